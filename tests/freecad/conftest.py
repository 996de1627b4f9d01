"""FreeCAD-hosted tests: FreeCAD 0.20 imported as a library from Debian's paths (see docs)."""

import os
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)
