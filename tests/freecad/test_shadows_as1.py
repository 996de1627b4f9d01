"""Exact shadow outlines on as1-oc-214.stp (the nearclip bench's view 0 and light) against two
independent methods: the core's segments (Appel Fig. 7) and the ray-engine segments (engine/rayshadows.py).
Before the fix the exact method lost 53 mm of real outline cast by the shafts (the light-side walk's
propagation went negative along a shaft through touching bores)."""

import os

import numpy as np
import pytest

from shared_models import AS1

pytestmark = pytest.mark.skipif(not os.path.exists(AS1), reason="needs ../shared/models/as1-oc-214.stp")


@pytest.fixture(scope="module")
def as1_bench():
    """The scene as bench/bench_nearclip.py loads it (tessellation 1e-3 of the diagonal)."""
    from AppelWorkbench.app.extract import ShapeItem, Tessellation, extract_shapes
    from AppelWorkbench.app.inputs import read_cad_shape

    shape = read_cad_shape(AS1)
    lin = 1e-3 * float(shape.BoundBox.DiagonalLength)
    return extract_shapes([ShapeItem("M", shape, "M")], Tessellation(linear=lin)), lin


def excess(a, b, seg, a_segments=False, b_segments=False):
    """Largest distance from points every `seg` along the pieces a to the pieces b (picture), less the
    allowed distance: the segment length, or for a segment method's outline the length of its piece
    there (a caster segment's shadow is that long on a receiver the light grazes: the method keeps or
    drops it whole by its midpoint). <= 0: a lies within the tolerance of b."""
    la, lb = np.linalg.norm(a[:, 2:] - a[:, :2], axis=1), np.linalg.norm(b[:, 2:] - b[:, :2], axis=1)
    n = np.maximum(1, np.ceil(la / seg).astype(int))
    owner = np.repeat(np.arange(len(a)), n + 1)
    t = np.concatenate([np.linspace(0, 1, k + 1) for k in n])
    p = a[owner, :2] + t[:, None] * (a[owner, 2:] - a[owner, :2])
    p0, d = b[:, :2], b[:, 2:] - b[:, :2]
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    dist, near = np.empty(len(p)), np.empty(len(p), int)
    for k in range(0, len(p), 512):
        q = p[k:k + 512, None, :]
        s = np.clip(np.einsum("pij,ij->pi", q - p0[None], d) / dd[None], 0, 1)
        e = np.linalg.norm(p0[None] + s[..., None] * d[None] - q, axis=2)
        near[k:k + 512] = e.argmin(axis=1)
        dist[k:k + 512] = e.min(axis=1)
    tol = np.full(len(p), seg)
    if a_segments:
        tol = np.maximum(tol, la[owner])
    if b_segments:
        tol = np.maximum(tol, lb[near])
    return float((dist - tol).max())


def off_material_lines(scene, model, tol):
    """Pieces (model (M,6)) not lying along a scene edge: an end farther than tol from every edge.
    A rim that touches the surface it would shadow (a bore's rim on its shaft) casts onto its own
    line: the ray engine reports it, the core's depth tolerance (touching parts) does not."""
    E = scene.edges
    A, B = scene.vertices[E[:, 0]], scene.vertices[E[:, 1]]
    D = B - A
    dd = np.maximum(np.einsum("ij,ij->i", D, D), 1e-300)

    def dist(P):
        out = np.empty(len(P))
        for k in range(0, len(P), 256):
            q = P[k:k + 256, None, :]
            t = np.clip(np.einsum("pij,ij->pi", q - A[None], D) / dd[None], 0, 1)
            out[k:k + 256] = np.linalg.norm(A[None] + t[..., None] * D[None] - q, axis=2).min(axis=1)
        return out
    return (dist(model[:, :3]) > tol) | (dist(model[:, 3:]) > tol)


def test_exact_shadow_outlines_on_as1_agree_with_core_and_ray_segments(as1_bench):
    from AppelWorkbench.engine import rayshadows, shadows
    from AppelWorkbench.engine.scene import Camera, Light

    scene, lin = as1_bench
    c, r = scene.center(), scene.radius()
    d = np.array((1.0, 0.8, 0.6)) / np.linalg.norm((1.0, 0.8, 0.6))
    eye = Camera.perspective(c + 3.0 * r * d, c - r * d, up=(0, 0, 1))
    light, seg = Light(direction=(0.4, -0.3, 1.0)), 2e-3 * r
    ex = shadows.shadow_outline_pieces(scene, eye, light, "exact", seg, lin)["xy"]
    cs = shadows.shadow_outline_pieces(scene, eye, light, "segments", seg, lin)["xy"]
    rs = rayshadows.shadow_outline_pieces(scene, eye, light, seg)
    assert len(ex) > 500 and len(cs) > 500
    assert excess(ex, cs, seg, b_segments=True) <= 0 and excess(cs, ex, seg, a_segments=True) <= 0
    assert excess(ex, rs["xy"], seg, b_segments=True) <= 0
    keep = off_material_lines(scene, rs["model"], 0.1 * seg)
    assert keep.sum() > 0.95 * len(keep)
    assert excess(rs["xy"][keep], ex, seg, a_segments=True) <= 0
