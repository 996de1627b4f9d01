"""The random light-ray experiment: marks land only where the light reaches and the eye sees, reproducibly."""

import numpy as np

from AppelWorkbench.engine import primitives
from AppelWorkbench.engine.render import RenderSettings, render
from AppelWorkbench.engine.scene import Camera, Light


def _render(n, seed=1968, lights=None):
    l = np.array([0.3, 0.5, 1.0]) / np.linalg.norm([0.3, 0.5, 1.0])
    st = RenderSettings(method="light-rays", scale=1.0, spacing_mm=0.1, light_rays=n, seed=seed)
    cam = Camera.orthographic((0, 0, 1), up=(0, 1, 0))
    return render(primitives.box_on_plate(), cam, lights or [Light(direction=tuple(l))], st), l


def _marks(r):
    seg = r.lines["light_rays"]
    h = seg[: len(seg) // 2]
    return np.column_stack([(h[:, 0] + h[:, 2]) / 2, h[:, 1]])


def test_no_mark_falls_in_the_cast_shadow():
    r, l = _render(4000)
    xy = _marks(r)
    # Rays cover the scene's bounding sphere; those that meet the plate or the box top are all seen.
    assert 0.3 * 4000 < len(xy) <= 4000
    # Analytic shadow on the plate: the ray from (x, y, 0) toward the light meets the unit box.
    p = np.column_stack([xy, np.zeros(len(xy))])
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (0 - p) / l, (1 - p) / l
    lo = np.nanmax(np.minimum(t0, t1), axis=1)
    hi = np.nanmin(np.maximum(t0, t1), axis=1)
    outside_box = ~((0 < xy[:, 0]) & (xy[:, 0] < 1) & (0 < xy[:, 1]) & (xy[:, 1] < 1))
    in_shadow = (hi > np.maximum(lo, 1e-9)) & outside_box
    assert not in_shadow.any()


def test_same_seed_same_marks_and_rays_shared_by_intensity():
    a, _ = _render(500, seed=7)
    b, _ = _render(500, seed=7)
    np.testing.assert_array_equal(a.lines["light_rays"], b.lines["light_rays"])
    lights = [Light(direction=(0.3, 0.5, 1.0), intensity=1), Light(direction=(-0.3, 0.1, 1.0), intensity=3)]
    c, _ = _render(800, lights=lights)
    assert 0.3 * 800 < len(_marks(c)) <= 800
    assert any("800 random rays" in n for n in c.notes)
