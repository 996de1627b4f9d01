"""The built-in scene (the paper's Fig. 1 console) and `bin/appel demo`."""

import os
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(scope="module")
def console():
    from AppelWorkbench.app.examples import load_example

    return load_example("console")


def test_console_is_a_hollow_sheet_metal_solid_over_a_bounded_plane(console):
    import FreeCAD

    doc = FreeCAD.newDocument("ConsoleTest")
    try:
        body, floor = console.build(doc, width=1000, depth=700, sheet=10)
        shape = body.Shape
        assert shape.isValid() and len(shape.Solids) == 1
        bb = shape.BoundBox
        assert (bb.XLength, bb.YLength) == pytest.approx((1000, 700))
        # Hollow: the walls hold a few percent of the box it fills.
        assert shape.Volume < 0.06 * bb.XLength * bb.YLength * bb.ZLength
        assert floor.Shape.ShapeType == "Face" and not floor.Shape.Solids
        fb = floor.Shape.BoundBox
        assert fb.ZLength == 0 and fb.ZMin == bb.ZMin and fb.YMax > bb.YMax + 500 and fb.YMin < bb.YMin
        from AppelWorkbench.app.extract import extract_objects

        scene = extract_objects([body, floor])
        assert [(o.name, o.kind) for o in scene.objects] == [("Console", "solid"), ("Floor", "sheet")]
        assert scene.signed_volume(0) == pytest.approx(shape.Volume, rel=1e-9)
    finally:
        FreeCAD.closeDocument(doc.Name)


def test_console_dimensions_are_arguments(console):
    a = console.console_shape(width=800, hutch_height=1200, sheet=5)
    b = console.console_shape(width=1600, hutch_height=1500, sheet=5)
    assert a.BoundBox.XLength == pytest.approx(800) and b.BoundBox.XLength == pytest.approx(1600)
    assert a.BoundBox.ZLength == pytest.approx(1200) and b.BoundBox.ZLength == pytest.approx(1500)


def test_demo_writes_document_svg_png_and_says_so(tmp_path):
    import FreeCAD

    out = tmp_path / "demo"
    r = subprocess.run([os.path.join(ROOT, "bin", "appel"), "demo", "-o", str(out)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    for name in ("demo.FCStd", "demo.svg", "demo.png", "demo.pdf"):
        assert (out / name).stat().st_size > 0
        assert str(out / name) in r.stdout
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == []
    # No noise from Qt: TechDraw's template asked for a QCoreApplication seven times (freecad_env.py).
    assert "QCoreApplication" not in r.stderr, r.stderr
    doc = FreeCAD.openDocument(str(out / "demo.FCStd"))
    try:
        assert {"Console", "Floor"} <= {o.Name for o in doc.Objects}
        # The page step: a live ShadedView on an ISO 7200 page, and demo.pdf exported from it.
        sv = doc.getObject("ShadedView")
        assert type(sv.Proxy).__name__ == "ShadedView" and sv.Status == "ok"
        page = doc.getObject("ShadedViewPage")
        assert page.Template.EditableTexts["FreeCAD_DRAWING"] == "shaded per Appel 1968"
        assert (out / "demo.pdf").read_bytes()[:5] == b"%PDF-"
    finally:
        FreeCAD.closeDocument(doc.Name)


def test_demo_uses_the_best_method_available():
    from AppelWorkbench.commands.demo import best_method

    assert best_method({"wireframe": 1}) == "wireframe"
    assert best_method({"wireframe": 1, "lines": 1, "points": 1}) == "points"
    assert best_method({"wireframe": 1, "points": 1, "cutting-planes": 1}) == "cutting-planes"
