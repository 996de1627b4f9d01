"""Shadow rays toward a distant light through the light-space grid (RayScene.light_grid): the same answers as the
BVH, byte for byte, on spheres over a ground quad; 'auto' takes the grid for a large batch of one direction only."""

import numpy as np
import pytest

from AppelWorkbench.engine import primitives
from AppelWorkbench.engine.raycast import RayScene
from AppelWorkbench.engine.scene import Camera, Scene, SceneObject


def _scene():
    parts, faces, fobj, base = [], [], [], 0
    for k, c in enumerate(((-1.2, -1.2, 1.0), (1.2, 0.3, 0.8))):
        s = primitives.uv_sphere(center=c, radius=0.9, n_lat=12, n_lon=24)
        parts.append(s.vertices)
        faces += [[list(base + t)] for t in s.triangles]
        fobj += [k] * len(s.triangles)
        base += len(s.vertices)
    parts.append(np.array([[-4, -4, 0], [4, -4, 0], [4, 4, 0], [-4, 4, 0]], float))
    faces.append([[base, base + 1, base + 2, base + 3]])
    fobj.append(2)
    objects = [SceneObject("A"), SceneObject("B"), SceneObject("Ground", "sheet")]
    return Scene.from_polygons(np.concatenate(parts), faces, fobj, None, objects)


@pytest.mark.parametrize("light", [(0.35, -0.25, 0.9), (0.0, 0.0, 1.0), (1.0, 0.0, 0.2), (-0.3, 0.5, 0.8)])
def test_light_grid_gives_the_bvh_answers_byte_for_byte(light):
    scene = _scene()
    c = scene.center()
    cam = Camera.perspective(c + 3.0 * scene.radius() * np.array([0.55, -0.65, 0.52]), c)
    u = np.linspace(-0.6, 0.6, 160)
    uv = np.stack(np.meshgrid(u, u), axis=-1).reshape(-1, 2)
    o, d = cam.eye_rays(uv, scene.radius())
    rays = RayScene(scene)
    hits = rays.first_hit(o, d)
    on = hits.hit
    p, f, e = hits.point[on], hits.face[on], hits.p_error[on]
    direction = np.asarray(light) / np.linalg.norm(light)
    got = {}
    for grid in ("off", "always", "auto"):
        rays.light_grid = grid
        got[grid] = [rays.occluded(p, directions=direction, exclude=f, p_error=e, threads=th) for th in (1, 2)]
        assert rays.used_light_grid == (grid != "off")  # auto: ~20k rays, 4 rays a triangle or more
    ref = got["off"][0]
    assert ref.any() and not ref.all()
    for grid, answers in got.items():
        for a in answers:
            assert a.tobytes() == ref.tobytes(), grid


def test_light_grid_keeps_the_bvh_for_mixed_directions_and_targets():
    scene = _scene()
    rays = RayScene(scene)
    rng = np.random.default_rng(3)
    p = rng.uniform(-3, 3, (20000, 3)) * [1, 1, 0.3] + [0, 0, 1]
    rays.light_grid = "always"
    d = np.tile([0.35, -0.25, 0.9], (len(p), 1))
    d[7, 2] = np.nextafter(0.9, 1.0)
    mixed = rays.occluded(p, directions=d)
    assert not rays.used_light_grid
    target = rays.occluded(p, targets=[0.5, 0.5, 9.0])
    assert not rays.used_light_grid
    rays.light_grid = "off"
    assert mixed.tobytes() == rays.occluded(p, directions=d).tobytes()
    assert target.tobytes() == rays.occluded(p, targets=[0.5, 0.5, 9.0]).tobytes()
    with pytest.raises(ValueError):
        rays.light_grid = "sometimes"
