"""Run a pen-plotter emulator on a pseudo-terminal: plot to it with bin/appel plot --port, see the result as SVG/PNG."""

from __future__ import annotations

import os
import sys
import time


def add_arguments(p):
    from ..output.devices import HANDSHAKES
    p.add_argument("--device", default="hp7475a", help="profile for units and speeds (default hp7475a)")
    p.add_argument("--buffer", type=int, default=256, metavar="BYTES", help="input buffer size (default 256)")
    p.add_argument("--handshake", choices=HANDSHAKES, default="query", help="flow control to honour (default query)")
    p.add_argument("--speed", type=float, metavar="MM_S", help="pen speed in mm/s (default: the profile's)")
    p.add_argument("--lift", type=float, metavar="S", help="pen lift/drop time in s (default: the profile's)")
    p.add_argument("--svg", metavar="FILE", help="write what was drawn as SVG (on exit)")
    p.add_argument("--png", metavar="FILE", help="write what was drawn as PNG (on exit)")
    p.add_argument("--link", metavar="PATH", help="also make PATH a symlink to the pty (a stable port name)")
    p.add_argument("--drop-after", type=int, metavar="N", help="drop the line after N bytes (fault injection)")
    p.add_argument("--fault", choices=("cable", "power"), default="cable",
                   help="what a drop is: cable (plotter keeps its buffer) or power (loses it)")
    p.add_argument("--lose-byte", type=int, action="append", default=[], metavar="N",
                   help="line noise: lose the N-th byte received (1 = the first); repeatable")
    p.add_argument("--exit-idle", type=float, metavar="S",
                   help="exit once S seconds pass with nothing to do after something was drawn")
    p.add_argument("--silent", action="store_true", help="never answer queries (a plotter that is off-line)")


def main(args):
    from ..engine.errors import InputError
    from ..output.devices import load_device
    from ..output.emulator import PlotterEmulator

    dev = load_device(args.device)
    if args.buffer < 16:
        raise InputError("--buffer must be at least 16 bytes")
    speed = args.speed or 10.0 * dev.pen_down_cm_s
    emu = PlotterEmulator(args.buffer, args.handshake, dev.units_per_mm, pen_down_mm_s=speed,
                          pen_up_mm_s=args.speed or 10.0 * dev.pen_up_cm_s, pen_lift_s=dev.pen_lift_s if args.lift is None else args.lift,
                          answers=not args.silent, drop_after=args.drop_after, fault=args.fault, lose_bytes=args.lose_byte,
                          log=lambda m: print(f"emulator: {m}", file=sys.stderr, flush=True))
    port = emu.start()
    if args.link:
        if os.path.lexists(args.link):
            os.unlink(args.link)
        os.symlink(port, args.link)
    print(f"plotter emulator ({dev.name} units, {args.buffer}-byte buffer, handshake {args.handshake}) on {port}",
          flush=True)
    last_bytes, last_change = -1, time.monotonic()
    try:
        while emu.error is None:
            time.sleep(0.05)
            if not emu.line_up and args.drop_after is not None and emu.bytes_received >= args.drop_after:
                emu.wait_idle(timeout=60)
                break
            busy = emu.buffer_has_command() or time.monotonic() < emu.busy_until
            if emu.bytes_received != last_bytes or busy:
                last_bytes, last_change = emu.bytes_received, time.monotonic()
            elif args.exit_idle and emu.segments and time.monotonic() - last_change >= args.exit_idle:
                break
    except KeyboardInterrupt:
        pass
    finally:
        emu.stop()
        if args.link and os.path.islink(args.link):
            os.unlink(args.link)
    if args.svg:
        emu.write_svg(args.svg)
    if args.png:
        emu.write_png(args.png)
    print(f"emulator: {len(emu.segments)} segments drawn, {emu.bytes_received} bytes received, "
          f"fullest buffer {emu.max_fill}/{args.buffer}", flush=True)
    if emu.error:
        print(f"emulator: {emu.error}", file=sys.stderr)
        return 1
    return 0
