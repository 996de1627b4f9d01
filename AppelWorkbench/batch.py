"""Batch jobs: many sheets (models x views x lights x methods) from one TOML file, shardable.

Each sheet is one `bin/appel render` run in its own process; K run at once (--jobs K); --shard I/N
keeps every N-th sheet so that any job runner can spread the work over machines. A sheet whose input
bytes and settings hash to what its last successful run recorded is skipped. Failures of one sheet
are reported and do not stop the others.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

from .engine.errors import InputError

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STAMP = ".appel-sheet.json"

# Keys of a sheet that become render options; lists repeat the option.
_OPTION_KEYS = {
    "view_dir": "--view-dir", "up": "--up", "eye": "--eye", "target": "--target", "light": "--light",
    "point_light": "--point-light", "spacing": "--spacing", "scale": "--scale", "method": "--method",
    "symbol": "--symbol", "contrast": "--contrast", "flight": "--flight", "ftone": "--ftone",
    "object": "--object", "preset": "--preset", "linear_deflection": "--linear-deflection",
    "angular_deflection": "--angular-deflection",
}
_REPEATABLE = {"light", "point_light", "object"}   # lists of these repeat the option; other lists are vectors
_FLAG_KEYS = {"ortho": "--ortho", "perspective": "--perspective", "hidden": "--hidden",
              "tangent_edges": "--tangent-edges"}


@dataclass(frozen=True)
class Sheet:
    name: str
    input: str
    settings: tuple   # sorted (key, value) pairs, values JSON-able

    def argv(self, outdir):
        args = [self.input]
        for key, value in self.settings:
            if key in _FLAG_KEYS:
                if value:
                    args.append(_FLAG_KEYS[key])
                continue
            opt = _OPTION_KEYS[key]
            repeat = key in _REPEATABLE and isinstance(value, list)
            for v in value if repeat else [value]:
                args.append(f"{opt}={_fmt(v)}")  # '=' form: values may start with '-'
        return args + ["-o", outdir]


def _fmt(v):
    if isinstance(v, (list, tuple)):
        return ",".join(repr(float(x)) if isinstance(x, float) else str(x) for x in v)
    return str(v)


def _check_keys(d, where):
    for k in d:
        if k not in _OPTION_KEYS and k not in _FLAG_KEYS and k not in ("name", "input", "model", "view", "lights"):
            raise InputError(f"{where}: unknown key {k!r}; allowed: {', '.join(sorted(_OPTION_KEYS | _FLAG_KEYS))}")


def load_jobs(path):
    """Expand a jobs TOML into sheets. Form (docs in README, 'Batch jobs'):

    [defaults]  any render option (method, spacing, ...)
    [[model]]  name, input      [[view]]  name, view_dir, up, ortho/perspective/eye/target
    [[lights]] name, light = ["dx,dy,dz@I", ...]     [[sheet]]  explicit sheets (name, input, options)
    methods = ["points", ...] at top level or in [defaults] as `method` (a list expands too).
    Every model x view x lights x method is a sheet named model-view-lights-method.
    """
    try:
        with open(path, "rb") as fh:
            d = tomllib.load(fh)
    except FileNotFoundError:
        raise InputError(f"no such jobs file: {path}") from None
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{path} is not valid TOML ({e}); fix the jobs file") from None
    base = os.path.dirname(os.path.abspath(path))
    defaults = dict(d.get("defaults", {}))
    _check_keys(defaults, "[defaults]")
    methods = d.get("methods") or defaults.pop("method", None) or ["points"]
    methods = methods if isinstance(methods, list) else [methods]
    sheets = []

    def resolve(p):
        return p if os.path.isabs(p) else os.path.normpath(os.path.join(base, p))

    models, views, lights = d.get("model", []), d.get("view", []), d.get("lights", []) or [{"name": "default"}]
    for m in models:
        for v in views or [{"name": "default"}]:
            for lt in lights:
                for meth in methods:
                    s = dict(defaults)
                    for part, where in ((v, "[[view]]"), (lt, "[[lights]]")):
                        extra = {k: x for k, x in part.items() if k != "name"}
                        _check_keys(extra, where)
                        s.update(extra)
                    s["method"] = meth
                    name = "-".join([m["name"], v["name"], lt["name"], meth])
                    sheets.append(_sheet(name, resolve(m["input"]), s))
    for sh in d.get("sheet", []):
        if "name" not in sh or "input" not in sh:
            raise InputError("every [[sheet]] needs a name and an input")
        extra = {k: x for k, x in sh.items() if k not in ("name", "input", "methods")}
        _check_keys(extra, f"[[sheet]] {sh['name']}")
        # A sheet with a methods list becomes one sheet per method, named <name>-<method>.
        own = sh.get("methods")
        for meth in (own if own else [None]):
            s = dict(defaults)
            s.setdefault("method", methods[0])
            s.update(extra)
            if meth is not None:
                s["method"] = meth
            sheets.append(_sheet(sh["name"] + (f"-{meth}" if meth else ""), resolve(sh["input"]), s))
    names = [s.name for s in sheets]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise InputError(f"sheet names must be unique; repeated: {', '.join(sorted(dup))}")
    if not sheets:
        raise InputError(f"{path} defines no sheets; add [[model]] (with [[view]]) or [[sheet]] tables")
    return sorted(sheets, key=lambda s: s.name)


def _sheet(name, inp, settings):
    return Sheet(name, inp, tuple(sorted((k, v) for k, v in settings.items())))


def parse_shard(text):
    try:
        i, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise InputError(f"--shard must look like I/N (e.g. 1/2), got {text!r}") from None
    if not (1 <= i <= n):
        raise InputError(f"--shard {text}: I must be between 1 and N")
    return i, n


def shard(sheets, i, n):
    """Sheet k (in name order) belongs to shard (k mod n) + 1."""
    return [s for k, s in enumerate(sheets) if k % n == i - 1]


def sheet_hash(sheet: Sheet):
    h = hashlib.sha256()
    h.update(json.dumps([sheet.name, sheet.settings], sort_keys=True).encode())
    try:
        with open(sheet.input, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
    except OSError:
        h.update(b"<missing>")
    return h.hexdigest()


def run_sheet(sheet: Sheet, outroot, appel=None):
    """Render one sheet unless its stamp says it is up to date. Returns (name, status, seconds, message)."""
    outdir = os.path.join(outroot, sheet.name)
    stamp = os.path.join(outdir, STAMP)
    digest = sheet_hash(sheet)
    try:
        with open(stamp, encoding="utf-8") as fh:
            if json.load(fh).get("hash") == digest:
                return sheet.name, "skipped", 0.0, "unchanged"
    except (OSError, ValueError):
        pass
    cmd = [sys.executable, appel or os.path.join(ROOT, "bin", "appel"), "render"] + sheet.argv(outdir)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        msg = (p.stderr.strip().splitlines() or ["exit %d" % p.returncode])[-1]
        return sheet.name, "failed", dt, msg
    os.makedirs(outdir, exist_ok=True)
    from .output.atomic import atomic_write
    atomic_write(stamp, json.dumps({"hash": digest, "seconds": round(dt, 3)}) + "\n")
    return sheet.name, "rendered", dt, ""


def run_batch(jobs_path, outroot, shard_spec=None, jobs=1, out=sys.stdout):
    sheets = load_jobs(jobs_path)
    if shard_spec:
        sheets = shard(sheets, *parse_shard(shard_spec))
    if jobs < 1:
        raise InputError("--jobs must be at least 1")
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        results = list(pool.map(lambda s: run_sheet(s, outroot), sheets))
    width = max([len(r[0]) for r in results] + [5])
    print(f"{'sheet':<{width}}  {'status':<8}  {'seconds':>8}  note", file=out)
    for name, status, dt, msg in results:
        print(f"{name:<{width}}  {status:<8}  {dt:8.2f}  {msg}", file=out)
    counts = {k: sum(1 for r in results if r[1] == k) for k in ("rendered", "skipped", "failed")}
    print(f"{len(results)} sheets: {counts['rendered']} rendered, {counts['skipped']} skipped, "
          f"{counts['failed']} failed", file=out)
    return results
