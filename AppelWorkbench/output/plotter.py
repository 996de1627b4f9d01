"""Send HPGL to a plotter over a serial port without losing a stroke: flow control, progress, pause, resume.

Every mode inserts an `OA;` (output actual position) query every few dozen bytes. The plotter answers it
only after it has executed every command before it, so each answer confirms a prefix of the job; the
journal records the first unconfirmed command. The sender never has more than `window` bytes past the
last confirmation on the line, so after a fault `--resume` redraws at most the commands within one window
(plus the one being drawn): the bound on strokes drawn twice. Resume begins with ESC.K (discard a half
received command), IN, the pen, its speed and a pen-up move to where the first unconfirmed command starts.
"""

from __future__ import annotations

import collections
import hashlib
import json
import os
import signal
import sys
import time
from dataclasses import dataclass

import numpy as np

from ..engine.errors import InputError
from .devices import HANDSHAKES, Device
from .hpgl_interp import PenState, mnemonic, numbers, split_commands, step

ESC_B, ESC_L, ESC_K = b"\x1b.B", b"\x1b.L", b"\x1b.K"
OA = b"OA;"                   # the position query each confirmation rides on


def line_seconds(nbytes, baud):
    """Seconds a serial line needs for nbytes at baud (8N1: ten bits a byte)."""
    return 10.0 * nbytes / float(baud)


def confirm_interval(buffer_bytes, confirm_every=None):
    """Bytes of commands between two OA position queries: a quarter of the plotter's buffer by default."""
    return confirm_every or max(24, buffer_bytes // 4)


def oa_due(since, every, last):
    """An OA goes after a command once `every` bytes have been sent since the last one, and after the last."""
    return since >= every or last


def bytes_on_line(text, buffer_bytes, confirm_every=None):
    """Bytes a fresh job puts on the line for `text`: ESC.K and ESC.L first, the commands, and an OA
    after every confirmation interval and after the last (the sender's own rule); not the ESC.B
    queries of `query` mode (3 bytes each), whose number depends on how fast the pen drains the buffer."""
    every = confirm_interval(buffer_bytes, confirm_every)
    cmds = split_commands(text)
    total, since = len(ESC_K) + len(ESC_L), 0
    for i, c in enumerate(cmds):
        n = len(c.encode())
        total += n
        since += n
        if oa_due(since, every, i == len(cmds) - 1):
            total += len(OA)
            since = 0
    return total


class PlotterError(InputError):
    """The line or the plotter failed (missing or busy port, no answer, lost line); the journal is kept."""


@dataclass(frozen=True)
class SendSettings:
    handshake: str = "query"
    baud: int = 9600
    timeout_s: float = 10.0          # longest wait for any answer before giving up
    window: int | None = None        # bytes allowed past the last confirmation; None: buffer (query, none)
                                     # or 2 x buffer (xonxoff, rtscts, where the handshake holds the line)
    confirm_every: int | None = None  # bytes between OA queries; None: a quarter of the buffer
    throttle: float = 0.8            # "none": assume the plotter runs at this fraction of the profile's speeds
    pace_baud: bool = True           # never write faster than the baud rate (a pty has no wire)
    progress: bool | None = None     # None: when stderr is a terminal


def journal_path_for(path):
    return os.fspath(path) + ".journal"


class Journal:
    """Append-only JSON lines: a header naming the job, then {"confirmed": k} (commands [0, k) are drawn)."""

    def __init__(self, path, header):
        self.path, self.header = path, header
        self.confirmed = 0
        self._fh = None
        self._synced = 0.0

    @staticmethod
    def confirmed_in(path):
        """Commands a journal says are drawn (0 when it is missing or unreadable)."""
        try:
            with open(path, encoding="utf-8") as fh:
                return max([int(json.loads(l).get("confirmed", 0)) for l in fh if l.strip().startswith("{")] or [0])
        except (OSError, ValueError):
            return 0

    @staticmethod
    def read(path, header):
        if not os.path.isfile(path):
            raise InputError(f"no journal {path}: nothing to resume; plot without --resume")
        confirmed, head = 0, None
        with open(path, encoding="utf-8") as fh:
            for line in fh:
                try:
                    rec = json.loads(line)
                except ValueError:
                    break                      # a torn last line: everything before it stands
                if head is None:
                    head = rec
                elif "confirmed" in rec:
                    confirmed = max(confirmed, int(rec["confirmed"]))
        if head is None or head.get("sha256") != header["sha256"]:
            raise InputError(f"journal {path} belongs to another file or version of it; plot without --resume "
                             "(or delete the journal)")
        j = Journal(path, head)
        j.confirmed = confirmed
        return j

    def open(self, fresh):
        self._fh = open(self.path, "w" if fresh else "a", encoding="utf-8")
        if fresh:
            self._fh.write(json.dumps(self.header) + "\n")
            self._write({"confirmed": self.confirmed}, sync=True)

    def confirm(self, k):
        if k > self.confirmed:
            self.confirmed = k
            self._write({"confirmed": k, "t": round(time.time(), 3)}, sync=time.monotonic() - self._synced > 0.25)

    def _write(self, rec, sync):
        self._fh.write(json.dumps(rec) + "\n")
        self._fh.flush()
        if sync:
            os.fsync(self._fh.fileno())
            self._synced = time.monotonic()

    def close(self, done):
        if self._fh:
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self._fh.close()
            self._fh = None
        if done and os.path.exists(self.path):
            os.unlink(self.path)


def open_port(port, baud, handshake, timeout_s):
    """A pyserial port for the handshake; PlotterError with what to change when it is missing or busy."""
    import serial

    if handshake not in HANDSHAKES:
        raise InputError(f"--handshake must be one of {', '.join(HANDSHAKES)} (got {handshake!r})")
    if not os.path.exists(port) and not port.upper().startswith("COM"):
        raise PlotterError(f"serial port {port} does not exist; list the ports with: bin/appel ports")
    try:
        return serial.Serial(port, baudrate=baud, timeout=0.01, write_timeout=timeout_s,
                             xonxoff=(handshake == "xonxoff"), rtscts=(handshake == "rtscts"), exclusive=True)
    except serial.SerialException as e:
        text = str(e)
        if "lock" in text.lower() or "busy" in text.lower() or "Errno 16" in text:
            raise PlotterError(f"serial port {port} is busy (another program has it open); close that program "
                               "or choose another --port") from None
        raise PlotterError(f"cannot open serial port {port} ({text}); check --port and your permissions "
                           "(the dialout group)") from None


def command_duration_s(before: PenState, cmd, device: Device, factor=1.0):
    """Estimated time a plotter takes for one command, from the profile's speeds (factor < 1: slower)."""
    m = mnemonic(cmd)
    if m not in ("PU", "PD", "PA", "PR"):
        return 0.05 if m == "SP" else 0.0
    after, _ = step(before, cmd)
    v = numbers(cmd)
    pts = np.asarray(v[: len(v) // 2 * 2], float).reshape(-1, 2)
    if not after.absolute:
        pts = np.cumsum(pts, axis=0) + [before.x, before.y]
    path = np.vstack([[before.x, before.y], pts])
    dist = float(np.hypot(*np.diff(path, axis=0).T).sum()) / device.units_per_mm
    speed = 10.0 * ((after.speed or device.pen_down_cm_s) if after.down else device.pen_up_cm_s)
    return (dist / speed + (device.pen_lift_s if after.down != before.down else 0.0)) / factor


class Sender:
    """One plot job on one port."""

    def __init__(self, text, device: Device, port, settings: SendSettings, journal_file, source_name="job"):
        self.device, self.port, self.s = device, port, settings
        self.commands = split_commands(text)
        self.sha = hashlib.sha256(text.encode()).hexdigest()
        self.header = {"version": 1, "file": source_name, "sha256": self.sha, "commands": len(self.commands),
                       "device": device.name}
        self.journal_file = journal_file
        # The pen state before every command (and after the last), the estimated time of each, and whether
        # the pen's position is known there (after an absolute move) for checking the plotter's OA answers.
        self.before, st = [], PenState()
        self.durations = []
        self.position_known, known, integral = [], False, True
        for c in self.commands:
            self.before.append(st)
            self.position_known.append(known)
            self.durations.append(command_duration_s(st, c, device))
            st, _ = step(st, c)
            if mnemonic(c) in ("PU", "PD", "PA", "PR"):
                v = numbers(c)
                integral = integral and all(float(x).is_integer() for x in v)
                known = known or (bool(v) and st.absolute)
        self.before.append(st)
        self.position_known.append(known)
        # Integer coordinates (every file we write): the plotter's position must match to the unit. Fractional
        # ones are rounded by the plotter in ways of its own, so they are not checked.
        self.check_position = integral
        self.remaining_s = np.r_[np.cumsum(self.durations[::-1])[::-1], 0.0]
        self.paused = False
        self.interrupts = 0
        self.stats = {"bytes": 0, "oa_queries": 0, "esc_b_queries": 0, "resumed_from": 0}

    # -- the line ---------------------------------------------------------------------------------------
    def _write(self, data: bytes):
        import serial
        try:
            if self.s.pace_baud and self.s.handshake != "rtscts":
                # The timing of a real line (10 bits a byte) in small writes, so an XOFF stops us quickly.
                for i in range(0, len(data), 16):
                    part = data[i:i + 16]
                    now = time.monotonic()
                    # (5 ms of credit so an oversleep does not slow the average below the baud rate)
                    self.line_free_at = max(self.line_free_at, now - 0.005) + line_seconds(len(part), self.s.baud)
                    if self.line_free_at - now > 0.002:
                        time.sleep(self.line_free_at - now)
                    self.ser.write(part)
                    self._read_answers()
            else:
                self.ser.write(data)
        except serial.SerialTimeoutException:
            raise PlotterError(f"the plotter on {self.port} held the line (XOFF or CTS) for {self.s.timeout_s:g} s; "
                               "check the pen and paper, then run again with --resume") from None
        except (serial.SerialException, OSError) as e:
            raise self._lost(e) from None

    def _lost(self, e):
        return PlotterError(f"lost the plotter on {self.port} after command {self.journal.confirmed} of "
                            f"{len(self.commands)} ({e}); journal kept: fix the cable or power, then run the "
                            "same command with --resume")

    def _read_answers(self):
        import serial
        try:
            n = self.ser.in_waiting
            data = self.ser.read(n) if n else b""
        except (serial.SerialException, OSError) as e:
            raise self._lost(e) from None
        self.rx += data
        while b"\r" in self.rx:
            line, _, self.rx = self.rx.partition(b"\r")
            fields = line.strip().replace(b"\n", b"").split(b",")
            if len(fields) >= 3 and self.pending_oa:
                offset, done_after, at = self.pending_oa.popleft()
                self._check_position(fields, at)
                self.confirmed_offset = max(self.confirmed_offset, offset)
                self.journal.confirm(done_after)
            elif len(fields) == 1 and fields[0].strip().lstrip(b"-").isdigit():
                self.numbers.append(int(fields[0]))

    def _check_position(self, fields, at):
        """An OA answer is the pen's position once everything before it has run: where the file puts it. A
        byte lost or garbled on the line moves it (a relative move carries the error on), so a mismatch stops
        the job before more is drawn astray: the plotter's buffer is discarded and the pen lifted; the journal
        keeps the last position that matched, and --resume redraws from there after an absolute move."""
        if not (self.check_position and self.position_known[at]):
            return
        try:
            x, y = int(fields[0]), int(fields[1])
        except ValueError:
            return
        want = self.before[at]
        if abs(x - want.x) <= 0.5 and abs(y - want.y) <= 0.5:
            return
        try:
            self.ser.write(ESC_K + b"PU;")   # not self._write: it reads answers while it paces
        except Exception:
            pass
        raise PlotterError(f"the plotter reports its pen at ({x},{y}) where the file puts it at ({want.x:.0f},{want.y:.0f}) "
                           f"(before command {at}): bytes were lost or garbled on the line; check the cable, the "
                           "baud rate and the handshake, then run the same command with --resume (it redraws from "
                           f"command {self.journal.confirmed})")

    def _ask(self, query: bytes, what):
        """Send a device-control query and wait for its numeric answer."""
        self.numbers.clear()
        self._write(query)
        t_end = time.monotonic() + self.s.timeout_s
        while not self.numbers:
            if time.monotonic() > t_end:
                raise PlotterError(f"the plotter on {self.port} did not answer {what} within {self.s.timeout_s:g} s; "
                                   "check that it is on and online, the cable and the baud rate "
                                   f"({self.s.baud}); journal kept")
            self._read_answers()
            time.sleep(0.002)
        return self.numbers.pop(0)

    # -- the job ----------------------------------------------------------------------------------------
    def run(self, resume=False, on_progress=None):
        start = 0
        previous = Journal.read(self.journal_file, self.header) if resume else None
        self.ser = open_port(self.port, self.s.baud, self.s.handshake, self.s.timeout_s)
        if previous is not None:
            self.journal = previous
            start = self.journal.confirmed
            self.journal.open(fresh=False)
        else:
            self.journal = Journal(self.journal_file, self.header)
            self.journal.open(fresh=True)
        self.stats["resumed_from"] = start
        self.rx, self.numbers, self.pending_oa = b"", [], collections.deque()
        self.line_free_at = 0.0
        old = signal.signal(signal.SIGINT, self._on_sigint) if _main_thread() else None
        done = False
        try:
            self.ser.reset_input_buffer()
            self._write(ESC_K)                      # drop a half-received command from before a fault
            size = self._ask(ESC_L, "the buffer-size query ESC.L")
            self.buffer = max(16, size if size > 0 else self.device.buffer_bytes)
            big = self.s.handshake in ("xonxoff", "rtscts")
            self.window = self.s.window or (2 * self.buffer if big else self.buffer)
            self.confirm_every = confirm_interval(self.buffer, self.s.confirm_every)
            self._stream(start, on_progress)
            done = True
        finally:
            if old is not None:
                signal.signal(signal.SIGINT, old)
            try:
                self.ser.close()
            except Exception:
                pass
            self.journal.close(done)
        return self.stats

    def _preamble(self, k):
        """Commands that put the plotter in the state before command k (after a fault: pen up, repositioned)."""
        if k == 0:
            return []
        st = self.before[k]
        out = ["IN;", "PU;"]
        if st.pen:
            out.append(f"SP{st.pen};")
        if st.speed:
            out.append(f"VS{st.speed:g};")
        out.append(f"PU{int(round(st.x))},{int(round(st.y))};")   # absolute: IN resets to PA
        if not st.absolute:
            out.append("PR;")                                   # the moves after k are relative
        if st.down:
            out.append("PD;")
        return out

    def _stream(self, start, on_progress):
        # The stream: (bytes, command index or -1 for the preamble, first command not done once it has run).
        pieces = [(c.encode(), -1, start) for c in self._preamble(start)]
        pieces += [(c.encode(), k, k + 1) for k, c in enumerate(self.commands) if k >= start]
        self.sent, self.confirmed_offset, self.sent_cmd = 0, 0, start
        since_oa, free_budget = 0, 0
        sim_free_at, sim_queue = time.monotonic(), collections.deque()   # "none": the modelled plotter
        last_progress = 0.0
        for i, (data, k, done_after) in enumerate(pieces):
            if self.paused:
                self._pause(done_after - 1 if k >= 0 else start)
            # Window: never more than `window` bytes past the last confirmation (every mode).
            while self.sent - self.confirmed_offset + len(data) > self.window:
                self._wait_confirmation()
            if self.s.handshake == "query":
                # Ask for the free space and spend at most half of it (Chiplotle, hpplot).
                while free_budget < len(data):
                    free = self._ask(ESC_B, "the buffer-space query ESC.B")
                    self.stats["esc_b_queries"] += 1
                    free_budget = free // 2
                    if free_budget < len(data):
                        time.sleep(0.003)           # let the pen make room
                free_budget -= len(data)
            elif self.s.handshake == "none":
                # Throttle: model the plotter draining at `throttle` x the profile's speeds; keep it half full.
                while True:
                    now = time.monotonic()
                    while sim_queue and sim_queue[0][0] <= now:
                        sim_queue.popleft()
                    if sum(n for _, n in sim_queue) + len(data) <= self.buffer // 2:
                        break
                    time.sleep(min(0.01, max(0.0005, sim_queue[0][0] - now)))
                    self._read_answers()
                dur = self.durations[k] / self.s.throttle if k >= 0 else 0.05
                start_t = max(sim_free_at, time.monotonic())
                sim_queue.append((start_t, len(data)))
                sim_free_at = start_t + dur
            self._write(data)
            self.sent += len(data)
            self.sent_cmd = max(self.sent_cmd, done_after)
            since_oa += len(data)
            self.stats["bytes"] += len(data)
            if oa_due(since_oa, self.confirm_every, i == len(pieces) - 1):
                self._send_oa(done_after)
                since_oa = 0
                if self.s.handshake == "query":
                    free_budget -= len(OA)
            self._read_answers()
            if on_progress and time.monotonic() - last_progress > 0.2:
                last_progress = time.monotonic()
                on_progress(self.journal.confirmed, len(self.commands), self.remaining_s[self.journal.confirmed])
        # Wait for the last confirmation: everything executed.
        while self.pending_oa:
            self._wait_confirmation()
        if on_progress:
            on_progress(self.journal.confirmed, len(self.commands), 0.0)

    def _send_oa(self, done_after, at=None):
        """OA after the bytes sent so far: its answer confirms the commands before done_after, and is the
        pen's position before command `at` (all sent; done_after unless the pause asks)."""
        # Registered before writing: a quick plotter can answer while the bytes are still being paced out.
        self.sent += len(OA)
        self.stats["oa_queries"] += 1
        self.pending_oa.append((self.sent, done_after, done_after if at is None else at))
        self._write(OA)

    def _wait_confirmation(self):
        """Wait for the next OA answer; the plotter may first have to draw up to a window of commands."""
        if not self.pending_oa:
            return
        busy = self.remaining_s[self.journal.confirmed] - self.remaining_s[min(self.sent_cmd, len(self.commands))]
        limit = self.s.timeout_s + 2.0 * busy / max(self.s.throttle, 0.1)
        t_end = time.monotonic() + limit
        n = len(self.pending_oa)
        while len(self.pending_oa) == n:
            if time.monotonic() > t_end:
                raise PlotterError(f"the plotter on {self.port} did not answer a position query (OA) within "
                                   f"{limit:.0f} s; journal kept: check it, then run again with --resume")
            self._read_answers()
            time.sleep(0.002)

    def _on_sigint(self, signum, frame):
        self.interrupts += 1
        if self.interrupts > 1 or self.paused:
            raise KeyboardInterrupt
        self.paused = True

    def _pause(self, next_cmd):
        """Ctrl-C: lift the pen after the command in progress, wait for it, then continue or stop."""
        self._write(b"PU;")
        self.sent += 3
        self._send_oa(self.journal.confirmed, at=self.sent_cmd)   # only to wait for the pen: confirms nothing new
        while self.pending_oa:
            self._wait_confirmation()
        print(f"\npaused with the pen up before command {next_cmd} of {len(self.commands)}; "
              "Enter continues, q then Enter stops (continue later with --resume)", file=sys.stderr, flush=True)
        answer = sys.stdin.readline() if sys.stdin and sys.stdin.isatty() else "q"
        if answer.strip().lower().startswith("q"):
            raise PlotterError(f"stopped by the user before command {next_cmd} of {len(self.commands)}; "
                               "journal kept: run the same command with --resume to continue")
        self.paused = False
        self.interrupts = 0


def _main_thread():
    import threading
    return threading.current_thread() is threading.main_thread()


def progress_printer(stream=sys.stderr, width=30):
    """A one-line progress bar with the estimated time left (from the profile's speeds)."""
    def show(done, total, left_s):
        frac = done / total if total else 1.0
        bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
        m, s = divmod(int(round(left_s)), 60)
        stream.write(f"\r[{bar}] {100 * frac:5.1f}%  {done}/{total} commands  {m}:{s:02d} left ")
        if done >= total:
            stream.write("\n")
        stream.flush()
    return show


def check_fits(text, device: Device, paper=None):
    """InputError when the HPGL moves outside the device's paper range (nothing is sent)."""
    p = device.paper(paper)
    st, lo, hi = PenState(), [np.inf, np.inf], [-np.inf, -np.inf]
    for c in split_commands(text):
        st, _ = step(st, c)
        if mnemonic(c) in ("PU", "PD", "PA", "PR"):
            lo = [min(lo[0], st.x), min(lo[1], st.y)]
            hi = [max(hi[0], st.x), max(hi[1], st.y)]
    if np.isfinite(lo[0]) and (lo[0] < p.x[0] or lo[1] < p.y[0] or hi[0] > p.x[1] or hi[1] > p.y[1]):
        raise InputError(f"the HPGL reaches ({lo[0]:.0f},{lo[1]:.0f})-({hi[0]:.0f},{hi[1]:.0f}) but {device.name} paper "
                         f"{p.name} is ({p.x[0]},{p.y[0]})-({p.x[1]},{p.y[1]}); use a larger --paper or export the "
                         "drawing again for this paper")


def send_hpgl(text, device: Device, port, settings: SendSettings | None = None, journal_file=None, resume=False,
              progress=None, source_name="job"):
    """Plot HPGL text on `port` (the GUI's Send to plotter and `bin/appel plot`). Returns the sender's stats."""
    settings = settings or SendSettings(handshake=device.handshake, baud=device.baud)
    if journal_file is None:
        journal_file = os.path.join(os.path.expanduser("~"), ".cache", "appel", "plot.journal")
        os.makedirs(os.path.dirname(journal_file), exist_ok=True)
    if progress is None and (settings.progress or (settings.progress is None and sys.stderr.isatty())):
        progress = progress_printer()
    sender = Sender(text, device, port, settings, journal_file, source_name)
    return sender.run(resume=resume, on_progress=progress or None)
