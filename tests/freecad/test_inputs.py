"""Every input format loads (files made here by FreeCAD), and every bad file is a one-line InputError."""

import json
import os

import numpy as np
import pytest

from AppelWorkbench.app.inputs import load_input
from AppelWorkbench.engine.errors import InputError
from AppelWorkbench.engine.scene import KIND_SHEET, KIND_SOLID
from shared_models import MODELS



@pytest.fixture(scope="module")
def files(tmp_path_factory):
    import FreeCAD
    import Mesh
    import Part

    d = tmp_path_factory.mktemp("inputs")
    shape = Part.makeBox(10, 20, 30).fuse(Part.makeCylinder(5, 40))
    shape = shape.removeSplitter()
    shape.exportStep(str(d / "part.step"))
    shape.exportIges(str(d / "part.igs"))
    Part.makeBox(10, 20, 30).exportIges(str(d / "box.igs"))
    shape.exportBrep(str(d / "part.brep"))
    Mesh.Mesh(Part.makeBox(10, 20, 30).tessellate(0.1)).write(str(d / "box.stl"))
    Mesh.Mesh(Part.makePlane(10, 10).tessellate(0.1)).write(str(d / "plane.stl"))
    (d / "part.scad").write_text("difference(){ cube([10,10,10]); translate([5,5,-1]) cylinder(r=2,h=12,$fn=24); }\n")
    doc = FreeCAD.newDocument("InputsTest")
    a = doc.addObject("Part::Feature", "Block")
    a.Shape = Part.makeBox(10, 10, 10)
    b = doc.addObject("Part::Feature", "Ball")
    b.Shape = Part.makeSphere(3, FreeCAD.Vector(20, 0, 0))
    c = doc.addObject("Part::Feature", "HiddenThing")
    c.Shape = Part.makeBox(1, 1, 1)
    c.Visibility = False
    doc.recompute()
    doc.saveAs(str(d / "doc.FCStd"))
    # A boolean made by a script: its inputs stay visible (no GUI hid them).
    box = doc.addObject("Part::Box", "CutBase")
    cyl = doc.addObject("Part::Cylinder", "CutTool")
    cut = doc.addObject("Part::Cut", "Cut")
    cut.Base, cut.Tool = box, cyl
    doc.recompute()
    doc.saveAs(str(d / "cut.FCStd"))
    for o in doc.Objects:
        o.Visibility = False
    doc.saveAs(str(d / "hidden.FCStd"))
    FreeCAD.closeDocument(doc.Name)
    (d / "empty.step").write_text("")
    (d / "nan.stp").write_text("NaN NaN NaN\n" * 50)
    (d / "nan.stl").write_text("solid x\nfacet normal 0 0 1\nouter loop\nvertex nan nan nan\nvertex 1 0 0\n"
                               "vertex 0 1 0\nendloop\nendfacet\nendsolid x\n")
    (d / "model.xyz").write_text("1 2 3\n")
    return d, shape


@pytest.mark.parametrize("name", ["part.step", "part.igs", "part.brep"])
def test_cad_exchange_formats_load_every_face(files, name):
    d, shape = files
    scene = load_input(d / name).scene
    assert len({(int(o), int(p)) for o, p in zip(scene.face_object, scene.face_patch)}) == len(shape.Faces)
    assert scene.face_areas().sum() == pytest.approx(shape.Area, rel=2e-3)


def test_step_and_brep_give_a_solid_with_outward_normals(files):
    d, shape = files
    for name in ("part.step", "part.brep"):
        scene = load_input(d / name).scene
        assert [o.kind for o in scene.objects] == [KIND_SOLID]
        assert scene.signed_volume(0) == pytest.approx(shape.Volume, rel=5e-3)


def test_iges_faces_that_close_are_sewn_into_a_solid(files):
    d, _ = files
    scene = load_input(d / "box.igs").scene
    assert [o.kind for o in scene.objects] == [KIND_SOLID]
    assert scene.signed_volume(0) == pytest.approx(6000.0, rel=1e-9)


def test_stl_closed_is_a_solid_open_is_a_sheet(files):
    d, _ = files
    box = load_input(d / "box.stl").scene
    assert [o.kind for o in box.objects] == [KIND_SOLID]
    assert box.signed_volume(0) == pytest.approx(6000.0, rel=1e-6)
    # The crease angle keeps the six sides apart and each side's triangles together: 12 drawn edges.
    assert len(box.drawn_edges()) == 12
    plane = load_input(d / "plane.stl").scene
    assert [o.kind for o in plane.objects] == [KIND_SHEET]
    assert len(plane.drawn_edges()) == 4


def test_openscad_file_goes_through_freecads_importer(files):
    d, _ = files
    loaded = load_input(d / "part.scad")
    scene = loaded.scene
    assert [o.kind for o in scene.objects] == [KIND_SOLID]
    # A 10 mm cube less a cylinder of radius 2 (the importer makes $fn=24 a true cylinder).
    result = loaded.document.getObject(scene.objects[0].name)
    assert result.Shape.Volume == pytest.approx(1000 - np.pi * 4 * 10, rel=2e-2)
    assert scene.signed_volume(0) == pytest.approx(result.Shape.Volume, rel=5e-3)


def test_fcstd_takes_visible_objects_or_the_named_ones(files):
    d, _ = files
    scene = load_input(d / "doc.FCStd").scene
    assert sorted(o.name for o in scene.objects) == ["Ball", "Block"]
    only = load_input(d / "doc.FCStd", objects=["HiddenThing"]).scene
    assert [o.name for o in only.objects] == ["HiddenThing"]
    with pytest.raises(InputError, match="no object named 'Nope'"):
        load_input(d / "doc.FCStd", objects=["Nope"])


def test_fcstd_with_nothing_visible_says_what_to_do(files):
    d, _ = files
    with pytest.raises(InputError, match="no visible solids or surfaces; show some objects or name them"):
        load_input(d / "hidden.FCStd")


def test_fcstd_draws_a_boolean_not_its_inputs(files):
    d, _ = files
    scene = load_input(d / "cut.FCStd").scene
    assert sorted(o.name for o in scene.objects) == ["Ball", "Block", "Cut"]


def test_scene_json_round_trip(files, tmp_path):
    d, _ = files
    scene = load_input(d / "part.step").scene
    p = tmp_path / "scene.json"
    data = scene.to_json_dict()
    data["camera"] = {"view_dir": [1, 1, 1], "up": [0, 0, 1]}
    data["lights"] = [{"direction": [0, 0, 1], "intensity": 1.0}]
    p.write_text(json.dumps(data))
    back = load_input(p)
    assert back.scene.n_faces == scene.n_faces and back.camera is not None and len(back.lights) == 1
    np.testing.assert_array_equal(back.scene.edge_class, scene.edge_class)


def test_splinecage_open_shell_loads_as_sheets():
    scene = load_input(os.path.join(MODELS, "splinecage.stp")).scene
    assert scene.objects and all(o.kind == KIND_SHEET for o in scene.objects)
    assert len({int(p) for p in scene.face_patch}) == 4


@pytest.mark.parametrize("name, message", [
    ("empty.step", "is empty"), ("nan.stp", "not a readable STEP file"), ("nan.stl", "no triangles|NaN"),
    ("model.xyz", "unknown extension"), ("missing.step", "no such file"),
])
def test_bad_files_are_one_line_input_errors(files, name, message):
    d, _ = files
    with pytest.raises(InputError, match=message) as e:
        load_input(d / name)
    assert "\n" not in str(e.value)
