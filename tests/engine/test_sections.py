"""Cutting planes (Appel Fig. 9) against an independent point-by-point oracle, invariances, degenerate planes."""

import numpy as np
import pytest

import brute_force
from section_scenes import fig14_scene, sheet_and_box_scene

from AppelWorkbench.engine import primitives, sections
from AppelWorkbench.engine.render import METHODS, RenderSettings, render
from AppelWorkbench.engine.scene import Camera, Light

ORTHO = Camera.orthographic((1.2, -1.0, 0.8))
PERSP = Camera.perspective((7.0, -9.0, 6.5), (0.0, 0.0, 0.5))

CASES = {
    "box_on_plate-ortho-2lights": (primitives.box_on_plate(), ORTHO,
                                   [Light(direction=(0.5, -0.3, 1.0)), Light(direction=(-1, -0.2, 0.6), intensity=0.5)]),
    "box_on_plate-persp-pointlight": (primitives.box_on_plate(), PERSP,
                                      [Light(position=(-2.5, -2.0, 4.0)), Light(direction=(0.3, -0.8, 0.6), intensity=2)]),
    "fig14-light-through-opening": (fig14_scene(), ORTHO, [Light(direction=(0.15, 0.25, 1.0))]),
    "fig14-persp": (fig14_scene(), Camera.perspective((6.0, -7.0, 6.0), (0, 0, 0.5)), [Light(position=(0.5, 0.8, 6.0))]),
    # A point light among the faces (under the plate): no light-space grid, every face is a candidate.
    "fig14-light-among-faces": (fig14_scene(), Camera.perspective((10.0, -12.0, 4.0), (0, 0, 0.5)),
                                [Light(position=(1.0, -0.3, 0.6))]),
    "sheet-two-sided": (sheet_and_box_scene(), Camera.orthographic((0.9, -1.4, 0.7)),
                        [Light(direction=(-0.4, 0.3, 1.0)), Light(direction=(0.2, 0.9, -0.3), intensity=0.7)]),
    "sphere-on-plate": (primitives.combine([
        (primitives.uv_sphere((0, 0, 1.0), 1.0, 12, 24).vertices,
         [[list(primitives.uv_sphere((0, 0, 1.0), 1.0, 12, 24).face_loops(f)[0])]
          for f in range(primitives.uv_sphere((0, 0, 1.0), 1.0, 12, 24).n_faces)],
         primitives.SceneObject("Sphere")),
        primitives.quad_polygons([[-3, -3, 0], [3, -3, 0], [3, 3, 0], [-3, 3, 0]]) + (primitives.SceneObject("Floor", "sheet"),),
    ]), ORTHO, [Light(direction=(0.6, -0.2, 0.7))]),
}


def _near_boundary(scene, camera, lights, xy, spacing):
    """For each spot: does the oracle's (face, lit) change within one spacing of it?"""
    ang = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    ring = np.concatenate([np.stack([np.cos(ang), np.sin(ang)], 1) * r for r in (0.25, 0.5, 1.0)]) * spacing
    pts = (xy[:, None, :] + ring[None, :, :]).reshape(-1, 2)
    f0, l0 = brute_force.shade(scene, camera, lights, xy)
    f1, l1 = brute_force.shade(scene, camera, lights, pts)
    k = len(ring)
    diff = (f1.reshape(-1, k) != f0[:, None]) | np.any(l1.reshape(-1, k, len(lights)) != l0[:, None, :], axis=2)
    return diff.any(axis=1)


def agreement(scene, camera, lights, sites, spacing):
    """(share of identical spots, positions of disagreements not within one spacing of a boundary)."""
    face, lit = brute_force.shade(scene, camera, lights, sites["xy"])
    same = (face == sites["face"]) & np.all(lit == sites["lit"], axis=1)
    bad = np.nonzero(~same)[0]
    far = bad[~_near_boundary(scene, camera, lights, sites["xy"][bad], spacing)] if len(bad) else bad
    return same.mean(), sites["xy"][far]


@pytest.mark.parametrize("name", sorted(CASES))
def test_cutting_planes_agree_with_point_by_point_oracle(name):
    scene, camera, lights = CASES[name]
    # Tone only: the shadow-outline pass (QI from the light) needs the model in front of a point light.
    r = render(scene, camera, lights, RenderSettings(method="cutting-planes", spacing_mm=2.0, shadow_outlines=None))
    share, far = agreement(scene, camera, lights, r.sites, r.spacing_model)
    assert len(r.sites["h"]) > 5000
    assert share >= 0.995, f"{name}: only {share:.4%} of spots agree"
    assert len(far) == 0, f"{name}: disagreements away from any face or shadow boundary at {far[:10].tolist()}"


def test_light_passes_through_the_opening():
    """Fig. 14: under the plate a lit patch of floor where the light falls through the hole, framed by shadow."""
    scene, camera, lights = CASES["fig14-light-through-opening"]
    r = render(scene, camera, lights, RenderSettings(method="cutting-planes", spacing_mm=1.0))
    floor = int(np.nonzero(scene.face_object == 1)[0][0])
    on_floor = r.sites["face"] == floor
    pts = sections.points_on_faces(scene, camera, r.sites["xy"][on_floor], r.sites["face"][on_floor])
    lit = r.sites["lit"][on_floor, 0]
    # The hole (x -0.6..0.8, y -0.4..0.5 at z 1..1.25) projected down along the light onto z = 0.
    d = np.asarray(lights[0].direction)
    shift_lo, shift_hi = -d[:2] / d[2] * 1.25, -d[:2] / d[2] * 1.0
    inner_lo = np.array([-0.6, -0.4]) + np.maximum(shift_lo, shift_hi)
    inner_hi = np.array([0.8, 0.5]) + np.minimum(shift_lo, shift_hi)
    inside = np.all((pts[:, :2] > inner_lo + 0.05) & (pts[:, :2] < inner_hi - 0.05), axis=1)
    assert inside.sum() > 20 and lit[inside].all()
    under = np.all((pts[:, :2] > np.array([-2, -1.5]) + 0.4) & (pts[:, :2] < np.array([2, 1.5]) - 0.4), axis=1)
    ring = under & ~np.all((pts[:, :2] > inner_lo - 0.3) & (pts[:, :2] < inner_hi + 0.3), axis=1)
    assert ring.sum() > 20 and not lit[ring].any()


def _rotate_about_view_axis(scene, camera, lights, angle):
    z = np.asarray(camera.view_dir)
    t = np.asarray(camera.target)
    c, s = np.cos(angle), np.sin(angle)
    K = np.array([[0, -z[2], z[1]], [z[2], 0, -z[0]], [-z[1], z[0], 0]])
    R = np.eye(3) + s * K + (1 - c) * K @ K
    sc = type(scene).from_polygons((scene.vertices - t) @ R.T + t, [[list(l) for l in scene.face_loops(f)]
                                                                  for f in range(scene.n_faces)],
                                   scene.face_object, scene.face_patch, scene.objects, scene.face_tone)
    cam = Camera(view_dir=tuple(z), up=tuple(R @ np.asarray(camera.up)), target=tuple(t), distance=camera.distance)
    ls = [Light(position=tuple(R @ (np.asarray(lt.position) - t) + t), intensity=lt.intensity) if lt.is_point else
          Light(direction=tuple(R @ np.asarray(lt.direction)), intensity=lt.intensity) for lt in lights]
    return sc, cam, ls


@pytest.mark.parametrize("name", ["box_on_plate-persp-pointlight", "fig14-light-through-opening", "sheet-two-sided"])
def test_rotation_about_the_view_axis_gives_the_same_intervals(name):
    scene, camera, lights = CASES[name]
    spacing = 2 * scene.radius() / 150
    a = sections.cut_rows(scene, camera, lights, spacing, -80, 80, threads=1)
    for angle in (0.7, 2.9):
        b = sections.cut_rows(*_rotate_about_view_axis(scene, camera, lights, angle), spacing, -80, 80, threads=2)
        assert len(a.face) == len(b.face) > 150
        assert np.array_equal(a.row, b.row) and np.array_equal(a.face, b.face) and np.array_equal(a.lit, b.lit)
        extent = np.abs(a.u).max()
        assert np.abs(a.u - b.u).max() <= 1e-9 * extent


def _contiguous(u):
    return np.array_equal(u[1:, 0], u[:-1, 1])


@pytest.mark.parametrize("perspective", [False, True])
def test_planes_through_vertices_along_edges_and_faces_edge_on_leave_no_gap(perspective):
    """Top view of a box on a plate with rows at exact multiples of 0.25: rows pass through the box's
    vertices, run along its edges and contain its side faces edge-on; every row still covers the
    plate's whole width with intervals that meet exactly."""
    scene = primitives.box_on_plate(box_hi=(1, 1, 5 if perspective else 1))
    if perspective:
        camera = Camera(view_dir=(0, 0, 1), up=(0, 1, 0), target=(0, 0, 0), distance=10.0)
    else:
        camera = Camera.orthographic((0, 0, 1), up=(0, 1, 0))
    lights = [Light(direction=(0.3, 0.2, 1.0))]
    ivs = sections.cut_rows(scene, camera, lights, 0.25, -11, 11, threads=1)
    rows_hitting_box = 0
    for k in range(-11, 12):
        u, face, _ = ivs.of_row(k)
        if k == -12 or k * 0.25 <= -3 or k * 0.25 > 3:
            continue
        assert len(u), f"row {k} is empty"
        assert _contiguous(u), f"row {k}: gap or overlap: {u.tolist()}"
        assert u[0, 0] == -3.0 and u[-1, 1] == 3.0, f"row {k} does not span the plate: {u[[0, -1]].tolist()}"
        rows_hitting_box += bool(np.any(face < 6))
    assert rows_hitting_box >= 4


def test_sites_sit_where_point_by_point_puts_them_and_clip_to_their_interval():
    scene, camera, lights = CASES["box_on_plate-ortho-2lights"]
    st = RenderSettings(method="cutting-planes", spacing_mm=2.0)
    r = render(scene, camera, lights, st)
    from AppelWorkbench.engine.halftone import roster

    xy, _ = roster(*_picture_range(scene, camera), r.spacing_model)
    assert np.array_equal(xy, r.sites["xy"])
    hit = r.sites["face"] >= 0
    clip, x = r.sites["clip"][hit], r.sites["xy"][hit, 0]
    assert np.all((clip[:, 0] <= x) & (x < clip[:, 1]))
    # Some symbols do meet an interval end (their arm is clipped there).
    half = 0.5 * r.sites["h"][hit] * st.max_symbol * r.spacing_model
    assert np.any((x - half < clip[:, 0]) | (x + half > clip[:, 1]))


def _picture_range(scene, camera):
    from AppelWorkbench.engine.render import picture_range

    return picture_range(scene, camera)


def test_faces_turned_from_the_light_get_the_largest_symbol_and_lit_faces_eq_1a():
    scene = primitives.box((0, 0, 0), (1, 1, 1))
    light = Light(direction=(0.2, -0.4, 1.0))
    r = render(scene, ORTHO, [light], RenderSettings(method="cutting-planes", spacing_mm=1.5))
    s = r.sites
    for f in np.unique(s["face"][s["face"] >= 0]):
        on = s["face"] == f
        cos = float(scene.face_normal[f] @ np.asarray(light.direction))
        if cos > 0:
            assert s["lit"][on, 0].all()
            assert np.allclose(s["h"][on], 0.8 * (1 - cos))
        else:
            assert not s["lit"][on, 0].any()
            assert np.allclose(s["h"][on], 1.0)


def test_effect_plan_skipping_cast_shadows_leaves_only_the_facing_test():
    scene, camera, lights = CASES["fig14-light-through-opening"]

    class Plan:
        def enabled(self, name, light=None):
            return name not in ("cast_shadows", "self_shadow")

    ivs_all = sections.cut_rows(scene, camera, lights, 0.05, -40, 40, threads=1)

    class Ctx:
        plan = Plan()

        def effect_on(self, name, light=None):
            return self.plan.enabled(name, light)

    ivs = sections.cut_rows(scene, camera, lights, 0.05, -40, 40, ctx=Ctx(), threads=1)
    assert ivs.stats["shadow_queries"] == 0 < ivs_all.stats["shadow_queries"]
    facing = sections.facing_table(scene, camera, lights)
    assert np.array_equal(ivs.lit[:, 0], facing[ivs.face, 0])
    assert (ivs_all.lit[:, 0] & ~facing[ivs_all.face, 0]).sum() == 0
    lit_length = lambda iv: float(np.sum(np.diff(iv.u, axis=1)[:, 0] * iv.lit[:, 0]))  # noqa: E731
    assert lit_length(ivs_all) < lit_length(ivs) - 0.5


@pytest.mark.skipif("points" not in METHODS, reason="the point-by-point method is not on main yet")
@pytest.mark.parametrize("name", ["box_on_plate-persp-pointlight", "fig14-light-through-opening", "sheet-two-sided"])
def test_cutting_planes_agree_with_method_points(name):
    scene, camera, lights = CASES[name]
    a = render(scene, camera, lights, RenderSettings(method="cutting-planes", spacing_mm=2.0)).sites
    b = render(scene, camera, lights, RenderSettings(method="points", spacing_mm=2.0)).sites
    assert np.array_equal(a["xy"], b["xy"])
    same = (a["face"] == b["face"]) & np.all(a["lit"] == b["lit"], axis=1)
    assert same.mean() >= 0.995
    bad = np.nonzero(~same)[0]
    near = _near_boundary(scene, camera, lights, a["xy"][bad], np.min(np.diff(np.unique(a["xy"][:, 1])))) \
        if len(bad) else np.zeros(0, bool)
    assert near.all(), f"disagreements away from boundaries at {a['xy'][bad[~near]][:10].tolist()}"


def test_more_lights_than_the_mask_holds_is_a_one_line_input_error():
    from AppelWorkbench.engine.errors import InputError

    lights = [Light(direction=(0.1 * i, 0.2, 1.0)) for i in range(33)]
    with pytest.raises(InputError, match="at most 32 lights"):
        render(primitives.box(), ORTHO, lights, RenderSettings(method="cutting-planes"))
