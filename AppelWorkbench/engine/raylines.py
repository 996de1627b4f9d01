"""Visible material lines from eye rays: each drawn edge sampled finely, the parts whose samples see the eye kept.

This is the point-by-point way to the outline (one ray per sample, as the paper's step 4 toward the
eye); the exact hidden-line pass is the QI method's (engine/visibility.py), used when it is present.
"""

import numpy as np

from .wireframe import edge_segments


def front_facing_edges(scene, camera, edge_ids):
    """Edges with at least one adjacent face turned to the eye (exact for one convex solid)."""
    keep = []
    o, x, y, z = camera.frame()
    for e in edge_ids:
        faces = scene.faces_of_edge(e)
        mid = scene.vertices[scene.edges[e]].mean(axis=0)
        to_eye = z if camera.distance is None else camera.eye - mid
        n = scene.face_normal[faces]
        if np.any(n @ to_eye > 0) or np.any(scene.face_two_sided()[faces]):
            keep.append(e)
    return np.asarray(keep, dtype=np.int64)


def visible_edge_segments(scene, camera, rays, edge_ids, sample_step, hidden=False):
    """(segments (M,4) in the picture frame, edge id (M,)) of the visible parts of the edges
    (with hidden=True: of the hidden parts instead).

    Each edge is cut into pieces no longer than sample_step on the picture plane; the midpoint of each
    piece casts a ray to the eye, excluding the edge's own faces; runs of visible pieces are drawn.
    """
    edge_ids = np.asarray(edge_ids, dtype=np.int64)
    if len(edge_ids) == 0:
        return np.zeros((0, 4)), np.zeros(0, np.int64)
    a3 = scene.vertices[scene.edges[edge_ids, 0]]
    b3 = scene.vertices[scene.edges[edge_ids, 1]]
    seg2, kept = edge_segments(scene, camera, edge_ids)
    ok = np.isin(edge_ids, kept)
    a3, b3 = a3[ok], b3[ok]
    edge_ids = edge_ids[ok]
    length2 = np.hypot(seg2[:, 2] - seg2[:, 0], seg2[:, 3] - seg2[:, 1])
    pieces = np.maximum(1, np.ceil(length2 / sample_step).astype(np.int64))
    owner = np.repeat(np.arange(len(edge_ids)), pieces)
    start = np.concatenate([[0], np.cumsum(pieces)[:-1]])
    k = np.arange(len(owner)) - start[owner]
    n = pieces[owner]
    # Sample at piece midpoints, never at the vertices (where other faces touch the edge).
    s = (k + 0.5) / n
    pts = a3[owner] + (b3[owner] - a3[owner]) * s[:, None]
    fs = scene.edge_face_start[edge_ids]
    count = scene.edge_face_start[edge_ids + 1] - fs
    f0 = scene.edge_faces[fs]
    f1 = np.where(count >= 2, scene.edge_faces[np.minimum(fs + 1, len(scene.edge_faces) - 1)], -1)
    ex = np.stack([f0, f1], axis=1).astype(np.int32)[owner]
    blocked = rays.hidden_from_eye(camera, pts, ex)
    out, ids = [], []
    vis = blocked if hidden else ~blocked
    for j in range(len(edge_ids)):
        m = vis[start[j]:start[j] + pieces[j]]
        if not m.any():
            continue
        nj = len(m)
        # Runs of visible pieces: [first, last] piece indices -> parameters of the piece ends.
        d = np.diff(np.concatenate([[False], m, [False]]).astype(np.int8))
        run_start = np.nonzero(d == 1)[0]
        run_end = np.nonzero(d == -1)[0]
        t = np.stack([run_start / nj, run_end / nj], axis=1).reshape(-1)
        ends = camera.project(a3[j] + (b3[j] - a3[j]) * t[:, None]).reshape(-1, 4)
        out.extend(ends)
        ids.extend([edge_ids[j]] * len(ends))
    if not out:
        return np.zeros((0, 4)), np.zeros(0, np.int64)
    return np.asarray(out), np.asarray(ids, dtype=np.int64)
