"""Accuracy presets (draft, normal, fine, plotter, print): the study's cheapest settings meeting each bound.

The numbers come from `bin/appel bench accuracy` (docs/accuracy.md), which rewrites
resources/presets.json; this module only reads it. Tessellation per preset is the mesher's
linear deflection as a fraction of the model's bounding diagonal, and its angular deflection.
"""

import json
import os

from .errors import InputError

PRESETS_PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                            "resources", "presets.json")
NAMES = ("draft", "normal", "fine", "plotter", "print")
# Tessellation per preset (not part of the spacing study): chord tolerance / bounding diagonal, angle.
TESSELLATION = {"draft": (3e-3, 0.5), "normal": (1e-3, 0.3), "fine": (2.5e-4, 0.15),
                "plotter": (1e-3, 0.3), "print": (2.5e-4, 0.15)}


def load_presets(path=PRESETS_PATH):
    try:
        with open(path, encoding="utf-8") as fh:
            table = json.load(fh)
    except (OSError, ValueError):
        table = {}
    for name in NAMES:
        entry = table.setdefault(name, {})
        entry.setdefault("spacing_mm", {"draft": 3.0, "normal": 2.0, "fine": 1.0, "plotter": 2.0,
                                        "print": 25.4 / 70}[name])
        entry["linear_fraction"], entry["angular"] = TESSELLATION[name]
    return table


def preset(name):
    """The settings of one preset; an InputError names the choices."""
    table = load_presets()
    if name not in table:
        raise InputError(f"unknown preset {name!r}; use one of: {', '.join(NAMES)}")
    return table[name]
