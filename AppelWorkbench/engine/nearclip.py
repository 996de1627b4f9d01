"""Hidden lines for a perspective eye with geometry at or behind it: the scene clipped to the view frustum.

Appel's eye rays only go forward, so what lies behind the eye is not in the picture. The core's QI
works in the projective screen space of the eye, where a point at or behind the eye has no image;
here the triangles and material lines are clipped (numpy) to the half-spaces in front of a near plane
and inside a frustum a little wider than the picture, then handed to the same core. Each triangle is
cut into 0-2 triangles, each edge at the planes; cut points are welded per (vertex, vertex) pair so
neighbouring triangles still share them, and every piece maps back to its scene edge and face.
A solid the near plane cuts is open afterwards: the eye sees its inside, so its faces hide from both
sides (two-sided); the cut borders are not drawn but bound the faces, so they are contour lines.
Output lines are clipped to the picture (engine/render.picture_range).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError

NEAR_FRACTION = 1e-5    # near plane: this fraction of the farthest vertex depth in front of the eye
FIELD_OF_VIEW_DEG = 90.0  # picture of an eye among the geometry: what lies within this angle (square)
FRUSTUM_MARGIN = 0.25   # triangles and lines are clipped to the picture widened by this share per side
DEPTH_TOLERANCE = 1e-7  # default depth tolerance, relative to the model's diagonal (as the core's)


def _depths(scene, camera, points=None):
    """Distance in front of the eye along the view axis (negative behind it)."""
    v = camera.to_view(scene.vertices if points is None else points)
    return camera.distance - v[:, 2]


def near_depth(scene, camera):
    """The near-plane depth when the perspective eye has used vertices at or behind it, where the
    core cannot project them (else None: the core sees the scene whole, as before).
    InputError when every vertex is at or behind the eye (nothing to see)."""
    if not camera.is_perspective or len(scene.triangles) == 0:
        return None
    used = np.unique(scene.triangles)
    dep = _depths(scene, camera)[used]
    dmax = float(dep.max())
    if not dmax > 0:
        raise InputError("every vertex is at or behind the eye; move --eye so the model is in front of it")
    return NEAR_FRACTION * dmax if float(dep.min()) <= 0 else None


def needs_clip(scene, camera):
    return near_depth(scene, camera) is not None


@dataclass
class ClippedMesh:
    """The clipped scene in the arrays the core takes, with provenance: edge_orig (E',) scene edge of
    each clipped edge, edge_u (E',2) the parameters of its ends along that scene edge (model space)."""

    vertices: np.ndarray
    triangles: np.ndarray
    tri_face: np.ndarray
    two_sided: np.ndarray
    edges: np.ndarray
    edge_orig: np.ndarray
    edge_u: np.ndarray
    cut_objects: np.ndarray


def frustum_planes(camera, near, pic_min, pic_max, margin=FRUSTUM_MARGIN):
    """(P,4) half-spaces a*vx + b*vy + c*vz + e >= 0 in view coordinates: in front of the near plane
    and inside the picture widened by margin (planes through the eye)."""
    d = camera.distance
    size = float(max(np.max(pic_max - pic_min), 1e-300))
    x0, y0 = pic_min - margin * size
    x1, y1 = pic_max + margin * size
    return np.array([
        [0.0, 0.0, -1.0, d - near],          # depth d - vz >= near
        [-d, 0.0, -x1, x1 * d],              # picture x <= x1
        [d, 0.0, x0, -x0 * d],               # picture x >= x0
        [0.0, -d, -y1, y1 * d],              # picture y <= y1
        [0.0, d, y0, -y0 * d],               # picture y >= y0
    ])


def _clip_one(V, T, tf, E, Eu, s):
    """Clip triangles T and edges E over vertices V to s >= 0 (s per vertex). Cut points are welded by
    vertex pair; a vertex exactly on the plane is its own cut point."""
    n = len(V)
    pairs = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]], E]) if len(T) or len(E) else np.zeros((0, 2), int)
    a, b = pairs.min(axis=1), pairs.max(axis=1)
    cross = ((s[a] > 0) & (s[b] < 0)) | ((s[a] < 0) & (s[b] > 0))
    keys = np.unique(a[cross].astype(np.int64) * n + b[cross])
    ka, kb = keys // n, keys % n
    t = s[ka] / (s[ka] - s[kb])
    V2 = np.concatenate([V, V[ka] + t[:, None] * (V[kb] - V[ka])])

    def cut(i, j):
        """Vertex where i (inside) - j (outside) meets the plane."""
        k = np.minimum(i, j).astype(np.int64) * n + np.maximum(i, j)
        pos = np.minimum(np.searchsorted(keys, k), max(len(keys) - 1, 0))
        return np.where(s[i] == 0, i, n + pos)

    inside = s >= 0
    tin = inside[T] if len(T) else np.zeros((0, 3), bool)
    k = tin.sum(axis=1)
    out_t, out_f = [T[k == 3]], [tf[k == 3]]
    rows = np.nonzero(k == 1)[0]
    if len(rows):
        r = np.argmax(tin[rows], axis=1)
        R = T[rows[:, None], (r[:, None] + np.arange(3)) % 3]
        out_t.append(np.stack([R[:, 0], cut(R[:, 0], R[:, 1]), cut(R[:, 0], R[:, 2])], axis=1))
        out_f.append(tf[rows])
    rows = np.nonzero(k == 2)[0]
    if len(rows):
        r = np.argmin(tin[rows], axis=1)
        R = T[rows[:, None], (r[:, None] + np.arange(3)) % 3]
        c1, c2 = cut(R[:, 1], R[:, 0]), cut(R[:, 2], R[:, 0])
        out_t += [np.stack([R[:, 1], R[:, 2], c2], axis=1), np.stack([R[:, 1], c2, c1], axis=1)]
        out_f += [tf[rows], tf[rows]]
    T2, tf2 = np.concatenate(out_t), np.concatenate(out_f)
    ok = (T2[:, 0] != T2[:, 1]) & (T2[:, 1] != T2[:, 2]) & (T2[:, 0] != T2[:, 2])
    T2, tf2 = T2[ok], tf2[ok]
    # Edges: keep the inside part, its ends' parameters along the scene edge carried along.
    i0, i1 = inside[E[:, 0]], inside[E[:, 1]]
    keep = i0 | i1
    E2, Eu2 = E.copy(), Eu.copy()
    for end, other in ((1, 0), (0, 1)):
        m = keep & ~inside[E[:, end]]
        if m.any():
            p, q = E[m, other], E[m, end]
            tau = s[p] / (s[p] - s[q])
            E2[m, end] = cut(p, q)
            Eu2[m, end] = Eu[m, other] + tau * (Eu[m, end] - Eu[m, other])
    keep &= E2[:, 0] != E2[:, 1]
    return V2, T2, tf2, E2[keep], Eu2[keep], np.nonzero(keep)[0]


def field_of_view_range(scene, camera, near):
    """Picture range (lo, hi) for an eye with geometry at or behind it. The projected vertices alone
    do not bound the picture then: a face crossing the eye plane projects without bound, and a vertex
    just in front of the eye far outside. The range is that of the scene clipped to the near plane and
    a square field of view of FIELD_OF_VIEW_DEG (a wide-angle lens) about the view axis."""
    half = camera.distance * np.tan(np.radians(FIELD_OF_VIEW_DEG / 2))
    cm = clip_scene(scene, camera, near, np.array([-half, -half]), np.array([half, half]), margin=0.0)
    if len(cm.triangles) == 0:
        raise InputError(f"nothing of the model lies within the eye's {FIELD_OF_VIEW_DEG:g} degree field of view; "
                         "turn the view toward the model")
    p = camera.project(cm.vertices[np.unique(cm.triangles)])
    p = np.clip(p, -half, half)   # cut points on the field's planes, rounding aside
    return p.min(axis=0), p.max(axis=0)


def clip_scene(scene, camera, near, pic_min, pic_max, margin=FRUSTUM_MARGIN):
    """ClippedMesh of the scene's triangles and edges inside the frustum (frustum_planes)."""
    V = np.asarray(scene.vertices, float)
    T = np.asarray(scene.triangles, np.int64).reshape(-1, 3)
    tf = np.asarray(scene.tri_face, np.int64)
    E = np.asarray(scene.edges, np.int64).reshape(-1, 2)
    Eu = np.tile([0.0, 1.0], (len(E), 1))
    orig = np.arange(len(E))
    # Objects the near plane cuts are open to the eye afterwards.
    behind = _depths(scene, camera) < near
    cut_obj = np.zeros(len(scene.objects) or 1, bool)
    tri_cut = behind[T].any(axis=1) if len(T) else np.zeros(0, bool)
    cut_obj[np.asarray(scene.face_object)[tf[tri_cut]]] = True
    for plane in frustum_planes(camera, near, pic_min, pic_max, margin):
        s = camera.to_view(V) @ plane[:3] + plane[3]
        V, T, tf, E, Eu, k = _clip_one(V, T, tf, E, Eu, s)
        orig = orig[k]
    # Compact: only vertices the triangles or edges use (the core groups vertices by screen position).
    used = np.unique(np.concatenate([T.ravel(), E.ravel()]))
    remap = np.full(len(V), -1, np.int64)
    remap[used] = np.arange(len(used))
    two = np.asarray(scene.face_two_sided(), bool) | cut_obj[np.asarray(scene.face_object)]
    return ClippedMesh(V[used], remap[T].reshape(-1, 3), tf, two, remap[E].reshape(-1, 2), orig, Eu, cut_obj)


def clip_segments_to_box(xy, lo, hi):
    """Liang-Barsky: (s0, s1) parameters of each segment (M,4) inside the box [lo, hi]; s0 >= s1 = outside."""
    p0, d = xy[:, :2], xy[:, 2:] - xy[:, :2]
    s0, s1 = np.zeros(len(xy)), np.ones(len(xy))
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(2):
            for bound, sign in ((lo[k], -1.0), (hi[k], 1.0)):
                num = sign * (bound - p0[:, k])   # distance to the bound, inside >= 0
                den = sign * d[:, k]
                par = den == 0
                out = par & (num < 0)
                s1 = np.where(out, -1.0, s1)
                r = num / np.where(par, 1.0, den)
                s1 = np.where(~par & (den > 0), np.minimum(s1, r), s1)
                s0 = np.where(~par & (den < 0), np.maximum(s0, r), s0)
    return s0, s1


def hidden_line_pieces(scene, camera, near, modes, check_every, tolerance):
    """visibility.hidden_line_pieces for a clipped view: the same dict. t is the parameter along the
    scene edge in model space (the projection of an edge through the eye plane does not exist)."""
    from .core import core, f64, i32
    from .render import picture_range
    from .visibility import frame_arrays, raise_for_status

    pic_min, pic_max = picture_range(scene, camera)
    cm = clip_scene(scene, camera, near, pic_min, pic_max)
    efs = np.asarray(scene.edge_face_start, np.int64)
    cnt = np.diff(efs)[cm.edge_orig]
    start = np.concatenate([[0], np.cumsum(cnt)])
    idx = np.repeat(efs[cm.edge_orig] - start[:-1], cnt) + np.arange(start[-1])
    frame, dist = frame_arrays(camera)
    if tolerance < 0:
        tolerance = DEPTH_TOLERANCE * 2.0 * scene.radius()
    if len(cm.triangles) == 0 or len(cm.edges) == 0:
        edge, t, qi, xy = (np.zeros(0, np.int32), np.zeros((0, 2)), np.zeros(0, np.int32), np.zeros((0, 4)))
        contour, stats = np.zeros(len(cm.edges), np.uint8), {}
    else:
        edge, t, qi, xy, contour, stats, status = core("hidden_lines").hidden_lines(
            f64(cm.vertices, 3), i32(cm.triangles, 3), i32(cm.tri_face), f64(scene.face_normal, 3),
            np.ascontiguousarray(cm.two_sided, dtype=np.uint8), i32(cm.edges, 2),
            np.ascontiguousarray(start, dtype=np.int64), i32(np.asarray(scene.edge_faces)[idx]),
            np.ascontiguousarray(np.asarray(modes)[cm.edge_orig], dtype=np.uint8), frame, dist,
            int(check_every), float(tolerance))
        raise_for_status(status)
        stats = dict(stats)
    # Clip to the picture; screen parameters along the clipped edge -> model parameters along the scene edge.
    xy = np.asarray(xy, float).reshape(-1, 4)
    s0, s1 = clip_segments_to_box(xy, pic_min, pic_max)
    keep = s1 > s0
    xy, s0, s1 = xy[keep], s0[keep], s1[keep]
    edge, qi, t = np.asarray(edge)[keep], np.asarray(qi)[keep], np.asarray(t, float).reshape(-1, 2)[keep]
    d = xy[:, 2:] - xy[:, :2]
    xy = np.concatenate([xy[:, :2] + s0[:, None] * d, xy[:, :2] + s1[:, None] * d], axis=1)
    ts = np.stack([t[:, 0] + s0 * (t[:, 1] - t[:, 0]), t[:, 0] + s1 * (t[:, 1] - t[:, 0])], axis=1)
    dep = _depths(None, camera, cm.vertices) if len(cm.vertices) else np.zeros(0)
    da, db = dep[cm.edges[edge, 0]][:, None], dep[cm.edges[edge, 1]][:, None]
    lam = ts * da / ((1 - ts) * db + ts * da)
    ua, ub = cm.edge_u[edge, 0][:, None], cm.edge_u[edge, 1][:, None]
    is_contour = np.zeros(scene.n_edges, bool)
    np.logical_or.at(is_contour, cm.edge_orig, np.asarray(contour).astype(bool))
    stats.update({"near_clipped": 1, "clipped_triangles": int(len(cm.triangles)), "clipped_edges": int(len(cm.edges)),
                  "opened_objects": int(cm.cut_objects.sum())})
    return {"edge": cm.edge_orig[edge].astype(np.int32), "t": ua + lam * (ub - ua), "qi": qi.astype(np.int32),
            "xy": xy, "edge_is_contour": is_contour, "stats": stats}
