"""A pen-plotter emulator on a pseudo-terminal: small input buffer drained at pen speed, ESC.B answers,
XON/XOFF or CTS-style backpressure, loud overflow, line drops for fault injection, SVG/PNG of what it drew."""

from __future__ import annotations

import os
import fcntl
import select
import struct
import termios
import sys
import threading
import time
import tty

import numpy as np

from ..engine.drawing import Drawing
from .hpgl_interp import PenState, mnemonic, step

XON, XOFF = b"\x11", b"\x13"
UART_FIFO = 16          # bytes a UART still sends after it is told to stop
XOFF_SLACK = 512        # bytes a sender may queue after an XOFF reached it before we call it ignored
FAULTS = ("cable", "power")


class EmulatorOverflow(RuntimeError):
    pass


class PlotterEmulator:
    """Plays a plotter at the master end of a pty; the sender opens `port` (the slave) like a serial port.

    handshake: "query"/"none" read everything (the sender must not overflow), "xonxoff" sends XOFF when free
    space falls under xoff_free and XON at xon_free, "rtscts" stops reading when the buffer is full (CTS low).
    drop_after: the line drops after this many bytes; fault "cable" keeps the buffer and pen state (the plotter
    drains what it has), "power" loses them (a power cycle).
    lose_bytes: byte numbers (1 = the first received) that line noise loses: the rest arrives, that byte never.
    """

    def __init__(self, buffer_bytes=256, handshake="query", units_per_mm=40.0, pen_down_mm_s=400.0,
                 pen_up_mm_s=None, pen_lift_s=0.0, time_scale=1.0, answers=True, drop_after=None, fault="cable",
                 xoff_free=None, xon_free=None, log=None, lose_bytes=(), record=False):
        if fault not in FAULTS:
            raise ValueError(f"fault must be one of {FAULTS}")
        self.size = int(buffer_bytes)
        self.handshake = handshake
        self.units_per_mm = float(units_per_mm)
        self.pen_down_mm_s = float(pen_down_mm_s)
        self.pen_up_mm_s = float(pen_up_mm_s or pen_down_mm_s)
        self.pen_lift_s = float(pen_lift_s)
        self.time_scale = float(time_scale)
        self.answers = answers
        self.drop_after = drop_after
        self.fault = fault
        self.lose_bytes = frozenset(int(k) for k in lose_bytes)
        self.received = bytearray() if record else None     # every byte off the line, lost ones too (tests)
        self.xoff_free = self.size // 2 if xoff_free is None else int(xoff_free)
        self.xon_free = (3 * self.size) // 4 if xon_free is None else int(xon_free)
        self.log = log
        self.buffer = bytearray()
        self.escape = bytearray()            # a device-control sequence being received
        self.state = PenState()
        self.segments = []                   # (x0, y0, x1, y1, pen) plotter units, in drawing order
        self.commands_done = 0
        self.bytes_received = 0
        self.max_fill = 0
        self.error = None
        self.line_up = False
        self.xoff_sent = False
        self.xoff_at = 0
        self.queued_at_xoff = 0
        self.most_after_xoff = 0          # most bytes that arrived after an XOFF (the sender's reaction)
        self.busy_until = 0.0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = None
        self.master = None
        self.port = None

    # -- line -------------------------------------------------------------------------------------------
    def start(self):
        """Open a fresh pty and serve it from a thread; returns the port path the sender opens."""
        self.master, slave = os.openpty()
        tty.setraw(slave)
        self.port = os.ttyname(slave)
        os.close(slave)
        self.line_up = True
        self.xoff_sent = False
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="plotter-emulator", daemon=True)
        self._thread.start()
        return self.port

    def reconnect(self, drop_after=None):
        """A new line after a drop (the cable plugged back in, or the plotter powered up again)."""
        self.stop(close_only=True)
        self.drop_after = None if drop_after is None else self.bytes_received + drop_after
        return self.start()

    def stop(self, close_only=False):
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(5)
        self._thread = None
        self._drop()

    def _drop(self):
        if self.master is not None:
            try:
                os.close(self.master)
            except OSError:
                pass
        self.master = None
        self.line_up = False

    def free(self):
        return self.size - len(self.buffer)

    # -- the loop ---------------------------------------------------------------------------------------
    def _run(self):
        try:
            while not self._stop.is_set():
                now = time.monotonic()
                wait = max(0.0, min(0.02, self.busy_until - now)) if self.busy_until > now else 0.02
                can_read = self.line_up and not (self.handshake == "rtscts" and self.free() <= 0)
                fds = [self.master] if can_read else []
                r, _, _ = select.select(fds, [], [], wait) if fds else ([], [], time.sleep(wait))
                if r:
                    self._receive()
                self._execute()
                self._flow()
                if not self.line_up and not self.buffer_has_command() and time.monotonic() >= self.busy_until:
                    if self._stop.wait(0.01):
                        break
        except EmulatorOverflow as e:
            self._fail(str(e))
        except Exception as e:           # the emulator must never die silently
            self._fail(f"plotter emulator crashed: {e!r}")

    def _fail(self, msg):
        self.error = msg
        print(f"plotter emulator: {msg}", file=sys.stderr, flush=True)
        self._drop()
        self._stop.set()

    def _queued(self):
        """Bytes the sender has written that wait in the pty (the host's transmit queue)."""
        return struct.unpack("i", fcntl.ioctl(self.master, termios.FIONREAD, b"\0\0\0\0"))[0]

    def _receive(self):
        want = 4096 if self.handshake != "rtscts" else max(0, self.free())
        if self.handshake == "xonxoff" and self.xoff_sent:
            # After XOFF the host's transmitter stops: what waits in the pty stays there, but for a UART's
            # FIFO. A sender that ignores XOFF keeps queueing: that is an error, reported loudly.
            queued = self._queued()
            if queued - self.queued_at_xoff > XOFF_SLACK:
                raise EmulatorOverflow(f"OVERFLOW: the sender ignored XOFF ({queued - self.queued_at_xoff} bytes "
                                       "written after it)")
            want = min(want, max(0, UART_FIFO - (self.bytes_received - self.xoff_at)))
            if want == 0:
                time.sleep(0.002)
                return
        elif self.handshake == "xonxoff":
            want = min(want, max(1, self.free() - self.xoff_free + 1))    # up to the XOFF threshold
        if self.drop_after is not None:
            want = min(want, self.drop_after - self.bytes_received)
        if want <= 0:
            return self._line_drop()
        try:
            data = os.read(self.master, want)
        except OSError:                   # the sender closed its end: nothing more to read for now
            data = b""
        if not data:
            time.sleep(0.005)
            return
        for b in data:
            self.bytes_received += 1
            if self.received is not None:
                self.received.append(b)
            if self.bytes_received in self.lose_bytes:
                if self.log:
                    self.log(f"line noise: byte {self.bytes_received} ({chr(b)!r}) lost")
                continue
            self._byte(b)
            if self.xoff_sent:
                self.most_after_xoff = max(self.most_after_xoff, self.bytes_received - self.xoff_at)
            if self.handshake == "xonxoff" and not self.xoff_sent and self.free() < self.xoff_free:
                self._flow()              # XOFF as soon as the threshold is crossed, byte by byte
        self.max_fill = max(self.max_fill, len(self.buffer))
        if self.drop_after is not None and self.bytes_received >= self.drop_after:
            self._line_drop()

    def _line_drop(self):
        if self.log:
            self.log(f"line dropped after {self.bytes_received} bytes ({self.fault})")
        self._drop()
        if self.fault == "power":
            self.buffer.clear()
            self.escape.clear()
            self.state = PenState()
            self.busy_until = 0.0

    def _byte(self, b):
        # Device-control escapes are acted on at once and never enter the buffer (HP 7475A manual, ch. 10).
        if self.escape or b == 0x1B:
            if b == 0x1B:
                self.escape.clear()       # an ESC starts a new sequence (one cut off by a line drop is dropped)
            self.escape.append(b)
            self._escape()
            return
        if len(self.buffer) >= self.size:
            raise EmulatorOverflow(f"OVERFLOW: byte {self.bytes_received} arrived with the {self.size}-byte buffer "
                                   f"full (handshake {self.handshake}); the sender outran the plotter")
        self.buffer.append(b)

    def _escape(self):
        e = bytes(self.escape)
        if len(e) < 3:
            if len(e) == 2 and e[1:2] != b".":
                self.escape.clear()
            return
        code = e[2:3]
        if code in b"@HIMNST":            # parameterised forms end with ':' (or the next escape)
            if not e.endswith(b":") and len(e) < 40:
                return
        self.escape.clear()
        reply = None
        if code == b"B":
            reply = f"{self.free()}\r"
        elif code == b"L":
            reply = f"{self.size}\r"
        elif code == b"O":
            reply = f"{0 if not self.buffer else 8}\r"
        elif code == b"E":
            reply = "0\r"
        elif code == b"K":                # abort graphics: discard the buffer and any half-received command
            self.buffer.clear()
        elif code == b"R":                # reset handshake state
            pass
        if reply is not None and self.answers and self.line_up:
            self._send(reply.encode())

    def _send(self, data):
        try:
            os.write(self.master, data)
        except OSError:
            pass

    def buffer_has_command(self):
        return b";" in self.buffer or b"\x03" in self.buffer

    def _take_command(self):
        """The next complete command from the buffer (removed: its bytes are free again), or None."""
        while self.buffer and self.buffer[0] in b" \t\r\n;":
            del self.buffer[0]
        if not self.buffer:
            return None
        term = b"\x03" if bytes(self.buffer[:2]).upper() == b"LB" else b";"
        j = self.buffer.find(term)
        if j < 0:
            return None
        cmd = bytes(self.buffer[: j + 1]).decode("ascii", "replace")
        del self.buffer[: j + 1]
        return cmd

    def _execute(self):
        while time.monotonic() >= self.busy_until:
            with self._lock:
                cmd = self._take_command()
                if cmd is None:
                    return
                before = self.state
                self.state, segs = step(self.state, cmd)
                self.segments.extend(segs)
                self.commands_done += 1
            if mnemonic(cmd) == "OA" and self.answers and self.line_up:
                s = self.state
                self._send(f"{int(round(s.x))},{int(round(s.y))},{1 if s.down else 0}\r".encode())
            self.busy_until = time.monotonic() + self._duration(before, cmd) * self.time_scale

    def _duration(self, before, cmd):
        m = mnemonic(cmd)
        if m not in ("PU", "PD", "PA", "PR"):
            return 0.0
        after, _ = step(before, cmd)
        from .hpgl_interp import numbers
        v = numbers(cmd)
        x, y, dist = before.x, before.y, 0.0
        for k in range(0, len(v) - 1, 2):
            nx, ny = (v[k], v[k + 1]) if after.absolute else (x + v[k], y + v[k + 1])
            dist += float(np.hypot(nx - x, ny - y))
            x, y = nx, ny
        speed = (10.0 * after.speed if (after.down and after.speed) else
                 (self.pen_down_mm_s if after.down else self.pen_up_mm_s))
        lift = self.pen_lift_s if after.down != before.down else 0.0
        return dist / self.units_per_mm / speed + lift

    def _flow(self):
        if self.handshake != "xonxoff" or not self.line_up:
            return
        free = self.free()
        if not self.xoff_sent and free < self.xoff_free:
            self._send(XOFF)
            self.xoff_sent = True
            self.xoff_at = self.bytes_received
            self.queued_at_xoff = self._queued()
        elif self.xoff_sent and free >= self.xon_free:
            self._send(XON)
            self.xoff_sent = False

    # -- results ----------------------------------------------------------------------------------------
    def wait_idle(self, timeout=30.0, settle=0.2):
        """Wait until the buffer is empty and the pen has stopped for `settle` seconds; False on timeout."""
        t_end = time.monotonic() + timeout
        quiet_since = None
        while time.monotonic() < t_end:
            idle = not self.buffer_has_command() and time.monotonic() >= self.busy_until
            if idle:
                quiet_since = quiet_since or time.monotonic()
                if time.monotonic() - quiet_since >= settle:
                    return True
            else:
                quiet_since = None
            time.sleep(0.01)
        return False

    def segments_mm(self):
        s = np.asarray([seg[:4] for seg in self.segments], float).reshape(-1, 4)
        return s / self.units_per_mm

    def to_drawing(self):
        """What the pens drew, as a Drawing (one layer per pen, page mm = plotter units / units_per_mm)."""
        seg = self.segments_mm()
        pens = np.asarray([s[4] for s in self.segments], int)
        w = float(seg[:, 0::2].max()) + 5 if len(seg) else 10.0
        h = float(seg[:, 1::2].max()) + 5 if len(seg) else 10.0
        d = Drawing(w, h, meta={"source": "plotter emulator"})
        for pen in sorted(set(pens.tolist())):
            layer = d.layer(f"pen{pen}")
            for s in seg[pens == pen]:
                layer.add(s.reshape(2, 2))
        return d

    def write_svg(self, path):
        from .atomic import atomic_write
        from .svg import drawing_to_svg
        atomic_write(path, drawing_to_svg(self.to_drawing(), title="what the plotter emulator drew"))

    def write_png(self, path, dpi=100.0):
        from .atomic import atomic_write
        from .raster import png_bytes, rasterize
        atomic_write(path, png_bytes(rasterize(self.to_drawing(), dpi=dpi, antialias=True)), mode="wb")

