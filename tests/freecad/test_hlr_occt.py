"""Our hidden lines against OpenCASCADE's reflectLines on real STEP models, and every QI against a ray count.

make test runs one model (all four views); APPEL_HLR_FULL=1 runs every model (bench/bench_hlr.py
records the same matrix in bench/results/hlr.json).
"""

import os
import sys

import numpy as np
import pytest

from AppelWorkbench.app.extract import ShapeItem, Tessellation, extract_shapes
from AppelWorkbench.app.inputs import read_cad_shape
from AppelWorkbench.engine import visibility
from AppelWorkbench.engine.scene import Camera

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "engine"))
from hlr_compare import compare_view  # noqa: E402
from qi_oracle import ray_count, screen  # noqa: E402

MODELS = os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "models")
if not os.path.isdir(MODELS):
    MODELS = "/work/shared/models"
ALL_MODELS = ["as1-oc-214.stp", "as1_pe_203.stp", "face_recognition_sample_part.stp", "splinecage.stp"]
QUICK_MODELS = ["face_recognition_sample_part.stp"]
VIEWS = [((1, 1, 1), (0, 0, 1)), ((1, -1, 0.5), (0, 0, 1)), ((0, 0, 1), (0, 1, 0)), ((-1, -2, 0.7), (0, 0, 1))]
FULL = os.environ.get("APPEL_HLR_FULL") == "1"


@pytest.fixture(scope="module", params=ALL_MODELS if FULL else QUICK_MODELS)
def model(request):
    shape = read_cad_shape(os.path.join(MODELS, request.param))
    deflection = 1e-3 * float(shape.BoundBox.DiagonalLength)
    scene = extract_shapes([ShapeItem("M", shape, "M")], Tessellation(linear=deflection))
    return request.param, shape, scene, deflection


def _check_against_opencascade(model, view, up):
    name, shape, scene, deflection = model
    cam = Camera.orthographic(view, up=up)
    p = visibility.hidden_line_pieces(scene, cam, tangent=True, depth_tolerance=deflection)
    r = compare_view(shape, scene, cam, up, deflection, p)
    where = f"{name} view {view}: far places (x, y, z, who the B-rep ray count sides with): " \
            f"ours {r['far_ours_places']} occt {r['far_occt_places']}"
    # Total length of the drawn lines (coincident lines counted once, at the comparison tolerance):
    # seen straight from above, a wall's bottom edges lie under its top edges in both drawings.
    assert r["ink_ours"] == pytest.approx(r["ink_occt"], rel=0.01), where + f" lengths {r['len_ours']} {r['len_occt']}"
    # 99% of each side's visible length within 0.05 mm + deflection of the other's, once the exact
    # ray count has decided the places where they differ.
    assert r["near_ours_decided"] >= 0.99, where
    assert r["near_occt_decided"] >= 0.99, where


def _check_against_ray_counts(model, view, up, check_every):
    name, shape, scene, deflection = model
    cam = Camera.orthographic(view, up=up)
    p = visibility.hidden_line_pieces(scene, cam, tangent=True, depth_tolerance=deflection, check_every=check_every)
    S = screen(scene, cam)
    e = scene.edges[p["edge"]]
    mid = S[e[:, 0]] + p["t"].mean(axis=1)[:, None] * (S[e[:, 1]] - S[e[:, 0]])
    ex = [scene.faces_of_edge(k) for k in p["edge"]]
    counts = ray_count(scene, cam, mid, ex, deflection, margin=1e-7, lines=list(zip(S[e[:, 0]], S[e[:, 1]], p["t"].mean(axis=1))))
    decided = [(k, c) for k, c in enumerate(counts) if c is not None]
    assert len(decided) >= 0.98 * len(counts)
    wrong = [(k, c, int(p["qi"][k])) for k, c in decided if c != p["qi"][k]]
    assert not wrong, f"{name} {view}: {len(wrong)} pieces (index, ray count, qi): {wrong[:5]}"


@pytest.mark.parametrize("view,up", VIEWS, ids=["111", "1-1.5", "001", "-1-2.7"])
def test_visible_lines_agree_with_opencascade(model, view, up):
    _check_against_opencascade(model, view, up)


@pytest.mark.parametrize("check_every", [1, 0], ids=["checked", "propagated"])
@pytest.mark.parametrize("view,up", VIEWS, ids=["111", "1-1.5", "001", "-1-2.7"])
def test_every_piece_qi_equals_a_direct_ray_count_at_its_midpoint(model, view, up, check_every):
    """checked: every piece re-checked by the core's count (a disagreement sweeps the line);
    propagated: no re-check at all, one seed per network of lines carried across vertices."""
    _check_against_ray_counts(model, view, up, check_every)


@pytest.mark.skipif(FULL, reason="the full matrix runs this view of this model")
def test_as1_seen_along_its_realigned_cylinder_walls():
    """as1-oc-214 from (0,0,1), where its B-spline cylinder walls are seen along their axis and the
    extraction re-meshed them (engine/prismwalls.py): against OpenCASCADE, and every piece's QI (no
    re-check) against a direct ray count."""
    shape = read_cad_shape(os.path.join(MODELS, "as1-oc-214.stp"))
    deflection = 1e-3 * float(shape.BoundBox.DiagonalLength)
    scene = extract_shapes([ShapeItem("M", shape, "M")], Tessellation(linear=deflection))
    assert scene.walls.aligned == 70
    model = ("as1-oc-214.stp", shape, scene, deflection)
    _check_against_opencascade(model, (0, 0, 1), (0, 1, 0))
    _check_against_ray_counts(model, (0, 0, 1), (0, 1, 0), 0)


def test_the_recheck_raises_no_false_alarm_where_the_propagation_is_right():
    """as1_pe_203 from (0,0,1): one piece's midpoint is t = 2/3 to the last bit, inside a run two ulps
    long that a triangle with a vertex on the line opens (its two edges' crossing parameters there
    differ by rounding) and that the pieces merge away (docs/hidden-lines.md, step 7). The propagated
    pieces are right (equal to the every-piece-checked ones), so checking every piece must find no
    disagreement, and the re-seed it would trigger must not happen."""
    shape = read_cad_shape(os.path.join(MODELS, "as1_pe_203.stp"))
    deflection = 1e-3 * float(shape.BoundBox.DiagonalLength)
    scene = extract_shapes([ShapeItem("M", shape, "M")], Tessellation(linear=deflection))
    for view, up in VIEWS:
        cam = Camera.orthographic(view, up=up)
        checked = visibility.hidden_line_pieces(scene, cam, tangent=True, depth_tolerance=deflection, check_every=1)
        propagated = visibility.hidden_line_pieces(scene, cam, tangent=True, depth_tolerance=deflection, check_every=0)
        assert checked["stats"]["checked"] > 1000
        assert checked["stats"]["disagreements"] == 0, view
        assert checked["stats"]["seeds"] == checked["stats"]["networks"], view
        for key in ("edge", "t", "qi"):
            assert np.array_equal(checked[key], propagated[key]), (view, key)
