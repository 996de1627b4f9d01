"""An independent point-by-point oracle in plain numpy (Appel's Fig. 6 steps 2-4), for small scenes in tests.

Every spot's eye ray is tested against every face polygon (plane hit + even-odd point-in-polygon),
the nearest hit kept; then one shadow ray per light against every other face. No BVH, no C++.
"""

import numpy as np


def _face_2d(scene, f):
    """Drop the dominant axis of face f's normal: (axes i, j, edges (E,2,2) in those axes)."""
    n = scene.face_normal[f]
    ax = int(np.argmax(np.abs(n)))
    i, j = [(1, 2), (2, 0), (0, 1)][ax]
    segs = []
    for loop in scene.face_loops(f):
        p = scene.vertices[loop][:, [i, j]]
        segs.append(np.stack([p, np.roll(p, -1, axis=0)], axis=1))
    return i, j, np.concatenate(segs)


def _inside(edges, q):
    """Even-odd test of points q (S,2) against polygon edges (E,2,2)."""
    a, b = edges[None, :, 0, :], edges[None, :, 1, :]
    py, px = q[:, None, 1], q[:, None, 0]
    cross = (a[..., 1] > py) != (b[..., 1] > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = a[..., 0] + (py - a[..., 1]) * (b[..., 0] - a[..., 0]) / (b[..., 1] - a[..., 1])
    return (np.count_nonzero(cross & (px < xint), axis=1) % 2) == 1


def _hits(scene, origins, dirs, f, tmin, tmax):
    """Ray parameters t in (tmin, tmax) where rays hit face f's polygon (nan where they do not)."""
    n, c = scene.face_normal[f], scene.face_offset[f]
    den = dirs @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (c - origins @ n) / den
    ok = np.isfinite(t) & (t > tmin) & (t < tmax)
    out = np.full(len(origins), np.nan)
    if not ok.any():
        return out
    i, j, edges = _face_2d(scene, f)
    p = origins[ok] + dirs[ok] * t[ok, None]
    inside = _inside(edges, p[:, [i, j]])
    sel = np.nonzero(ok)[0][inside]
    out[sel] = t[sel]
    return out


def lit_side(scene, camera, lights, f, point):
    """Appel's step 4 facing rule (solids: outer side seen and lit; sheets: the seen side is lit)."""
    n = scene.face_normal[f]
    eye = camera.eye - point if camera.is_perspective else np.asarray(camera.view_dir)
    seen = np.sign(n @ eye)
    sheet = scene.objects[scene.face_object[f]].kind == "sheet"
    out = []
    for lt in lights:
        lv = (np.asarray(lt.position) - point) if lt.is_point else np.asarray(lt.direction)
        side = np.sign(n @ lv)
        out.append(bool(side == seen and seen != 0) if sheet else bool(side > 0 and seen > 0))
    return out


def shade(scene, camera, lights, xy):
    """(face (S,), lit (S,L)) for picture points xy (S,2)."""
    xy = np.asarray(xy, float)
    R = scene.radius()
    o, d = camera.eye_rays(xy, R)
    best = np.full(len(xy), np.inf)
    face = np.full(len(xy), -1)
    for f in range(scene.n_faces):
        if not np.any(scene.face_normal[f]):
            continue
        t = _hits(scene, o, d, f, 0.0, np.inf)
        better = np.isfinite(t) & (t < best)
        best[better] = t[better]
        face[better] = f
    lit = np.zeros((len(xy), len(lights)), bool)
    hit = np.nonzero(face >= 0)[0]
    p = o[hit] + d[hit] * best[hit, None]
    for k, s in enumerate(hit):
        lit[s] = lit_side(scene, camera, lights, face[s], p[k])
    eps = 1e-9
    for i, lt in enumerate(lights):
        cand = hit[lit[hit, i]]
        if not len(cand):
            continue
        pc = o[cand] + d[cand] * best[cand, None]
        if lt.is_point:
            sd = np.asarray(lt.position)[None, :] - pc
            tmax = 1.0 - eps
        else:
            sd = np.broadcast_to(np.asarray(lt.direction) * (4 * R + 1.0), pc.shape)
            tmax = 1.0
        blocked = np.zeros(len(cand), bool)
        for f in range(scene.n_faces):
            if not np.any(scene.face_normal[f]):
                continue
            own = face[cand] == f
            t = _hits(scene, pc, sd, f, eps, tmax)
            blocked |= np.isfinite(t) & ~own
        lit[cand[blocked], i] = False
    return face, lit
