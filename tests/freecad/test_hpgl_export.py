"""HPGL from a ShadedView (File > Export, Export HPGL) and Send to plotter over a real pty (emulator)."""

import importlib.util

import numpy as np
import pytest

import FreeCAD
from AppelWorkbench.app import features, hpgl_export
from AppelWorkbench.engine.errors import InputError

HAVE_HPGL = importlib.util.find_spec("AppelWorkbench.output.hpgl") is not None
HAVE_PLOTTER = importlib.util.find_spec("AppelWorkbench.output.plotter") is not None


@pytest.fixture
def view():
    doc = FreeCAD.newDocument("HpglTest")
    box = doc.addObject("Part::Box", "Box")
    box.Length, box.Width, box.Height = 40, 30, 20
    doc.recompute()
    yield features.make_shaded_view([box], method="wireframe", scale=1.0)
    FreeCAD.closeDocument(doc.Name)


def _segments_mm(drawing):
    return sum(len(p) - 1 for layer in drawing.layers.values() for p in layer.polylines)


def test_export_hpgl_writes_the_views_strokes_or_says_plainly_it_is_not_there(view, tmp_path):
    path = tmp_path / "v.hpgl"
    if not HAVE_HPGL:
        with pytest.raises(InputError, match="not available yet"):
            hpgl_export.write_hpgl(view, str(path))
        assert not path.exists()
        return
    # File > Export calls module.export(selection, filename); a page counts for its view.
    hpgl_export.export([features.page_of(view)], str(path))
    text = path.read_text()
    assert text.startswith("IN;") and "PD" in text
    # The pen-down points span the drawing's strokes at the device's unit (40 / mm or 1021 / in).
    from AppelWorkbench.output.devices import load_device
    dev = load_device(hpgl_export.device_name())
    # (Interpreted, not read off the PD numbers: after each pen's first move they are relative.)
    from AppelWorkbench.output.hpgl_interp import PenState, split_commands, step
    st, segs = PenState(), []
    for c in split_commands(text):
        st, drawn = step(st, c)
        segs += drawn
    pts = np.array([s[:4] for s in segs], float).reshape(-1, 2) / dev.units_per_mm
    lo, hi = view.Proxy.result.drawing.bounds()
    assert np.allclose(sorted(np.ptp(pts, axis=0)), sorted(hi - lo), atol=0.2)


def test_export_of_a_selection_without_a_view_is_one_line(view, tmp_path):
    if not HAVE_HPGL:
        pytest.skip("output/hpgl.py is not installed (covered by the not-available test above)")
    box = view.Sources[0]
    hpgl_export.export([box], str(tmp_path / "x.hpgl"))   # reports, writes nothing
    assert not (tmp_path / "x.hpgl").exists()


def test_send_to_plotter_draws_every_stroke_on_an_emulated_plotter(view):
    if not (HAVE_HPGL and HAVE_PLOTTER):
        with pytest.raises(InputError, match="not available yet"):
            hpgl_export.send_to_plotter(view, port="/dev/null")
        return
    from AppelWorkbench.output.devices import load_device
    from AppelWorkbench.output.emulator import PlotterEmulator
    from AppelWorkbench.app import preferences
    preferences.params().SetString("PlotterDevice", "hp7475a")
    dev = load_device("hp7475a")
    emu = PlotterEmulator(1024, dev.handshake, dev.units_per_mm, pen_down_mm_s=4000.0)
    port = emu.start()
    try:
        hpgl_export.send_to_plotter(view, port=port)
    finally:
        emu.stop()
    assert emu.error is None
    drawing = view.Proxy.result.drawing
    assert len(emu.segments) >= _segments_mm(drawing) * 0.99
    seg = np.asarray([s[:4] for s in emu.segments], float) / dev.units_per_mm
    span = seg.reshape(-1, 2).max(axis=0) - seg.reshape(-1, 2).min(axis=0)
    lo, hi = drawing.bounds()
    assert np.allclose(sorted(span), sorted(hi - lo), atol=0.1)   # same size on paper (maybe rotated)
