"""Method "light-rays": the paper's random light-ray experiment ("even for about 1000 light rays results were splotchy").

N rays shot at random from each light at the scene; a mark where each first pierces a surface that the
eye sees. Rays are shared among lights by intensity (eq. 3-4). Seeded, so a drawing is reproducible.
"""

import numpy as np

from .drawing import LAYER_LIGHT_RAYS
from .points import outline_lines
from .raycast import RayScene


def _orthonormal(w):
    a = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(w, a)
    u /= np.linalg.norm(u)
    return u, np.cross(w, u)


def light_rays(scene, light, n, rng):
    """(origins, directions) of n random rays from the light toward the scene's bounding sphere."""
    c, r = scene.center(), max(scene.radius(), 1e-12)
    if not light.is_point:
        # A distant light: parallel rays through random points of the disc that covers the scene.
        w = -np.asarray(light.direction, float)
        u, v = _orthonormal(w)
        rho, phi = r * np.sqrt(rng.random(n)), 2 * np.pi * rng.random(n)
        start = c - w * (2 * r + 1.0)
        o = start + (rho * np.cos(phi))[:, None] * u + (rho * np.sin(phi))[:, None] * v
        return o, np.broadcast_to(w, o.shape).copy()
    # A point light: directions uniform over the cone that holds the bounding sphere (or all around).
    p = np.asarray(light.position, float)
    to_c = c - p
    dist = float(np.linalg.norm(to_c))
    cos_max = np.sqrt(max(0.0, 1.0 - (r / dist) ** 2)) if dist > r else -1.0
    w = to_c / dist if dist > 0 else np.array([0.0, 0.0, -1.0])
    u, v = _orthonormal(w)
    cz = 1.0 - rng.random(n) * (1.0 - cos_max)
    sz = np.sqrt(np.maximum(0.0, 1.0 - cz * cz))
    phi = 2 * np.pi * rng.random(n)
    d = cz[:, None] * w + (sz * np.cos(phi))[:, None] * u + (sz * np.sin(phi))[:, None] * v
    return np.broadcast_to(p, d.shape).copy(), d


def mark_segments(xy, size):
    """Plus-sign marks (two segments each) of full width size at picture points xy (K,2)."""
    r = 0.5 * size
    x, y = xy[:, 0], xy[:, 1]
    horiz = np.stack([x - r, y, x + r, y], axis=1)
    vert = np.stack([x, y - r, x, y + r], axis=1)
    return np.concatenate([horiz, vert])


def run(ctx):
    scene, camera, lights, st = ctx.scene, ctx.camera, ctx.lights, ctx.settings
    rays = RayScene.for_scene(scene, st.threads)
    rng = np.random.default_rng(st.seed)
    marks = []
    n_total = int(st.light_rays)
    if lights and n_total > 0:
        share = np.array([L.intensity for L in lights], float)
        counts = np.floor(share / share.sum() * n_total).astype(int)
        counts[0] += n_total - counts.sum()
        with ctx.timed("light_rays"):
            for light, n in zip(lights, counts):
                if n == 0:
                    continue
                o, d = light_rays(scene, light, n, rng)
                hits = rays.first_hit(o, d)
                m = hits.hit
                p, f = hits.point[m], hits.face[m]
                # Only piercing points the eye sees leave a mark on the picture.
                seen = ~rays.hidden_from_eye(camera, p, f)
                q = camera.project(p[seen])
                marks.append(q[np.all(np.isfinite(q), axis=1)])  # behind a perspective eye: no mark
    xy = np.concatenate(marks) if marks else np.zeros((0, 2))
    ctx.lines[LAYER_LIGHT_RAYS] = mark_segments(xy, ctx.spacing_model * st.max_symbol * 0.5)
    ctx.line_attrs[LAYER_LIGHT_RAYS] = {"mark": np.tile(np.arange(len(xy)), 2)}
    ctx.notes.append(f"light-rays: {n_total} random rays, {len(xy)} marks seen by the eye")
    with ctx.timed("light_rays_outline"):
        outline_lines(ctx, rays)
