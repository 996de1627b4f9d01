"""Meshes of cylinders built the way a mesher builds them (each rim sampled on its own), shared by
tests/engine/test_prismwalls.py and bench/bench_walls.py."""

import numpy as np

from AppelWorkbench.engine.scene import KIND_SOLID, Scene, SceneObject


class Mesh:
    """Vertices and per-face triangles, built face by face with shared vertices by exact position."""

    def __init__(self):
        self.index, self.coords, self.faces = {}, [], []

    def vid(self, p):
        key = tuple(float(c) for c in p)
        if key not in self.index:
            self.index[key] = len(self.coords)
            self.coords.append(key)
        return self.index[key]

    def face(self, tris):
        self.faces.append(np.asarray(tris, np.int64).reshape(-1, 3))
        return len(self.faces) - 1

    @property
    def verts(self):
        return np.asarray(self.coords, np.float64)


def arc(c, r, z, a0, a1, n, axis=2, phase=0.0):
    """n segments of a circle arc a0 -> a1 at level z across the axis (inner points shifted by phase of
    a segment, as a mesher sampling this rim on its own might)."""
    t = np.linspace(a0, a1, n + 1)
    t[1:-1] += phase * (a1 - a0) / n
    pts = np.zeros((n + 1, 3))
    other = [i for i in range(3) if i != axis]
    pts[:, other[0]] = c[0] + r * np.cos(t)
    pts[:, other[1]] = c[1] + r * np.sin(t)
    pts[:, axis] = z
    return pts, t


def strip(m, top, ttop, bot, tbot, outward=True):
    """Triangles of a wall strip between two rims (vertex ids and angles), merging by angle."""
    tris, i, j = [], 0, 0
    while i < len(top) - 1 or j < len(bot) - 1:
        if j == len(bot) - 1 or (i < len(top) - 1 and ttop[i + 1] <= tbot[j + 1]):
            tri = (top[i], bot[j], top[i + 1])
            i += 1
        else:
            tri = (top[i], bot[j], bot[j + 1])
            j += 1
        tris.append(tri if outward else tri[::-1])
    return tris


def cylinder(m, c=(0.0, 0.0), r=5.0, z0=0.0, z1=10.0, n_top=(13, 14), n_bot=(14, 13), phase=(0.5, 0.0),
             axis=2, cuts=(0.0, np.pi), caps=True):
    """A closed cylinder (two half walls meeting at the cut angles, caps fanned from their centres):
    the face ids of its walls. Each half wall's top rim has n_top[h] segments, its bottom n_bot[h]."""
    walls, rims = [], {z0: [], z1: []}
    other = [i for i in range(3) if i != axis]
    for h, (a0, a1) in enumerate([(cuts[0], cuts[1]), (cuts[1], cuts[0] + 2 * np.pi)]):
        tp, tt = arc(c, r, z1, a0, a1, n_top[h], axis, phase[0])
        bp, tb = arc(c, r, z0, a0, a1, n_bot[h], axis, phase[1])
        if h == 0:
            first = tp[0], bp[0]
        else:                                   # the full turn ends exactly where it began
            tp[-1], bp[-1] = first
        top, bot = [m.vid(p) for p in tp], [m.vid(p) for p in bp]
        rims[z1] += top[:-1]
        rims[z0] += bot[:-1]
        walls.append(m.face(strip(m, top, tt, bot, tb, outward=axis != 1)))
    if caps:
        for z, up in ((z1, True), (z0, False)):
            cen = np.zeros(3)
            cen[other] = c
            cen[axis] = z
            ci = m.vid(cen)
            ring = rims[z]
            tris = [(ci, ring[i], ring[(i + 1) % len(ring)]) for i in range(len(ring))]
            if up == (axis == 1):
                tris = [t[::-1] for t in tris]
            m.face(tris)
    return walls


def scene_of(verts, face_tris):
    """A one-solid scene of the mesh: every triangle its own face, its B-rep face as the patch."""
    faces = [[list(t)] for tris in face_tris for t in tris.tolist()]
    patch = [g for g, tris in enumerate(face_tris) for _ in range(len(tris))]
    return Scene.from_polygons(verts, faces, face_patch=patch, objects=[SceneObject("C", KIND_SOLID)])
