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
    as_library = "FreeCAD" not in sys.modules
    if as_library:
        _add_path(FREECAD_LIB)
    try:
        import FreeCAD
    except ImportError:
        raise InputError(f"FreeCAD 0.20 is not installed (no {FREECAD_LIB}/FreeCAD.so); "
                         f"install it with: {APT_HINT}") from None
    if as_library:
        _qt_core_application()
    for m in mods:
        _add_path(os.path.join(FREECAD_MOD, m))
    if mods:
        _add_path(FREECAD_MOD)
        _add_path(FREECAD_EXT)
    return FreeCAD


_QT_APP = None


def _qt_core_application():
    """TechDraw asks Qt for the application's path when it loads or recomputes a page template, and Qt
    prints "QCoreApplication::applicationFilePath: Please instantiate the QApplication object first"
    each time there is none (seven lines in `make demo`). A plain Python process that imports FreeCAD
    as a library gets one QCoreApplication (no GUI, no event loop), kept for the process. Inside
    FreeCAD or freecadcmd (which may start the GUI's QApplication later) this is never called."""
    global _QT_APP
    try:
        from PySide2 import QtCore
    except ImportError:
        return
    if QtCore.QCoreApplication.instance() is None:
        _QT_APP = QtCore.QCoreApplication(["appel"])
