"""Subcommands of bin/appel, one module each (the table is AppelWorkbench/cli.py SUBCOMMANDS)."""
