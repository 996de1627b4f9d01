"""Hidden lines by quantitative invisibility: known answers, and every piece against a numpy ray count."""

import numpy as np
import pytest

from AppelWorkbench.engine import primitives, visibility
from AppelWorkbench.engine.drawing import LAYER_HIDDEN, LAYER_HIDDEN_DEEP, LAYER_OUTLINE, dashed_polylines
from AppelWorkbench.engine.render import RenderSettings, render
from AppelWorkbench.engine.scene import Camera, SceneObject

from qi_oracle import ray_count, screen


def two_boxes_behind():
    bp = primitives.box_polygons
    return primitives.combine([(*bp((0, 0, 0), (4, 1, 1)), SceneObject("Rear")),
                               (*bp((1, -1, 2), (3, 2, 3)), SceneObject("Front1")),
                               (*bp((1.5, -1, 4), (2.5, 2, 5)), SceneObject("Front2"))])


def runs_of(scene, pieces, a, b):
    """(t1, qi) runs of the scene edge from vertex a to vertex b."""
    e = int(np.nonzero((scene.edges[:, 0] == min(a, b)) & (scene.edges[:, 1] == max(a, b)))[0][0])
    k = pieces["edge"] == e
    return [(round(float(t1), 12), int(q)) for t1, q in zip(pieces["t"][k, 1], pieces["qi"][k])]


def test_unit_cube_from_111_shows_nine_visible_and_three_hidden_edges_with_qi_1():
    for cam in (Camera.orthographic((1, 1, 1)), Camera.perspective((4, 4, 4), (0.5, 0.5, 0.5))):
        lines, attrs, stats = visibility.layered_lines(primitives.box(), cam)
        assert len(lines[LAYER_OUTLINE]) == 9
        assert len(lines[LAYER_HIDDEN]) == 3
        assert len(lines[LAYER_HIDDEN_DEEP]) == 0
        assert list(attrs[LAYER_HIDDEN]["qi"]) == [1, 1, 1]
        assert stats["contours"] == 6 and stats["disagreements"] == 0
        # The hidden edges are the three at the far corner (0,0,0).
        hidden_edges = primitives.box().edges[attrs[LAYER_HIDDEN]["edge"]]
        assert all(0 in e for e in hidden_edges)


def test_rear_box_edges_read_qi_0_1_2_1_0_where_two_front_boxes_hide_them():
    s = two_boxes_behind()
    p = visibility.hidden_line_pieces(s, Camera.orthographic((0, 0, 1), up=(0, 1, 0)))
    # Hand-derived: top edges of the rear box (z = 1, x from 0 to 4) pass under the front boxes'
    # top faces x in [1, 3] (one face) and x in [1.5, 2.5] (two faces).
    expect = [(0.25, 0), (0.375, 1), (0.625, 2), (0.75, 1), (1.0, 0)]
    assert runs_of(s, p, 4, 5) == expect      # (0,0,1)-(4,0,1)
    assert runs_of(s, p, 6, 7) == expect      # (0,1,1)-(4,1,1)
    assert runs_of(s, p, 4, 6) == [(1.0, 0)]  # x = 0 end, in the open
    assert p["stats"]["disagreements"] == 0


def test_perspective_puts_the_qi_change_where_the_projection_says():
    s = two_boxes_behind()
    cam = Camera.perspective((2, 0.5, 50), (2, 0.5, 0), up=(0, 1, 0))
    p = visibility.hidden_line_pieces(s, cam)
    runs = runs_of(s, p, 4, 5)
    assert [q for _, q in runs] == [0, 1, 2, 1, 0]
    # The rear edge (z = 1) meets the front top edge x = 1 (z = 3) where (x-2)*50/49 = (1-2)*50/47.
    x = 4 * runs[0][0]
    assert x == pytest.approx(2 - 49 / 47, abs=1e-9)


def random_scene(rng, n=3):
    parts = []
    for i in range(n):
        for j in range(n):
            lo = np.array([1.6 * i + rng.uniform(0, 0.3), 1.6 * j + rng.uniform(0, 0.3), rng.uniform(0, 2)])
            v, f = primitives.box_polygons(lo, lo + rng.uniform([0.3, 0.3, 0.5], [0.9, 0.9, 3.0]))
            c = v.mean(axis=0)
            a = rng.uniform(0, np.pi)
            R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
            parts.append(((v - c) @ R.T + c, f, SceneObject(f"B{i}{j}")))
    return primitives.combine(parts)


@pytest.mark.parametrize("seed", range(6))
def test_every_piece_equals_a_numpy_ray_count_at_its_midpoint(seed):
    rng = np.random.default_rng(seed)
    s = random_scene(rng)
    view = rng.uniform(-1, 1, 3) * [1, 1, 0.3] + [0, 0, 0.6]
    cam = Camera.orthographic(view) if seed % 2 == 0 else Camera.perspective(
        s.center() + 30 * view / np.linalg.norm(view), s.center())
    p = visibility.hidden_line_pieces(s, cam, check_every=0)
    S = screen(s, cam)
    e = s.edges[p["edge"]]
    tm = p["t"].mean(axis=1)[:, None]
    mid = S[e[:, 0]] + tm * (S[e[:, 1]] - S[e[:, 0]])
    ex = [s.faces_of_edge(k) for k in p["edge"]]
    tol = 1e-7 * 2 * s.radius()
    counts = ray_count(s, cam, mid, ex, tol, lines=list(zip(S[e[:, 0]], S[e[:, 1]], tm[:, 0])))
    decided = [(c, q) for c, q in zip(counts, p["qi"]) if c is not None]
    assert len(decided) > 0.95 * len(counts)
    assert all(c == q for c, q in decided), [(c, q) for c, q in decided if c != q][:5]
    assert p["stats"]["crossings"] > 0


def test_method_lines_renders_visible_and_hidden_layers_with_qi_kept():
    s = two_boxes_behind()
    cam = Camera.orthographic((1, 0.4, 2))
    r = render(s, cam, [], RenderSettings(method="lines", hidden_lines=True, shadow_outlines=None))
    assert len(r.lines[LAYER_OUTLINE]) and len(r.lines[LAYER_HIDDEN]) and len(r.lines[LAYER_HIDDEN_DEEP])
    assert set(r.line_attrs[LAYER_HIDDEN_DEEP]["qi"]) >= {2}
    assert set(r.line_attrs[LAYER_HIDDEN]["qi"]) == {1}
    # The drawing's dashed layers hold the same lines, chained: the same length on the page, and no
    # more polylines than segments.
    for name in (LAYER_HIDDEN, LAYER_HIDDEN_DEEP):
        seg = r.lines[name]
        polys = r.drawing.layers[name].polylines
        on_page = sum(np.hypot(*np.diff(p, axis=0).T).sum() for p in polys)
        assert on_page == pytest.approx(r.drawing.meta["scale"] * np.hypot(*(seg[:, 2:] - seg[:, :2]).T).sum())
        assert 0 < len(polys) <= len(seg)
    off = render(s, cam, [], RenderSettings(method="lines", hidden_lines=False, shadow_outlines=None))
    assert LAYER_HIDDEN not in off.lines or len(off.lines[LAYER_HIDDEN]) == 0
    assert len(r.lines_json()["hidden"]) == len(r.lines[LAYER_HIDDEN]) + len(r.lines[LAYER_HIDDEN_DEEP])


def test_smooth_edges_are_drawn_only_where_they_are_contours():
    s = primitives.uv_sphere(n_lat=12, n_lon=24)
    cam = Camera.orthographic((0.3, 0.2, 1))
    p = visibility.hidden_line_pieces(s, cam)
    drawn = np.unique(p["edge"])
    assert len(drawn) > 0
    assert np.all(p["edge_is_contour"][drawn])
    assert p["edge_is_contour"].sum() < 0.2 * s.n_edges


def test_collinear_overlaps_are_drawn_once():
    lines, _, _ = visibility.layered_lines(primitives.box(), Camera.orthographic((0, 0, 1), up=(0, 1, 0)))
    vis = lines[LAYER_OUTLINE]
    assert len(vis) == 4
    assert np.linalg.norm(vis[:, 2:] - vis[:, :2], axis=1).sum() == pytest.approx(4.0)


def test_a_hidden_edge_under_a_visible_one_is_drawn_once_visible():
    # A box seen straight from above: the bottom edges lie under the top edges. The tie rule puts two of
    # them inside the top face (QI 1, docs/hidden-lines.md); the drawing shows each line once, solid.
    lines, attrs, _ = visibility.layered_lines(primitives.box(), Camera.orthographic((0, 0, 1), up=(0, 1, 0)))
    p = visibility.hidden_line_pieces(primitives.box(), Camera.orthographic((0, 0, 1), up=(0, 1, 0)))
    assert sorted(p["qi"].tolist()) == [0, 0, 0, 0, 0, 0, 1, 1]   # the core's QI is kept as it is
    assert len(lines[LAYER_OUTLINE]) == 4 and len(lines[LAYER_HIDDEN]) == 0


def test_collinear_runs_straddling_a_rounding_boundary_are_one_line():
    tol = 1e-9
    # Offsets 1e-12 either side of tol/2 and directions either side of vertical: each pair is one line.
    segs = np.array([[0, 0.5 * tol - 1e-12, 1, 0.5 * tol - 1e-12], [0.5, 0.5 * tol + 1e-12, 2, 0.5 * tol + 1e-12],
                     [5, 0, 5 - 1e-17, 1], [5, 0.5, 5 + 1e-17, 2]])
    kept, idx = visibility.covered_once(segs, tol)
    assert idx.tolist() == [0, 1, 2, 3]
    assert kept[1].tolist() == pytest.approx([1, 0.5 * tol + 1e-12, 2, 0.5 * tol + 1e-12])
    assert kept[3, 1] == pytest.approx(1.0) and kept[3, 3] == 2.0
    # A short run turned by 4e-9 rad (its far end 0.4 tol off): on the line still; 1.5 tol off: not.
    kept, idx = visibility.covered_once(np.array([[0, 0, 4, 0], [1, 0, 1.1, 0.4 * tol], [1, 0, 1.1, 1.5 * tol]]), tol)
    assert idx.tolist() == [0, 2]
    # Ranked: the visible (rank 0) middle stays whole, the hidden one around it keeps its two ends.
    kept, idx = visibility.covered_once(np.array([[0, 0, 3, 0], [1, 0, 2, 0]]), tol, rank=np.array([1, 0]))
    assert idx.tolist() == [0, 0, 1] and kept[:, [0, 2]].tolist() == [[0, 1], [2, 3], [1, 2]]


def test_eye_inside_the_model_is_clipped_not_an_error():
    # Geometry behind the eye is clipped away (engine/nearclip.py, tests/engine/test_nearclip.py).
    p = visibility.hidden_line_pieces(primitives.box(), Camera.perspective((0.5, 0.5, 0.5), (0, 0, -3)))
    assert p["stats"]["near_clipped"] == 1 and np.all(np.isfinite(p["xy"]))


def test_a_hidden_rim_is_one_chain_so_its_dashes_run_round_it():
    # A 48-sided prism seen from above and aside: the far part of its bottom rim is hidden, 20-odd
    # short segments. Each segment its own polyline, the dash pattern restarted at each (every segment
    # began with a dash: solid to the eye); chained, it runs on round the rim.
    n, r, h = 48, 10.0, 5.0
    ang = 2 * np.pi * np.arange(n) / n
    ring = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
    v = np.vstack([np.c_[ring, np.zeros(n)], np.c_[ring, np.full(n, h)]])
    faces = [[list(range(n))[::-1]], [list(range(n, 2 * n))]]
    faces += [[[k, (k + 1) % n, n + (k + 1) % n, n + k]] for k in range(n)]
    s = primitives.combine([(v, faces, SceneObject("Prism"))])
    r_ = render(s, Camera.orthographic((0.5, 0.0, 1.0)), [], RenderSettings(method="lines", hidden_lines=True,
                                                                           shadow_outlines=None))
    seg = r_.lines[LAYER_HIDDEN]
    layer = r_.drawing.layers[LAYER_HIDDEN]
    # The hidden side edges, each a line of its own, and the rim's hidden arc as one chain through
    # the vertices where they meet it.
    assert len(seg) >= 40
    longest = max(layer.polylines, key=len)
    assert len(longest) - 1 >= 20
    assert len(layer.polylines) <= len(seg) - (len(longest) - 2)
    on, off = layer.dash
    length = sum(np.hypot(*np.diff(p, axis=0).T).sum() for p in layer.polylines)
    assert len(dashed_polylines(layer)) <= length / (on + off) + len(layer.polylines)


def test_visible_lines_come_as_connected_paths():
    # The unit cube from (1,1,1): 9 visible edges, a closed silhouette of 6 and 3 meeting at the front
    # corner. A polyline per segment gave 9 paths in the SVG; chained, at most 3, the same length.
    r = render(primitives.box(), Camera.orthographic((1, 1, 1)), [], RenderSettings(method="lines", shadow_outlines=None))
    seg = r.lines[LAYER_OUTLINE]
    polys = r.drawing.layers[LAYER_OUTLINE].polylines
    assert len(seg) == 9
    assert len(polys) <= 3
    on_page = sum(np.hypot(*np.diff(p, axis=0).T).sum() for p in polys)
    assert on_page == pytest.approx(r.drawing.meta["scale"] * np.hypot(*(seg[:, 2:] - seg[:, :2]).T).sum())
    from AppelWorkbench.output.svg import drawing_to_svg
    group = drawing_to_svg(r.drawing).split('<g id="outline"')[1].split("</g>")[0]
    assert group.count("M") == len(polys)
