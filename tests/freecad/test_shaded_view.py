"""ShadedView: the parametric object, its page view, light changes, save / reopen / recompute / export."""

import os
import re

import numpy as np
import pytest

import FreeCAD
import Part
from FreeCAD import Vector as V
from AppelWorkbench.app import features, page_export, techdraw
from AppelWorkbench.engine.errors import InputError
from AppelWorkbench.engine.render import METHODS
from AppelWorkbench.engine.scene import Camera, Light
from fc_run import run_job
from pdf_raster import ink_bbox, pdf_grey, region
from shared_models import MODELS

SHADING = [m for m in ("points", "cutting-planes") if m in METHODS]


@pytest.fixture
def doc():
    d = FreeCAD.newDocument("ShadedViewTest")
    yield d
    FreeCAD.closeDocument(d.Name)


def box_on_plate(doc):
    box = doc.addObject("Part::Box", "Box")
    box.Length, box.Width, box.Height = 40, 30, 25
    plate = doc.addObject("Part::Feature", "Plate")
    plate.Shape = Part.makePlane(120, 100, V(-40, -35, 0))
    doc.recompute()
    return box, plate


def test_make_shaded_view_puts_one_symbol_view_on_an_iso_page_at_a_standard_scale(doc):
    box, plate = box_on_plate(doc)
    sv = features.make_shaded_view([box, plate], title="Box on plate")
    assert sv.Status == "ok", sv.Status
    page = features.page_of(sv)
    assert page is not None and os.path.basename(page.Template.Template) == "A4_Landscape_ISO7200TD.svg"
    (sym,) = techdraw.symbol_views(page)
    assert features.owned_views(sv) == [sym] and len(page.Views) == 1
    sheet = techdraw.SHEETS["A4"]
    assert (sym.X.Value, sym.Y.Value) == sheet.area_center and sym.Scale == 1.0
    # Fit: a standard scale, and the drawing fits the free area above the title block.
    assert sv.RenderScale in (1.0, 0.5, 0.4, 0.2) and techdraw.drawing_fits(page, sv.Proxy.result.drawing)
    assert page.Template.EditableTexts["FC-SC"] == techdraw.scale_text(sv.RenderScale)
    assert page.Scale == sv.RenderScale
    assert page.Template.EditableTexts["DRAWING_TITLE"] == "Box on plate"
    # Position, two ways: a model corner through Camera -> pageFromPicture -> symbol centre, and the
    # same corner found as a vertex of the outline polylines in the symbol's own SVG.
    cam = sv.Proxy.result.camera
    corner = np.array([[40.0, 0.0, 25.0]])
    px, py = features.page_point(sv, cam.project(corner)[0])
    x0, y0, x1, y1 = techdraw.view_bounds(sym)
    svg_pts = _outline_points(sym.Symbol)            # viewBox mm, y down
    page_pts = np.stack([x0 + svg_pts[:, 0], y1 - svg_pts[:, 1]], axis=1)
    assert np.min(np.hypot(page_pts[:, 0] - px, page_pts[:, 1] - py)) < 1e-2


def _outline_points(svg):
    g = re.search(r'<g id="outline"[^>]*>(.*?)</g>', svg, re.S).group(1)
    nums = re.findall(r"[ML]([-0-9.]+),([-0-9.]+)", g)
    return np.array(nums, float)


def test_source_and_property_changes_recompute_the_view(doc):
    box, plate = box_on_plate(doc)
    sv = features.make_shaded_view([box], scale=1.0)
    sym = features.symbol_view(sv)
    w0 = sv.DrawingSize.x
    box.Length = 80
    doc.recompute()
    assert sv.DrawingSize.x > w0 + 20                   # the source changed -> the view recomputed
    svg0 = sym.Symbol
    sv.ViewDirection = V(1, -2, 1)
    doc.recompute()
    assert sym.Symbol != svg0
    assert not [o.Name for o in doc.Objects if "Touched" in o.State or "Invalid" in o.State]


def test_removing_a_view_removes_its_page_views_and_empty_page(doc):
    box, _ = box_on_plate(doc)
    sv = features.make_shaded_view([box], part_view="under")
    names = {o.Name for o in features.owned_views(sv)} | {features.page_of(sv).Name, sv.Name}
    features.remove_shaded_view(sv)
    assert not names & {o.Name for o in doc.Objects}
    assert {o.TypeId for o in doc.Objects} == {"Part::Box", "Part::Feature"}


def test_user_mistakes_answer_in_one_line_not_a_traceback(doc):
    with pytest.raises(InputError, match="select one or more solids"):
        features.make_shaded_view([])
    box, _ = box_on_plate(doc)
    with pytest.raises(InputError, match="no property"):
        features.make_shaded_view([box], Colour=3)
    sv = features.make_shaded_view([box])
    sv.UpVector = sv.ViewDirection            # up along the view: impossible camera
    doc.recompute()
    assert "up vector is parallel" in sv.Status and "\n" not in sv.Status


def test_part_view_under_the_shaded_view_has_the_same_projection(doc):
    box, _ = box_on_plate(doc)
    sv = features.make_shaded_view([box], part_view="under", scale=1.0)
    part = [v for v in features.owned_views(sv) if v.isDerivedFrom("TechDraw::DrawViewPart")]
    assert len(part) == 1
    (pv,) = part
    assert pv.Scale == sv.RenderScale and pv.Source == [box]
    # Every visible edge end of TechDraw's own HLR lands on our outline vertices on the page.
    sym = features.symbol_view(sv)
    x0, y0, x1, y1 = techdraw.view_bounds(sym)
    ours = _outline_points(sym.Symbol)
    ours = np.stack([x0 + ours[:, 0], y1 - ours[:, 1]], axis=1)
    ends = np.array([(p.Point.x, p.Point.y) for e in pv.getVisibleEdges() for p in e.Vertexes])
    td = np.stack([pv.X.Value + ends[:, 0], pv.Y.Value - ends[:, 1]], axis=1)   # TechDraw 2D is y down
    d = np.min(np.hypot(td[:, None, 0] - ours[None, :, 0], td[:, None, 1] - ours[None, :, 1]), axis=1)
    assert len(td) >= 6 and d.max() < 0.05, d.max()
    sv.PartView = "none"                               # off again: the part view goes
    doc.recompute()
    assert [v.Name for v in features.owned_views(sv)] == [sym.Name] and len(features.page_of(sv).Views) == 1


@pytest.mark.skipif(not SHADING, reason="no shading method in engine.render.METHODS yet (points / cutting-planes)")
@pytest.mark.parametrize("method", SHADING)
def test_turning_the_light_onto_a_face_changes_the_svg_and_shrinks_its_symbols(doc, method):
    box, plate = box_on_plate(doc)
    # Eye at (1,-1,1): faces +x, -y, +z seen. Light 1 on +x (the -y face dark), light 2 on -y.
    sv = features.make_shaded_view([box, plate], method=method, scale=1.0,
                                   camera=Camera.orthographic((1, -1, 1)),
                                   lights=[Light(direction=(1.0, 0.3, 0.8))], Spacing=2.0)
    assert sv.Status == "ok", sv.Status
    sym = features.symbol_view(sv)
    before_svg, before = sym.Symbol, _face_sizes(sv, (0, -1, 0))
    sv.LightVectors = [V(0.3, -1.0, 0.8)]
    doc.recompute()
    after_svg, after = sym.Symbol, _face_sizes(sv, (0, -1, 0))
    assert after_svg != before_svg
    assert len(before) > 20 and len(after) > 20
    assert np.mean(after) < 0.8 * np.mean(before), (np.mean(before), np.mean(after))
    # Second way: the plus signs measured in the SVG inside the -y face's projected polygon.
    assert _svg_plus_sizes(after_svg, sv, box) < 0.8 * _svg_plus_sizes(before_svg, sv, box)


def _face_sizes(sv, normal):
    r = sv.Proxy.result
    s, sc = r.sites, r.scene
    f = np.asarray(s["face"])
    ok = f >= 0
    on = np.zeros(len(f), bool)
    on[ok] = (np.asarray([o.name for o in sc.objects])[sc.face_object[f[ok]]] == "Box") & \
        (sc.face_normal[f[ok]] @ np.asarray(normal, float) > 0.99)
    return np.asarray(s["h"], float)[on]


def _svg_plus_sizes(svg, sv, box):
    """Mean horizontal bar length of the plus signs centred well inside the -y face (SVG mm)."""
    r = sv.Proxy.result
    face = np.array([[0, 0, 0], [40, 0, 0], [40, 0, 25], [0, 0, 25]], float)
    poly = r.transform.apply(r.camera.project(face))
    poly[:, 1] = r.drawing.height_mm - poly[:, 1]
    c = poly.mean(axis=0)
    inner = c + 0.7 * (poly - c)
    g = re.search(r'<g id="tone[^"]*"[^>]*>(.*?)</g>', svg, re.S).group(1)
    segs = np.array(re.findall(r"M([-0-9.]+),([-0-9.]+) L([-0-9.]+),([-0-9.]+)", g), float)
    horiz = segs[np.abs(segs[:, 1] - segs[:, 3]) < 1e-6]
    mid = 0.5 * (horiz[:, :2] + horiz[:, 2:])
    inside = _in_convex(inner, mid)
    return float(np.mean(np.abs(horiz[inside, 2] - horiz[inside, 0]))) if inside.any() else 0.0


def _in_convex(poly, pts):
    """Points strictly inside a convex polygon (either orientation)."""
    e = np.roll(poly, -1, axis=0) - poly
    cross = e[None, :, 0] * (pts[:, None, 1] - poly[None, :, 1]) - e[None, :, 1] * (pts[:, None, 0] - poly[None, :, 0])
    return np.all(cross > 0, axis=1) | np.all(cross < 0, axis=1)


def test_saved_view_reopens_migrates_recomputes_and_exports_in_fresh_freecadcmd(doc, tmp_path):
    box, plate = box_on_plate(doc)
    sv = features.make_shaded_view([box, plate], title="Reopened")
    # An "old file": a property that a later schema added is missing and the schema is 0.
    sv.removeProperty("FTone")
    sv.removeProperty("AlignWalls")                          # schema 3's
    sv.SchemaVersion = 0
    saved, again = str(tmp_path / "v.FCStd"), str(tmp_path / "v2.FCStd")
    doc.saveAs(saved)
    rc, out, res = run_job("reopen", tmp_path, {"fcstd": saved, "view": sv.Name, "out": again,
                                                 "set": {"Scale": 0.2}})
    assert rc == 0 and res.get("ok"), out[-3000:] + res.get("error", "")
    assert res["proxy"] == "AppelWorkbench.app.features.ShadedView" and not res["gui_up"]
    assert os.path.join("home", "Mod", "AppelWorkbench") in res["module_file"]   # found through Mod
    assert "FTone" in res["props"] and "AlignWalls" in res["props"] and res["schema"] == features.SCHEMA
    assert res["status"] == "ok" and not res["invalid"] and not res["svg_same"]
    # Export the recomputed file from yet another fresh (offscreen) freecadcmd; check both files.
    page = features.page_of(sv)
    svg, pdf = str(tmp_path / "p.svg"), str(tmp_path / "p.pdf")
    page_export.export_fcstd(again, page.Name, svg, pdf)
    text = open(svg).read()
    assert "Reopened" in text and "shaded per Appel 1968" in text
    assert text.count(" L") > 20                               # the view's polylines (Qt rewrites ids)
    img, ppm = pdf_grey(pdf)
    x0, y0, x1, y1 = res["bounds"]                             # the view as recomputed at 1:5
    m = 3.0
    bx = ink_bbox(region(img, ppm, x0 - m, y0 - m, x1 + m, y1 + m, 210.0), ppm, y1 - y0 + 2 * m)
    assert bx is not None                                      # ink where the shaded view is ...
    got = (bx[0] + x0 - m, bx[1] + y0 - m, bx[2] + x0 - m, bx[3] + y0 - m)
    assert np.allclose(got, (x0, y0, x1, y1), atol=2.5)        # ... and only there (2 mm margin + pen)
    title = region(img, ppm, 167, 35, 228, 42, 210.0)
    assert (title < 160).sum() > 20                            # the title field is written


def test_step_assembly_as1_gets_a_shaded_view(doc):
    shape = Part.read(os.path.join(MODELS, "as1-oc-214.stp"))
    objs = []
    for i, s in enumerate(shape.Solids):
        f = doc.addObject("Part::Feature", f"Solid{i}")
        f.Shape = s
        objs.append(f)
    sv = features.make_shaded_view(objs, method=SHADING[0] if SHADING else None, Accuracy="draft",
                                   Tones=[0.6 + 0.4 * (i % 2) for i in range(len(objs))])
    assert sv.Status == "ok", sv.Status
    assert techdraw.drawing_fits(features.page_of(sv), sv.Proxy.result.drawing)
    assert sum(len(p) - 1 for p in sv.Proxy.result.drawing.layer("outline").polylines) > 50   # segments (lines come chained)


@pytest.mark.skipif(not SHADING, reason="no shading method in engine.render.METHODS yet (points / cutting-planes)")
def test_acceptance_demo_console_view_light_save_reopen_export(doc, tmp_path):
    """Issue 6 acceptance, on the demo scene (the paper's Fig. 1 console) from end to end."""
    from AppelWorkbench.app.examples import load_example
    console = load_example("console")
    body, floor = console.build(doc)
    fig1 = console.VIEWS["fig1"]
    cam = Camera.orthographic(fig1["view_dir"], fig1["up"])
    # Light 1 from the right: the console's left side (normal -x, seen by the eye) is in shadow.
    sv = features.make_shaded_view([body, floor], camera=cam, lights=[Light(direction=(0.6, -0.8, 1.0))],
                                   method=SHADING[0], title="Appel 1968, Fig. 1")
    assert sv.Status == "ok", sv.Status
    page = features.page_of(sv)
    (sym,) = techdraw.symbol_views(page)
    assert (sym.X.Value, sym.Y.Value) == techdraw.SHEETS["A4"].area_center and sym.Scale == 1.0
    assert page.Scale == sv.RenderScale and page.Template.EditableTexts["FC-SC"] == techdraw.scale_text(sv.RenderScale)
    assert techdraw.drawing_fits(page, sv.Proxy.result.drawing)
    # Position: the console's vertex nearest the eye lands on an outline vertex of the symbol.
    v = np.array([[p.X, p.Y, p.Z] for p in body.Shape.Vertexes])
    near = v[np.argmax(v @ np.asarray(sv.Proxy.result.camera.view_dir))]
    px, py = features.page_point(sv, sv.Proxy.result.camera.project(near[None])[0])
    x0, y0, x1, y1 = techdraw.view_bounds(sym)
    pts = _outline_points(sym.Symbol)
    assert np.min(np.hypot(x0 + pts[:, 0] - px, y1 - pts[:, 1] - py)) < 1e-2
    # Light 2 from the left: the side is newly lit, the SVG changes and its symbols shrink.
    side_before, svg_before = _console_side_sizes(sv), sym.Symbol
    sv.LightVectors = [V(-0.8, -0.4, 0.6)]
    doc.recompute()
    side_after = _console_side_sizes(sv)
    assert sym.Symbol != svg_before and len(side_before) > 30
    assert np.mean(side_after) < 0.7 * np.mean(side_before), (np.mean(side_before), np.mean(side_after))
    # Save, reopen in a fresh freecadcmd, recompute there, export SVG and PDF, check both.
    saved, again = str(tmp_path / "console.FCStd"), str(tmp_path / "console2.FCStd")
    doc.saveAs(saved)
    rc, out, res = run_job("reopen", tmp_path, {"fcstd": saved, "view": sv.Name, "out": again, "set": {}})
    assert rc == 0 and res.get("ok"), out[-3000:] + res.get("error", "")
    assert res["status"] == "ok" and res["svg_same"] and not res["invalid"]   # same settings, same drawing
    svg, pdf = str(tmp_path / "c.svg"), str(tmp_path / "c.pdf")
    page_export.export_fcstd(again, page.Name, svg, pdf)
    text = open(svg).read()
    assert "Appel 1968, Fig. 1" in text and "shaded per Appel 1968" in text and text.count(" L") > 500
    img, ppm = pdf_grey(pdf)
    x0, y0, x1, y1 = res["bounds"]
    m = 3.0
    bx = ink_bbox(region(img, ppm, x0 - m, y0 - m, x1 + m, y1 + m, 210.0), ppm, y1 - y0 + 2 * m)
    got = (bx[0] + x0 - m, bx[1] + y0 - m, bx[2] + x0 - m, bx[3] + y0 - m)
    assert np.allclose(got, (x0, y0, x1, y1), atol=2.5)        # ink where the view is, and only there
    assert (region(img, ppm, x0, y0, x1, y1, 210.0) < 160).mean() > 0.02   # shaded, not just outlined
    assert (region(img, ppm, 167, 35, 228, 42, 210.0) < 160).sum() > 20    # title field written


def _console_side_sizes(sv):
    """Symbol sizes on the console's largest face with normal -x (its left side)."""
    r = sv.Proxy.result
    sc, s = r.scene, r.sites
    names = np.asarray([o.name for o in sc.objects])
    cand = np.nonzero((names[sc.face_object] == "Console") & (sc.face_normal @ np.array([-1.0, 0, 0]) > 0.99))[0]
    side = cand[np.argmax(sc.face_areas()[cand])]
    f = np.asarray(s["face"])
    return np.asarray(s["h"], float)[f == side]


def test_accuracy_preset_sets_the_study_spacing_method_and_tessellation(doc):
    from AppelWorkbench.engine.presets import NAMES, TESSELLATION, preset
    cyl = doc.addObject("Part::Cylinder", "Cyl")
    cyl.Radius, cyl.Height = 20, 30
    doc.recompute()
    sv = features.make_shaded_view([cyl], recompute=False)
    assert list(sv.getEnumerationsOfProperty("Accuracy")) == list(NAMES)   # the CLI's --preset names
    draft_tris = len(features.scene_of(sv).triangles)
    sv.Accuracy = "fine"                                     # the user picks a preset ...
    fine = preset("fine")
    assert sv.Spacing.Value == pytest.approx(fine["spacing_mm"]) and sv.Method == fine["method"]
    assert len(features.scene_of(sv).triangles) > 2 * draft_tris   # ... and curved faces get finer
    assert TESSELLATION["fine"][0] < TESSELLATION["draft"][0]
    sv.Spacing = 2.5                                         # an edit after the preset stays
    assert sv.Spacing.Value == 2.5 and sv.Accuracy == "fine"
    # Explicit settings beside a preset win over it.
    other = features.make_shaded_view([cyl], method="points", Accuracy="print", Spacing=3.0, recompute=False)
    assert other.Method == "points" and other.Spacing.Value == 3.0 and other.Accuracy == "print"
    with pytest.raises(InputError, match="use one of: draft, normal"):
        features.make_shaded_view([cyl], Accuracy="coarse", recompute=False)


def test_schema_1_view_keeps_its_accuracy_and_spacing_when_the_presets_grow(doc):
    box, plate = box_on_plate(doc)
    sv = features.make_shaded_view([box, plate], recompute=False)
    with sv.Proxy.quietly():                                 # build an old object as schema 1 saved it
        sv.Accuracy = ["draft", "normal", "fine"]
        sv.Accuracy = "fine"
        sv.Spacing = 2.5
        sv.SchemaVersion = 1
    sv.Proxy.setup(sv)                                       # what onDocumentRestored runs
    assert len(sv.getEnumerationsOfProperty("Accuracy")) == 5 and sv.Accuracy == "fine"
    assert sv.Spacing.Value == 2.5 and sv.SchemaVersion == features.SCHEMA


def test_align_walls_property_reaches_the_extraction(doc):
    """AlignWalls on (the default) re-meshes as1-oc-214's B-spline cylinder walls; off keeps the mesher's."""
    from shared_models import AS1
    if not os.path.exists(AS1):
        pytest.skip("needs ../shared/models/as1-oc-214.stp")
    part = doc.addObject("Part::Feature", "AS1")
    part.Shape = Part.read(AS1)
    sv = features.make_shaded_view([part], title="Walls")
    assert sv.AlignWalls is True
    assert features.scene_of(sv).walls.aligned == 70
    sv.AlignWalls = False
    assert features.scene_of(sv).walls.aligned == 0
