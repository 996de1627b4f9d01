"""Shared shading semantics: lit side of solids and sheets, cos, falloff, eq. 1-6, effect switches."""

import numpy as np
import pytest

from AppelWorkbench.engine import primitives
from AppelWorkbench.engine.scene import Camera, Light
from AppelWorkbench.engine.shading import distance_range, kept_lights, shade_spots, spot_lighting
from AppelWorkbench.engine.tone import ToneSettings


class _Plan:
    """A stand-in effect plan with the planner's interface: the named (effect, light) pairs are off."""

    def __init__(self, off):
        self.off = set(off)

    def enabled(self, name, light):
        return (name, light) not in self.off and (name, None) not in self.off


class _Ctx:
    def __init__(self, off):
        self.plan = _Plan(off)

    def effect_on(self, name, light=None):
        return self.plan.enabled(name, light)


def _top_face(scene):
    return int(np.nonzero(np.isclose(scene.face_normal[:, 2], 1.0) & (scene.face_object == 0))[0][0])


def test_solid_top_face_lit_eq1a_and_turned_away_face_carries_hs():
    s = primitives.box()
    cam = Camera.orthographic((0.3, -0.4, 1.0))
    d = np.array([0.2, 0.1, 1.0])
    d /= np.linalg.norm(d)
    light = Light(direction=tuple(d))
    top = _top_face(s)
    bottom = int(np.nonzero(np.isclose(s.face_normal[:, 2], -1.0))[0][0])
    pts = np.array([[0.5, 0.5, 1.0], [0.5, 0.5, 0.0]])
    h, lit, lg = shade_spots(s, cam, [light], [top, bottom], pts)
    assert lit[:, 0].tolist() == [True, False]
    assert h[0] == pytest.approx(0.8 * (1 - d[2]), abs=1e-15)
    assert h[1] == 1.0
    assert lg.seen_sign.tolist() == [1.0, -1.0]


def test_sheet_is_lit_on_the_side_the_eye_sees_when_the_light_is_on_that_side():
    s = primitives.box_on_plate()
    plate = int(np.nonzero(s.face_object == 1)[0][0])
    n = s.face_normal[plate]
    p = np.array([[2.5, 2.5, 0.0]])
    up, down = tuple(n), tuple(-n)
    for eye_side, light_side, expect in ((up, up, True), (down, down, True), (up, down, False), (down, up, False)):
        cam = Camera.orthographic(eye_side, up=(0, 1, 0))
        lg = spot_lighting(s, cam, [Light(direction=light_side)], [plate], p)
        assert bool(lg.lit_side[0, 0]) is expect
        assert lg.cos[0, 0] == pytest.approx(1.0)


def test_point_light_falloff_is_dref_over_d_squared_and_skippable():
    s = primitives.box()
    cam = Camera.orthographic((0, 0, 1), up=(0, 1, 0))
    light = Light(position=(0.5, 0.5, 5.0))
    top = _top_face(s)
    pts = np.array([[0.5, 0.5, 1.0]])
    lg = spot_lighting(s, cam, [light], [top], pts)
    # D_ref balances the nearest surface point (the top's centre, D = 4) and the farthest (a bottom
    # corner, D^2 = 0.25 + 0.25 + 25): (D_ref/4)^2 - 1 = 1 - D_ref^2/25.5.
    dref2 = 2.0 / (1 / 16.0 + 1 / 25.5)
    assert lg.falloff[0, 0] == pytest.approx(dref2 / 16.0)
    assert dref2 / 16.0 - 1 == pytest.approx(1 - dref2 / 25.5)
    h, lit, _ = shade_spots(s, cam, [light], [top], pts)
    assert h[0] == pytest.approx(0.8 * (1 - min(1.0, lg.falloff[0, 0])))
    lg_off = spot_lighting(s, cam, [light], [top], pts, ctx=_Ctx({("falloff", 0)}))
    assert lg_off.falloff[0, 0] == 1.0


def test_distance_range_is_exact_on_faces_edges_and_vertices():
    s = primitives.box()                                   # the unit cube
    for p, near, far in [((0.5, 0.5, 5.0), 4.0, np.sqrt(25.5)),          # over a face: its interior
                         ((2.0, 0.5, 3.0), np.sqrt(5.0), np.sqrt(4 + 0.25 + 9)),   # nearest on an edge
                         ((-1.0, -1.0, -1.0), np.sqrt(3.0), np.sqrt(12.0))]:        # nearest at a vertex
        assert distance_range(s, p) == pytest.approx((near, far), rel=1e-12)


def test_two_lights_1_and_3_blocked_combinations_follow_eq2_to_5():
    s = primitives.box()
    cam = Camera.orthographic((0.3, -0.4, 1.0))
    l1, l2 = np.array([0.0, 0.6, 0.8]), np.array([0.6, 0.0, 0.8])
    lights = [Light(direction=tuple(l1), intensity=1.0), Light(direction=tuple(l2), intensity=3.0)]
    top = _top_face(s)
    pts = np.tile([[0.5, 0.5, 1.0]], (4, 1))
    blocked = np.array([[False, False], [False, True], [True, False], [True, True]])
    h, lit, _ = shade_spots(s, cam, lights, [top] * 4, pts, blocked=blocked)
    a, b = 0.25 * 0.8 * (1 - 0.8), 0.75 * 0.8 * (1 - 0.8)
    np.testing.assert_allclose(h, [a + b, a + 0.75, 0.25 + b, 1.0], atol=1e-15)
    assert (lit == ~blocked).all()


def test_dropped_extra_light_gives_its_share_to_the_others_and_is_reported_unlit():
    s = primitives.box()
    cam = Camera.orthographic((0.3, -0.4, 1.0))
    lights = [Light(direction=(0, 0.6, 0.8)), Light(direction=(0.6, 0, 0.8), intensity=0.01)]
    ctx = _Ctx({("extra_lights", 1)})
    assert kept_lights(lights, ctx).tolist() == [True, False]
    h, lit, _ = shade_spots(s, cam, lights, [_top_face(s)], [[0.5, 0.5, 1.0]], ctx=ctx)
    assert h[0] == pytest.approx(0.8 * 0.2)
    assert lit[0].tolist() == [True, False]


def test_surface_tones_apply_eq6_unless_skipped():
    s = primitives.box(tone=0.5)
    cam = Camera.orthographic((0.3, -0.4, 1.0))
    top = _top_face(s)
    tone = ToneSettings(contrast_h=0.8, flight=0.5, ftone=0.2)
    light = [Light(direction=(0, 0.6, 0.8))]
    h, _, _ = shade_spots(s, cam, light, [top], [[0.5, 0.5, 1.0]], tone=tone)
    assert h[0] == pytest.approx((0.8 * 0.2 * 0.5 + 0.2) * 0.5)
    h_off, _, _ = shade_spots(s, cam, light, [top], [[0.5, 0.5, 1.0]], tone=tone, ctx=_Ctx({("surface_tones", None)}))
    assert h_off[0] == pytest.approx(0.8 * 0.2)
