"""Independent oracle: first-hit face ids on as1-oc-214.stp agree with embreex (float Embree 4, run in the
bench venv as a subprocess) on >= 99.9% of spots away from edges, in an orthographic and a perspective view;
and every ray path of ours (packets, 4-wide and binary BVH, the light-space grid of shadow rays toward a
distant light, AVX2 and SSE2 kernels) gives bit-identical first hits, points and shadow answers there (one
as1 load for both)."""

import os

import numpy as np
import pytest

from AppelWorkbench.engine.raycast import RayScene
from AppelWorkbench.engine.render import picture_range
from AppelWorkbench.engine.scene import Camera

from shared_models import AS1
pytestmark = pytest.mark.skipif(not os.path.exists(AS1), reason="needs ../shared/models/as1-oc-214.stp")


@pytest.fixture(scope="module")
def as1():
    from AppelWorkbench.app.inputs import load_input

    return load_input(AS1).scene


def _near_segments(p, a, b, radius):
    """(N,) bool: point p lies within about `radius` (between radius and 3*radius) of a segment a-b.

    Segments are sampled every radius/2 and binned on a grid of cell `radius`; a point is near when a
    sample lies in its cell or the 8 around it."""
    length = np.hypot(*(b - a).T)
    k = np.maximum(1, np.ceil(length / (0.5 * radius)).astype(int))
    owner = np.repeat(np.arange(len(a)), k + 1)
    t = np.concatenate([np.linspace(0, 1, m + 1) for m in k])
    s = a[owner] + (b - a)[owner] * t[:, None]
    cells = np.unique(np.floor(s / radius).astype(np.int64), axis=0)
    key = lambda c: c[:, 0] * 1_000_003 + c[:, 1]
    occupied = key(cells)
    pc = np.floor(p / radius).astype(np.int64)
    near = np.zeros(len(p), bool)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            near |= np.isin(key(pc + [dx, dy]), occupied)
    return near


@pytest.mark.parametrize("view", ["ortho", "perspective"])
def test_first_hit_faces_agree_with_embreex_away_from_edges(as1, view):
    from bench.embree_oracle import embree_rays

    c = as1.center()
    if view == "ortho":
        cam = Camera.orthographic((0.55, -0.65, 0.52), target=tuple(c))
    else:
        cam = Camera.perspective(c + 3.0 * as1.radius() * np.array([-0.45, -0.7, 0.55]), c)
    lo, hi = picture_range(as1, cam)
    n = 160
    uv = np.stack(np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n)), axis=-1).reshape(-1, 2)
    o, d = cam.eye_rays(uv, as1.radius())
    ours = RayScene.for_scene(as1).first_hit(o, d).face
    emb = embree_rays(as1, o, d)
    prim = emb["prim"]
    theirs = np.where(prim >= 0, as1.tri_face[np.maximum(prim, 0)], -1)
    # Away from edges: farther than 0.2% of the picture from every projected face boundary (the
    # polygon edges; triangle edges inside a face do not change the face id).
    e = as1.edges
    a2, b2 = cam.project(as1.vertices[e[:, 0]]), cam.project(as1.vertices[e[:, 1]])
    far = ~_near_segments(uv, a2, b2, 0.002 * float(np.max(hi - lo)))
    assert far.sum() > 0.5 * len(uv)
    agree = (ours == theirs)[far].mean()
    print(f"{view}: {agree:.5f} of {far.sum()} spots away from edges agree; all spots {(ours == theirs).mean():.5f}")
    assert agree >= 0.999, f"{agree:.5f} of {far.sum()} spots agree"
    assert (ours >= 0).sum() > 0.3 * len(uv)


LIGHT = np.array([0.35, -0.25, 0.9]) / np.linalg.norm([0.35, -0.25, 0.9])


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
    # (light grid "always": the shadow rays toward LIGHT through the light-space grid, not the BVH)
    paths = [("wide", "sse2", "off"), ("packet", "sse2", "off"), ("packet", "avx2", "off"), ("wide", "avx2", "off"),
             ("binary", "avx2", "off"), ("packet", "sse2", "always"), ("packet", "avx2", "always"),
             ("binary", "avx2", "always")]
    for traversal, isa, grid in paths:
        rays.traversal, rays.light_grid = traversal, grid
        try:
            rays.isa = isa
        except ValueError:  # this CPU has no AVX2: only the baseline runs
            continue
        got = _answers(rays, o, d)
        for k, (a, b) in enumerate(zip(ref, got)):
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), (traversal, isa, grid, k)
