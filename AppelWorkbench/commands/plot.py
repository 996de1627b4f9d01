"""Send an HPGL file to a pen plotter on a serial port (flow control, progress, Ctrl-C pause, --resume)."""

from __future__ import annotations

import os


def add_arguments(p):
    from ..output.devices import HANDSHAKES
    p.add_argument("file", help="HPGL file (from bin/appel render --hpgl, or any HP-GL file)")
    p.add_argument("--port", required=True, help="serial port, e.g. /dev/ttyUSB0 (list them: bin/appel ports)")
    p.add_argument("--device", default="hp7475a", help="device profile name or .toml path (default hp7475a)")
    p.add_argument("--paper", help="paper of the profile the file was made for (default: the profile's)")
    p.add_argument("--handshake", choices=HANDSHAKES, help="flow control (default: the profile's; query = ESC.B)")
    p.add_argument("--baud", type=int, help="baud rate (default: the profile's)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted plot from its journal")
    p.add_argument("--journal", metavar="PATH", help="journal file (default FILE.journal)")
    p.add_argument("--timeout", type=float, default=10.0, metavar="S", help="longest wait for an answer (default 10)")
    p.add_argument("--throttle", type=float, default=0.8, metavar="F",
                   help="handshake none: assume the plotter runs at F x the profile's speeds (default 0.8)")
    p.add_argument("--no-progress", dest="progress", action="store_false", default=None, help="no progress bar")


def main(args):
    from ..engine.errors import InputError
    from ..output.devices import load_device
    from ..output.plotter import Journal, SendSettings, check_fits, journal_path_for, send_hpgl

    device = load_device(args.device)
    if not os.path.isfile(args.file):
        raise InputError(f"HPGL file {args.file} does not exist; make one with: bin/appel render MODEL --hpgl FILE")
    with open(args.file, encoding="ascii", errors="replace") as fh:
        text = fh.read()
    check_fits(text, device, args.paper)
    journal = args.journal or journal_path_for(args.file)
    if not args.resume and Journal.confirmed_in(journal) > 0:
        raise InputError(f"an unfinished plot of {args.file} left {journal}; continue it with --resume, "
                         "or delete the journal to start over")
    if not 0.05 <= args.throttle <= 1.0:
        raise InputError("--throttle must be between 0.05 and 1")
    settings = SendSettings(handshake=args.handshake or device.handshake, baud=args.baud or device.baud,
                            timeout_s=args.timeout, throttle=args.throttle, progress=args.progress)
    stats = send_hpgl(text, device, args.port, settings, journal, resume=args.resume,
                      source_name=os.path.abspath(args.file))
    start = f" (resumed at command {stats['resumed_from']})" if args.resume else ""
    print(f"plotted {args.file} on {args.port}{start}: {stats['bytes']} bytes, {stats['oa_queries']} confirmations")
    return 0
