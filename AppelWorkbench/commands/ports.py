"""List the serial ports a plotter can be on (pyserial's list_ports)."""

from __future__ import annotations


def add_arguments(p):
    p.add_argument("-v", "--verbose", action="store_true", help="also show the hardware id")


def main(args):
    from serial.tools import list_ports

    ports = sorted(list_ports.comports(), key=lambda p: p.device)
    if not ports:
        print("no serial ports found (a USB-serial adapter shows up as /dev/ttyUSB0 or /dev/ttyACM0)")
        return 0
    for p in ports:
        extra = f"  [{p.hwid}]" if args.verbose else ""
        print(f"{p.device}\t{p.description or '-'}{extra}")
    return 0
