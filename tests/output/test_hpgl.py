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


def _on_segments(pts, segs, tol=1e-9):
    """Each point's distance to the nearest of the segments (M, 4)."""
    a, b = segs[:, :2], segs[:, 2:]
    d = b - a
    L2 = np.maximum((d * d).sum(1), 1e-300)
    t = np.clip(((pts[:, None, :] - a) * d).sum(2) / L2, 0, 1)
    q = a + t[..., None] * d
    return np.sqrt(((pts[:, None, :] - q) ** 2).sum(2)).min(1)


def _segments(polys):
    return np.array([np.r_[p[k], p[k + 1]] for p in polys for k in range(len(p) - 1)])


def _samples(polys, step=0.02):
    out = []
    for p in polys:
        for a, b in zip(p[:-1], p[1:]):
            m = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
            out.append(a + np.linspace(0, 1, m + 1)[:, None] * (b - a))
    return np.concatenate(out)


@pytest.mark.parametrize("clipped", [False, True])
def test_plus_signs_in_one_stroke_draw_the_same_ink_with_one_lift_each(clipped):
    from AppelWorkbench.engine.halftone import plus_signs_in_one_stroke, roster, symbol_polylines

    rng = np.random.default_rng(11)
    xy, _ = roster((0, 0), (30, 20), 2.0)
    size = rng.uniform(0.0, 1.8, len(xy))
    clip = np.c_[xy[:, 0] - rng.uniform(0, 1.2, len(xy)), xy[:, 0] + rng.uniform(-0.5, 1.2, len(xy))] if clipped else None
    arms = list(symbol_polylines(xy, size, clip_x=clip))
    one = plus_signs_in_one_stroke(arms)
    # The same ink: every point of either lies on the other.
    assert _on_segments(_samples(arms), _segments(one)).max() < 1e-9
    assert _on_segments(_samples(one), _segments(arms)).max() < 1e-9
    # One stroke per sign that has both arms; a sign clipped to one arm stays one stroke.
    full = int(sum(1 for p, q in zip(arms[:-1], arms[1:]) if p[0, 1] == p[1, 1] and q[0, 0] == q[1, 0]
                   and min(p[:, 0]) <= q[0, 0] <= max(p[:, 0])))
    assert len(one) == len(arms) - full and full > 0
    # The price: the vertical arm drawn twice (2 r more pen-down travel a sign).
    length = lambda ps: sum(np.hypot(*np.diff(p, axis=0).T).sum() for p in ps)
    vert = sum(np.hypot(*(q[1] - q[0])) for p, q in zip(arms[:-1], arms[1:]) if len(q) == 2 and q[0, 0] == q[1, 0]
               and p[0, 1] == p[1, 1] and min(p[:, 0]) <= q[0, 0] <= max(p[:, 0]))
    assert length(one) == pytest.approx(length(arms) + vert)


def test_a_halftone_plots_with_half_the_pen_lifts_unless_asked_otherwise():
    from plotkit import wireframe_and_halftone

    d = wireframe_and_halftone()
    dev = load_device("hp7475a")
    tone_only = parse_pen_map(["*=0", "tone=1"])
    one = drawing_to_hpgl(d, dev, HpglOptions(pen_map=tone_only))
    two = drawing_to_hpgl(d, dev, HpglOptions(pen_map=tone_only, one_stroke_plus=False))
    assert two.after.pen_lifts > 1.9 * one.after.pen_lifts
    assert one.plot_time_s < 0.7 * two.plot_time_s


def test_the_summary_gives_the_serial_line_time_and_says_when_it_is_the_slower():
    import dataclasses

    from AppelWorkbench.app.job import hpgl_summary
    from AppelWorkbench.output.plotter import line_seconds

    dev = load_device("hp7475a")
    res = drawing_to_hpgl(small(), dev)
    nbytes = len(res.text.encode())
    assert line_seconds(nbytes, 9600) == pytest.approx(nbytes * 10 / 9600)
    fast = hpgl_summary(res, dev)
    assert f"at {dev.baud} baud" in fast and "the slower" not in fast
    slow_dev = dataclasses.replace(dev, baud=50)    # ten bytes a second: the file outlasts the mechanism
    assert line_seconds(nbytes, 50) > res.plot_time_s
    assert "the slower" in hpgl_summary(res, slow_dev)


def test_relative_moves_draw_exactly_the_absolute_segments_in_fewer_bytes():
    # A tone of 400 plus signs: short moves, where PR's small numbers pay most.
    d = small()
    g = np.stack(np.meshgrid(np.linspace(15, 85, 20), np.linspace(15, 45, 20)), -1).reshape(-1, 2)
    for x, y in g:
        d.layer("tone").add(np.array([[x - 0.6, y], [x + 0.6, y]]))
        d.layer("tone").add(np.array([[x, y - 0.6], [x, y + 0.6]]))
    for name in device_names():
        dev = load_device(name)
        rel = drawing_to_hpgl(d, dev).text
        ab = drawing_to_hpgl(d, dev, HpglOptions(relative=False)).text
        assert "PR;" in rel and "PR" not in ab, name
        # The same segments, in the same order, to the plotter unit: PR moves are differences of the
        # rounded absolute points, so nothing accumulates.
        assert _drawn(rel) == _drawn(ab), name
        assert len(rel) < 0.75 * len(ab), (name, len(rel), len(ab))
        # Every pen's strokes start with one absolute move (a pen change never inherits a position).
        cmds = [c.strip() for c in split_commands(rel) if not c.startswith("VS")]
        for k, c in enumerate(cmds):
            if c.startswith("SP") and c != "SP0;":
                assert cmds[k + 1] == "PA;" and cmds[k + 2].startswith("PU") and cmds[k + 3] == "PR;", (name, cmds[k:k + 4])


def test_absolute_flag_reaches_the_writer():
    from AppelWorkbench.output.hpgl import hpgl_request
    assert hpgl_request({"hpgl": "x.hpgl"})[2].relative
    assert not hpgl_request({"hpgl": "x.hpgl", "absolute": True})[2].relative
