"""HPGL writer: golden text per device profile (units, ranges, rotation, pens, VS), placement, paper errors."""

import os

import numpy as np
import pytest

from AppelWorkbench.engine.drawing import Drawing
from AppelWorkbench.engine.errors import InputError
from AppelWorkbench.output.devices import device_names, load_device
from AppelWorkbench.output.hpgl import HpglOptions, drawing_to_hpgl, parse_pen_map
from AppelWorkbench.output.hpgl_interp import PenState, split_commands, step

from plotkit import ROOT, canonical, drawing_segments_units

GOLDEN = os.path.join(ROOT, "tests", "data", "golden", "hpgl")


def small():
    """A 100 x 60 mm page: a frame (outline), a dashed-style hidden line, two plus signs on two tone plates."""
    d = Drawing(100.0, 60.0)
    d.layer("outline").add(np.array([[10, 10], [90, 10], [90, 50], [10, 50], [10, 10]]))
    d.layer("hidden").add(np.array([[10, 10], [90, 50]]))
    d.layer("tone").add(np.array([[20, 30], [24, 30]]))
    d.layer("tone").add(np.array([[22, 28], [22, 32]]))
    d.layer("tone.1").add(np.array([[70, 30], [73, 30]]))
    d.layer("tone.1").add(np.array([[71.5, 28.5], [71.5, 31.5]]))
    return d


CASES = {name: HpglOptions() for name in device_names()}
CASES["hp7475a-rot90-pens"] = HpglOptions(rotation=90, pen_map=(("outline", 1), ("hidden", 2), ("tone", 3),
                                                                  ("tone.1", 4)), pen_speeds=((3, 10.0),))
CASES["hp7550a-origin-A3"] = HpglOptions(paper="A3", placement="origin", pen_map=(("*", 2), ("hidden", 0)))


@pytest.mark.parametrize("case", sorted(CASES))
def test_golden_hpgl_per_device(case, update_golden):
    device = load_device(case.split("-")[0])
    text = drawing_to_hpgl(small(), device, CASES[case]).text
    path = os.path.join(GOLDEN, f"{case}.hpgl")
    if update_golden or not os.path.exists(path):
        if not update_golden:
            pytest.fail(f"no golden file {path}; run pytest --update-golden and review it")
        os.makedirs(GOLDEN, exist_ok=True)
        with open(path, "w") as fh:
            fh.write(text)
    with open(path) as fh:
        assert text == fh.read(), f"HPGL for {case} changed; review and rerun with --update-golden"


def test_every_drawn_segment_is_a_drawing_segment_within_a_unit():
    d = small()
    for name in device_names():
        device = load_device(name)
        text = drawing_to_hpgl(d, device).text
        st, got = PenState(), []
        for c in split_commands(text):
            st, segs = step(st, c)
            got += [canonical(s) for s in segs]
        want = {canonical(s) for s in drawing_segments_units(d, device)}
        assert set(got) == want and len(got) == len(want), name
        # Integer coordinates within half a unit of the exact transform.
        exact = np.array(drawing_segments_units(d, device))
        assert np.abs(exact - np.rint(exact)).max() <= 0.5


def test_centre_placement_centres_the_page_and_origin_uses_the_corner():
    d = small()
    dev = load_device("hpgl2")
    res = drawing_to_hpgl(d, dev)
    paper = dev.paper()
    # The frame 10..90 x 10..50 mm on a 100 x 60 page: its centre is the page's, so the paper's.
    x0, y0, x1, y1 = res.bbox_units
    assert abs((x0 + x1) / 2 - (paper.x[0] + paper.x[1]) / 2) <= 1
    assert abs((y0 + y1) / 2 - (paper.y[0] + paper.y[1]) / 2) <= 1
    res = drawing_to_hpgl(d, dev, HpglOptions(placement="origin"))
    assert res.bbox_units[:2] == (400, 400)


def test_pen_map_puts_layers_on_their_pens_and_vs_per_pen():
    res = drawing_to_hpgl(small(), load_device("hp7475a"),
                          HpglOptions(pen_map=parse_pen_map(["tone=2", "tone.1=3,hidden=0"]), pen_speeds=((2, 15.0),)))
    cmds = res.text.split("\n")
    assert cmds[0] == "IN;" and cmds[-2:] == ["SP0;", ""]
    assert [c for c in cmds if c.startswith(("SP", "VS"))] == ["SP1;", "VS;", "SP2;", "VS15;", "SP3;", "VS;", "SP0;"]
    assert res.pens == {1: ["outline"], 2: ["tone"], 3: ["tone.1"]}


def test_drawing_larger_than_the_paper_is_an_error_not_a_clip():
    d = Drawing(310.0, 210.0)
    d.layer("outline").add(np.array([[5, 5], [300, 200]]))
    with pytest.raises(InputError, match=r"does not fit hp7475a paper A4 .*larger --paper"):
        drawing_to_hpgl(d, load_device("hp7475a"))
    drawing_to_hpgl(d, load_device("hp7475a"), HpglOptions(paper="A3", rotation=0))   # fits A3
    with pytest.raises(InputError, match="pens 1..6"):
        drawing_to_hpgl(small(), load_device("hp7475a"), HpglOptions(pen_map=(("tone", 7),)))
    with pytest.raises(InputError, match="bad pen map item"):
        parse_pen_map(["tone:2"])
    with pytest.raises(InputError, match="has no paper 'A3'"):
        drawing_to_hpgl(small(), load_device("hp7440a"), HpglOptions(paper="A3"))


def test_long_strokes_split_into_commands_within_the_profile_limit():
    d = Drawing(200.0, 150.0)
    t = np.linspace(0, 2 * np.pi, 300)
    d.layer("outline").add(np.c_[100 + 60 * np.cos(t), 75 + 60 * np.sin(t)])
    dev = load_device("hp7475a")
    cmds = split_commands(drawing_to_hpgl(d, dev).text)
    assert max(len(c.strip()) for c in cmds) <= dev.max_command_bytes


def _drawn(text):
    st, got = PenState(), []
    for c in split_commands(text):
        st, segs = step(st, c)
        got += segs
    return got


def test_hidden_lines_are_plotted_dashed_as_on_the_page_unless_asked_solid():
    # small()'s hidden line runs 10,10 -> 90,50 (89.44 mm) with the hidden layer's 1.5 / 1.0 mm pattern.
    d = small()
    dev = load_device("hp7475a")
    only_hidden = HpglOptions(pen_map=parse_pen_map(["*=0", "hidden=1"]))
    segs = _drawn(drawing_to_hpgl(d, dev, only_hidden).text)
    L = float(np.hypot(80, 40))
    n = int(np.ceil(L / 2.5))
    drawn_mm = sum(np.hypot(s[2] - s[0], s[3] - s[1]) for s in segs) / dev.units_per_mm
    assert len(segs) == n
    assert drawn_mm == pytest.approx((n - 1) * 1.5 + min(1.5, L - (n - 1) * 2.5), abs=n / dev.units_per_mm)
    solid = _drawn(drawing_to_hpgl(d, dev, HpglOptions(pen_map=only_hidden.pen_map, dashes=False)).text)
    assert len(solid) == 1
    assert np.hypot(solid[0][2] - solid[0][0], solid[0][3] - solid[0][1]) / dev.units_per_mm == pytest.approx(L, abs=0.05)
