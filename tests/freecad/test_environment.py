"""FreeCAD is importable as a library and sees Debian's numpy, never a pip one that would shadow it."""

import numpy


def test_freecad_imports_with_part_and_meshpart():
    import FreeCAD  # noqa: F401
    import MeshPart  # noqa: F401
    import Part

    assert Part.makeBox(1, 2, 3).Volume == 6.0


def test_numpy_is_debians():
    assert numpy.__file__.startswith("/usr/lib/python3/dist-packages"), numpy.__file__
