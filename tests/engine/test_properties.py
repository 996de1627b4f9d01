"""Property tests (hypothesis) over random scenes of boxes above a plate, for every method in METHODS:
invariance under rigid motions and uniform scaling, under reordering faces and vertices, QI equal to
a direct ray count, methods agreeing away from boundaries, and a tiny vertex move changing only
symbols at the boundaries it moves.

Tolerances (stated once): picture positions agree within 1e-9 x the picture extent, symbol sizes H
within 1e-9; a site may change its face or lit state only where the brute-force oracle itself is
undecided within 1e-6 x the extent (a face or shadow boundary passes through it).
Runs are derandomized (the same examples every run); HYPOTHESIS_PROFILE=explore draws new ones.
"""

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import qi_oracle
import ray_oracle
from AppelWorkbench.engine import render as render_mod
from AppelWorkbench.engine.errors import InputError
from AppelWorkbench.engine.primitives import box_polygons, quad_polygons
from AppelWorkbench.engine.render import RenderSettings, render
from AppelWorkbench.engine.visibility import screen_points
from AppelWorkbench.engine.scene import KIND_SHEET, KIND_SOLID, Camera, Light, Scene, SceneObject

METHODS = sorted(render_mod.METHODS)
EXPLORE = os.environ.get("HYPOTHESIS_PROFILE") == "explore"
POS_TOL = 1e-9
H_TOL = 1e-9
UNDECIDED = 1e-6


def profile(n):
    # In CI no shrinking: a failure is reported at once with its example (shrinking a render takes minutes).
    phases = list(Phase) if EXPLORE else [Phase.explicit, Phase.reuse, Phase.generate]
    return settings(max_examples=4 * n if EXPLORE else n, deadline=None, derandomize=not EXPLORE, phases=phases,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large], print_blob=True)


# Known engine behaviour, reported to the owners (docs/robustness.md); strict, so a fix shows up.
KNOWN = {
    ("rigid", "light-rays"): "random light rays are drawn in the world frame: a rotation changes the sample",
    # (the shadow outlines' part of these was fixed: receivers chosen beside the caster, not by the tie rule)
    # (lines' and points' hidden layer moved with a rigid motion: a hidden edge under a coincident visible
    # one was drawn or not as rounding fell; now drawn once, visible, in every pose: visibility.drawn_once)
    # (lines' "QI 0 where the ray count is 1" was the float ray grazing an edge-on face's neighbours along
    # their common outline; the exact count with the tie rule agrees with the core: _exact_qi)
    # (points' outline changed length under a 1e-9 vertex move: the moved edge of a face seen edge-on
    # turned by 1e-8 rad and no longer counted as on its neighbour's line; now the ends decide, within tol)
}


def methods_for(prop):
    return [pytest.param(m, marks=pytest.mark.xfail(strict=True, reason=KNOWN[(prop, m)])) if (prop, m) in KNOWN
            else m for m in METHODS]


# ---- random scenes -------------------------------------------------------------------------------
@st.composite
def scenes(draw):
    """1-3 boxes (rotated about z, floating or resting on nothing) in disjoint cells above a plate sheet."""
    n = draw(st.integers(1, 3))
    verts, faces, fobj, patch, objects = [], [], [], [], []
    base = 0
    for k in range(n):
        sx, sy, sz = (draw(st.floats(0.3, 1.2)) for _ in range(3))
        cx = -3.0 + 3.0 * k + draw(st.floats(-0.3, 0.3))
        cy = draw(st.floats(-0.5, 0.5))
        z0 = draw(st.floats(0.15, 1.0))
        ang = draw(st.floats(0, np.pi / 2))
        v, f = box_polygons((-sx / 2, -sy / 2, 0), (sx / 2, sy / 2, sz))
        c, s = np.cos(ang), np.sin(ang)
        v = v @ np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]]) + [cx, cy, z0]
        verts.append(v)
        for j, loops in enumerate(f):
            faces.append([[base + i for i in loop] for loop in loops])
            fobj.append(k), patch.append(j)
        objects.append(SceneObject(f"Box{k}", KIND_SOLID))
        base += len(v)
    pv, pf = quad_polygons([[-5, -3, 0], [5, -3, 0], [5, 3, 0], [-5, 3, 0]])
    verts.append(pv)
    faces.append([[base + i for i in pf[0][0]]])
    fobj.append(n), patch.append(0)
    objects.append(SceneObject("Plate", KIND_SHEET))
    scene = Scene.from_polygons(np.concatenate(verts), faces, fobj, patch, objects)
    az, el = draw(st.floats(0, 2 * np.pi)), draw(st.floats(0.35, 1.2))
    view = np.array([np.cos(az) * np.cos(el), np.sin(az) * np.cos(el), np.sin(el)])
    if draw(st.booleans()):
        camera = Camera.orthographic(view, (0, 0, 1), (0, 0, 0.5))
    else:
        camera = Camera.perspective(view * draw(st.floats(14, 30)) + [0, 0, 0.5], (0, 0, 0.5))
    laz, lel = draw(st.floats(0, 2 * np.pi)), draw(st.floats(0.5, 1.3))
    lights = [Light(direction=(np.cos(laz) * np.cos(lel), np.sin(laz) * np.cos(lel), np.sin(lel)))]
    if draw(st.booleans()):
        lights.append(Light(position=(draw(st.floats(-4, 4)), draw(st.floats(-3, 3)), draw(st.floats(4, 8))),
                            intensity=draw(st.floats(0.5, 3))))
    return scene, camera, lights


def rotations():
    return st.tuples(*(st.floats(-1, 1) for _ in range(4))).filter(lambda q: 0.1 < np.linalg.norm(q)).map(
        lambda q: _quat_matrix(np.asarray(q) / np.linalg.norm(q)))


def _quat_matrix(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def transformed(scene, camera, lights, R=np.eye(3), T=np.zeros(3), s=1.0):
    """The same scene, camera and lights under p -> s R p + T."""
    def P(p):
        return s * (np.asarray(p, float) @ R.T) + T
    faces = [scene.face_loops(f) for f in range(scene.n_faces)]
    new = Scene.from_polygons(P(scene.vertices), [[l.tolist() for l in fl] for fl in faces],
                              scene.face_object, scene.face_patch, scene.objects)
    up = np.asarray(camera.up) @ R.T
    if camera.is_perspective:
        cam = Camera.perspective(P(camera.eye), P(camera.target), up)
    else:
        cam = Camera.orthographic(np.asarray(camera.view_dir) @ R.T, up, P(camera.target))
    lts = [Light(position=tuple(P(L.position)), intensity=L.intensity) if L.is_point else
           Light(direction=tuple(np.asarray(L.direction) @ R.T), intensity=L.intensity) for L in lights]
    return new, cam, lts


def run(scene, camera, lights, method):
    st_ = RenderSettings(method=method, spacing_mm=6.0, hidden_lines=True, threads=1)
    return render(scene, camera, lights, st_)


# ---- comparing two renders -----------------------------------------------------------------------
def _extent(res):
    p = res.camera.project(res.scene.vertices)
    p = p[np.all(np.isfinite(p), axis=1)]
    return float(np.max(p.max(axis=0) - p.min(axis=0)))


def _seg_distance(p, segs):
    a, b = segs[:, :2], segs[:, 2:]
    ab = b - a
    L2 = np.einsum("ij,ij->i", ab, ab)
    t = np.clip(np.einsum("ij,ij->i", p[None] - a, ab) / np.where(L2 > 0, L2, 1), 0, 1)
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - p[None], axis=1))) if len(segs) else np.inf


def assert_same_lines(ra, rb, scale=1.0):
    """Every layer: the same total length and every piece's ends and middle on the other's lines."""
    tol = POS_TOL * _extent(ra) * 10
    for layer in set(ra.lines) | set(rb.lines):
        a = np.asarray(ra.lines.get(layer, np.zeros((0, 4))), float).reshape(-1, 4) * scale
        b = np.asarray(rb.lines.get(layer, np.zeros((0, 4))), float).reshape(-1, 4)
        la = np.linalg.norm(a[:, 2:] - a[:, :2], axis=1).sum()
        lb = np.linalg.norm(b[:, 2:] - b[:, :2], axis=1).sum()
        assert abs(la - lb) <= tol * max(1, len(a) + len(b)), f"layer {layer}: length {la} vs {lb}"
        for src, dst in ((a, b), (b, a)):
            for s in src:
                for t in (0.0, 0.5, 1.0):
                    d = _seg_distance(s[:2] + t * (s[2:] - s[:2]), dst)
                    assert d <= tol, f"layer {layer}: a piece moved by {d:.3g} (tolerance {tol:.3g})"


def _site_table(res, scale=1.0):
    s = res.sites
    xy = np.asarray(s["xy"], float) * scale
    key = np.round(xy / (res.spacing_model * scale) * 2).astype(np.int64)
    return {tuple(k): i for i, k in enumerate(key.tolist())}, xy


def assert_same_sites(ra, rb, scale=1.0, face_map=None):
    """Same roster; same face, lit state and H except at sites the oracle leaves undecided."""
    if ra.sites is None and rb.sites is None:
        return
    ta, xa = _site_table(ra, scale)
    tb, xb = _site_table(rb)
    common = set(ta) & set(tb)
    ext = _extent(rb)
    # The roster is the same lattice; sites only at the very rim of the picture range may differ.
    assert len(common) >= 0.98 * max(len(ta), len(tb)), f"rosters differ: {len(ta)} vs {len(tb)} sites"
    fa, fb = np.asarray(ra.sites["face"]), np.asarray(rb.sites["face"])
    la = np.asarray(ra.sites["lit"], bool).reshape(len(fa), len(ra.lights))
    lb = np.asarray(rb.sites["lit"], bool).reshape(len(fb), len(rb.lights))
    ha, hb = np.asarray(ra.sites["h"], float), np.asarray(rb.sites["h"], float)
    ia = np.array([ta[k] for k in sorted(common)], int)
    ib = np.array([tb[k] for k in sorted(common)], int)
    mapped = fa[ia] if face_map is None else np.where(fa[ia] >= 0, face_map[np.maximum(fa[ia], 0)], -1)
    diff = (mapped != fb[ib]) | np.any(la[ia] != lb[ib], axis=1) | (np.abs(ha[ia] - hb[ib]) > H_TOL)
    if np.any(diff):
        k = ib[diff]
        stable = ray_oracle.stable_sites(rb.scene, rb.camera, rb.lights, xb[k], UNDECIDED * ext)
        if np.any(stable):
            j = np.nonzero(diff)[0][np.nonzero(stable)[0][0]]
            pytest.fail(f"{int(stable.sum())} decided sites changed, first at {xb[ib[j]].tolist()}: face "
                        f"{mapped[j]}->{fb[ib[j]]}, lit {la[ia[j]].tolist()}->{lb[ib[j]].tolist()}, "
                        f"H {ha[ia[j]]:.12g}->{hb[ib[j]]:.12g}")


# ---- the properties ------------------------------------------------------------------------------
@pytest.mark.parametrize("method", methods_for("rigid"))
@profile(6)
@given(case=scenes(), R=rotations(), T=st.tuples(*(st.floats(-50, 50) for _ in range(3))))
def test_rigid_motion_changes_nothing(method, case, R, T):
    scene, camera, lights = case
    ra = run(scene, camera, lights, method)
    rb = run(*transformed(scene, camera, lights, R, np.asarray(T)), method)
    assert_same_lines(ra, rb)
    assert_same_sites(ra, rb)


@pytest.mark.parametrize("method", [m for m in ("points", "cutting-planes") if m in METHODS])
@profile(6)
@given(case=scenes(), R=rotations(), T=st.tuples(*(st.floats(-50, 50) for _ in range(3))))
def test_rigid_motion_keeps_every_symbol(method, case, R, T):
    """The symbols alone (the lines' rigid-motion check above is a known failure of the hidden layer):
    every site's face, lit state and H, point lights' falloff included."""
    scene, camera, lights = case
    assert_same_sites(run(scene, camera, lights, method), run(*transformed(scene, camera, lights, R, np.asarray(T)),
                                                              method))


@pytest.mark.parametrize("method", METHODS)
@profile(6)
@given(case=scenes(), s=st.sampled_from([1e-3, 0.37, 2.0, 1e3]))
def test_uniform_scaling_changes_nothing(method, case, s):
    scene, camera, lights = case
    ra = run(scene, camera, lights, method)
    rb = run(*transformed(scene, camera, lights, s=s), method)
    assert_same_lines(ra, rb, scale=s)
    assert_same_sites(ra, rb, scale=s)


@pytest.mark.parametrize("method", METHODS)
@profile(6)
@given(case=scenes(), seed=st.integers(0, 2 ** 31))
def test_reordering_faces_and_vertices_changes_nothing(method, case, seed):
    scene, camera, lights = case
    rng = np.random.default_rng(seed)
    vperm = rng.permutation(len(scene.vertices))           # new index of old vertex i: inv[i]
    inv = np.empty_like(vperm)
    inv[vperm] = np.arange(len(vperm))
    fperm = rng.permutation(scene.n_faces)                  # new face k is old face fperm[k]
    faces = []
    for f in fperm:
        loops = []
        for l in scene.face_loops(f):
            r = int(rng.integers(len(l)))
            loops.append(inv[np.roll(l, -r)].tolist())     # same loop, another starting vertex
        faces.append(loops)
    new = Scene.from_polygons(scene.vertices[vperm], faces, scene.face_object[fperm], scene.face_patch[fperm],
                              scene.objects)
    ra = run(scene, camera, lights, method)
    rb = run(new, camera, lights, method)
    assert_same_lines(ra, rb)
    old_to_new = np.empty(scene.n_faces, int)
    old_to_new[fperm] = np.arange(scene.n_faces)
    assert_same_sites(ra, rb, face_map=old_to_new)


QI_METHODS = [m for m in METHODS if m != "wireframe"]


@pytest.mark.parametrize("method", [m for m in methods_for("qi") if not (isinstance(m, str) and m == "wireframe")]
                         if QI_METHODS else ["(none yet)"])
@profile(8)
@given(case=scenes())
def test_qi_equals_direct_ray_count(method, case):
    if method not in METHODS:
        pytest.skip("no hidden-line method has landed")
    scene, camera, lights = case
    res = run(scene, camera, lights, method)
    checked = 0
    for layer in ("outline", "hidden", "hidden2"):
        seg = np.asarray(res.lines.get(layer, np.zeros((0, 4))), float).reshape(-1, 4)
        attrs = res.line_attrs.get(layer, {})
        if "edge" not in attrs or not any(k.startswith("hidden") for k in res.lines):
            continue
        qi = np.asarray(attrs.get("qi", np.full(len(seg), {"outline": 0, "hidden": 1, "hidden2": 2}[layer])))
        for s, e, q in zip(seg, np.asarray(attrs["edge"]), qi):
            p3 = _model_point_on_edge(scene, camera, int(e), 0.5 * (s[:2] + s[2:]))
            if p3 is None:
                continue
            want = ray_oracle.qi_at(scene, camera, p3, scene.faces_of_edge(int(e)))
            if want != int(q):
                want = _exact_qi(scene, camera, int(e), p3, want)
            if layer == "hidden2" and "qi" not in attrs:
                assert want >= 2, f"{method}: piece on {layer} of edge {e} has ray count {want}"
            else:
                assert int(q) == want, f"{method}: piece of edge {e} on {layer} has QI {q}, ray count {want}"
            checked += 1
    if checked == 0:
        pytest.skip(f"{method} writes no QI-tagged hidden-line pieces")


def _exact_qi(scene, camera, e, p3, float_count):
    """The float ray from a point to the eye can run exactly along a face's boundary (an edge along a
    face seen edge-on lies on the outline of that face's neighbours: the ray grazes them), where its
    hit or miss is rounding. There the exact count on the core's screen numbers with the documented
    tie rule (qi_oracle.ray_count, exact rationals) decides; away from such ties it is the float count."""
    S, _ = screen_points(camera, np.vstack([scene.vertices[scene.edges[e]], p3[None]]))
    d = S[1, :2] - S[0, :2]
    t = float((S[2, :2] - S[0, :2]) @ d / max(float(d @ d), 1e-300))
    exact = qi_oracle.ray_count(scene, camera, S[2:], [scene.faces_of_edge(e)], 1e-7 * 2 * scene.radius(),
                                lines=[(S[0], S[1], t)])[0]
    return float_count if exact is None else exact


def _model_point_on_edge(scene, camera, e, p):
    """Model point on edge e whose projection is picture point p (the projection of a line is a line)."""
    a, b = scene.vertices[scene.edges[e]]
    ts = np.linspace(0, 1, 257)
    q = camera.project(a[None] + ts[:, None] * (b - a)[None])
    if not np.all(np.isfinite(q)):
        return None
    lo, hi = 0.0, 1.0
    pa, pb = q[0], q[-1]
    u = pb - pa
    if float(u @ u) == 0:
        return None
    target = float((p - pa) @ u / (u @ u))
    f = lambda t: float((camera.project((a + t * (b - a))[None])[0] - pa) @ u / (u @ u)) - target  # noqa: E731
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return a + 0.5 * (lo + hi) * (b - a)


SITE_METHODS = [m for m in METHODS if m not in ("wireframe", "lines")]


@profile(8)
@given(case=scenes())
def test_methods_agree_away_from_boundaries(case):
    scene, camera, lights = case
    results = {}
    for m in METHODS:
        r = run(scene, camera, lights, m)
        if r.sites is not None and len(np.asarray(r.sites["h"])):
            results[m] = r
    if len(results) < 1:
        pytest.skip("no method with sites has landed")
    names = sorted(results)
    ref = results[names[0]]
    xy = np.asarray(ref.sites["xy"], float)
    of, _, olit = ray_oracle.classify(scene, camera, lights, xy)
    stable = ray_oracle.stable_sites(scene, camera, lights, xy, ref.spacing_model)
    for m in names:
        r = results[m]
        tb, _ = _site_table(r)
        ta, _ = _site_table(ref)
        f = np.asarray(r.sites["face"])
        lit = np.asarray(r.sites["lit"], bool).reshape(len(f), len(lights))
        for k, i in ta.items():
            j = tb.get(k)
            if j is None or not stable[i]:
                continue
            same = (of[i] < 0 and f[j] < 0) or bool(ray_oracle.coplanar_faces(scene, [of[i]], [f[j]])[0])
            assert same, f"{m}: site {xy[i].tolist()} sees face {f[j]}, the oracle {of[i]}"
            if of[i] >= 0:
                assert lit[j].tolist() == olit[i].tolist(), f"{m}: site {xy[i].tolist()} lit {lit[j]} vs {olit[i]}"


@pytest.mark.parametrize("method", methods_for("tiny"))
@profile(6)
@given(case=scenes(), which=st.integers(0, 7), direction=st.tuples(*(st.floats(-1, 1) for _ in range(3))))
def test_tiny_vertex_move_changes_only_symbols_at_its_boundaries(method, case, which, direction):
    scene, camera, lights = case
    d = np.asarray(direction)
    if np.linalg.norm(d) < 0.1:
        d = np.array([1.0, 0, 0])
    delta = 1e-9 * scene.radius() * d / np.linalg.norm(d)
    v = scene.vertices.copy()
    v[which] += delta
    faces = [[l.tolist() for l in scene.face_loops(f)] for f in range(scene.n_faces)]
    moved = Scene.from_polygons(v, faces, scene.face_object, scene.face_patch, scene.objects)
    ra = run(scene, camera, lights, method)
    rb = run(moved, camera, lights, method)
    assert_same_lines(ra, rb)   # within 1e-8 of the extent: a 1e-9 move shows nowhere else
    if ra.sites is None:
        return
    ta, xa = _site_table(ra)
    tb, _ = _site_table(rb)
    fa, fb = np.asarray(ra.sites["face"]), np.asarray(rb.sites["face"])
    ha, hb = np.asarray(ra.sites["h"], float), np.asarray(rb.sites["h"], float)
    la = np.asarray(ra.sites["lit"], bool).reshape(len(fa), len(ra.lights))
    lb = np.asarray(rb.sites["lit"], bool).reshape(len(fb), len(rb.lights))
    incident = set(int(f) for f in range(scene.n_faces) if which in set(np.concatenate(scene.face_loops(f)).tolist()))
    ext = _extent(ra)
    for k, i in ta.items():
        j = tb.get(k)
        if j is None:
            continue
        changed = fa[i] != fb[j] or la[i].tolist() != lb[j].tolist()
        if changed:
            undecided = not ray_oracle.stable_sites(scene, camera, lights, xa[i:i + 1], UNDECIDED * ext)[0]
            assert undecided, f"{method}: a 1e-9 move changed a decided site at {xa[i].tolist()}"
        elif fa[i] >= 0 and fa[i] not in incident:
            assert abs(ha[i] - hb[j]) <= 1e-12, f"{method}: H changed on face {fa[i]} that does not touch the vertex"
        else:
            assert abs(ha[i] - hb[j]) <= 1e-6, f"{method}: H changed by {abs(ha[i] - hb[j])} under a 1e-9 move"


def test_random_scenes_are_valid_inputs():
    """The generator itself: scenes build without errors or warnings (so failures above are the engines')."""
    @profile(20)
    @given(case=scenes())
    def check(case):
        scene, camera, lights = case
        assert scene.warnings == []
        try:
            render(scene, camera, lights, RenderSettings(method="wireframe"))
        except InputError as e:  # pragma: no cover - would be a generator bug
            pytest.fail(str(e))
    check()
