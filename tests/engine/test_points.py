"""Point-by-point shading (Appel's Fig. 6): known shadow areas, eq. 1a/1b, eq. 2-5, eq. 6, sheets, acne, outlines."""

import numpy as np
import pytest

from AppelWorkbench.engine import primitives
from AppelWorkbench.engine.raycast import RayScene
from AppelWorkbench.engine.render import RenderSettings, render
from AppelWorkbench.engine.scene import Camera, Light, Scene, SceneObject
from AppelWorkbench.engine.tone import ToneSettings


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _ray_hits_unit_box(p, d):
    """Independent oracle: does the ray p + t d (t > 0) meet the open box (0,1)^3? (slab test)"""
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = (0.0 - p) / d
        t1 = (1.0 - p) / d
    lo = np.nanmax(np.minimum(t0, t1), axis=1)
    hi = np.nanmin(np.maximum(t0, t1), axis=1)
    return (hi > np.maximum(lo, 0.0))


def _render(scene, camera, lights, spacing_model, **kw):
    st = RenderSettings(method="points", scale=1.0, spacing_mm=spacing_model, shadow_outlines=None, **kw)
    return render(scene, camera, lights, st)


TOP = Camera.orthographic((0, 0, 1), up=(0, 1, 0))


@pytest.mark.parametrize("spacing", [0.1, 0.05, 0.025])
def test_box_on_plate_shadow_area_within_the_spacing_bound(spacing):
    # Shadow of the unit box on the plate z=0 under a distant light l: the hull of the base and the
    # top square shifted by -(lx, ly)/lz, less the base (hidden under the box from the top view):
    # area |a| + |b|. Bound: every misclassified spot lies within the staggered lattice's covering
    # radius R = 0.625 s of the region's boundary, so |N s^2 - A| <= 2 R P = 1.25 P s.
    l = _unit((0.3, 0.5, 1.0))
    a, b = l[0] / l[2], l[1] / l[2]
    area = abs(a) + abs(b)
    perimeter = 4 + 2 * np.hypot(a, b) + 4
    r = _render(primitives.box_on_plate(), TOP, [Light(direction=tuple(l))], spacing)
    s = r.sites
    plate = np.nonzero(r.scene.face_object == 1)[0]
    on_plate = np.isin(s["face"], plate)
    shadowed = on_plate & ~s["lit"][:, 0]
    est = shadowed.sum() * spacing ** 2
    assert abs(est - area) <= 1.25 * perimeter * spacing, (est, area)
    # And every site agrees with the analytic shadow test of its plate point.
    xy = s["xy"][on_plate]
    p = np.column_stack([xy, np.zeros(len(xy))])
    expect = _ray_hits_unit_box(p, np.broadcast_to(l, p.shape))
    assert (expect == shadowed[on_plate]).mean() >= 0.995
    assert np.all(s["h"][shadowed] == 1.0)


def test_lit_faces_carry_eq1a_exactly_and_faces_turned_away_carry_hs():
    l = _unit((0.5, -0.3, 0.8))
    cam = Camera.orthographic((0.6, -0.8, 0.7))
    scene = primitives.box_on_plate()
    r = _render(scene, cam, [Light(direction=tuple(l))], 0.05)
    s = r.sites
    box_faces = np.nonzero(scene.face_object == 0)[0]
    seen = 0
    for f in box_faces:
        m = s["face"] == f
        if not m.any():
            continue
        seen += 1
        cos_l = float(scene.face_normal[f] @ l)
        if cos_l > 0:
            assert np.all(s["lit"][m, 0])
            np.testing.assert_allclose(s["h"][m], 0.8 * (1 - cos_l), rtol=0, atol=1e-12)
        else:
            assert not s["lit"][m, 0].any()
            assert np.all(s["h"][m] == 1.0)
    assert seen == 3
    assert np.all(s["h"][s["face"] < 0] == 0)


def test_two_lights_of_intensity_1_and_3_give_eq2_to_5_in_all_four_combinations():
    l1, l2 = _unit((0.8, 0.1, 1.0)), _unit((-0.2, 0.9, 1.0))
    lights = [Light(direction=tuple(l1), intensity=1.0), Light(direction=tuple(l2), intensity=3.0)]
    r = _render(primitives.box_on_plate(), TOP, lights, 0.04)
    s = r.sites
    plate = np.isin(s["face"], np.nonzero(r.scene.face_object == 1)[0])
    lit = s["lit"][plate]
    xy = s["xy"][plate]
    p = np.column_stack([xy, np.zeros(len(xy))])
    # Lit flags against the analytic slab oracle, light by light.
    for i, l in enumerate((l1, l2)):
        assert (_ray_hits_unit_box(p, np.broadcast_to(l, p.shape)) == ~lit[:, i]).mean() >= 0.995
    c1, c2 = l1[2], l2[2]   # the plate's normal is +z or -z; cos = |n.l|
    a, b = 0.25 * 0.8 * (1 - c1), 0.75 * 0.8 * (1 - c2)
    h = s["h"][plate]
    combos = {(True, True): a + b, (True, False): a + 0.75, (False, True): 0.25 + b, (False, False): 1.0}
    for (f1, f2), want in combos.items():
        m = (lit[:, 0] == f1) & (lit[:, 1] == f2)
        assert m.sum() >= 5, (f1, f2)
        np.testing.assert_allclose(h[m], want, rtol=0, atol=1e-12)


def test_eq6_surface_tones_scale_sizes_as_the_formula_says():
    l = _unit((0.3, 0.2, 1.0))
    scene = primitives.box_on_plate()
    scene.face_tone = np.where(scene.face_object == 0, 0.5, 1.0)
    tone = ToneSettings(contrast_h=0.8, flight=0.6, ftone=0.25)
    cam = Camera.orthographic((0.6, -0.8, 0.7))
    base = _render(scene, cam, [Light(direction=tuple(l))], 0.05)
    toned = _render(scene, cam, [Light(direction=tuple(l))], 0.05, tone=tone)
    on = base.sites["face"] >= 0
    h0, h1 = base.sites["h"][on], toned.sites["h"][on]
    tone_k = scene.face_tone[base.sites["face"][on]]
    h_light = h0 / tone_k     # the base render applies eq. 6 with FLIGHT 1, FTONE 0: H * TONE_k
    np.testing.assert_allclose(h1, np.clip((h_light * 0.6 + 0.25) * tone_k, 0, 1), atol=1e-12)
    assert not np.allclose(h1, h0)
    assert np.any(tone_k == 0.5) and np.any(tone_k == 1.0)


def test_sheet_seen_from_below_is_lit_by_a_light_below_and_dark_from_a_light_above():
    scene = primitives.box_on_plate()
    below = Camera.orthographic((0.1, 0.2, -1.0), up=(0, 1, 0))
    plate_faces = np.nonzero(scene.face_object == 1)[0]
    for l, expect in (((0.2, 0.1, -1.0), True), ((0.2, 0.1, 1.0), False)):
        r = _render(scene, below, [Light(direction=l)], 0.1)
        m = np.isin(r.sites["face"], plate_faces)
        # Under the box the plate hides nothing from a light below (the box is above it).
        assert m.sum() > 100
        assert np.all(r.sites["lit"][m, 0] == expect)


def test_no_shadow_acne_at_10000_spots_on_a_flat_lit_face():
    # A tilted square sheet far from the origin, lit obliquely: every spot on it must be lit.
    n = _unit((0.2, -0.35, 0.9))
    u = _unit(np.cross(n, (0, 0, 1)))
    w = np.cross(n, u)
    c = np.array([4321.123, -987.654, 55.5])
    corners = [c + 60 * (sx * u + sy * w) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    scene = Scene.from_polygons(corners, [[[0, 1, 2, 3]]], objects=(SceneObject("Sheet", "sheet"),))
    cam = Camera.perspective(c + 400 * _unit(n + 0.3 * u), c, up=tuple(w))
    light = Light(direction=tuple(_unit(n - 0.6 * u + 0.2 * w)))
    r = _render(scene, cam, [light], 1.0)
    on = r.sites["face"] == 0
    assert on.sum() >= 10000
    assert r.sites["lit"][on, 0].all()


def test_eye_ray_hits_project_back_to_their_spots_in_perspective_and_orthographic():
    scene = primitives.box_on_plate()
    rays = RayScene.for_scene(scene)
    uv = np.random.default_rng(5).uniform(-2, 2, size=(3000, 2))
    for cam in (Camera.perspective((5, -7, 6), (0, 0, 0.3)), Camera.orthographic((0.6, -0.8, 0.7))):
        hits = rays.eye_hits(cam, uv)
        assert hits.hit.mean() > 0.5
        np.testing.assert_allclose(cam.project(hits.point[hits.hit]), uv[hits.hit], atol=1e-9)
        # The hit is the nearest plane: no surface between the eye and the hit point.
        assert not rays.hidden_from_eye(cam, hits.point[hits.hit], hits.face[hits.hit]).any()


def test_unit_cube_from_111_draws_exactly_its_9_visible_edges_in_full():
    scene = primitives.box()
    cam = Camera.orthographic((1, 1, 1))
    # Forced on: the hidden-line outline (exact QI lines once engine/visibility.py is present, else
    # eye rays; the planner would prove back-face culling exact for one box).
    r = _render(scene, cam, [Light(direction=(0.3, 0.4, 1))], 0.02, force=("hidden_lines",))
    assert any("from eye rays" in n or "exact hidden lines (QI)" in n for n in r.notes)
    edges = r.line_attrs["outline"]["edge"]
    assert len(set(edges.tolist())) == 9
    hidden_corner = 0   # the corner at the origin: its three edges are hidden
    assert all(hidden_corner not in scene.edges[e] for e in edges)
    seg = r.lines["outline"]
    length = np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]).sum()
    full = sum(np.linalg.norm(np.subtract(*cam.project(scene.vertices[scene.edges[e]]))) for e in set(edges.tolist()))
    assert length == pytest.approx(full, rel=1e-9)


def test_skipping_cast_shadows_casts_no_shadow_rays_and_leaves_facing_only():
    class Plan:
        def enabled(self, name, light):
            return not (name in ("cast_shadows", "self_shadow") and light == 0)

    l = _unit((0.3, 0.5, 1.0))
    st = RenderSettings(method="points", scale=1.0, spacing_mm=0.1, shadow_outlines=None)
    r = render(primitives.box_on_plate(), TOP, [Light(direction=tuple(l))], st, plan=Plan())
    plate = np.isin(r.sites["face"], np.nonzero(r.scene.face_object == 1)[0])
    assert r.sites["lit"][plate, 0].all()
    assert any("0 shadow rays" in n for n in r.notes)


def test_symbols_json_lists_every_spot_with_h_face_and_lit_per_light():
    lights = [Light(direction=(0.3, 0.5, 1.0)), Light(direction=(-0.5, 0.2, 1.0), intensity=2)]
    r = _render(primitives.box_on_plate(), TOP, lights, 0.2)
    js = r.symbols_json()
    assert len(js["sites"]) == len(r.sites["h"])
    x, y, h, f, lit = js["sites"][0]
    assert len(lit) == 2 and isinstance(f, int)
    assert any(site[3] >= 0 and site[2] > 0 for site in js["sites"])


def test_hidden_parts_of_edges_go_to_the_hidden_layer_when_asked():
    scene = primitives.box()
    cam = Camera.orthographic((1, 1, 1))
    st = RenderSettings(method="points", scale=1.0, spacing_mm=0.02, shadow_outlines=None, hidden_lines=True,
                        force=("hidden_lines", "hidden_layer"))
    r = render(scene, cam, [Light(direction=(0.3, 0.4, 1))], st)
    hidden = set(r.line_attrs["hidden"]["edge"].tolist())
    assert hidden == {e for e in range(scene.n_edges) if 0 in scene.edges[e]}
