"""Run a benchmark or study from bench/ (accuracy, rays, hlr, sections, plot, plan, ...)."""

import importlib
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _available():
    names = []
    for f in sorted(os.listdir(os.path.join(ROOT, "bench"))):
        if f.endswith(".py") and not f.startswith("_") and f != "accuracy_report.py":
            names.append(f[:-3].removeprefix("bench_"))
    return names


def add_arguments(p):
    p.add_argument("name", help="which benchmark: " + ", ".join(_available()))
    p.add_argument("rest", nargs="...", help="options of that benchmark (e.g. --quick)")


def main(args):
    from ..engine.errors import InputError

    if args.name not in _available():
        raise InputError(f"unknown benchmark {args.name!r}; use one of: {', '.join(_available())}")
    if ROOT not in sys.path:
        sys.path.insert(0, ROOT)
    mod_name = args.name if os.path.exists(os.path.join(ROOT, "bench", args.name + ".py")) else "bench_" + args.name
    mod = importlib.import_module("bench." + mod_name)
    return int(mod.main(args.rest) or 0)
