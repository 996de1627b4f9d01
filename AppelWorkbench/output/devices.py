"""Plotter device profiles (resources/plotters/*.toml): load, validate field by field, list."""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field

from ..engine.errors import InputError

PROFILE_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                           "resources", "plotters")
HANDSHAKES = ("query", "xonxoff", "rtscts", "none")
ORIGINS = ("lower-left", "center")
PAPER_ALIASES = {"ANSI_A": "A", "ANSI-A": "A", "LETTER": "A", "ANSI_B": "B", "ANSI-B": "B", "TABLOID": "B",
                 "LEDGER": "B"}


class DeviceError(InputError):
    """A profile with bad fields: the message lists each one (one line), `problems` keeps them apart."""

    def __init__(self, source, problems):
        self.problems = list(problems)
        super().__init__(f"{source}: " + "; ".join(self.problems))


@dataclass(frozen=True)
class Paper:
    name: str
    x: tuple      # (min, max) plotter units
    y: tuple

    def size_mm(self, units_per_mm):
        return (self.x[1] - self.x[0]) / units_per_mm, (self.y[1] - self.y[0]) / units_per_mm


@dataclass(frozen=True)
class Device:
    name: str
    model: str
    language: str
    units_per_mm: float
    pens: int
    origin: str
    x_direction: int
    y_direction: int
    rotation: int
    default_paper: str
    buffer_bytes: int
    max_command_bytes: int
    pen_down_cm_s: float
    pen_up_cm_s: float
    pen_lift_s: float
    vs_max_cm_s: float | None
    baud: int
    handshake: str
    papers: dict = field(default_factory=dict)
    pen_speeds: dict = field(default_factory=dict)   # pen -> VS cm/s
    source: str = ""

    def paper(self, name=None):
        key = (name or self.default_paper).strip().upper().replace(" ", "_")
        key = PAPER_ALIASES.get(key, key)
        if key not in self.papers:
            raise InputError(f"device {self.name} has no paper {name!r}; use --paper with one of: "
                             f"{', '.join(self.papers)}")
        return self.papers[key]


# field -> (kind, required); kinds check the value and say what they expect.
_TOP = {
    "name": ("str", True), "model": ("str", False), "language": ("language", True),
    "units_per_mm": ("positive", True), "pens": ("pens", True), "origin": ("origin", False),
    "x_direction": ("direction", False), "y_direction": ("direction", False), "rotation": ("rotation", False),
    "default_paper": ("str", False), "buffer_bytes": ("buffer", False), "max_command_bytes": ("command", False),
    "speed": ("table", True), "serial": ("table", False), "paper": ("table", True), "pen_speeds": ("table", False),
}
_SPEED = {"pen_down_cm_s": ("positive", True), "pen_up_cm_s": ("positive", True),
          "pen_lift_s": ("nonnegative", True), "vs_max_cm_s": ("positive", False)}
_SERIAL = {"baud": ("baud", False), "handshake": ("handshake", False)}


def _check(kind, v):
    """None when v is a valid `kind`, else what was expected."""
    num = isinstance(v, (int, float)) and not isinstance(v, bool)
    if kind == "str":
        return None if isinstance(v, str) and v.strip() else "a non-empty string"
    if kind == "table":
        return None if isinstance(v, dict) else "a table ([section])"
    if kind == "positive":
        return None if num and v > 0 and v == v and v != float("inf") else "a positive number"
    if kind == "nonnegative":
        return None if num and v >= 0 and v != float("inf") else "a number >= 0"
    if kind == "pens":
        return None if isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 256 else "an integer 1..256"
    if kind == "direction":
        return None if v in (1, -1) and not isinstance(v, bool) else "1 or -1"
    if kind == "rotation":
        return None if v in (0, 90, 180, 270) and not isinstance(v, bool) else "0, 90, 180 or 270"
    if kind == "origin":
        return None if v in ORIGINS else " or ".join(repr(o) for o in ORIGINS)
    if kind == "language":
        return None if v in ("HP-GL", "HP-GL/2") else "'HP-GL' or 'HP-GL/2'"
    if kind == "handshake":
        return None if v in HANDSHAKES else "one of " + ", ".join(HANDSHAKES)
    if kind == "baud":
        return None if isinstance(v, int) and not isinstance(v, bool) and 50 <= v <= 4_000_000 else "a baud rate such as 9600"
    if kind == "buffer":
        return None if isinstance(v, int) and not isinstance(v, bool) and 16 <= v <= 1 << 24 else "an integer >= 16 (bytes)"
    if kind == "command":
        return None if isinstance(v, int) and not isinstance(v, bool) and 24 <= v <= 4096 else "an integer 24..4096 (bytes)"
    raise AssertionError(kind)


def _fields(table, spec, prefix, problems):
    for key in table:
        if key not in spec:
            problems.append(f"unknown field {prefix}{key!r} (known: {', '.join(spec)})")
    for key, (kind, required) in spec.items():
        if key not in table:
            if required:
                problems.append(f"missing field {prefix}{key} ({_check(kind, object()) or kind})")
            continue
        why = _check(kind, table[key])
        if why:
            problems.append(f"{prefix}{key} must be {why} (got {table[key]!r})")


def parse_device(data: dict, source="profile") -> Device:
    """A Device from a parsed TOML table; DeviceError naming every bad field."""
    problems = []
    _fields(data, _TOP, "", problems)
    speed = data.get("speed") if isinstance(data.get("speed"), dict) else {}
    serial = data.get("serial") if isinstance(data.get("serial"), dict) else {}
    _fields(speed, _SPEED, "speed.", problems)
    _fields(serial, _SERIAL, "serial.", problems)
    papers = {}
    paper_tab = data.get("paper") if isinstance(data.get("paper"), dict) else {}
    if "paper" in data and not paper_tab:
        problems.append("paper must hold at least one [paper.NAME] with x = [min, max] and y = [min, max]")
    for pname, p in paper_tab.items():
        if not isinstance(p, dict):
            problems.append(f"paper.{pname} must be a table with x and y")
            continue
        rng = {}
        for axis in ("x", "y"):
            v = p.get(axis)
            ok = (isinstance(v, list) and len(v) == 2 and all(isinstance(c, int) and not isinstance(c, bool) for c in v)
                  and v[0] < v[1])
            if not ok:
                problems.append(f"paper.{pname}.{axis} must be [min, max] integer plotter units with min < max "
                                f"(got {v!r})")
            rng[axis] = tuple(v) if ok else None
        extra = set(p) - {"x", "y"}
        if extra:
            problems.append(f"unknown field paper.{pname}.{sorted(extra)[0]!r} (known: x, y)")
        if rng["x"] and rng["y"]:
            key = pname.strip().upper()
            papers[PAPER_ALIASES.get(key, key)] = Paper(key, rng["x"], rng["y"])
    pen_speeds = {}
    pens = data.get("pens") if _check("pens", data.get("pens")) is None else 256
    for k, v in (data.get("pen_speeds") or {}).items() if isinstance(data.get("pen_speeds"), dict) else ():
        if not (str(k).isdigit() and 1 <= int(k) <= pens):
            problems.append(f"pen_speeds key {k!r} must be a pen number 1..{pens}")
        elif _check("positive", v):
            problems.append(f"pen_speeds.{k} must be a positive speed in cm/s (got {v!r})")
        else:
            pen_speeds[int(k)] = float(v)
    vs_max = speed.get("vs_max_cm_s")
    if isinstance(vs_max, (int, float)) and vs_max > 0:
        for pen, v in pen_speeds.items():
            if v > vs_max:
                problems.append(f"pen_speeds.{pen} = {v} exceeds speed.vs_max_cm_s = {vs_max}")
    default_paper = data.get("default_paper")
    if papers and isinstance(default_paper, str):
        key = PAPER_ALIASES.get(default_paper.strip().upper(), default_paper.strip().upper())
        if key not in papers:
            problems.append(f"default_paper {default_paper!r} is not one of the [paper.*] tables ({', '.join(papers)})")
    if problems:
        raise DeviceError(source, problems)
    return Device(
        name=data["name"], model=data.get("model", data["name"]), language=data["language"],
        units_per_mm=float(data["units_per_mm"]), pens=int(data["pens"]), origin=data.get("origin", "lower-left"),
        x_direction=int(data.get("x_direction", 1)), y_direction=int(data.get("y_direction", 1)),
        rotation=int(data.get("rotation", 0)), default_paper=(default_paper or next(iter(papers))).upper(),
        buffer_bytes=int(data.get("buffer_bytes", 256)), max_command_bytes=int(data.get("max_command_bytes", 72)),
        pen_down_cm_s=float(speed["pen_down_cm_s"]), pen_up_cm_s=float(speed["pen_up_cm_s"]),
        pen_lift_s=float(speed["pen_lift_s"]),
        vs_max_cm_s=float(vs_max) if vs_max is not None else None,
        baud=int(serial.get("baud", 9600)), handshake=serial.get("handshake", "query"),
        papers=papers, pen_speeds=pen_speeds, source=source)


def device_names():
    return sorted(f[:-5] for f in os.listdir(PROFILE_DIR) if f.endswith(".toml"))


def load_device(name_or_path: str) -> Device:
    """A shipped profile by name (hp7475a, ...) or a user's .toml file by path."""
    if name_or_path.endswith(".toml") or os.sep in name_or_path:
        path = name_or_path
        if not os.path.isfile(path):
            raise InputError(f"device profile {path} does not exist; give a .toml file or one of: "
                             f"{', '.join(device_names())}")
    else:
        path = os.path.join(PROFILE_DIR, name_or_path + ".toml")
        if not os.path.isfile(path):
            raise InputError(f"unknown device {name_or_path!r}; use one of: {', '.join(device_names())} "
                             "or a path to your own .toml profile")
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{os.path.basename(path)}: not valid TOML ({e}); fix the file") from None
    return parse_device(data, os.path.basename(path))
