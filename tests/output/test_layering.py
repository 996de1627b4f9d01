"""engine/ and output/ never import FreeCAD or Qt: checked on the source and on a real import."""

import ast
import os
import subprocess
import sys

from plotkit import ROOT

FORBIDDEN = {"FreeCAD", "FreeCADGui", "Part", "Mesh", "MeshPart", "TechDraw", "PySide", "PySide2", "PySide6"}


def test_no_freecad_import_in_engine_or_output_sources():
    bad = []
    for folder in ("engine", "output"):
        base = os.path.join(ROOT, "AppelWorkbench", folder)
        for name in sorted(os.listdir(base)):
            if not name.endswith(".py"):
                continue
            tree = ast.parse(open(os.path.join(base, name)).read())
            for node in ast.walk(tree):
                mods = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                       [node.module or ""] if isinstance(node, ast.ImportFrom) and node.level == 0 else []
                bad += [f"{folder}/{name}: {m}" for m in mods if m.split(".")[0] in FORBIDDEN]
    assert not bad, bad


def test_the_plotter_path_imports_without_freecad():
    code = ("import sys; import AppelWorkbench.output.plotter, AppelWorkbench.output.hpgl, "
            "AppelWorkbench.output.emulator, AppelWorkbench.engine.optimize; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in %r))" % (FORBIDDEN,))
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
