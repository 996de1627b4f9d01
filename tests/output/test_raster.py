"""The PNG rasterizer: pen widths exact wherever a line falls, anti-aliased previews as dark as the ink,
dashed layers drawn dashed (as the SVG and the plotter draw them), PNG bytes that decode back."""

import numpy as np
import pytest

from AppelWorkbench.engine.drawing import Drawing, dash_polyline, dashed_polylines
from AppelWorkbench.engine.halftone import roster, symbol_strokes
from AppelWorkbench.output.raster import png_bytes, rasterize, read_png_grey

DPI = 25.4  # one pixel per mm: page mm are pixels


def one_line(poly, stroke_mm, dash=None, size=(40.0, 20.0)):
    d = Drawing(*size)
    layer = d.layer("outline")
    layer.stroke_mm, layer.dash = stroke_mm, dash
    layer.add(np.asarray(poly, float))
    return d


def ink(img):
    return (255.0 - img.astype(float)) / 255.0


@pytest.mark.parametrize("y", [10.0, 10.25, 10.5, 10.75, 11.0, 7.999999])
@pytest.mark.parametrize("width", [1.0, 3.0])
def test_a_pen_covers_as_many_rows_as_it_is_wide_wherever_it_falls(y, width):
    # A line on a pixel border (y integral) took two rows for a 1 px pen: every eighth row of a
    # halftone preview came out bold.
    img = rasterize(one_line([[5, y], [30, y]], width), dpi=DPI)
    rows = np.nonzero((img == 0).any(axis=1))[0]
    assert len(rows) == round(width), (y, rows)
    cols = np.nonzero((img == 0).any(axis=0))[0]
    assert len(cols) == 25 + round(width), cols   # square caps: half the pen beyond each end


@pytest.mark.parametrize("offset", [0.0, 0.3, 0.5, 0.77])
def test_antialiased_ink_of_an_axis_aligned_stroke_is_its_area(offset):
    for width in (0.4, 1.0, 2.6):
        img = rasterize(one_line([[5 + offset, 8 + offset], [5 + offset, 15.5 + offset]], width), dpi=DPI,
                        antialias=True)
        want = width * (7.5 + width)
        assert ink(img).sum() == pytest.approx(want, rel=0.01, abs=0.02), (offset, width)
        # A thin pen is grey, never black: at most its width's share of a pixel.
        assert ink(img).max() <= min(1.0, width) + 0.01
        if offset == 0.5:   # the pen within one pixel column
            assert ink(img).max() == pytest.approx(min(1.0, width), abs=0.01)


def test_antialiased_ink_of_a_slanted_stroke_is_its_area():
    rng = np.random.default_rng(3)
    for _ in range(20):
        a = rng.uniform([4, 4], [16, 8])
        ang = rng.uniform(0.1, 1.4)
        L = rng.uniform(8, 20)
        b = a + L * np.array([np.cos(ang), np.sin(ang)])
        w = rng.uniform(0.6, 2.5)
        img = rasterize(one_line([a, b], w, size=(60.0, 40.0)), dpi=DPI, antialias=True)
        want = L * w + np.pi * (w / 2) ** 2   # round caps
        assert ink(img).sum() == pytest.approx(want, rel=0.04), (a, b, w)


@pytest.mark.parametrize("pen_mm", [0.1, 0.18, 0.4])
def test_antialiased_preview_of_a_halftone_is_as_dark_as_its_ink(pen_mm):
    # Plus signs of width s drawn with pen w (square caps): ink 2 (s + w) w - w^2 each (the arms
    # overlap once). At the previews' 150 dpi a 0.1 mm pen is 0.6 px: the ink mask widens it to a
    # whole pixel (a preview far darker than the plot); the anti-aliased preview must not.
    d = Drawing(60.0, 60.0)
    tone = d.layer("tone")
    tone.stroke_mm = pen_mm
    xy, _ = roster((10, 10), (50, 50), 2.5)
    s = 1.6
    for c in xy:
        for p in symbol_strokes(c, s):
            tone.add(p)
    want = len(xy) * (2 * (s + pen_mm) * pen_mm - pen_mm ** 2)
    px_mm2 = (25.4 / 150.0) ** 2
    assert ink(rasterize(d, dpi=150.0, antialias=True)).sum() * px_mm2 == pytest.approx(want, rel=0.03)
    if pen_mm == 0.1:
        assert ink(rasterize(d, dpi=150.0)).sum() * px_mm2 > 1.5 * want


def test_dash_polyline_lengths_and_positions():
    rng = np.random.default_rng(5)
    for _ in range(50):
        p = np.cumsum(rng.uniform(-5, 5, size=(rng.integers(2, 7), 2)), axis=0)
        on, off = rng.uniform(0.3, 3), rng.uniform(0.2, 2)
        seg = np.hypot(*np.diff(p, axis=0).T)
        total = seg.sum()
        dashes = dash_polyline(p, on, off)
        period = on + off
        n = int(np.ceil(total / period))
        assert len(dashes) == n
        want = (n - 1) * on + min(on, total - (n - 1) * period)
        got = sum(np.hypot(*np.diff(q, axis=0).T).sum() for q in dashes)
        assert got == pytest.approx(want, rel=1e-9)
        assert np.allclose(dashes[0][0], p[0])
        # Every dash point lies on the polyline.
        for q in dashes:
            for x in q:
                dist = min(_point_segment(x, p[i], p[i + 1]) for i in range(len(p) - 1))
                assert dist < 1e-9


def test_a_dash_across_a_corner_keeps_the_corner():
    dashes = dash_polyline([[0, 0], [1, 0], [1, 5]], 2.0, 1.0)
    assert np.allclose(dashes[0], [[0, 0], [1, 0], [1, 1]])
    assert np.allclose(dashes[1], [[1, 2], [1, 4]])
    assert len(dashes) == 2


def test_dashed_layers_rasterize_with_gaps_and_solid_ones_without():
    img = rasterize(one_line([[2, 10], [32, 10]], 0.5, dash=(1.5, 1.0)), dpi=10 * DPI)
    row = (img == 0).any(axis=0)
    runs = np.diff(np.r_[0, row.astype(int), 0])
    assert (runs == 1).sum() == 12       # ceil(30 / 2.5) dashes
    solid = rasterize(one_line([[2, 10], [32, 10]], 0.5), dpi=10 * DPI)
    assert (np.diff(np.r_[0, (solid == 0).any(axis=0).astype(int), 0]) == 1).sum() == 1
    d = one_line([[2, 10], [32, 10]], 0.5)
    assert dashed_polylines(d.layers["outline"]) is d.layers["outline"].polylines


def test_png_bytes_decode_back():
    rng = np.random.default_rng(1)
    for shape in ((7, 5), (3, 4, 3)):
        img = rng.integers(0, 256, size=shape).astype(np.uint8)
        assert np.array_equal(read_png_grey(png_bytes(img)), img)


def _point_segment(x, a, b):
    d = b - a
    t = 0.0 if not d @ d else float(np.clip((x - a) @ d / (d @ d), 0, 1))
    return float(np.hypot(*(x - (a + t * d))))
