"""The scene: assemblies of planes (Appel's polyhedra and sheets), the camera and the lights.

Faces are planar polygons with holes over one shared vertex array; a triangulation of them feeds the
ray caster; unique edges carry their adjacent faces and a class. Every face keeps its provenance
(object, B-rep face index), so results map back to FreeCAD and to layers.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

from .errors import InputError
from .triangulate import triangulate_polygon

# Edge classes.
EDGE_SHARP = 0      # between two faces that meet at an angle (drawn)
EDGE_SMOOTH = 1     # inside one smooth surface, e.g. between triangles of a cylinder (not drawn)
EDGE_BOUNDARY = 2   # a sheet's border: one adjacent face (drawn)
EDGE_TANGENT = 3    # between two different faces that meet tangentially (a fillet meets a plane)
EDGE_CLASS_NAMES = {EDGE_SHARP: "sharp", EDGE_SMOOTH: "smooth", EDGE_BOUNDARY: "boundary", EDGE_TANGENT: "tangent"}

KIND_SOLID = "solid"
KIND_SHEET = "sheet"


def _vec3(v, what):
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(f"{what} must be three finite numbers X,Y,Z, got {v!r}")
    return a


def _cross(a, b):
    """a x b of two 3-vectors (numpy's cross costs ~40 us a call on 3-vectors; this ~2 us)."""
    a0, a1, a2 = (float(c) for c in a)
    b0, b1, b2 = (float(c) for c in b)
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _unit(v, what):
    a = _vec3(v, what)
    n = float(np.linalg.norm(a))
    if n == 0.0:
        raise InputError(f"{what} must not be the zero vector")
    return a / n


@dataclass(frozen=True)
class SceneObject:
    """One FreeCAD object (or one JSON object): a closed solid or a two-sided sheet."""

    name: str
    kind: str = KIND_SOLID
    label: str = ""
    tone: float = 1.0


@dataclass(frozen=True)
class Light:
    """A distant light (direction toward it) or a point light (position); intensity S (Appel eq. 3)."""

    direction: tuple | None = None
    position: tuple | None = None
    intensity: float = 1.0

    def __post_init__(self):
        if (self.direction is None) == (self.position is None):
            raise InputError("a light needs exactly one of a direction (distant light) or a position (point light)")
        if not (np.isfinite(self.intensity) and self.intensity > 0):
            raise InputError(f"light intensity must be a positive number, got {self.intensity!r}")
        if self.direction is not None:
            object.__setattr__(self, "direction", tuple(_unit(self.direction, "light direction")))
        else:
            object.__setattr__(self, "position", tuple(_vec3(self.position, "point light position")))

    @property
    def is_point(self) -> bool:
        return self.position is not None

    def to_json(self):
        d = {"intensity": self.intensity}
        if self.is_point:
            d["position"] = list(self.position)
        else:
            d["direction"] = list(self.direction)
        return d

    @staticmethod
    def from_json(d):
        return Light(direction=d.get("direction"), position=d.get("position"), intensity=float(d.get("intensity", 1.0)))


@dataclass(frozen=True)
class Camera:
    """Viewpoint. view_dir points from the target toward the eye (TechDraw's convention: 0,0,1 = top).

    distance None means orthographic; otherwise the eye is at target + view_dir * distance and the
    picture plane passes through the target, perpendicular to view_dir.
    Frame (as OpenCASCADE's reflectLines): z = view_dir, x = normalize(up x z), y = z x x.
    """

    view_dir: tuple
    up: tuple = (0.0, 0.0, 1.0)
    target: tuple = (0.0, 0.0, 0.0)
    distance: float | None = None

    _frame: tuple = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self):
        z = _unit(self.view_dir, "view direction")
        up = _unit(self.up, "up vector")
        x = _cross(up, z)
        n = float(np.linalg.norm(x))
        if n < 1e-9:
            raise InputError("the up vector is parallel to the view direction; choose an --up that is not along the view")
        object.__setattr__(self, "view_dir", tuple(z))
        object.__setattr__(self, "up", tuple(up))
        object.__setattr__(self, "target", tuple(_vec3(self.target, "camera target")))
        # The frame once (every projection and core call reads it): read-only arrays, shared.
        x = x / n
        frame = (np.asarray(self.target, dtype=float), x, _cross(z, x), np.asarray(self.view_dir, dtype=float))
        for a in frame:
            a.flags.writeable = False
        object.__setattr__(self, "_frame", frame)
        if self.distance is not None:
            d = float(self.distance)
            if not (np.isfinite(d) and d > 0):
                raise InputError("the eye must not coincide with the target; move --eye away from --target")
            object.__setattr__(self, "distance", d)

    @staticmethod
    def orthographic(view_dir, up=(0, 0, 1), target=(0, 0, 0)):
        return Camera(view_dir=view_dir, up=up, target=target, distance=None)

    @staticmethod
    def perspective(eye, target, up=(0, 0, 1)):
        e, t = _vec3(eye, "eye"), _vec3(target, "target")
        d = e - t
        n = float(np.linalg.norm(d))
        if n == 0:
            raise InputError("the eye must not coincide with the target; move --eye away from --target")
        return Camera(view_dir=d / n, up=up, target=t, distance=n)

    @property
    def is_perspective(self) -> bool:
        return self.distance is not None

    @property
    def eye(self):
        if self.distance is None:
            return None
        return np.asarray(self.target) + np.asarray(self.view_dir) * self.distance

    def frame(self):
        """(origin, x, y, z) of the picture frame as read-only numpy arrays."""
        return self._frame

    def frame_json(self):
        o, x, y, z = self.frame()
        return {"origin": o.tolist(), "x": x.tolist(), "y": y.tolist(), "z": z.tolist()}

    def to_view(self, points):
        """Model points (N,3) -> view coordinates (N,3): x, y in the picture frame, z toward the eye."""
        o, x, y, z = self.frame()
        q = np.asarray(points, dtype=float) - o
        return np.stack([q @ x, q @ y, q @ z], axis=-1)

    def project(self, points):
        """Model points (N,3) -> picture-plane coordinates (N,2) in model mm (perspective divides)."""
        v = self.to_view(points)
        if self.distance is None:
            return v[:, :2].copy()
        w = self.distance - v[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.where(w > 0, self.distance / w, np.nan)
        return v[:, :2] * s[:, None]

    def eye_rays(self, uv, scene_radius):
        """Rays (origins, directions) through picture points uv (N,2); directions are not normalized."""
        o, x, y, z = self.frame()
        uv = np.asarray(uv, dtype=float)
        p = o + uv[:, :1] * x + uv[:, 1:2] * y
        if self.distance is None:
            back = float(np.linalg.norm(o)) + 2.0 * scene_radius + 1.0
            origins = p + z * back
            dirs = np.broadcast_to(-z, p.shape).copy()
        else:
            origins = np.broadcast_to(self.eye, p.shape).copy()
            dirs = p - self.eye
        return origins, dirs

    def to_json(self):
        d = {"view_dir": list(self.view_dir), "up": list(self.up), "target": list(self.target)}
        if self.distance is not None:
            d["eye"] = self.eye.tolist()
        return d

    @staticmethod
    def from_json(d):
        if "eye" in d:
            return Camera.perspective(d["eye"], d.get("target", (0, 0, 0)), d.get("up", (0, 0, 1)))
        return Camera.orthographic(d["view_dir"], d.get("up", (0, 0, 1)), d.get("target", (0, 0, 0)))


@dataclass
class Scene:
    """Planar faces with holes over shared vertices, their triangulation, and classified unique edges.

    Ragged arrays: face f has loops face_loop_start[f]..face_loop_start[f+1]; loop l has vertices
    loop_verts[loop_start[l]:loop_start[l+1]]; the first loop is the outer boundary, counter-clockwise
    seen from the side the normal points to; the others are holes (clockwise).
    """

    vertices: np.ndarray
    loop_verts: np.ndarray
    loop_start: np.ndarray
    face_loop_start: np.ndarray
    face_normal: np.ndarray
    face_offset: np.ndarray
    face_object: np.ndarray
    face_patch: np.ndarray
    face_tone: np.ndarray
    triangles: np.ndarray
    tri_face: np.ndarray
    edges: np.ndarray
    edge_face_start: np.ndarray
    edge_faces: np.ndarray
    edge_class: np.ndarray
    objects: tuple = ()
    warnings: list = field(default_factory=list)

    # ---- sizes and accessors ----------------------------------------------------------------------
    @property
    def n_faces(self) -> int:
        return len(self.face_object)

    @property
    def n_edges(self) -> int:
        return len(self.edges)

    def face_loops(self, f):
        """List of vertex-index arrays of face f (outer first)."""
        out = []
        for l in range(self.face_loop_start[f], self.face_loop_start[f + 1]):
            out.append(self.loop_verts[self.loop_start[l]:self.loop_start[l + 1]])
        return out

    def faces_of_edge(self, e):
        return self.edge_faces[self.edge_face_start[e]:self.edge_face_start[e + 1]]

    def face_two_sided(self):
        """(F,) bool: faces of sheets are two-sided."""
        kinds = np.array([o.kind == KIND_SHEET for o in self.objects] or [False], dtype=bool)
        return kinds[self.face_object] if self.n_faces else np.zeros(0, dtype=bool)

    def face_provenance(self, f):
        """(object name, B-rep face index) of scene face f."""
        return self.objects[int(self.face_object[f])].name, int(self.face_patch[f])

    def bounds(self):
        if len(self.vertices) == 0:
            return np.zeros(3), np.zeros(3)
        used = np.unique(self.loop_verts) if len(self.loop_verts) else np.arange(len(self.vertices))
        v = self.vertices[used]
        return v.min(axis=0), v.max(axis=0)

    def radius(self):
        lo, hi = self.bounds()
        return 0.5 * float(np.linalg.norm(hi - lo))

    def center(self):
        lo, hi = self.bounds()
        return 0.5 * (lo + hi)

    def face_areas(self):
        """(F,) polygon areas (holes subtracted), from the triangulation."""
        v = self.vertices
        t = self.triangles
        a = 0.5 * np.linalg.norm(np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]), axis=1)
        return np.bincount(self.tri_face, weights=a, minlength=self.n_faces)

    def signed_volume(self, obj=None):
        """Signed volume of the triangulated faces (of one object, or all): > 0 for outward normals."""
        v = self.vertices
        t = self.triangles
        if obj is not None:
            t = t[self.face_object[self.tri_face] == obj]
        return float(np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]])).sum() / 6.0)

    def drawn_edges(self, tangent=False):
        """Indices of the material lines that are drawn: sharp and boundary (and tangent if asked)."""
        keep = (self.edge_class == EDGE_SHARP) | (self.edge_class == EDGE_BOUNDARY)
        if tangent:
            keep |= self.edge_class == EDGE_TANGENT
        return np.nonzero(keep)[0]

    # ---- construction -------------------------------------------------------------------------------
    @staticmethod
    def from_polygons(vertices, faces, face_object=None, face_patch=None, objects=None, face_tone=None,
                      triangles=None, tri_face=None, tangent_pairs=(), check=True):
        """Build a scene from vertices (N,3) and faces: a list whose items are lists of loops
        (outer first, then holes), each loop a sequence of vertex indices.

        triangles/tri_face may be given (e.g. from FreeCAD's mesher); otherwise each polygon is
        triangulated here. tangent_pairs: (object, patch_a, patch_b) triples whose shared edges are tangent.
        """
        vertices = np.ascontiguousarray(np.asarray(vertices, dtype=np.float64).reshape(-1, 3))
        if check and not np.all(np.isfinite(vertices)):
            bad = int(np.nonzero(~np.all(np.isfinite(vertices), axis=1))[0][0])
            raise InputError(f"vertex {bad} has a NaN or infinite coordinate; fix or remove it in the input")
        loops_flat, loop_start, face_loop_start = [], [0], [0]
        for f, loops in enumerate(faces):
            if len(loops) == 0:
                raise InputError(f"face {f} has no boundary loop")
            for loop in loops:
                loop = [int(i) for i in loop]
                # Drop repeated consecutive vertices (and a closing repeat of the first).
                clean = [i for k, i in enumerate(loop) if i != loop[k - 1]] if len(loop) > 1 else loop
                if check and any(i < 0 or i >= len(vertices) for i in clean):
                    raise InputError(f"face {f} refers to a vertex index outside 0..{len(vertices) - 1}")
                loops_flat.extend(clean)
                loop_start.append(len(loops_flat))
            face_loop_start.append(len(loop_start) - 1)
        n_faces = len(faces)
        objects = tuple(objects) if objects else (SceneObject("Object", KIND_SOLID),)
        face_object = np.zeros(n_faces, np.int32) if face_object is None else np.asarray(face_object, np.int32)
        face_patch = np.arange(n_faces, dtype=np.int32) if face_patch is None else np.asarray(face_patch, np.int32)
        if face_tone is None:
            tones = np.array([o.tone for o in objects], dtype=float)
            face_tone = tones[face_object] if n_faces else np.zeros(0)
        scene = Scene(
            vertices=vertices,
            loop_verts=np.asarray(loops_flat, dtype=np.int32),
            loop_start=np.asarray(loop_start, dtype=np.int64),
            face_loop_start=np.asarray(face_loop_start, dtype=np.int64),
            face_normal=np.zeros((n_faces, 3)), face_offset=np.zeros(n_faces),
            face_object=face_object, face_patch=face_patch, face_tone=np.asarray(face_tone, dtype=float),
            triangles=np.zeros((0, 3), np.int32), tri_face=np.zeros(0, np.int32),
            edges=np.zeros((0, 2), np.int32), edge_face_start=np.zeros(1, np.int64),
            edge_faces=np.zeros(0, np.int32), edge_class=np.zeros(0, np.int8), objects=objects,
        )
        scene._compute_planes()
        if triangles is None:
            scene._triangulate()
        else:
            scene.triangles = np.ascontiguousarray(np.asarray(triangles, dtype=np.int32).reshape(-1, 3))
            scene.tri_face = np.ascontiguousarray(np.asarray(tri_face, dtype=np.int32))
        scene._build_edges(tangent_pairs)
        if check:
            from .orientation import orientation_warnings  # the check needs the finished scene
            scene.warnings.extend(orientation_warnings(scene))
        return scene

    def _loop_edges(self, loops):
        """For the given loop indices: (vertex, next vertex in its loop, position of its loop in
        `loops`) for every loop vertex, in loop order (vectorized over the ragged arrays)."""
        loops = np.asarray(loops, dtype=np.int64)
        start = self.loop_start[loops]
        lens = self.loop_start[loops + 1] - start
        total = int(lens.sum())
        which = np.repeat(np.arange(len(loops)), lens)
        pos = np.arange(total) - np.repeat(np.cumsum(lens) - lens, lens)
        base = start[which]
        cur = self.loop_verts[base + pos]
        nxt = self.loop_verts[base + (pos + 1) % lens[which]] if total else cur
        return cur, nxt, which

    def _compute_planes(self):
        """Newell's method on each outer loop: robust unit normal, plane offset through the centroid."""
        if self.n_faces == 0:
            return
        v = self.vertices
        cur, nxt, face = self._loop_edges(self.face_loop_start[:-1])
        p, q = v[cur], v[nxt]
        terms = np.stack([(p[:, 1] - q[:, 1]) * (p[:, 2] + q[:, 2]),
                          (p[:, 2] - q[:, 2]) * (p[:, 0] + q[:, 0]),
                          (p[:, 0] - q[:, 0]) * (p[:, 1] + q[:, 1])], axis=1)
        n = np.zeros((self.n_faces, 3))
        centroid = np.zeros((self.n_faces, 3))
        np.add.at(n, face, terms)
        np.add.at(centroid, face, p)
        counts = np.bincount(face, minlength=self.n_faces)
        ln = np.linalg.norm(n, axis=1)
        ok = (ln > 0) & np.isfinite(ln)
        for f in np.nonzero(~ok)[0]:
            self.warnings.append(f"face {f} has zero area; it is kept but never drawn or hit")
        n[ok] /= ln[ok, None]
        n[~ok] = 0.0
        centroid[ok] /= counts[ok, None]
        self.face_normal = n
        self.face_offset = np.where(ok, np.einsum("ij,ij->i", n, centroid), 0.0)

    def _triangulate(self):
        tris, tf = [], []
        v = self.vertices
        for f in range(self.n_faces):
            n = self.face_normal[f]
            if not np.any(n):
                continue
            loops = self.face_loops(f)
            if len(loops) == 1 and len(loops[0]) == 3:
                tris.append(tuple(loops[0]))
                tf.append(f)
                continue
            # Project onto the plane's dominant axes, keeping orientation along n.
            ax = int(np.argmax(np.abs(n)))
            i, j = [(1, 2), (2, 0), (0, 1)][ax]
            if n[ax] < 0:
                i, j = j, i
            allv = np.concatenate(loops)
            local = {int(g): k for k, g in enumerate(allv)}
            pts2 = v[allv][:, [i, j]]
            local_loops = [[local[int(g)] for g in loop] for loop in loops]
            for a, b, c in triangulate_polygon(pts2, local_loops):
                tris.append((int(allv[a]), int(allv[b]), int(allv[c])))
                tf.append(f)
        self.triangles = np.asarray(tris, dtype=np.int32).reshape(-1, 3)
        self.tri_face = np.asarray(tf, dtype=np.int32)

    def _build_edges(self, tangent_pairs=()):
        """Unique undirected edges of the polygon loops, their faces, and a class per edge."""
        loop_face = np.repeat(np.arange(self.n_faces, dtype=np.int32), np.diff(self.face_loop_start))
        a, b, which = self._loop_edges(np.arange(len(self.loop_start) - 1))
        if len(a) == 0:
            return
        fa = loop_face[which]
        keep = a != b
        a, b, fa = a[keep], b[keep], fa[keep]
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        key = lo.astype(np.int64) * (len(self.vertices) + 1) + hi
        uniq, inv = np.unique(key, return_inverse=True)
        order = np.argsort(inv, kind="stable")
        counts = np.bincount(inv, minlength=len(uniq))
        self.edges = np.stack([(uniq // (len(self.vertices) + 1)), uniq % (len(self.vertices) + 1)], axis=1).astype(np.int32)
        self.edge_face_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        self.edge_faces = fa[order].astype(np.int32)
        cls = np.full(len(uniq), EDGE_SHARP, dtype=np.int8)
        cls[counts == 1] = EDGE_BOUNDARY
        two = np.nonzero(counts == 2)[0]
        f0 = self.edge_faces[self.edge_face_start[two]]
        f1 = self.edge_faces[self.edge_face_start[two] + 1]
        same_obj = self.face_object[f0] == self.face_object[f1]
        same_patch = same_obj & (self.face_patch[f0] == self.face_patch[f1])
        cls[two[same_patch]] = EDGE_SMOOTH
        if tangent_pairs:
            tp = {(int(o), int(min(p, q)), int(max(p, q))) for o, p, q in tangent_pairs}
            for k, e in enumerate(two):
                if same_obj[k] and not same_patch[k]:
                    p, q = int(self.face_patch[f0[k]]), int(self.face_patch[f1[k]])
                    if (int(self.face_object[f0[k]]), min(p, q), max(p, q)) in tp:
                        cls[e] = EDGE_TANGENT
        self.edge_class = cls

    # ---- JSON form (docs/scene-format.md) ------------------------------------------------------------
    def to_json_dict(self):
        faces = []
        for f in range(self.n_faces):
            faces.append({
                "loops": [loop.tolist() for loop in self.face_loops(f)],
                "object": int(self.face_object[f]),
                "patch": int(self.face_patch[f]),
                "tone": float(self.face_tone[f]),
            })
        tangent = sorted({
            (int(self.face_object[fs[0]]), *sorted((int(self.face_patch[fs[0]]), int(self.face_patch[fs[1]]))))
            for e in np.nonzero(self.edge_class == EDGE_TANGENT)[0]
            for fs in [self.faces_of_edge(e)]
        })
        return {
            "format": "appel-scene",
            "version": 1,
            "units": "mm",
            "vertices": self.vertices.tolist(),
            "objects": [{"name": o.name, "kind": o.kind, "label": o.label, "tone": o.tone} for o in self.objects],
            "faces": faces,
            "triangles": self.triangles.tolist(),
            "tri_face": self.tri_face.tolist(),
            "tangent_patches": [list(t) for t in tangent],
        }

    @staticmethod
    def from_json_dict(d, check=True):
        if not isinstance(d, dict) or d.get("format", "appel-scene") != "appel-scene":
            raise InputError("not an appel scene JSON file (expected \"format\": \"appel-scene\")")
        try:
            objects = [SceneObject(o.get("name", f"Object{i}"), o.get("kind", KIND_SOLID), o.get("label", ""),
                                   float(o.get("tone", 1.0))) for i, o in enumerate(d.get("objects") or [{}])]
            for o in objects:
                if o.kind not in (KIND_SOLID, KIND_SHEET):
                    raise InputError(f"object {o.name!r} has kind {o.kind!r}; use \"solid\" or \"sheet\"")
            faces_in = d["faces"]
            faces = [f["loops"] if isinstance(f, dict) else [f] for f in faces_in]
            fobj = [int(f.get("object", 0)) if isinstance(f, dict) else 0 for f in faces_in]
            if any(o < 0 or o >= len(objects) for o in fobj):
                raise InputError("a face refers to an object index that is not in \"objects\"")
            patch = [int(f.get("patch", k)) if isinstance(f, dict) else k for k, f in enumerate(faces_in)]
            tone = [float(f.get("tone", objects[fobj[k]].tone)) if isinstance(f, dict) else objects[fobj[k]].tone
                    for k, f in enumerate(faces_in)]
            tris = d.get("triangles")
            tri_face = d.get("tri_face")
            return Scene.from_polygons(
                d["vertices"], faces, fobj, patch, objects, tone,
                triangles=tris if tris is not None and tri_face is not None else None,
                tri_face=tri_face if tris is not None and tri_face is not None else None,
                tangent_pairs=[tuple(t) for t in d.get("tangent_patches", [])], check=check)
        except InputError:
            raise
        except (KeyError, TypeError, ValueError, IndexError) as e:
            raise InputError(f"scene JSON is malformed ({type(e).__name__}: {e}); see docs/scene-format.md") from None


def load_scene_file(path):
    """Read a scene JSON file (docs/scene-format.md); camera and lights in it are returned too."""
    try:
        with open(path, encoding="utf-8") as fh:
            d = json.load(fh)
    except FileNotFoundError:
        raise InputError(f"no such file: {path}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"{path} is not valid JSON ({e}); fix the file or give a CAD file") from None
    scene = Scene.from_json_dict(d)
    camera = Camera.from_json(d["camera"]) if "camera" in d else None
    lights = [Light.from_json(x) for x in d.get("lights", [])]
    return scene, camera, lights, d
