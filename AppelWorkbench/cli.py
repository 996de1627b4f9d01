"""The headless entry `bin/appel`: argparse with one subcommand per module in SUBCOMMANDS."""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback

from .engine.errors import AppelError

# Subcommand name -> module with add_arguments(parser) and main(args) -> exit code. Each issue adds its row.
SUBCOMMANDS = {
    "render": "AppelWorkbench.commands.render",
    "batch": "AppelWorkbench.commands.batch",
    "bench": "AppelWorkbench.commands.bench",
    "demo": "AppelWorkbench.commands.demo",
    "plan": "AppelWorkbench.commands.plan",
    "plot": "AppelWorkbench.commands.plot",
    "ports": "AppelWorkbench.commands.ports",
    "emulate": "AppelWorkbench.commands.emulate",
}


class _Parser(argparse.ArgumentParser):
    """argparse with our one-line error form (`appel: error: ...`, exit 2)."""

    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(2, f"appel: error: {message}\n")


def build_parser():
    parser = _Parser(prog="appel", description="Shaded line drawings after Appel (1968): "
                     "plus-sign halftones, cast shadows, hidden lines.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name, modname in SUBCOMMANDS.items():
        mod = importlib.import_module(modname)
        doc = (mod.__doc__ or "").strip().splitlines()[0] if mod.__doc__ else ""
        p = sub.add_parser(name, help=doc, description=doc)
        mod.add_arguments(p)
        p.set_defaults(_module=mod)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._module.main(args) or 0)
    except AppelError as e:
        print(f"appel: error: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        print("appel: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # an internal failure: ours, not the user's
        if os.environ.get("APPEL_DEBUG"):
            traceback.print_exc()
        where = traceback.extract_tb(e.__traceback__)[-1]
        print(f"appel: internal error: {type(e).__name__}: {e} (at {os.path.basename(where.filename)}:"
              f"{where.lineno}; rerun with APPEL_DEBUG=1 for the traceback)", file=sys.stderr)
        return 1
