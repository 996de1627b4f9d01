"""Every corpus case (tests/data/corpus) through every method in engine.render.METHODS and both shadow
outlines: no crash, no NaN, no missing or doubled line or site, agreement with a brute-force oracle
and between methods, and the case's expected QI, lit state, shadow area and errors."""

import functools
import glob
import importlib
import itertools
import json
import os

import numpy as np
import pytest

import ray_oracle
from AppelWorkbench.engine import nearclip
from AppelWorkbench.engine import render as render_mod
from AppelWorkbench.engine import visibility
from AppelWorkbench.engine.errors import InputError
from AppelWorkbench.engine.render import RenderSettings, picture_range, render
from AppelWorkbench.engine.scene import load_scene_file

CORPUS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data", "corpus")
PATHS = sorted(glob.glob(os.path.join(CORPUS, "*.json")))
NAMES = [os.path.splitext(os.path.basename(p))[0] for p in PATHS]
METHODS = sorted(render_mod.METHODS)
# Engine bugs the corpus found and reported to their owners: test id -> reason. Each is a strict xfail,
# so the test fails again (XPASS) the day the engine is fixed and the entry must go.
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus_known_failures.json"), encoding="utf-8") as _fh:
    KNOWN_FAILURES = json.load(_fh)


@pytest.fixture(autouse=True)
def _known_failure(request):
    reason = KNOWN_FAILURES.get(request.node.name)
    if reason:
        request.applymarker(pytest.mark.xfail(strict=True, reason=reason))


def _doc(name):
    with open(os.path.join(CORPUS, name + ".json"), encoding="utf-8") as fh:
        return json.load(fh)


def _expect(name):
    return _doc(name)["expect"]


def _settings(name, method):
    st = _doc(name).get("settings", {})
    return RenderSettings(method=method, spacing_mm=float(st.get("spacing_mm", 4.0)), hidden_lines=True, threads=1,
                          depth_tolerance=st.get("depth_tolerance"))


@functools.lru_cache(maxsize=None)
def _loaded(name):
    scene, camera, lights, _ = load_scene_file(os.path.join(CORPUS, name + ".json"))
    return scene, camera, lights


@functools.lru_cache(maxsize=None)
def _rendered(name, method):
    scene, camera, lights = _loaded(name)
    return render(scene, camera, lights, _settings(name, method))


OK_NAMES = [n for n in NAMES if not _expect(n).get("error")]
ERR_NAMES = [n for n in NAMES if _expect(n).get("error")]


def _xfail(name, method):
    """Kept for readability at each test's start; known failures are marked by the fixture above."""


def _extent(res):
    return float(max(np.max(np.abs(res_pic_range(res))), 1e-300))


def res_pic_range(res):
    scene = res.scene
    used = np.unique(scene.loop_verts)
    p = res.camera.project(scene.vertices[used])
    p = p[np.all(np.isfinite(p), axis=1)]
    return np.concatenate([p.max(axis=0) - p.min(axis=0), [res.spacing_model]])


def _has_sites(res):
    return res.sites is not None and len(np.asarray(res.sites["h"])) > 0


def _claims_hidden(res):
    """A method that writes hidden layers claims every piece of every drawn edge (QI 0, 1, 2+)."""
    return any(k.startswith("hidden") for k in res.lines) or res.settings.method == "wireframe"


def _pieces(res):
    """(segments (M,4), edge ids (M,), qi (M,)) over all line layers that carry edge ids."""
    segs, eids, qis = [], [], []
    for layer, seg in res.lines.items():
        if layer not in ("outline", "hidden", "hidden2"):
            continue
        seg = np.asarray(seg, float).reshape(-1, 4)
        attrs = res.line_attrs.get(layer, {})
        if "edge" not in attrs or len(seg) == 0:
            continue
        base_qi = {"outline": 0, "hidden": 1, "hidden2": 2}[layer]
        qi = np.asarray(attrs.get("qi", np.full(len(seg), base_qi)))
        if res.settings.method == "wireframe":
            qi = np.full(len(seg), -1)
        segs.append(seg), eids.append(np.asarray(attrs["edge"])), qis.append(qi)
    if not segs:
        return np.zeros((0, 4)), np.zeros(0, int), np.zeros(0, int)
    return np.concatenate(segs), np.concatenate(eids), np.concatenate(qis)


# ---- errors --------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", ERR_NAMES)
def test_bad_input_gives_one_line_input_error(name, method):
    frag = _expect(name)["error"]
    with pytest.raises(InputError) as ei:
        scene, camera, lights = load_scene_file(os.path.join(CORPUS, name + ".json"))[:3]
        render(scene, camera, lights, _settings(name, method))
    msg = str(ei.value)
    assert "\n" not in msg and msg.strip(), msg
    assert frag.lower() in msg.lower(), f"{name}: message {msg!r} lacks {frag!r}"


# ---- no crash, no NaN ----------------------------------------------------------------------------
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", OK_NAMES)
def test_case_renders_finite(name, method):
    _xfail(name, method)
    res = _rendered(name, method)
    for layer, seg in res.lines.items():
        seg = np.asarray(seg, float)
        assert np.all(np.isfinite(seg)), f"{name}/{method}: NaN or inf in layer {layer}"
    if res.sites is not None:
        s = res.sites
        S = len(np.asarray(s["h"]))
        assert np.asarray(s["xy"]).shape == (S, 2)
        assert np.all(np.isfinite(np.asarray(s["xy"], float))), f"{name}/{method}: NaN site position"
        h = np.asarray(s["h"], float)
        assert np.all(np.isfinite(h)) and np.all((h >= 0) & (h <= 1 + 1e-12)), f"{name}/{method}: H outside [0, 1]"
        lit = np.asarray(s["lit"])
        assert lit.size == S * len(res.lights), f"{name}/{method}: lit has {lit.size} entries for {S} sites"
    for layer in res.drawing.layers.values():
        for poly in layer.polylines:
            assert np.all(np.isfinite(poly)), f"{name}/{method}: NaN on the page"


@pytest.mark.parametrize("name", OK_NAMES)
def test_expected_warnings_reported(name):
    frags = _expect(name).get("warnings", [])
    if not frags:
        pytest.skip("no warning expected")
    scene, camera, lights = _loaded(name)
    said = " | ".join(scene.warnings + [n for m in METHODS for n in _rendered(name, m).notes]).lower()
    for frag in frags:
        assert frag.lower() in said, f"{name}: expected a warning about {frag!r}, got {said!r}"


# ---- lines: none missing, none doubled, expected QI ----------------------------------------------
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", OK_NAMES)
def test_lines_complete_and_single(name, method):
    """Every drawn edge is on the drawing over its whole length in the picture, and once.

    Where drawn edges coincide on the picture (a box seen from above has its bottom edges under its top
    edges; an unwelded box has each edge twice; the edges of a face seen edge-on fall on one line) the
    drawing shows one line, visible if either edge is visible there (visibility.covered_once). So an
    edge counts as drawn where a piece of it or of a coincident edge covers it, and no two pieces of
    any edges or layers lie on one another; and where pieces meet on one line, the one drawn has the
    least QI that a direct ray count (visibility.direct_qi, the oracle) gives the coincident edges
    there. An edge seen end-on projects to a point and has no length to draw."""
    _xfail(name, method)
    res = _rendered(name, method)
    seg, eid, qi = _pieces(res)
    if len(seg) == 0 and not _claims_hidden(res):
        pytest.skip(f"{method} writes no edge-tagged lines")
    scene, camera = res.scene, res.camera
    ext = float(np.max(res_pic_range(res)[:2]))
    tol = 1e-7 * ext if _claims_hidden(res) else res.spacing_model
    complete = _claims_hidden(res)
    drawn = set(int(e) for e in scene.drawn_edges(tangent=res.settings.tangent_edges))
    picture = picture_range(scene, camera)
    proj = {}
    for e in drawn | set(int(x) for x in eid):
        a3, b3 = scene.vertices[scene.edges[e]]
        ab = camera.project(np.array([a3, b3]))
        if np.all(np.isfinite(ab)) and not (camera.is_perspective and _behind_eye(camera, a3, b3)):
            proj[e] = ab
    for e, (a, b) in proj.items():
        L = float(np.linalg.norm(b - a))
        if L < 1e-9 * ext:
            continue
        u, n = (b - a) / L, np.array([-(b - a)[1], (b - a)[0]]) / L
        mine = seg[eid == e]
        off = np.abs(np.concatenate([(mine[:, 0:2] - a) @ n, (mine[:, 2:4] - a) @ n]))
        assert np.all(off <= tol), f"{name}/{method}: a piece of edge {e} leaves its edge by {off.max():.3g}"
    # Drawn once: no two pieces (of any edges, on any layers) overlap on one line by more than tol.
    # The wire frame (Appel's Fig. 1) projects every edge as it is, so there only an edge's own pieces.
    for i in range(len(seg)):
        other = seg[i + 1:] if method != "wireframe" else np.where((eid[i + 1:] == eid[i])[:, None], seg[i + 1:], np.nan)
        iv, on = _on_line(seg[i, :2], seg[i, 2:], other, tol)
        if len(iv):
            iv = np.sort(iv, axis=1)
            Li = float(np.linalg.norm(seg[i, 2:] - seg[i, :2]))
            over = (np.minimum(iv[:, 1], 1.0) - np.maximum(iv[:, 0], 0.0)) * Li
            j = i + 1 + np.nonzero(on)[0]
            assert np.all(over <= tol), (f"{name}/{method}: edge {eid[j][np.argmax(over)]} is drawn over edge {eid[i]} "
                                         f"({over.max():.3g} twice)")
    if not complete:
        return
    oracle = nearclip.near_depth(scene, camera) is None and res.settings.method != "wireframe"
    deep_qi = "qi" in res.line_attrs.get("hidden2", {})
    for e in sorted(drawn):
        if e not in proj:
            continue
        a, b = proj[e]
        L = float(np.linalg.norm(b - a))
        if L < 1e-9 * ext:
            continue   # seen end-on: a point, no length
        # Lines are clipped to the picture (an eye among the geometry sees a field of view only).
        s0, s1 = (float(v[0]) for v in nearclip.clip_segments_to_box(np.concatenate([a, b])[None], *picture))
        iv, on = _on_line(a, b, seg, tol)
        cov = np.clip(np.sort(iv, axis=1), s0, s1)
        cov = cov[np.argsort(cov[:, 0])] if len(cov) else np.array([[s1, s1]])
        gaps = np.maximum(0.0, cov[1:, 0] - np.maximum.accumulate(cov[:-1, 1])) if len(cov) > 1 else np.zeros(0)
        miss = (max(0.0, cov[0, 0] - s0) + max(0.0, s1 - cov[:, 1].max()) + gaps.sum()) * L
        assert miss <= 2 * tol + 1e-12, f"{name}/{method}: edge {e} {scene.edges[e].tolist()} has {miss:.3g} of its length missing"
        if not oracle:
            continue
        # Visible if either is visible: the drawn QI is the least direct count among the coincident edges.
        ends = np.unique(np.clip(np.concatenate([cov.ravel(), [s0, s1]]), s0, s1))
        for m in [0.5 * (x + y) for x, y in zip(ends[:-1], ends[1:]) if (y - x) * L > 1e-6 * ext]:
            k = np.nonzero(on)[0][(np.sort(iv, axis=1)[:, 0] <= m) & (np.sort(iv, axis=1)[:, 1] >= m)]
            got = int(qi[k].min())
            p2 = a + m * (b - a)
            want = min(_direct_qi_on_edge(scene, camera, f, p2, res.settings.depth_tolerance) for f in proj
                       if f in drawn and _covers(proj[f], a, b, p2, tol))
            if not deep_qi:
                got, want = min(got, 2), min(want, 2)
            assert got == want, (f"{name}/{method}: edge {e} {scene.edges[e].tolist()} at {p2.tolist()} is drawn with "
                                 f"QI {got}, a direct ray count gives {want}")


def _on_line(a, b, segs, tol):
    """(intervals (K,2) along a->b as fractions, mask (M,)) of the segments with both ends within tol
    of the line through a and b."""
    L = float(np.linalg.norm(b - a))
    if L == 0 or len(segs) == 0:
        return np.zeros((0, 2)), np.zeros(len(segs), bool)
    u, n = (b - a) / L, np.array([-(b - a)[1], (b - a)[0]]) / L
    on = (np.abs((segs[:, :2] - a) @ n) <= tol) & (np.abs((segs[:, 2:] - a) @ n) <= tol)
    iv = np.stack([(segs[on, :2] - a) @ u, (segs[on, 2:] - a) @ u], axis=1) / L
    return iv, on


def _covers(fab, a, b, p, tol):
    """The projected edge fab lies on the line a-b (coincides with it, not merely crosses it) and
    passes through picture point p."""
    return bool(_on_line(a, b, np.concatenate(fab)[None], tol)[1][0]) and _point_segment_distance(p, np.concatenate(fab)) <= tol


def _direct_qi_on_edge(scene, camera, e, p2, depth_tolerance=None):
    """Direct ray count at the point of scene edge e that projects to p2 (perspective-correct)."""
    a3, b3 = scene.vertices[scene.edges[e]]
    a, b = camera.project(np.array([a3, b3]))
    s = float(np.clip((p2 - a) @ (b - a) / max(float((b - a) @ (b - a)), 1e-300), 0.0, 1.0))
    if camera.is_perspective:
        wa, wb = camera.distance - camera.to_view(np.array([a3, b3]))[:, 2]
        s = s * wa / (s * wa + (1 - s) * wb)
    faces = scene.faces_of_edge(e)
    return int(visibility.direct_qi(scene, camera, (a3 + s * (b3 - a3))[None], exclude=np.asarray([faces]),
                                    depth_tolerance=depth_tolerance)[0])


def _behind_eye(camera, *pts):
    z = camera.to_view(np.array(pts))[:, 2]
    return bool(np.any(z >= camera.distance * (1 - 1e-9)))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", OK_NAMES)
def test_expected_qi(name, method):
    _xfail(name, method)
    exp = _expect(name).get("qi", [])
    res = _rendered(name, method)
    seg, eid, qi = _pieces(res)
    if not exp or not _claims_hidden(res) or res.settings.method == "wireframe":
        pytest.skip("no QI expected here or the method draws no hidden lines")
    scene, camera = res.scene, res.camera
    ext = float(np.max(res_pic_range(res)[:2]))
    for q in exp:
        a, b = q["edge"]
        e = int(np.nonzero((scene.edges[:, 0] == min(a, b)) & (scene.edges[:, 1] == max(a, b)))[0][0])
        p3 = scene.vertices[a] + q["t"] * (scene.vertices[b] - scene.vertices[a])
        p = camera.project(p3[None])[0]
        mine, mq = seg[eid == e], qi[eid == e]
        d = [_point_segment_distance(p, s) for s in mine]
        want = q["qi"]
        if not d or min(d) > 1e-7 * ext:
            # Drawn once where edges coincide (test_lines_complete_and_single): the piece drawn there
            # may be a coincident edge's, with the least QI of the two; the edge's own QI is then
            # the core's piece there (left off the drawing, not lost).
            ab = camera.project(scene.vertices[[a, b]])
            on = _on_line(ab[0], ab[1], seg, 1e-7 * ext)[1]
            dc = [_point_segment_distance(p, s) for s in seg[on]]
            assert dc and min(dc) <= 1e-7 * ext, f"{name}/{method}: no piece of edge {a}-{b} or on it at t={q['t']}"
            drawn_qi = int(qi[on][int(np.argmin(dc))])
            assert drawn_qi <= want or (want >= 2 and drawn_qi >= 2), \
                f"{name}/{method}: edge {a}-{b} at t={q['t']} is drawn with QI {drawn_qi} over its own {want}"
            own = _core_pieces(name)
            mine, mq = own["xy"][own["edge"] == e], own["qi"][own["edge"] == e]
            d = [_point_segment_distance(p, s) for s in mine]
            assert d and min(d) <= 1e-7 * ext, f"{name}/{method}: the core has no piece of edge {a}-{b} at t={q['t']}"
        got = int(mq[int(np.argmin(d))])
        assert got == want or (want >= 2 and got >= 2 and "qi" not in res.line_attrs.get("hidden2", {})), \
            f"{name}/{method}: QI of edge {a}-{b} at t={q['t']} is {got}, expected {want}"


@functools.lru_cache(maxsize=None)
def _core_pieces(name):
    scene, camera, _ = _loaded(name)
    return visibility.hidden_line_pieces(scene, camera, check_every=1,
                                         depth_tolerance=_doc(name).get("settings", {}).get("depth_tolerance"))


def _point_segment_distance(p, s):
    a, b = s[:2], s[2:]
    ab = b - a
    t = 0.0 if not np.any(ab) else float(np.clip((p - a) @ ab / (ab @ ab), 0, 1))
    return float(np.linalg.norm(a + t * ab - p))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", OK_NAMES)
def test_expected_visible_picture(name, method):
    _xfail(name, method)
    exp = _expect(name).get("visible_picture")
    res = _rendered(name, method)
    if not exp or method == "wireframe" or len(np.asarray(res.lines.get("outline", []))) == 0:
        pytest.skip("no visible picture expected or no outline drawn")
    ext = float(np.max(res_pic_range(res)[:2]))
    tol = 1e-7 * ext if _claims_hidden(res) else res.spacing_model
    got = np.asarray(res.lines["outline"], float).reshape(-1, 4)
    want = np.asarray(exp, float).reshape(-1, 4)
    for src, dst, what in ((want, got, "missing from"), (got, want, "extra in")):
        for s in src:
            for t in np.linspace(0, 1, 11):
                p = s[:2] + t * (s[2:] - s[:2])
                d = min(_point_segment_distance(p, x) for x in dst)
                assert d <= tol, f"{name}/{method}: point {p.tolist()} {what} the visible outline (off {d:.3g})"


# ---- sites: expected spots, shadow area, cracks, agreement with the oracle -----------------------
def _sites(res):
    s = res.sites
    S = len(np.asarray(s["h"]))
    return (np.asarray(s["xy"], float).reshape(S, 2), np.asarray(s["face"]).astype(int), np.asarray(s["h"], float),
            np.asarray(s["lit"], bool).reshape(S, len(res.lights)))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", OK_NAMES)
def test_expected_spots(name, method):
    _xfail(name, method)
    exp = _expect(name)
    res = _rendered(name, method)
    if not _has_sites(res) or not exp.get("spots"):
        pytest.skip("the method places no sites or no spot is expected")
    xy, face, h, lit = _sites(res)
    sp_m = res.spacing_model
    for sp in exp["spots"]:
        uv = res.camera.project(np.array([sp["at"]]))[0]
        d = np.linalg.norm(xy - uv, axis=1)
        near = np.nonzero(d <= (1e-9 * max(1.0, float(np.abs(uv).max())) + 1e-12 if sp["exact_site"] else sp_m))[0]
        assert len(near), f"{name}/{method}: no site near {sp['at']} (picture {uv.tolist()})"
        if sp["exact_site"]:
            assert len(near) == 1, f"{name}/{method}: {len(near)} sites at one roster position {uv.tolist()}"
        for k in near:
            assert face[k] in sp["faces"], f"{name}/{method}: site {xy[k].tolist()} sees face {face[k]}, expected {sp['faces']}"
            if sp["lit"] is not None:
                assert lit[k].tolist() == sp["lit"], f"{name}/{method}: site {xy[k].tolist()} lit {lit[k].tolist()}, expected {sp['lit']}"
            if sp.get("h") is not None:
                assert abs(h[k] - sp["h"]) <= 1e-6, f"{name}/{method}: site {xy[k].tolist()} H {h[k]}, expected {sp['h']}"


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", OK_NAMES)
def test_expected_shadow_area(name, method):
    _xfail(name, method)
    exp = _expect(name).get("shadow_area")
    res = _rendered(name, method)
    if not exp or not _has_sites(res):
        pytest.skip("no shadow area expected or no sites")
    xy, face, h, lit = _sites(res)
    s = res.spacing_model
    n = int(np.sum((face == exp["face"]) & ~lit[:, exp["light"]]))
    area = n * s * s
    bound = exp["perimeter"] * s
    print(f"{name}/{method}: shadow area {area:.4f} vs {exp['area']:.4f} (bound {bound:.4f}, spacing {s:.4f})")
    assert abs(area - exp["area"]) <= bound


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", OK_NAMES)
def test_no_doubled_or_missing_sites(name, method):
    _xfail(name, method)
    res = _rendered(name, method)
    if not _has_sites(res):
        pytest.skip("no sites")
    xy, face, _, _ = _sites(res)
    hit = xy[face >= 0]
    key = np.round(hit / res.spacing_model * 2).astype(np.int64)
    uniq = np.unique(key, axis=0)
    assert len(uniq) == len(key), f"{name}/{method}: {len(key) - len(uniq)} roster positions carry two sites"


ORACLE_SITES = 3000   # the oracle checks an evenly spread subset of at most this many sites per case


def _oracle(name, method):
    """(indices, face, lit, stable): the oracle at an evenly spread subset of the method's sites,
    cached by position so methods with the same roster (points, cutting planes) share it."""
    res = _rendered(name, method)
    xy, _, _, _ = _sites(res)
    idx = np.arange(0, len(xy), max(1, -(-len(xy) // ORACLE_SITES)))
    return (idx, *_oracle_at(name, np.ascontiguousarray(xy[idx]).tobytes(), res.spacing_model))


@functools.lru_cache(maxsize=None)
def _oracle_at(name, xy_bytes, spacing):
    scene, camera, lights = _loaded(name)
    xy = np.frombuffer(xy_bytes, float).reshape(-1, 2)
    face, _, lit = ray_oracle.classify(scene, camera, lights, xy)
    return face, lit, ray_oracle.stable_sites(scene, camera, lights, xy, spacing)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", OK_NAMES)
def test_sites_agree_with_oracle_away_from_boundaries(name, method):
    _xfail(name, method)
    res = _rendered(name, method)
    if not _has_sites(res):
        pytest.skip("no sites")
    xy, face, _, lit = _sites(res)
    idx, of, olit, stable = _oracle(name, method)
    xy, face, lit = xy[idx], face[idx], lit[idx]
    same_face = ((of < 0) & (face < 0)) | ray_oracle.coplanar_faces(res.scene, of, face)
    bad = stable & ~(same_face & ((of < 0) | np.all(olit == lit, axis=1)))
    assert not np.any(bad), (f"{name}/{method}: {int(bad.sum())} of {int(stable.sum())} interior sites disagree with "
                             f"the ray oracle, first at {xy[bad][0].tolist()}: face {face[bad][0]} lit "
                             f"{lit[bad][0].tolist()} vs oracle {of[bad][0]} {olit[bad][0].tolist()}")


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", OK_NAMES)
def test_no_cracks_inside_silhouette(name, method):
    _xfail(name, method)
    if not _expect(name).get("no_crack"):
        pytest.skip("not a crack case")
    res = _rendered(name, method)
    if not _has_sites(res):
        pytest.skip("no sites")
    xy, face, _, _ = _sites(res)
    scene, camera = res.scene, res.camera
    inside = ray_oracle.first_hits(scene, camera, xy)[0] >= 0
    for k in range(8):
        a = 2 * np.pi * (k + 0.5) / 8
        inside &= ray_oracle.first_hits(scene, camera, xy + 0.5 * res.spacing_model * np.array([np.cos(a), np.sin(a)]))[0] >= 0
    holes = inside & (face < 0)
    assert not np.any(holes), f"{name}/{method}: {int(holes.sum())} sites inside the silhouette miss every face, e.g. {xy[holes][0].tolist()}"


@pytest.mark.parametrize("name", OK_NAMES)
def test_uniform_lit_face(name):
    exp = _expect(name).get("uniform_lit_face")
    if not exp:
        pytest.skip("not an acne case")
    n = 0
    for m in METHODS:
        res = _rendered(name, m)
        if not _has_sites(res):
            continue
        xy, face, _, lit = _sites(res)
        on = face == exp["face"]
        n += int(on.sum())
        assert np.all(lit[on, exp["light"]]), f"{name}/{m}: {int((~lit[on, exp['light']]).sum())} acne spots on face {exp['face']}"
    if n == 0:
        pytest.skip("no method with sites yet")


# ---- agreement between methods -------------------------------------------------------------------
PAIRS = list(itertools.combinations(METHODS, 2))


@pytest.mark.parametrize("pair", PAIRS, ids=[f"{a}-vs-{b}" for a, b in PAIRS])
@pytest.mark.parametrize("name", OK_NAMES)
def test_methods_agree_away_from_boundaries(name, pair):
    a, b = pair
    ra, rb = _rendered(name, a), _rendered(name, b)
    if _has_sites(ra) and _has_sites(rb):
        xa, fa, _, la = _sites(ra)
        xb, fb, _, lb = _sites(rb)
        idx, _, _, st_sub = _oracle(name, a)
        stable = np.zeros(len(xa), bool)
        stable[idx] = st_sub   # sites outside the oracle's subset count as undecided (not compared)
        ka = {tuple(k): i for i, k in enumerate(np.round(xa / ra.spacing_model * 2).astype(np.int64).tolist())}
        checked = bad = 0
        for j, k in enumerate(np.round(xb / rb.spacing_model * 2).astype(np.int64).tolist()):
            i = ka.get(tuple(k))
            if i is None or not stable[i]:
                continue
            checked += 1
            same = ((fa[i] < 0) and (fb[j] < 0)) or bool(ray_oracle.coplanar_faces(ra.scene, [fa[i]], [fb[j]])[0])
            if not same or (fa[i] >= 0 and la[i].tolist() != lb[j].tolist()):
                bad += 1
        assert bad == 0, f"{name}: {a} and {b} disagree on {bad} of {checked} interior sites"
        return
    sa, ea, qa = _pieces(ra)
    sb, eb, qb = _pieces(rb)
    if _claims_hidden(ra) and _claims_hidden(rb) and "wireframe" not in pair and len(sa) and len(sb):
        ext = float(np.max(res_pic_range(ra)[:2]))
        for s, e in zip(sa[qa == 0], ea[qa == 0]):
            m = sb[(eb == e) & (qb == 0)]
            mid = 0.5 * (s[:2] + s[2:])
            assert len(m) and min(_point_segment_distance(mid, x) for x in m) <= 1e-6 * ext, \
                f"{name}: visible piece of edge {e} in {a} is not visible in {b}"
        return
    pytest.skip("the two methods share no comparable output")


# ---- shadow outlines: exact vs segment-by-segment ------------------------------------------------
def _shadows():
    try:
        return importlib.import_module("AppelWorkbench.engine.shadows")
    except ImportError:
        return None


@pytest.mark.parametrize("name", OK_NAMES)
def test_shadow_outlines_agree_and_finite(name):
    mod = _shadows()
    if mod is None:
        pytest.skip("engine/shadows.py has not landed")
    scene, camera, lights = _loaded(name)
    if not lights:
        pytest.skip("no light")
    seglen = 0.01 * scene.radius()
    exact = np.asarray(mod.shadow_outlines(scene, camera, lights, method="exact", segment_length=seglen), float).reshape(-1, 4)
    segs = np.asarray(mod.shadow_outlines(scene, camera, lights, method="segments", segment_length=seglen), float).reshape(-1, 4)
    assert np.all(np.isfinite(exact)) and np.all(np.isfinite(segs)), f"{name}: NaN in a shadow outline"
    if len(exact) == 0 and len(segs) == 0:
        return
    # Hausdorff distance (sampled) within the segment length, plus the projection's scale.
    scale = float(np.max(np.abs(camera.project(scene.vertices[np.unique(scene.loop_verts)]))) or 1.0)
    tol = 2 * seglen * max(1.0, _proj_gain(camera, scene)) + 1e-9 * scale
    for src, dst, what in ((exact, segs, "exact->segments"), (segs, exact, "segments->exact")):
        assert len(dst), f"{name}: {what}: one method drew no shadow outline"
        for s in src[:: max(1, len(src) // 200)]:
            for t in (0.0, 0.5, 1.0):
                p = s[:2] + t * (s[2:] - s[:2])
                d = min(_point_segment_distance(p, x) for x in dst)
                assert d <= tol, f"{name}: {what} Hausdorff {d:.3g} > {tol:.3g} at {p.tolist()}"


def _proj_gain(camera, scene):
    if not camera.is_perspective:
        return 1.0
    z = camera.to_view(scene.vertices)[:, 2]
    w = camera.distance - z
    w = w[w > 0]
    return float(camera.distance / w.min()) if len(w) else 1.0
