"""The TechDraw page: ISO 7200 sheet, filled title block, one symbol view placed and scaled exactly, exported."""

import re

import numpy as np
import pytest

import FreeCAD  # noqa: F401  (conftest puts FreeCAD on the path)
from AppelWorkbench.app import page_export, techdraw
from AppelWorkbench.engine import primitives
from AppelWorkbench.engine.render import RenderSettings, render
from AppelWorkbench.engine.scene import Camera, Light
from pdf_raster import ink_bbox, pdf_grey, region


def _box_drawing(scale=1.0):
    scene = primitives.box((0, 0, 0), (50, 50, 50))
    r = render(scene, Camera.orthographic((1, -1, 1)), [Light(direction=(1, 1, 2))],
               RenderSettings(scale=scale, margin_mm=0.0))
    return r.drawing


@pytest.fixture
def doc():
    d = FreeCAD.newDocument("PageTest")
    yield d
    FreeCAD.closeDocument(d.Name)


def test_symbol_svg_sizes_in_96dpi_px_with_a_millimetre_viewbox():
    d = _box_drawing()
    svg = techdraw.symbol_svg(d)
    w = float(re.search(r'width="([0-9.]+)"', svg).group(1))
    vb = [float(t) for t in re.search(r'viewBox="([^"]+)"', svg).group(1).split()]
    assert vb[2] == pytest.approx(d.width_mm, abs=1e-3)
    assert w == pytest.approx(d.width_mm * 96 / 25.4, abs=1e-3)   # not "mm": Qt would read 90 dpi


def test_scale_text_reads_like_a_drawing():
    assert techdraw.scale_text(1.0) == "1:1"
    assert techdraw.scale_text(0.5) == "1:2"
    assert techdraw.scale_text(2.0) == "2:1"
    assert techdraw.scale_text(0.4) == "1:2.5"


def test_unknown_sheet_is_a_one_line_input_error(doc):
    from AppelWorkbench.engine.errors import InputError
    with pytest.raises(InputError, match="A4, A3"):
        techdraw.make_page(doc, "B7")


def test_page_holds_one_symbol_view_placed_scaled_and_exported(doc, tmp_path):
    d = _box_drawing(scale=1.0)
    page = techdraw.build_page(doc, d, size="A4", title="Box at 1:1", center=(100.0, 120.0), date="01/02/2026")
    doc.recompute()
    views = techdraw.symbol_views(page)
    assert len(views) == 1 and len(page.Views) == 1
    v = views[0]
    assert (v.X.Value, v.Y.Value, v.Scale, v.ScaleType) == (100.0, 120.0, 1.0, "Custom")
    x0, y0, x1, y1 = techdraw.view_bounds(v)
    assert x1 - x0 == pytest.approx(d.width_mm) and y1 - y0 == pytest.approx(d.height_mm)
    texts = page.Template.EditableTexts
    assert texts["DRAWING_TITLE"] == "Box at 1:1" and texts["FC-SC"] == "1:1"
    assert texts["FreeCAD_DRAWING"] == "shaded per Appel 1968" and texts["FC-DATE"] == "01/02/2026"

    svg, pdf = tmp_path / "page.svg", tmp_path / "page.pdf"
    page_export.export_page(page, svg=str(svg), pdf=str(pdf))
    text = svg.read_text()
    assert "Box at 1:1" in text and "shaded per Appel 1968" in text

    # The PDF raster: the view's ink spans exactly its computed bounds (50 mm cube at 1:1: 70.7 mm wide).
    img, ppm = pdf_grey(str(pdf), dpi=100)
    H = 210.0
    area = region(img, ppm, x0 - 5, y0 - 5, x1 + 5, y1 + 5, H)
    bx = ink_bbox(area, ppm, y1 + 5 - (y0 - 5))
    got = (bx[0] + x0 - 5, bx[1] + y0 - 5, bx[2] + x0 - 5, bx[3] + y0 - 5)
    for g, e in zip(got, (x0, y0, x1, y1)):
        assert g == pytest.approx(e, abs=0.5)   # half a millimetre: one pixel plus the pen


def test_title_block_is_filled_in_the_pdf(doc, tmp_path):
    d = _box_drawing(scale=0.5)
    filled = techdraw.build_page(doc, d, title="A filled title", date="01/02/2026")
    blank = techdraw.make_page(doc, "A4", name="Blank")
    doc.recompute()
    page_export.export_page(filled, pdf=str(tmp_path / "f.pdf"))
    page_export.export_page(blank, pdf=str(tmp_path / "b.pdf"))
    f, ppm = pdf_grey(str(tmp_path / "f.pdf"))
    b, _ = pdf_grey(str(tmp_path / "b.pdf"))
    # Title (168,36..), note (108,18..) and scale (271,36..) fields, page mm y up (from the template).
    for (x0, y0, x1, y1) in ((167, 35, 228, 42), (107, 17, 190, 24), (268, 35, 285, 42)):
        rf, rb = region(f, ppm, x0, y0, x1, y1, 210.0), region(b, ppm, x0, y0, x1, y1, 210.0)
        assert (rf < 160).sum() > 20, (x0, y0)               # ink: the field has text
        assert np.count_nonzero((rf < 160) != (rb < 160)) > 20   # and not the template's placeholder


@pytest.mark.parametrize("size", ["A4", "A3"])
def test_sheet_area_is_the_free_space_inside_the_frame_above_the_title_block(doc, tmp_path, size):
    sheet = techdraw.SHEETS[size]
    page = techdraw.make_page(doc, size, name="Sheet" + size)
    doc.recompute()
    page_export.export_page(page, pdf=str(tmp_path / "s.pdf"))
    img, ppm = pdf_grey(str(tmp_path / "s.pdf"))
    x0, y0, x1, y1 = sheet.area
    assert (region(img, ppm, x0, y0, x1, y1, sheet.height) < 128).sum() == 0   # nothing printed inside
    # ... and the frame / title block lie within 3 mm beyond each edge of the area.
    for r in ((x0 - 3, y0, x0, y1), (x1, y0, x1 + 3, y1), (x0, y1, x1, y1 + 3), (x0, y0 - 3, x1, y0)):
        band = region(img, ppm, *r, sheet.height) < 128
        assert band.mean(axis=0).max() > 0.4 or band.mean(axis=1).max() > 0.4, r   # A3: block is 45 % wide


def test_composed_page_svg_without_gui_places_the_symbol_where_techdraw_does(doc, tmp_path):
    d = _box_drawing(scale=1.0)
    page = techdraw.build_page(doc, d, title="Composed", center=(120.0, 110.0))
    doc.recompute()
    svg = page_export.compose_page_svg(page)
    assert "Composed" in svg and "<svg" in svg[:2000] and svg.count("<svg") == 1   # no nested <svg>
    x0, y0, x1, y1 = techdraw.view_bounds(techdraw.symbol_views(page)[0])
    tx, ty = (float(t) for t in re.search(r'<g transform="translate\(([-0-9.]+),([-0-9.]+)\) scale\(1', svg).groups())
    assert (tx, ty) == (pytest.approx(x0, abs=1e-3), pytest.approx(210.0 - y1, abs=1e-3))
