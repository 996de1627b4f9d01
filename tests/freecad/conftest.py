"""FreeCAD-hosted tests: FreeCAD 0.20 imported as a library from Debian's paths (see docs)."""

import os
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

# FreeCAD must be imported before Part/Mesh/MeshPart (importing Part first segfaults).
import FreeCAD  # noqa: E402,F401
