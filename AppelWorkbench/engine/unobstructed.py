"""Cheap proofs, before any ray is cast, that nothing can hide anything from a viewpoint (eye or light).

A viewpoint is the eye (hidden lines) or a light (shadows). A surface point facing the viewpoint can be
hidden from it only by a surface of its own object (never, if the object is a convex solid or a flat
sheet) or by another object (never, if the objects' outlines as seen from the viewpoint are disjoint).
These are the planner's facts (docs/effects.md). Every yes is exact or holds with a margin far above
rounding; when in doubt the answer is "may be hidden", so a skip is never unsafe.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .core import orient3d
from .scene import KIND_SHEET, KIND_SOLID, Scene

# A face is "grazed" by a viewpoint when the viewpoint lies this close (relative to the scene size)
# to the face's plane; the facing test of the shading methods may then fall either way, so no proof.
GRAZE_REL = 1e-9
# Convexity up to rounding: violations within this fraction of the object's size, and then lights and
# eyes must stay GRAZE_ROUNDED (radians) off every face plane, far above the folds rounding can make.
ROUNDING_REL = 1e-12
REFLEX_REL = 1e-9
GRAZE_ROUNDED = 1e-7
# Separation margin between outlines seen from a viewpoint, relative to the outline extents.
SEPARATION_REL = 1e-9
# Work budget of the exact convexity test (predicate evaluations per object).
CONVEXITY_BUDGET = 2e7
_CHUNK = 200_000


@dataclass(frozen=True)
class Viewpoint:
    """Either a point (perspective eye, point light) or a direction toward it (orthographic, distant)."""

    point: tuple | None = None
    direction: tuple | None = None

    @staticmethod
    def of_camera(camera):
        if camera.is_perspective:
            return Viewpoint(point=tuple(camera.eye))
        return Viewpoint(direction=tuple(camera.view_dir))

    @staticmethod
    def of_light(light):
        if light.is_point:
            return Viewpoint(point=tuple(light.position))
        return Viewpoint(direction=tuple(light.direction))

    def same_as(self, other, scale):
        """True when both viewpoints coincide within GRAZE_REL of the scene size (the Wylie et al. case)."""
        if (self.point is None) != (other.point is None):
            return False
        if self.point is not None:
            return float(np.linalg.norm(np.subtract(self.point, other.point))) <= GRAZE_REL * scale
        return float(np.linalg.norm(np.subtract(self.direction, other.direction))) <= GRAZE_REL


def object_faces(scene: Scene, obj: int):
    return np.nonzero(scene.face_object == obj)[0]


def object_vertices(scene: Scene, obj: int):
    faces = object_faces(scene, obj)
    tris = scene.triangles[np.isin(scene.tri_face, faces)]
    return np.unique(tris) if len(tris) else np.zeros(0, int)


def _oriented_triangles(scene: Scene, faces):
    """Triangles of the given faces, wound counter-clockwise seen from the face normal's side."""
    sel = np.isin(scene.tri_face, faces)
    t = scene.triangles[sel].astype(np.int64)
    tf = scene.tri_face[sel]
    v = scene.vertices
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    flip = np.einsum("ij,ij->i", n, scene.face_normal[tf]) < 0
    t[flip] = t[flip][:, [0, 2, 1]]
    return t, tf


def closed_objects(scene: Scene):
    """(objects,) bool: every edge of the object's faces has exactly two faces, both of this object."""
    n_obj = len(scene.objects)
    ok = np.ones(n_obj, bool)
    counts = np.diff(scene.edge_face_start)
    if len(counts) == 0:
        return ok
    obj_of = scene.face_object[scene.edge_faces]
    edge_of = np.repeat(np.arange(len(counts)), counts)
    two = counts == 2
    first = scene.edge_face_start[:-1]
    mixed = np.zeros(len(counts), bool)
    mixed[two] = obj_of[first[two]] != obj_of[first[two] + 1]
    bad_edge = ~two | mixed
    ok[np.unique(obj_of[bad_edge[edge_of]])] = False
    return ok


def _certain_orient_signs(v, tris, verts):
    """(signs (k,V) int8, certain (k,V) bool, dist (k,V)): orient3d(a, b, c, p) signs from floats,
    certain where the float value exceeds a generous rounding bound (32 eps |b-a||c-a|(|a|+|p|)); the
    others go to the exact predicates. dist: float distances of the vertices from the planes."""
    a, b, c = v[tris[:, 0]], v[tris[:, 1]], v[tris[:, 2]]
    n = np.cross(b - a, c - a)
    p = v[verts]
    det = np.einsum("ij,ij->i", n, a)[:, None] - n @ p.T          # N.(a - p): Shewchuk's orient3d sign
    ab_ac = np.linalg.norm(b - a, axis=1) * np.linalg.norm(c - a, axis=1)
    bound = 32 * np.finfo(float).eps * ab_ac[:, None] * (np.linalg.norm(a, axis=1)[:, None]
                                                         + np.linalg.norm(p, axis=1)[None, :])
    certain = np.abs(det) > bound
    dist = det / np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
    return np.sign(det).astype(np.int8), certain, dist


def reflex_objects(scene: Scene):
    """Objects with an edge that is clearly reflex: the centroid of one adjacent face lies in front of
    the other face's plane by more than REFLEX_REL of the scene size (far beyond rounding), so some
    vertex does too and the object is not convex. O(edges), the cheap first test."""
    counts = np.diff(scene.edge_face_start)
    two = np.nonzero(counts == 2)[0]
    if len(two) == 0 or scene.n_faces == 0:
        return set()
    f0 = scene.edge_faces[scene.edge_face_start[two]]
    f1 = scene.edge_faces[scene.edge_face_start[two] + 1]
    same = scene.face_object[f0] == scene.face_object[f1]
    f0, f1 = f0[same], f1[same]
    outer_start = scene.loop_start[scene.face_loop_start[:-1]]
    outer_end = scene.loop_start[scene.face_loop_start[:-1] + 1]
    sums = np.add.reduceat(scene.vertices[scene.loop_verts], outer_start, axis=0) if len(outer_start) else None
    cen = sums / np.maximum(outer_end - outer_start, 1)[:, None]
    tol = REFLEX_REL * max(2 * scene.radius(), 1e-300)
    n, off = scene.face_normal, scene.face_offset
    d01 = np.einsum("ij,ij->i", n[f0], cen[f1]) - off[f0]
    d10 = np.einsum("ij,ij->i", n[f1], cen[f0]) - off[f1]
    bad = (d01 > tol) | (d10 > tol)
    return set(np.unique(scene.face_object[f0[bad]]).tolist())


def object_label(scene: Scene, obj: int):
    """The object's name, with its index when several objects share the name."""
    name = scene.objects[obj].name
    if sum(1 for o in scene.objects if o.name == name) > 1:
        return f"{name}#{obj}"
    return name


def self_hiding_free(scene: Scene, obj: int, closed=None, reflex=None):
    """(level, why): level "exact" when no point of the object can be hidden by the object itself from
    a viewpoint it faces, by exact predicates: a closed convex solid (every vertex on or behind every
    face's plane, each face exactly planar) or an exactly flat sheet; "rounding" when that holds up to
    ROUNDING_REL of the object's size (the float coordinates of a convex solid, e.g. a meshed sphere,
    fold by rounding); None when the object may hide itself."""
    o = scene.objects[obj]
    label = object_label(scene, obj)
    faces = object_faces(scene, obj)
    if len(faces) == 0:
        return "exact", "empty object"
    verts = object_vertices(scene, obj)
    tris, tri_face = _oriented_triangles(scene, faces)
    sheet = o.kind == KIND_SHEET
    if sheet:
        tris, tri_face = tris[:1], tri_face[:1]
        what = "flat sheet"
    elif o.kind != KIND_SOLID or not (closed_objects(scene)[obj] if closed is None else closed):
        return None, f"{label} is not a closed solid"
    else:
        what = "convex solid"
        if obj in (reflex_objects(scene) if reflex is None else reflex):
            return None, f"{label} is not convex (it has a reflex edge)"
    if len(tris) * len(verts) > CONVEXITY_BUDGET:
        return None, f"{label} is too large to prove convex cheaply"
    v = scene.vertices
    size = float(np.ptp(v[verts], axis=0).max()) or 1.0
    tol = ROUNDING_REL * size
    pos = np.full(len(v), -1)
    pos[verts] = np.arange(len(verts))
    # Each face's vertices are one contiguous run of loop_verts.
    v_start = scene.loop_start[scene.face_loop_start[:-1]]
    v_end = scene.loop_start[scene.face_loop_start[1:]]
    level = "exact"
    step = max(1, _CHUNK // max(len(verts), 1))
    unsure_rows = []
    for s0 in range(0, len(tris), step):
        t, tf = tris[s0:s0 + step], tri_face[s0:s0 + step]
        k = len(t)
        sign, certain, dist = _certain_orient_signs(v, t, verts)
        on_face = np.zeros((k, len(verts)), bool)
        if not sheet:
            lens = (v_end[tf] - v_start[tf]).astype(np.int64)
            rows = np.repeat(np.arange(k), lens)
            idx = np.repeat(v_start[tf] - np.concatenate([[0], np.cumsum(lens)[:-1]]), lens) + np.arange(lens.sum())
            on_face[rows, pos[scene.loop_verts[idx]]] = True
        # Exactly planar faces, no vertex in front of any face plane (orient3d < 0 = in front);
        # a sheet: every vertex on the plane of its first triangle. First the float-certain signs.
        bad = (sign != 0) if sheet else ((on_face & (sign != 0)) | (~on_face & (sign < 0)))
        bad &= certain
        if np.any(bad):
            if np.any(np.abs(dist[bad]) > tol):
                return None, f"{label} is not a {what}"
            level = "rounding"
        # A triangle's own corners are on its plane: no predicate needed (an exact zero is the slow case).
        own = (verts[None, :] == t[:, 0:1]) | (verts[None, :] == t[:, 1:2]) | (verts[None, :] == t[:, 2:3])
        ti, vi = np.nonzero(~certain & ~own)
        unsure_rows.append((s0 + ti, vi, on_face[ti, vi], dist[ti, vi]))
    # Then the exact predicates where the floats could not decide.
    if unsure_rows:
        ti, vi, onf, dist = (np.concatenate(x) for x in zip(*unsure_rows))
        if len(ti):
            sign = np.asarray(orient3d(v[tris[ti, 0]], v[tris[ti, 1]], v[tris[ti, 2]], v[verts[vi]]), np.int8)
            bad = (sign != 0) if sheet else ((onf & (sign != 0)) | (~onf & (sign < 0)))
            if np.any(bad):
                if np.any(np.abs(dist[bad]) > tol):
                    return None, f"{label} is not a {what}"
                level = "rounding"
    if level == "exact":
        return "exact", f"{label} is a {what} (exact test)"
    return "rounding", f"{label} is a {what} up to rounding ({ROUNDING_REL:g} of its size)"


def grazed_faces(scene: Scene, view: Viewpoint, margin=GRAZE_REL, faces=None):
    """Faces whose plane passes within margin (relative to the scene size) of a point viewpoint, or
    within margin (radians) of parallel to a direction, exact zeros of a direction excepted (those the
    facing test reads as "not facing" every time): there the facing test has no sound sign."""
    faces = np.arange(scene.n_faces) if faces is None else np.asarray(faces, int)
    n = scene.face_normal[faces]
    ok = np.any(n != 0, axis=1)
    if view.point is not None:
        d = n @ np.asarray(view.point, float) - scene.face_offset[faces]
        g = np.abs(d) <= margin * max(2 * scene.radius(), 1e-300)
    else:
        d = n @ np.asarray(view.direction, float)
        g = (np.abs(d) <= margin) & (d != 0)
    return faces[g & ok]


def _frame(u):
    u = np.asarray(u, float)
    a = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, u)
    x /= np.linalg.norm(x)
    return x, np.cross(u, x)


def project_from(scene: Scene, view: Viewpoint, verts):
    """2D coordinates of vertices as seen from the viewpoint, or None when some vertex is not in front
    of the viewpoint's horizon (the plane through a point viewpoint facing the scene centre)."""
    p = scene.vertices[verts]
    if view.direction is not None:
        x, y = _frame(view.direction)
        return np.stack([p @ x, p @ y], axis=1)
    c = scene.center()
    P = np.asarray(view.point, float)
    u = c - P
    nu = float(np.linalg.norm(u))
    if nu == 0:
        return None
    u /= nu
    q = p - P
    depth = q @ u
    if np.any(depth <= SEPARATION_REL * max(scene.radius(), 1e-300)):
        return None
    x, y = _frame(u)
    return np.stack([(q @ x) / depth, (q @ y) / depth], axis=1)


def convex_hull_2d(pts):
    """Counter-clockwise convex hull (Andrew's monotone chain) of (N,2) points."""
    pts = np.unique(np.asarray(pts, float), axis=0)
    if len(pts) <= 2:
        return pts
    # Akl-Toussaint: drop points strictly inside the polygon of the 8 extreme points (a safe margin).
    if len(pts) > 64:
        x, y = pts[:, 0], pts[:, 1]
        ext = pts[[np.argmin(x), np.argmax(x), np.argmin(y), np.argmax(y),
                   np.argmin(x + y), np.argmax(x + y), np.argmin(x - y), np.argmax(x - y)]]
        poly = convex_hull_2d(ext)
        if len(poly) >= 3:
            e = np.roll(poly, -1, axis=0) - poly
            cross = e[:, None, 0] * (y[None, :] - poly[:, None, 1]) - e[:, None, 1] * (x[None, :] - poly[:, None, 0])
            scale = np.abs(pts).max() * np.abs(e).max() + 1e-300
            inside = np.all(cross > 1e-9 * scale, axis=0)
            pts = pts[~inside]

    def half(points):
        h = []
        for p in points:
            while len(h) >= 2 and ((h[-1][0] - h[-2][0]) * (p[1] - h[-2][1])
                                   - (h[-1][1] - h[-2][1]) * (p[0] - h[-2][0])) <= 0:
                h.pop()
            h.append(p)
        return h

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _separated(ha, hb, margin):
    """True when some edge of either convex hull has the whole other hull beyond it by > margin."""
    for h, other in ((ha, hb), (hb, ha)):
        if len(h) < 3:
            continue
        e = np.roll(h, -1, axis=0) - h
        out = np.stack([e[:, 1], -e[:, 0]], axis=1)   # outward normals of a CCW polygon
        out /= np.linalg.norm(out, axis=1, keepdims=True)
        dist = np.einsum("kj,knj->kn", out, other[None, :, :] - h[:, None, :])
        if np.any(np.all(dist > margin, axis=1)):
            return True
    lo_a, hi_a, lo_b, hi_b = ha.min(0), ha.max(0), hb.min(0), hb.max(0)
    return bool(np.any(lo_a > hi_b + margin) or np.any(lo_b > hi_a + margin))


def overlapping_pairs(scene: Scene, view: Viewpoint, objects=None, first_only=False):
    """Pairs of objects whose outlines, seen from the viewpoint, may overlap (only the first one found
    with first_only); None when some object is not in front of the viewpoint's horizon (then any pair
    may overlap). Boxes first, convex hulls only for pairs whose boxes overlap."""
    objs = list(range(len(scene.objects))) if objects is None else list(objects)
    proj = {}
    for o in objs:
        verts = object_vertices(scene, o)
        if len(verts) == 0:
            continue
        q = project_from(scene, view, verts)
        if q is None:
            return None
        proj[o] = q
    if not proj:
        return []
    lo = {o: q.min(axis=0) for o, q in proj.items()}
    hi = {o: q.max(axis=0) for o, q in proj.items()}
    extent = max(float(np.max(np.max(list(hi.values()), axis=0) - np.min(list(lo.values()), axis=0))), 1e-300)
    margin = SEPARATION_REL * extent
    hulls = {}

    def hull(o):
        if o not in hulls:
            hulls[o] = convex_hull_2d(proj[o])
        return hulls[o]

    keys = sorted(proj)
    pairs = []
    for i, a in enumerate(keys):
        for b in keys[i + 1:]:
            if np.any(lo[a] > hi[b] + margin) or np.any(lo[b] > hi[a] + margin):
                continue
            if not _separated(hull(a), hull(b), margin):
                pairs.append((a, b))
                if first_only:
                    return pairs
    return pairs
