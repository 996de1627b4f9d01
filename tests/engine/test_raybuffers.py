"""Large first-hit batches reuse the output buffers of freed results (the core keeps them): a result still
referenced is never handed out again, and a result written into reused buffers is the same bytes."""

import numpy as np

from AppelWorkbench.engine import primitives
from AppelWorkbench.engine.raycast import RayScene
from AppelWorkbench.engine.render import picture_range
from AppelWorkbench.engine.scene import Camera, Scene, SceneObject


def _rays():
    s = primitives.uv_sphere(center=(0.0, 0.0, 1.0), radius=1.0, n_lat=12, n_lon=24)
    faces = [[list(t)] for t in s.triangles]
    scene = Scene.from_polygons(s.vertices, faces, [0] * len(faces), None, [SceneObject("Ball")])
    c = scene.center()
    camera = Camera.perspective(c + 3.0 * scene.radius() * np.array([0.55, -0.65, 0.52]), c)
    lo, hi = picture_range(scene, camera)
    mid, half = (lo + hi) / 2, 0.8 * (hi - lo)  # the picture and a margin of misses around it
    # 512 x 512 rays: output arrays of 1-6 MB, the point and error ones large enough to be kept
    u = np.linspace(mid[0] - half[0], mid[0] + half[0], 512)
    v = np.linspace(mid[1] - half[1], mid[1] + half[1], 512)
    uv = np.stack(np.meshgrid(u, v), axis=-1).reshape(-1, 2)
    o, d = camera.eye_rays(uv, scene.radius())
    return RayScene(scene), o, d


def _bytes(h):
    return [np.ascontiguousarray(a).tobytes() for a in (h.face, h.tri, h.t, h.point, h.p_error)]


def test_results_stay_intact_while_later_batches_reuse_freed_buffers():
    rays, o, d = _rays()
    first = rays.first_hit(o, d, threads=1)
    kept = _bytes(first)
    assert 0.2 < first.hit.mean() < 0.9
    for threads in (1, 2, 1, 2):
        later = rays.first_hit(o, d, threads=threads)
        assert _bytes(later) == kept
        later.point[:] = np.nan  # scribbled over, then freed: the next batch gets these buffers back
        later.p_error[:] = -1.0
        later.t[:] = 0.0
        del later
    assert _bytes(first) == kept  # never handed out while referenced
