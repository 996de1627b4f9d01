"""Every ray path (packets, 4-wide and binary BVH, AVX2 and SSE2 kernels) gives bit-identical first hits, points and
shadow answers on as1-oc-214.stp (eye rays in picture order, shadow rays toward a distant light)."""

import os

import numpy as np
import pytest

from AppelWorkbench.engine.raycast import RayScene
from AppelWorkbench.engine.render import picture_range
from AppelWorkbench.engine.scene import Camera

AS1 = "/work/shared/models/as1-oc-214.stp"
pytestmark = pytest.mark.skipif(not os.path.exists(AS1), reason="needs ../shared/models/as1-oc-214.stp")
LIGHT = np.array([0.35, -0.25, 0.9]) / np.linalg.norm([0.35, -0.25, 0.9])


@pytest.fixture(scope="module")
def as1():
    from AppelWorkbench.app.inputs import load_input

    return load_input(AS1).scene


def _answers(rays, o, d):
    hits = rays.first_hit(o, d)
    on = hits.hit
    shadow = rays.occluded(hits.point[on], directions=LIGHT, exclude=hits.face[on], p_error=hits.p_error[on])
    to_eye = rays.occluded(hits.point[on], targets=o[0], exclude=hits.face[on], p_error=hits.p_error[on])
    counts = rays.count_hits(o, d)
    return [hits.face, hits.tri, hits.t, hits.point, hits.p_error, shadow, to_eye, counts]


@pytest.mark.parametrize("view", ["perspective", "ortho"])
def test_every_ray_path_gives_bit_identical_answers_on_as1(as1, view):
    c = as1.center()
    if view == "ortho":
        cam = Camera.orthographic((0.55, -0.65, 0.52), target=tuple(c))
    else:
        cam = Camera.perspective(c + 3.0 * as1.radius() * np.array([0.55, -0.65, 0.52]), c)
    lo, hi = picture_range(as1, cam)
    n = 200
    uv = np.stack(np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n)), axis=-1).reshape(-1, 2)
    o, d = cam.eye_rays(uv, as1.radius())
    rays = RayScene(as1)
    assert rays.traversal == "packet"
    rays.traversal, rays.isa = "binary", "sse2"
    ref = _answers(rays, o, d)
    assert ref[0].__ge__(0).mean() > 0.3 and ref[5].any() and not ref[5].all()
    paths = [("wide", "sse2"), ("packet", "sse2"), ("packet", "avx2"), ("wide", "avx2"), ("binary", "avx2")]
    for traversal, isa in paths:
        rays.traversal = traversal
        try:
            rays.isa = isa
        except ValueError:  # this CPU has no AVX2: only the baseline runs
            continue
        got = _answers(rays, o, d)
        for k, (a, b) in enumerate(zip(ref, got)):
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), (traversal, isa, k)
