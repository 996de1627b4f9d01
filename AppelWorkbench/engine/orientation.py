"""Checks that solids are closed and consistently wound, so inverted normals are reported, not drawn wrong.

A face's spatial side (Appel's "seen from its spatial side") comes from its winding; a face wound
against its neighbours, or a whole body turned inside out, would silently flip which faces count
as hiding. The scene reports each such body in its warnings with what to change.
"""

import numpy as np

from .scene import EDGE_BOUNDARY, KIND_SOLID


def _half_edges(scene):
    a_list, b_list, f_list = [], [], []
    for f in range(scene.n_faces):
        if not np.any(scene.face_normal[f]):
            continue   # zero-area faces are reported on their own
        for loop in scene.face_loops(f):
            if len(loop) < 2:
                continue
            a_list.append(loop)
            b_list.append(np.roll(loop, -1))
            f_list.append(np.full(len(loop), f))
    if not a_list:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0, int)
    a, b, f = np.concatenate(a_list), np.concatenate(b_list), np.concatenate(f_list)
    keep = a != b
    return a[keep], b[keep], f[keep]


def orientation_warnings(scene):
    """One-line warnings for solids that are open, have faces wound against their neighbours, or
    have inward normals (negative volume)."""
    out = []
    solid = np.array([o.kind == KIND_SOLID for o in scene.objects], bool)
    if scene.n_faces == 0 or not np.any(solid):
        return out
    a, b, f = _half_edges(scene)
    n = len(scene.vertices) + 1
    key = np.minimum(a, b).astype(np.int64) * n + np.maximum(a, b)
    fwd = a < b
    obj = scene.face_object[f]
    order = np.lexsort((f, obj, key))
    key, fwd, f, obj = key[order], fwd[order], f[order], obj[order]
    # Pairs of half-edges on one edge within one object: a consistent shell runs them opposite ways.
    eq = (key[1:] == key[:-1]) & (obj[1:] == obj[:-1])
    # Only manifold edges (exactly two half-edges in the object) say how a neighbour is wound.
    pair = eq & solid[obj[1:]]
    pair[1:] &= ~eq[:-1]
    pair[:-1] &= ~eq[1:]
    i = np.nonzero(pair)[0]
    bad = fwd[i] == fwd[i + 1]
    shared = np.bincount(np.concatenate([f[i], f[i + 1]]), minlength=scene.n_faces)
    wrong = np.bincount(np.concatenate([f[i][bad], f[i + 1][bad]]), minlength=scene.n_faces)
    flipped = np.nonzero((shared > 0) & (2 * wrong > shared))[0]
    for fa in flipped[:5]:
        name = scene.objects[int(scene.face_object[fa])].name
        out.append(f"face {int(fa)} of solid {name!r} is wound against its neighbours (inverted normal); "
                   f"reverse that face's loop")
    if len(flipped) > 5:
        out.append(f"{len(flipped) - 5} more faces are wound against their neighbours")
    seen = {}
    for fa in range(scene.n_faces):
        loops = scene.face_loops(fa)
        sig = (int(scene.face_object[fa]), tuple(sorted(int(v) for v in loops[0]))) if len(loops[0]) > 2 else None
        if sig is not None and sig in seen:
            out.append(f"face {fa} duplicates face {seen[sig]} (same vertices); remove one of them")
        elif sig is not None:
            seen[sig] = fa
    for k, o in enumerate(scene.objects):
        if o.kind != KIND_SOLID:
            continue
        faces_k = scene.face_object == k
        e_faces = scene.edge_faces[scene.edge_face_start[:-1]] if scene.n_edges else np.zeros(0, int)
        real = np.any(scene.face_normal != 0, axis=1)
        open_edges = int(np.sum((scene.edge_class == EDGE_BOUNDARY) & faces_k[e_faces] & real[e_faces])) \
            if scene.n_edges else 0
        if open_edges:
            out.append(f"solid {o.name!r} is an open shell ({open_edges} boundary edges); close it or make it a sheet")
            continue
        if len(flipped) and np.any(faces_k[flipped]):
            continue
        if np.any(faces_k) and scene.signed_volume(k) < 0:
            out.append(f"solid {o.name!r} has inward normals (negative volume); reverse all its faces")
    return out
