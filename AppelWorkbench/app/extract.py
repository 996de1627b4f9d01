"""FreeCAD shapes -> engine Scene: planar B-rep faces as whole polygons, curved faces as triangles.

Appel's machine drew "assemblies of planes". A planar B-rep face becomes one polygon (outer loop and
holes taken from the boundary of its mesh triangles, so its vertices match the neighbouring curved
faces exactly); a curved face stays a patch of triangles whose shared edges are smooth. Solids get
outward normals, open shells and bare faces become two-sided sheets, and edges where two B-rep faces
meet tangentially (a fillet runs into a plane) are classed tangent from the surfaces' real normals.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from ..engine.errors import InputError, InternalError
from ..engine.prismwalls import WallReport, align_walls
from ..engine.scene import KIND_SHEET, KIND_SOLID, Scene, SceneObject
from .freecad_env import load_freecad


@dataclass(frozen=True)
class Tessellation:
    """Mesher settings (MeshPart.meshFromShape). linear None: 0.1 % of the model's bounding diagonal."""

    linear: float | None = None
    angular: float = 0.3          # radians
    tangent_angle: float = 0.01   # radians: faces whose normals differ less along an edge are tangent
    align_walls: bool = True      # prism walls along a coordinate axis re-meshed along it (prismwalls.py)

    def validated(self):
        if self.linear is not None and not (np.isfinite(self.linear) and self.linear > 0):
            raise InputError("--linear-deflection must be a positive number of millimetres")
        if not (np.isfinite(self.angular) and 0 < self.angular < np.pi):
            raise InputError("--angular-deflection must be an angle in radians between 0 and pi")
        return self


@dataclass
class ShapeItem:
    """One FreeCAD object to extract: its name (provenance), label, shape and tone."""

    name: str
    shape: object
    label: str = ""
    tone: float = 1.0


def extract_objects(objects, tessellation: Tessellation = Tessellation()) -> Scene:
    """Scene of FreeCAD document objects (anything with a .Shape), placed globally (App::Part aware)."""
    load_freecad()
    import Part

    items = [ShapeItem(o.Name, Part.getShape(o), getattr(o, "Label", o.Name)) for o in objects]
    return extract_shapes(items, tessellation)


def extract_shapes(items, tessellation: Tessellation = Tessellation()) -> Scene:
    """Scene of ShapeItems. Face provenance: (item name, index into item.shape.Faces)."""
    load_freecad()
    tess = tessellation.validated()
    items = list(items)
    if not items:
        raise InputError("nothing to draw: no solids, shells or faces were selected; name them with --object")
    linear = tess.linear
    if linear is None:
        diag = max(float(it.shape.BoundBox.DiagonalLength) for it in items if not it.shape.isNull())
        linear = max(1e-4, 1e-3 * diag)
    acc = _Accumulator()
    for it in items:
        _extract_one(acc, it, linear, tess)
    if not acc.faces:
        raise InputError("the selected objects have no faces to draw; select solids, shells or faces")
    scene = Scene.from_polygons(np.concatenate(acc.vertices), acc.faces, acc.face_object, acc.face_patch,
                                acc.objects, triangles=np.concatenate(acc.triangles),
                                tri_face=np.asarray(acc.tri_face, np.int32), tangent_pairs=acc.tangent)
    scene.warnings[:0] = acc.warnings
    scene.tessellation_deflection = float(linear)  # hidden lines: parts touching on curved faces (visibility.py)
    scene.walls = WallReport.merged(acc.walls)     # what the wall alignment did (engine/prismwalls.py)
    return scene


class _Accumulator:
    def __init__(self):
        self.vertices, self.faces, self.face_object, self.face_patch = [], [], [], []
        self.triangles, self.tri_face, self.objects, self.tangent = [], [], [], []
        self.n_vertices = 0
        self.warnings = []
        self.walls = []


def _extract_one(acc, item, linear, tess):
    import MeshPart

    shape = item.shape
    if shape.isNull() or not shape.Faces:
        raise InputError(f"object {item.name!r} has no faces (only edges or points); select solids or surfaces")
    # A copy so the triangulation cached on the shape never leaks a coarser or finer mesh into ours.
    shape = shape.copy()
    faces = shape.Faces
    bb = shape.BoundBox
    if not all(np.isfinite([bb.XMin, bb.XMax, bb.YMin, bb.YMax, bb.ZMin, bb.ZMax])):
        raise InputError(f"object {item.name!r} has NaN or infinite coordinates; fix the model")
    groups = _group_faces(shape, faces)

    # One mesh of the whole shape: shared points on shared edges, one segment per B-rep face. The
    # mesher leaves its triangulation on the faces; we read it back per face in double precision
    # (Mesh points are single precision), merging points by exact coordinates.
    mesh = MeshPart.meshFromShape(Shape=shape, LinearDeflection=float(linear),
                                  AngularDeflection=float(tess.angular), Relative=False, Segments=True)
    if mesh.countSegments() != len(faces):
        raise InternalError(f"the mesher gave {mesh.countSegments()} segments for {len(faces)} faces "
                            f"of {item.name!r}")
    index, coords, face_tris = {}, [], []
    for i, face in enumerate(faces):
        pts, tris = face.tessellate(float(linear))
        local = []
        for p in pts:
            key = (p.x, p.y, p.z)
            k = index.get(key)
            if k is None:
                k = index[key] = len(coords)
                coords.append(key)
            local.append(k)
        local = np.asarray(local, dtype=np.int64)
        t = local[np.asarray(tris, dtype=np.int64).reshape(-1, 3)] if len(tris) else np.zeros((0, 3), np.int64)
        face_tris.append(t)
    verts = np.asarray(coords, dtype=np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(verts)):
        raise InputError(f"object {item.name!r} has NaN or infinite coordinates; fix the model")
    planar = [_is_planar(f) for f in faces]
    plane_normal = {}   # B-rep normal of each planar face (constant over the face)
    for i, face in enumerate(faces):
        face_tris[i], nb = _orient_like_brep(face, face_tris[i], verts)
        if planar[i] and nb is not None:
            plane_normal[i] = nb
    if tess.align_walls:
        try:
            verts, face_tris, walls = align_walls(verts, face_tris, [i for i in range(len(faces)) if not planar[i]],
                                                  float(linear))
            acc.walls.append(walls)
        except Exception as e:  # a fault of ours: the mesher's walls still make a right drawing
            acc.warnings.append(f"{item.name}: cylinder walls kept as meshed (their alignment failed: {e})")
    base = acc.n_vertices

    for kind, face_ids in groups:
        obj_index = len(acc.objects)
        label = item.label or item.name
        if len(groups) > 1:
            label = f"{label} ({kind} {sum(1 for o in acc.objects if o.name == item.name) + 1})"
        acc.objects.append(SceneObject(item.name, kind, label, item.tone))
        first_face, first_chunk = len(acc.faces), len(acc.triangles)
        for i in face_ids:
            tris = face_tris[i]
            if len(tris) == 0:
                acc.warnings.append(f"{item.name} Face{i + 1} could not be meshed and is left out")
                continue
            loops = _boundary_loops(tris, verts) if planar[i] else None
            if loops:
                f = len(acc.faces)
                acc.faces.append([[base + v for v in loop] for loop in loops])
                acc.tri_face.extend([f] * len(tris))
            else:
                f0 = len(acc.faces)
                acc.faces.extend([[[base + int(a), base + int(b), base + int(c)]] for a, b, c in tris])
                acc.tri_face.extend(range(f0, f0 + len(tris)))
            acc.face_object.extend([obj_index] * (len(acc.faces) - len(acc.face_object)))
            acc.face_patch.extend([i] * (len(acc.faces) - len(acc.face_patch)))
            acc.triangles.append(tris + base)
        if kind == KIND_SOLID:
            _orient_outward(acc, first_face, first_chunk, verts, base)
        candidates = _mesh_near_tangent(face_tris, face_ids, verts, 2 * tess.angular + tess.tangent_angle)
        acc.tangent.extend((obj_index, a, b) for a, b in _tangent_pairs(faces, face_ids, plane_normal,
                                                                                  tess.tangent_angle, candidates))
    acc.vertices.append(verts)
    acc.n_vertices += len(verts)


def _group_faces(shape, faces):
    """[(kind, face indices)]: each solid, then each shell outside solids (closed: solid, open:
    sheet), then the remaining bare faces as one sheet."""
    index = defaultdict(list)
    for i, f in enumerate(faces):
        index[f.hashCode()].append(i)

    def lookup(f):
        for i in index.get(f.hashCode(), ()):
            if faces[i].isSame(f):
                return i
        raise InternalError("a face of a sub-shape is missing from the shape's face list")

    used = np.zeros(len(faces), bool)
    groups = []
    for solid in shape.Solids:
        ids = sorted({lookup(f) for f in solid.Faces})
        used[ids] = True
        groups.append((KIND_SOLID, ids))
    for shell in shape.Shells:
        ids = sorted({lookup(f) for f in shell.Faces})
        if used[ids].any():
            continue
        used[ids] = True
        groups.append((KIND_SOLID if shell.isClosed() else KIND_SHEET, ids))
    rest = np.nonzero(~used)[0].tolist()
    if rest:
        groups.append((KIND_SHEET, rest))
    return groups


def _is_planar(face):
    import Part

    surf = face.Surface
    if isinstance(surf, Part.Plane):
        return True
    if isinstance(surf, (Part.Cylinder, Part.Cone, Part.Sphere, Part.Toroid)):
        return False
    # STEP files often carry planes as B-spline or offset surfaces.
    try:
        return face.findPlane(1e-7) is not None
    except Exception:
        return False


def _orient_like_brep(face, tris, verts):
    """Triangles of one face turned so their normal agrees with the B-rep face normal (which
    includes the face's Orientation) at the centroid of the largest triangle; and that normal."""
    if len(tris) == 0:
        return tris, None
    n = np.cross(verts[tris[:, 1]] - verts[tris[:, 0]], verts[tris[:, 2]] - verts[tris[:, 0]])
    k = int(np.argmax(np.einsum("ij,ij->i", n, n)))
    c = verts[tris[k]].mean(axis=0)
    import FreeCAD

    try:
        u, v = face.Surface.parameter(FreeCAD.Vector(*c))
        nb = face.normalAt(u, v)
    except Exception:
        return tris, None
    nb = np.array([nb.x, nb.y, nb.z])
    if float(n[k] @ nb) < 0:
        return tris[:, ::-1].copy(), nb
    return tris, nb


def _boundary_loops(tris, verts):
    """Outer loop then holes of a planar face from its triangles' directed edges used once; the outer
    loop is the one of largest |signed area| along the triangles' normal (it comes out positive).
    None if the boundary does not close (a broken mesh): then the face stays triangles."""
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    fwd = {(int(a), int(b)) for a, b in e}
    nxt = defaultdict(list)
    for a, b in fwd:
        if (b, a) not in fwd:
            nxt[a].append(b)
    loops = []
    while nxt:
        start = next(iter(nxt))
        loop, u = [start], start
        while True:
            v = nxt[u].pop()
            if not nxt[u]:
                del nxt[u]
            if v == start:
                break
            loop.append(v)
            u = v
            if u not in nxt:
                return None     # a broken boundary: the caller keeps the face's triangles instead
        loops.append(loop)
    p = verts
    area_vec = np.cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]]).sum(axis=0)
    n = area_vec / max(np.linalg.norm(area_vec), 1e-300)

    def signed_area(loop):
        q = p[loop]
        return 0.5 * float(np.cross(q, np.roll(q, -1, axis=0)).sum(axis=0) @ n)

    areas = [signed_area(l) for l in loops]
    order = sorted(range(len(loops)), key=lambda k: -abs(areas[k]))
    return [loops[k] for k in order]


def _orient_outward(acc, first_face, first_chunk, verts, base):
    """Flip a solid whose mesh has negative signed volume (normals inward), so normals point out."""
    chunks = acc.triangles[first_chunk:]
    if not chunks:
        return
    tris = np.concatenate(chunks) - base
    vol = np.einsum("ij,ij->i", verts[tris[:, 0]], np.cross(verts[tris[:, 1]], verts[tris[:, 2]])).sum() / 6.0
    if vol > 0:
        return
    for f in range(first_face, len(acc.faces)):
        acc.faces[f] = [loop[::-1] for loop in acc.faces[f]]
    for k in range(first_chunk, len(acc.triangles)):
        acc.triangles[k] = acc.triangles[k][:, ::-1].copy()


def _mesh_near_tangent(face_tris, face_ids, verts, max_angle):
    """Pairs (i, j) of B-rep faces whose mesh triangles meet somewhere at less than max_angle: the
    only ones that can be tangent (the mesher keeps triangle normals within its angular deflection
    of the surface), so the B-rep test runs on these alone."""
    ids = [i for i in face_ids if len(face_tris[i])]
    if not ids:
        return set()
    tris = np.concatenate([face_tris[i] for i in ids])
    patch = np.concatenate([np.full(len(face_tris[i]), i) for i in ids])
    n = np.cross(verts[tris[:, 1]] - verts[tris[:, 0]], verts[tris[:, 2]] - verts[tris[:, 0]])
    n /= np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
    e = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    owner = np.tile(np.arange(len(tris)), 3)
    order = np.lexsort((e[:, 1], e[:, 0]))
    e, owner = e[order], owner[order]
    same = np.all(e[1:] == e[:-1], axis=1)
    a, b = owner[:-1][same], owner[1:][same]
    cross = patch[a] != patch[b]
    a, b = a[cross], b[cross]
    near = np.abs(np.einsum("ij,ij->i", n[a], n[b])) >= np.cos(max_angle)
    return {(int(min(p, q)), int(max(p, q))) for p, q in zip(patch[a][near], patch[b][near])}


def _tangent_pairs(faces, face_ids, plane_normal, max_angle, candidates=None):
    """Pairs (i, j) of B-rep faces of one group that meet tangentially (G1) along a shared edge:
    the surface normals agree, up to sign, at three points along the edge. plane_normal: the
    constant normals of planar faces (no surface projection needed for those); candidates: the
    only pairs worth testing (None: all)."""
    import FreeCAD

    owner = defaultdict(list)
    edge_of = {}
    for i in face_ids:
        for e in faces[i].Edges:
            h = e.hashCode()
            if i not in owner[h]:
                owner[h].append(i)
                edge_of[h] = e
    cos_max = np.cos(max_angle)

    def normal(i, p):
        if i in plane_normal:
            return plane_normal[i]
        u, v = faces[i].Surface.parameter(p)
        n = faces[i].normalAt(u, v)
        return np.array([n.x, n.y, n.z])

    pairs = set()
    for h, fs in owner.items():
        if len(fs) != 2 or (min(fs), max(fs)) in pairs:
            continue
        if candidates is not None and (min(fs), max(fs)) not in candidates:
            continue
        edge = edge_of[h]
        if edge.isNull() or edge.Length <= 0:
            continue
        t0, t1 = edge.ParameterRange
        ok = True
        for s in (0.5, 0.25, 0.75):     # the middle first: most edges fail there
            p = edge.valueAt(t0 + s * (t1 - t0))
            a, b = normal(fs[0], p), normal(fs[1], p)
            if abs(float(a @ b)) < cos_max * np.linalg.norm(a) * np.linalg.norm(b):
                ok = False
                break
            if fs[0] in plane_normal and fs[1] in plane_normal:
                break
        if ok:
            pairs.add((min(fs), max(fs)))
    return sorted(pairs)
