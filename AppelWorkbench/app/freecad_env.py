"""Import FreeCAD as a library from plain /usr/bin/python3 (Debian's paths), or fail in one line."""

import os
import sys

from ..engine.errors import InputError

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
FREECAD_MOD = "/usr/share/freecad/Mod"
FREECAD_EXT = "/usr/share/freecad/Ext"
APT_HINT = "sudo apt-get install freecad"


def _add_path(p):
    if os.path.isdir(p) and p not in sys.path:
        sys.path.append(p)


def load_freecad(mods=()):
    """Return the FreeCAD module, importing it as a library if we are not inside FreeCAD.

    mods: names of FreeCAD's Python Mod folders to put on sys.path too (e.g. "OpenSCAD"), which
    plain Python does not see (the home path resolves to the lib folder, which has no Mod).
    """
    if "FreeCAD" not in sys.modules:
        _add_path(FREECAD_LIB)
    try:
        import FreeCAD
    except ImportError:
        raise InputError(f"FreeCAD 0.20 is not installed (no {FREECAD_LIB}/FreeCAD.so); "
                         f"install it with: {APT_HINT}") from None
    for m in mods:
        _add_path(os.path.join(FREECAD_MOD, m))
    if mods:
        _add_path(FREECAD_MOD)
        _add_path(FREECAD_EXT)
    return FreeCAD
