"""A small HPGL interpreter: split text into commands and track pen state (used by the sender and the emulator)."""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

_NUM = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def split_commands(text: str):
    """Commands with their terminator (';', or ETX for LB) and the line break that follows, in order."""
    out, i, n = [], 0, len(text)
    while i < n:
        while i < n and text[i] in " \t\r\n;":
            i += 1
        if i >= n:
            break
        if text[i] == "\x1b":                       # device-control escape: ESC . X [params] [:]
            j = i + 3
            while j < n and text[j - 1] != ":" and text[j] not in "\x1b" and text[j].isascii() and \
                    (text[j].isdigit() or text[j] in ";:"):
                j += 1
            out.append(text[i:j])
            i = j
            continue
        term = "\x03" if text[i:i + 2].upper() == "LB" else ";"
        j = text.find(term, i)
        j = n if j < 0 else j + 1
        while j < n and text[j] in "\r\n":
            j += 1
        out.append(text[i:j])
        i = j
    return out


def mnemonic(cmd: str):
    return cmd[:2].upper() if cmd and cmd[0] != "\x1b" else cmd[:3]


def numbers(cmd: str):
    return [float(v) for v in _NUM.findall(cmd[2:].split("\x03")[0])]


@dataclass(frozen=True)
class PenState:
    pen: int = 0
    down: bool = False
    x: float = 0.0
    y: float = 0.0
    absolute: bool = True
    speed: float | None = None     # VS cm/s; None = the device's default


def step(state: PenState, cmd: str):
    """State after one command and the segments it drew [(x0, y0, x1, y1, pen), ...]."""
    m = mnemonic(cmd)
    if m == "IN" or m == "DF":
        return PenState(pen=state.pen if m == "DF" else state.pen, x=state.x, y=state.y), []
    if m == "SP":
        v = numbers(cmd)
        return replace(state, pen=int(v[0]) if v else 0, down=False), []
    if m == "VS":
        v = numbers(cmd)
        return replace(state, speed=v[0] if v else None), []
    if m in ("PU", "PD", "PA", "PR"):
        down = {"PU": False, "PD": True}.get(m, state.down)
        absolute = {"PA": True, "PR": False}.get(m, state.absolute)
        v = numbers(cmd)
        segs = []
        x, y = state.x, state.y
        for k in range(0, len(v) - 1, 2):
            nx, ny = (v[k], v[k + 1]) if absolute else (x + v[k], y + v[k + 1])
            if down and state.pen > 0:
                segs.append((x, y, nx, ny, state.pen))
            x, y = nx, ny
        return replace(state, down=down, absolute=absolute, x=x, y=y), segs
    return state, []
