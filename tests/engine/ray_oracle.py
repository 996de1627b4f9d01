"""Brute-force numpy ray oracle (no BVH, no core): first hits, lit state and QI by direct ray count.

It shares no code with the engines, so the corpus and the property tests can compare every method
against it. It is exact only away from boundaries: callers ask `stable_sites` where it is decisive.
Semantics follow the brief's shading contract: a spot on face f is lit by light i when the eye sees
the face from its lit side (solid: n.l > 0 and the eye on the outer side; sheet: eye and light on the
same side) and no other face blocks the segment to the light.
"""

import numpy as np

_CHUNK = 1 << 21   # rays x triangles per numpy block


def triangle_corners(scene):
    return scene.vertices[scene.triangles]  # (T,3,3)


def ray_hits(orig, dirs, tri):
    """t (R,T) of each ray against each triangle (inf where missed); edges and vertices inclusive."""
    orig = np.asarray(orig, float).reshape(-1, 3)
    dirs = np.asarray(dirs, float).reshape(-1, 3)
    R, T = len(orig), len(tri)
    out = np.full((R, T), np.inf)
    if R == 0 or T == 0:
        return out
    p0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    step = max(1, _CHUNK // max(T, 1))
    for s in range(0, R, step):
        o, d = orig[s:s + step, None, :], dirs[s:s + step, None, :]
        pv = np.cross(d, e2[None])
        det = np.einsum("rtk,tk->rt", pv, e1)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            tv = o - p0[None]
            u = np.einsum("rtk,rtk->rt", tv, pv) * inv
            qv = np.cross(tv, e1[None])
            v = np.einsum("rtk,rk->rt", qv, d[:, 0]) * inv
            t = np.einsum("rtk,tk->rt", qv, e2) * inv
            tol = 1e-12
            ok = (det != 0) & (u >= -tol) & (v >= -tol) & (u + v <= 1 + tol) & np.isfinite(t)
        out[s:s + step] = np.where(ok, t, np.inf)
    return out


def eye_rays(camera, uv, scene):
    return camera.eye_rays(np.asarray(uv, float).reshape(-1, 2), scene.radius())


def first_hits(scene, camera, uv):
    """(face (S,) with -1 for none, t (S,), point (S,3)) of the eye rays through picture points uv."""
    o, d = eye_rays(camera, uv, scene)
    t = ray_hits(o, d, triangle_corners(scene))
    t = np.where(t > 1e-12 * max(1.0, float(np.max(np.abs(o))) if len(o) else 1.0), t, np.inf)
    k = np.argmin(t, axis=1) if t.shape[1] else np.zeros(len(o), int)
    tt = t[np.arange(len(o)), k] if t.shape[1] else np.full(len(o), np.inf)
    face = np.where(np.isfinite(tt), scene.tri_face[k] if t.shape[1] else -1, -1)
    p = o + d * np.where(np.isfinite(tt), tt, 0.0)[:, None]
    return face.astype(int), tt, p


def view_vectors(camera, p):
    """Vectors from points p (S,3) toward the eye (ortho: the view direction)."""
    if camera.is_perspective:
        return camera.eye[None, :] - p
    return np.broadcast_to(np.asarray(camera.view_dir), p.shape)


def light_vectors(light, p):
    if light.is_point:
        return np.asarray(light.position)[None, :] - p
    return np.broadcast_to(np.asarray(light.direction), p.shape)


def lit_state(scene, camera, lights, face, p):
    """(S,L) bool: spot p on face `face` lit by each light (seen side, then a shadow ray)."""
    S = len(face)
    out = np.zeros((S, len(lights)), bool)
    hit = face >= 0
    if not np.any(hit) or not lights:
        return out
    two = scene.face_two_sided()
    n = scene.face_normal[face[hit]]
    pv = p[hit]
    nv = np.einsum("ij,ij->i", n, view_vectors(camera, pv))
    tri = triangle_corners(scene)
    for i, L in enumerate(lights):
        lv = light_vectors(L, pv)
        nl = np.einsum("ij,ij->i", n, lv)
        side = np.where(two[face[hit]], nl * nv > 0, (nl > 0) & (nv > 0))
        t = ray_hits(pv, lv, tri)
        own = scene.tri_face[None, :] == face[hit][:, None]
        scale = max(1.0, float(np.max(np.abs(pv))))
        t = np.where(own | (t <= 1e-12 * scale / np.maximum(np.linalg.norm(lv, axis=1), 1e-300)[:, None]), np.inf, t)
        tmax = 1.0 if L.is_point else np.inf
        blocked = np.any(t < tmax, axis=1)
        out[np.nonzero(hit)[0], i] = side & ~blocked
    return out


def classify(scene, camera, lights, uv):
    """face (S,), t (S,), lit (S,L) for picture points uv."""
    face, t, p = first_hits(scene, camera, uv)
    return face, t, lit_state(scene, camera, lights, face, p)


def stable_sites(scene, camera, lights, uv, radius, n_ring=8, grazing_ok=False):
    """(S,) bool: the oracle's answer (hit depth class and lit state) is the same at uv and on a ring
    of n_ring points at `radius` around it, i.e. the site is away from face and shadow boundaries.
    A site whose face has the eye or a light in its plane is not stable unless grazing_ok (a corpus
    case that puts the light in the plane on purpose expects the documented tie rule there)."""
    uv = np.asarray(uv, float).reshape(-1, 2)
    face, t, lit = classify(scene, camera, lights, uv)
    ok = np.ones(len(face), bool) if grazing_ok else ~grazing(scene, camera, lights, uv, face)
    for k in range(n_ring):
        a = 2 * np.pi * (k + 0.5) / n_ring
        f2, t2, lit2 = classify(scene, camera, lights, uv + radius * np.array([np.cos(a), np.sin(a)]))
        same_face = (face == f2) | ((face >= 0) & (f2 >= 0) & coplanar_faces(scene, face, f2))
        ok &= same_face & np.all(lit == lit2, axis=1) & ((face >= 0) == (f2 >= 0))
    return ok


def coplanar_faces(scene, fa, fb):
    """(S,) bool: faces fa[i] and fb[i] lie in one oriented plane (coincident faces are equivalent)."""
    fa, fb = np.asarray(fa), np.asarray(fb)
    ok = (fa >= 0) & (fb >= 0)
    a, b = np.where(ok, fa, 0), np.where(ok, fb, 0)
    same_n = np.all(np.abs(scene.face_normal[a] - scene.face_normal[b]) < 1e-9, axis=1)
    scale = max(1.0, scene.radius())
    same_d = np.abs(scene.face_offset[a] - scene.face_offset[b]) <= 1e-9 * scale
    return ok & ((fa == fb) | (same_n & same_d))


def qi_at(scene, camera, p, own_faces=()):
    """Quantitative invisibility of model point p: the faces (seen from their spatial side; sheets
    always) that the segment from p to the eye pierces, each face counted once."""
    p = np.asarray(p, float).reshape(1, 3)
    d = view_vectors(camera, p)
    t = ray_hits(p, d, triangle_corners(scene))[0]
    scale = max(1.0, float(np.max(np.abs(p))))
    tmin = 1e-12 * scale / max(float(np.linalg.norm(d)), 1e-300)
    tmax = 1.0 if camera.is_perspective else np.inf
    hit = (t > tmin) & (t < tmax)
    faces = set(int(f) for f in scene.tri_face[hit]) - set(int(f) for f in own_faces)
    two = scene.face_two_sided()
    count = 0
    for f in faces:
        if two[f] or float(scene.face_normal[f] @ d[0]) > 0:
            count += 1
    return count


def grazing(scene, camera, lights, uv, face, cos_tol=1e-9):
    """(S,) bool: the eye or a light lies (within cos_tol) in the plane of the face hit at uv, so the
    seen or lit side is a coin toss for rounding even though the site is far from any edge."""
    out = np.zeros(len(face), bool)
    hit = face >= 0
    if not np.any(hit):
        return out
    _, _, p = first_hits(scene, camera, uv[hit])
    n = scene.face_normal[face[hit]]
    vecs = [view_vectors(camera, p)] + [light_vectors(L, p) for L in lights]
    g = np.zeros(int(hit.sum()), bool)
    for v in vecs:
        v = v / np.maximum(np.linalg.norm(v, axis=1), 1e-300)[:, None]
        g |= np.abs(np.einsum("ij,ij->i", n, v)) <= cos_tol
    out[hit] = g
    return out
