"""Shadow outlines segment by segment on the ray engine (Appel 1968, Fig. 7, steps 1-6), from any viewpoint.

The core's shadow outlines see the scene projectively from the light and from the eye, which is not
possible when a point light or a perspective eye has geometry around it (a lamp in a room, an eye
inside an assembly). The paper's segment method needs no projection: it only casts rays from the
light and toward the eye, and the ray engine (engine/raycast.py) answers those from any origin.
"""

from __future__ import annotations

import numpy as np

from .raycast import RayScene

CHUNK = 1 << 18       # segments per batch of rays (bounds memory on long contours)


def exact_impossible(scene, camera, light):
    """Why the exact (projective) method cannot run for this view and light, or None."""
    from .nearclip import near_depth

    if near_depth(scene, camera) is not None:
        return "part of the model is at or behind the perspective eye"
    if light.is_point and len(scene.triangles):
        c = scene.center()
        z = np.asarray(light.position, float) - c
        n = float(np.linalg.norm(z))
        if not n > 0:
            return "the point light is at the centre of the model"
        dep = (np.asarray(light.position, float) - scene.vertices[np.unique(scene.triangles)]) @ (z / n)
        if float(dep.min()) <= 0:
            return "the point light has part of the model around it"
    return None


def _toward_light(light, points):
    """(S,3) vectors from points toward the light (not normalized; a direction for a distant light)."""
    p = np.asarray(points, float).reshape(-1, 3)
    if light.is_point:
        return np.asarray(light.position, float)[None, :] - p
    return np.broadcast_to(np.asarray(light.direction, float), p.shape)


def face_lit_side(scene, light, faces, points):
    """(S,) bool: the light is on the outer side of each face's plane (n.l > 0) at those points."""
    return np.einsum("ij,ij->i", scene.face_normal[faces], _toward_light(light, points)) > 0


def _edge_face_third_vertex(scene):
    """(edge, face) incidence -> a vertex of face next to the edge (third vertex of a triangle on it),
    as flat arrays parallel to scene.edge_faces (-1 where no triangle carries the edge)."""
    T = np.asarray(scene.triangles, np.int64).reshape(-1, 3)
    n, F = len(scene.vertices), max(scene.n_faces, 1)
    tf = np.asarray(scene.tri_face, np.int64)
    u = np.concatenate([T[:, 0], T[:, 1], T[:, 2]])
    v = np.concatenate([T[:, 1], T[:, 2], T[:, 0]])
    w = np.concatenate([T[:, 2], T[:, 0], T[:, 1]])
    f = np.concatenate([tf, tf, tf])
    key = (np.minimum(u, v) * n + np.maximum(u, v)) * F + f
    order = np.argsort(key, kind="stable")
    key, w = key[order], w[order]
    E = np.asarray(scene.edges, np.int64)
    cnt = np.diff(scene.edge_face_start)
    e_of = np.repeat(np.arange(len(E)), cnt)
    q = (E[e_of, 0] * n + E[e_of, 1]) * F + np.asarray(scene.edge_faces, np.int64)
    pos = np.minimum(np.searchsorted(key, q), max(len(key) - 1, 0))
    ok = key[pos] == q if len(key) else np.zeros(len(q), bool)
    return np.where(ok, w[pos] if len(key) else -1, -1), e_of


def shadow_casting_edges(scene, light):
    """Appel's step 1: edges that are contour lines seen from the light (all their faces on one side
    of the plane through the edge and the light; a sheet's or open shell's border). Returns (edge ids,
    (K,2) the first two faces of each, -1 for none)."""
    third, e_of = _edge_face_third_vertex(scene)
    E = np.asarray(scene.edges, np.int64)
    A, B = scene.vertices[E[e_of, 0]], scene.vertices[E[e_of, 1]]
    C = scene.vertices[np.maximum(third, 0)]
    side = np.sign(np.einsum("ij,ij->i", np.cross(B - A, _toward_light(light, A)), C - A))
    side[third < 0] = 0
    pos = np.zeros(len(E), int)
    neg = np.zeros(len(E), int)
    np.add.at(pos, e_of, side > 0)
    np.add.at(neg, e_of, side < 0)
    ids = np.nonzero((pos > 0) != (neg > 0))[0]
    fs = scene.edge_face_start[ids]
    cnt = scene.edge_face_start[ids + 1] - fs
    f0 = scene.edge_faces[fs]
    f1 = np.where(cnt >= 2, scene.edge_faces[np.minimum(fs + 1, len(scene.edge_faces) - 1)], -1)
    return ids, np.stack([f0, f1], axis=1).astype(np.int32)


def _project_on_plane(scene, light, faces, points):
    """Points moved along their light rays onto the planes of faces; (P (S,3), ok (S,))."""
    n, off = scene.face_normal[faces], scene.face_offset[faces]
    p = np.asarray(points, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        if light.is_point:
            L = np.asarray(light.position, float)
            den = np.einsum("ij,ij->i", n, p - L)
            t = (off - n @ L) / den
            out = L + t[:, None] * (p - L)
            ok = np.isfinite(t) & (t > 0)
        else:
            d = np.asarray(light.direction, float)
            den = n @ d
            s = (np.einsum("ij,ij->i", n, p) - off) / den
            out = p - s[:, None] * d
            ok = np.isfinite(s)
    return out, ok & np.all(np.isfinite(out), axis=1)


def _first_hit_beyond(rays, origins, dirs, exclude, eps, tries=4):
    """First surface hit along dirs from origins, skipping hits on the excluded faces (the caster's own)."""
    o = origins + eps[:, None] * dirs
    face = np.full(len(o), -1, np.int64)
    point = np.zeros_like(o)
    todo = np.arange(len(o))
    for _ in range(tries):
        if len(todo) == 0:
            break
        h = rays.first_hit(o[todo], dirs[todo])
        f = h.face.astype(np.int64)
        again = (f >= 0) & np.any(f[:, None] == exclude[todo], axis=1)
        done = ~again
        face[todo[done]] = f[done]
        point[todo[done]] = h.point[done]
        o[todo[again]] = h.point[again] + eps[todo[again], None] * dirs[todo[again]]
        todo = todo[again]
    return face, point


def shadow_outline_pieces(scene, camera, light, segment_length, threads=2):
    """For one light: dict xy (M,4) picture frame, model (M,6), receiver (M,), stats (as engine/shadows)."""
    rays = RayScene.for_scene(scene, threads)
    stats = {"casters": 0, "segments": 0, "pieces": 0, "dropped": 0}
    ids, cf = shadow_casting_edges(scene, light)
    stats["casters"] = int(len(ids))
    E = scene.edges[ids]
    A, B = scene.vertices[E[:, 0]], scene.vertices[E[:, 1]]
    # Step 3: subdivide every shadow-casting line into segments K1-K2 of at most the segment length.
    n = np.maximum(1, np.ceil(np.linalg.norm(B - A, axis=1) / segment_length).astype(np.int64))
    owner = np.repeat(np.arange(len(ids)), n)
    k = np.arange(len(owner)) - np.repeat(np.cumsum(n) - n, n)
    stats["segments"] = int(len(owner))
    # Coordinates' magnitude (relative offsets: a 1e-4 mm model and a 1e5 mm one alike).
    scale = max(scene.radius() + float(np.linalg.norm(scene.center())), 1e-300)
    out_xy, out_model, out_recv = [], [], []
    for c0 in range(0, len(owner), CHUNK):
        j, kk = owner[c0:c0 + CHUNK], k[c0:c0 + CHUNK]
        a, d = A[j], (B[j] - A[j]) / n[j][:, None]
        K1, K2 = a + kk[:, None] * d, a + (kk + 1)[:, None] * d
        KM = 0.5 * (K1 + K2)
        ex = cf[j]
        # Step 4: the light must reach KM (no surface between, the caster's own faces left out) ...
        if light.is_point:
            blocked = rays.occluded(KM, targets=np.asarray(light.position, float), exclude=ex, threads=threads)
            away = KM - np.asarray(light.position, float)
        else:
            blocked = rays.occluded(KM, directions=np.asarray(light.direction, float), exclude=ex, threads=threads)
            away = np.broadcast_to(-np.asarray(light.direction, float), KM.shape)
        length = np.linalg.norm(away, axis=1)
        m = ~blocked & (length > 1e-12 * scale)
        stats["dropped"] += int(blocked.sum())
        sel = np.nonzero(m)[0]
        dirs = away[sel] / length[sel, None]
        # ... then the next surface behind KM along the light ray receives its shadow (one shadow per point).
        recv, kms = _first_hit_beyond(rays, KM[sel], dirs, ex[sel], np.full(len(sel), 1e-9 * scale))
        hit = recv >= 0
        sel, recv, kms = sel[hit], recv[hit], kms[hit]
        # A receiver seen from its shadow side (from the light) shows no outline (a solid face's inside).
        two = scene.face_two_sided()[recv]
        lit_side = two | face_lit_side(scene, light, recv, kms)
        stats["dropped"] += int((~lit_side).sum())
        sel, recv, kms, two = sel[lit_side], recv[lit_side], kms[lit_side], two[lit_side]
        # Project K1 and K2 onto the receiving plane along the light rays.
        S1, ok1 = _project_on_plane(scene, light, recv, K1[sel])
        S2, ok2 = _project_on_plane(scene, light, recv, K2[sel])
        # Step 5: the eye must see that side of the receiver and KMS itself (an occlusion ray to the eye).
        from .shading import eye_vectors
        ev = eye_vectors(camera, kms)
        nr = scene.face_normal[recv]
        eye_side = np.einsum("ij,ij->i", nr, ev)
        light_side = np.einsum("ij,ij->i", nr, _toward_light(light, kms))
        seen = np.where(two, np.sign(eye_side) == np.sign(light_side), eye_side > 0) & (eye_side != 0)
        ok = ok1 & ok2 & seen
        if camera.is_perspective:
            ok &= (camera.distance - camera.to_view(kms)[:, 2]) > 0
        if ok.any():
            hidden = rays.hidden_from_eye(camera, kms[ok], np.stack([recv[ok], np.full(ok.sum(), -1)], axis=1).astype(np.int32),
                                          threads=threads)
            idx = np.nonzero(ok)[0]
            ok[idx[hidden]] = False
        stats["dropped"] += int((~ok).sum())
        out_model.append(np.concatenate([S1[ok], S2[ok]], axis=1))
        out_recv.append(recv[ok])
    model = np.concatenate(out_model) if out_model else np.zeros((0, 6))
    recv = np.concatenate(out_recv) if out_recv else np.zeros(0, np.int64)
    # Step 6: project K1S-K2S onto the picture plane (clipped to the frustum for a perspective eye).
    xy, model, recv = _to_picture(scene, camera, model, recv)
    stats["pieces"] = int(len(xy))
    return {"xy": xy, "model": model, "receiver": recv.astype(np.int32), "stats": stats}


def _to_picture(scene, camera, model, recv):
    if len(model) == 0:
        return np.zeros((0, 4)), np.zeros((0, 6)), recv
    if not camera.is_perspective:
        p = camera.project(model.reshape(-1, 3)).reshape(-1, 4)
        return p, model, recv
    from .nearclip import clip_segments_to_box, near_depth
    from .render import picture_range

    near = near_depth(scene, camera)
    if near is None:
        near = 0.0
    P, Q = model[:, :3], model[:, 3:]
    dP = camera.distance - camera.to_view(P)[:, 2] - near
    dQ = camera.distance - camera.to_view(Q)[:, 2] - near
    keep = (dP > 0) | (dQ > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = dP / (dP - dQ)
    cut = P + np.where(keep & np.isfinite(tau), tau, 0.0)[:, None] * (Q - P)
    P, Q = np.where((dP <= 0)[:, None], cut, P), np.where((dQ <= 0)[:, None], cut, Q)
    P, Q, recv = P[keep], Q[keep], recv[keep]
    xy = np.concatenate([camera.project(P), camera.project(Q)], axis=1)
    lo, hi = picture_range(scene, camera)
    s0, s1 = clip_segments_to_box(xy, lo, hi)
    k = (s1 > s0) & np.all(np.isfinite(xy), axis=1)
    d = xy[:, 2:] - xy[:, :2]
    xy = np.concatenate([xy[:, :2] + s0[:, None] * d, xy[:, :2] + s1[:, None] * d], axis=1)[k]
    return xy, np.concatenate([P, Q], axis=1)[k], recv[k]
