"""Read what the user gives us (FCStd, STEP, IGES, BREP, STL, OpenSCAD, scene JSON) into a Scene.

Every user mistake (missing file, unreadable or empty file, NaN coordinates, nothing selected,
unknown extension) becomes an InputError with one line that says what to change.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
from dataclasses import dataclass, field

import numpy as np

from ..engine.errors import InputError
from ..engine.scene import KIND_SHEET, KIND_SOLID, Scene, SceneObject, load_scene_file
from .extract import ShapeItem, Tessellation, extract_objects, extract_shapes
from .freecad_env import load_freecad

CAD_EXTENSIONS = {".step": "STEP", ".stp": "STEP", ".iges": "IGES", ".igs": "IGES", ".brep": "BREP",
                  ".brp": "BREP"}
EXTENSIONS = sorted([".fcstd", ".stl", ".scad", ".json", *CAD_EXTENSIONS])
STL_CREASE_DEG = 30.0   # mesh edges bending more than this are material lines


@dataclass
class Loaded:
    """A loaded input: the scene, and camera/lights if the file carried them (scene JSON)."""

    scene: Scene
    name: str
    camera: object = None
    lights: list = field(default_factory=list)
    document: object = None


def load_input(path, objects=(), tessellation: Tessellation = Tessellation()) -> Loaded:
    """Load one input file. objects: names (or labels) to select in a FreeCAD document."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError(f"no such file: {path}")
    if os.path.isdir(path):
        raise InputError(f"{path} is a folder; give a model file ({', '.join(EXTENSIONS)})")
    ext = os.path.splitext(path)[1].lower()
    name = _object_name(path)
    if ext not in EXTENSIONS:
        raise InputError(f"cannot read {os.path.basename(path)!r}: unknown extension {ext or '(none)'}; "
                         f"use one of {', '.join(EXTENSIONS)}")
    if os.path.getsize(path) == 0:
        raise InputError(f"{path} is empty; export the model again")
    if objects and ext not in (".fcstd", ".scad"):
        raise InputError("--object selects objects of a FreeCAD document (.FCStd or .scad); "
                         f"{os.path.basename(path)} holds one shape, so drop --object")
    if ext == ".json":
        scene, camera, lights, _ = load_scene_file(path)
        return Loaded(scene, name, camera, lights)
    if ext in CAD_EXTENSIONS:
        return Loaded(extract_shapes([ShapeItem(name, read_cad_shape(path), name)], tessellation), name)
    if ext == ".stl":
        return Loaded(read_stl(path, name), name)
    if ext == ".fcstd":
        doc = _open_document(path)
        return Loaded(extract_objects(select_objects(doc, objects), tessellation), name, document=doc)
    doc = read_scad(path)
    return Loaded(extract_objects(select_objects(doc, objects, roots_only=True), tessellation), name, document=doc)


def _object_name(path):
    stem = os.path.splitext(os.path.basename(path))[0]
    return "".join(c if c.isalnum() or c in "_-" else "_" for c in stem) or "Model"


def read_cad_shape(path):
    """A STEP, IGES or BREP file as one Part shape (a compound for assemblies)."""
    load_freecad()
    import Part

    kind = CAD_EXTENSIONS[os.path.splitext(path)[1].lower()]
    shape = Part.Shape()
    try:
        shape.read(path)
    except Exception as e:  # OCC reader failures come as Part.OCCError or FreeCAD's Base.FreeCADError
        raise InputError(f"{path} is not a readable {kind} file ({_message(e)}); "
                         "export it again from the CAD program") from None
    if shape.isNull() or not shape.Faces:
        raise InputError(f"{path} holds no faces (no solids, shells or surfaces); export the 3D geometry")
    if kind == "IGES" and not shape.Solids:
        shape = _sew_into_solids(shape)
    return shape


def _message(e):
    """One line from a FreeCAD exception (whose args may be a dict with sErrMsg)."""
    arg = e.args[0] if e.args else None
    text = arg.get("sErrMsg", "") if isinstance(arg, dict) else str(e)
    return " ".join(str(text).split())[:200] or type(e).__name__


def _sew_into_solids(shape):
    """IGES carries faces, not solids: sew them, and make closed shells solids (open ones stay sheets)."""
    import Part

    sewn = shape.copy()
    try:
        sewn.sewShape()
        shells = sewn.Shells
        if not shells or len(sewn.Faces) != len(shape.Faces):
            return shape
        parts = [Part.Solid(s) if s.isClosed() else s for s in shells]
        loose = [f for f in sewn.Faces if not any(f.isSame(g) for s in shells for g in s.Faces)]
        return Part.makeCompound(parts + loose)
    except Exception:
        return shape


def read_stl(path, name):
    """An STL mesh as a scene: a solid if closed, else a sheet. Triangles are grouped into smooth
    patches (edges bending less than STL_CREASE_DEG are smooth), so flat regions are not criss-crossed."""
    load_freecad()
    import Mesh

    try:
        mesh = Mesh.Mesh(path)
    except Exception as e:
        raise InputError(f"{path} is not a readable STL file ({_message(e)}); export it again") from None
    pts, facets = mesh.Topology
    if not facets:
        raise InputError(f"{path} holds no triangles; export the mesh again")
    verts = np.array([(p.x, p.y, p.z) for p in pts], dtype=np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(verts)):
        raise InputError(f"{path} has NaN or infinite coordinates; fix the mesh")
    tris = np.asarray(facets, dtype=np.int64).reshape(-1, 3)
    cross = np.cross(verts[tris[:, 1]] - verts[tris[:, 0]], verts[tris[:, 2]] - verts[tris[:, 0]])
    tris = tris[np.linalg.norm(cross, axis=1) > 0]
    if len(tris) == 0:
        raise InputError(f"{path} has only zero-area triangles; export the mesh again")
    closed = _is_closed(tris)
    if closed:
        vol = np.einsum("ij,ij->i", verts[tris[:, 0]], np.cross(verts[tris[:, 1]], verts[tris[:, 2]])).sum()
        if vol < 0:
            tris = tris[:, ::-1].copy()
    patch = _smooth_patches(verts, tris, np.cos(np.radians(STL_CREASE_DEG)))
    obj = SceneObject(name, KIND_SOLID if closed else KIND_SHEET, name)
    return Scene.from_polygons(verts, [[t.tolist()] for t in tris], np.zeros(len(tris), np.int32), patch, [obj],
                               triangles=tris, tri_face=np.arange(len(tris), dtype=np.int32))


def _is_closed(tris):
    e = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    return bool(np.all(counts == 2))


def _smooth_patches(verts, tris, cos_crease):
    """Patch id per triangle: connected groups across edges whose normals differ less than the crease."""
    n = np.cross(verts[tris[:, 1]] - verts[tris[:, 0]], verts[tris[:, 2]] - verts[tris[:, 0]])
    n /= np.linalg.norm(n, axis=1)[:, None]
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    owner = np.tile(np.arange(len(tris)), 3)
    key = np.sort(e, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    key, owner = key[order], owner[order]
    same = np.all(key[1:] == key[:-1], axis=1)
    a, b = owner[:-1][same], owner[1:][same]
    smooth = np.einsum("ij,ij->i", n[a], n[b]) >= cos_crease
    parent = np.arange(len(tris))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for x, y in zip(a[smooth], b[smooth]):
        rx, ry = find(x), find(y)
        if rx != ry:
            parent[max(rx, ry)] = min(rx, ry)
    roots = np.array([find(x) for x in range(len(tris))])
    return np.unique(roots, return_inverse=True)[1].astype(np.int32)


def _open_document(path):
    FreeCAD = load_freecad()
    try:
        return FreeCAD.openDocument(os.path.abspath(path))
    except Exception as e:
        raise InputError(f"{path} is not a readable FreeCAD document ({_message(e)}); "
                         "save it again from FreeCAD") from None


def read_scad(path):
    """An OpenSCAD file through FreeCAD's OpenSCAD importer (which runs Debian's `openscad`)."""
    FreeCAD = load_freecad(mods=("OpenSCAD",))
    exe = shutil.which("openscad")
    if exe is None:
        raise InputError("reading .scad files needs the openscad program; install it with: "
                         "sudo apt-get install openscad")
    params = FreeCAD.ParamGet("User parameter:BaseApp/Preferences/Mod/OpenSCAD")
    if not os.path.isfile(params.GetString("openscadexecutable")):
        params.SetString("openscadexecutable", exe)
    # ply (the importer's parser) prints grammar warnings to stderr at every load: keep them out.
    with contextlib.redirect_stderr(io.StringIO()):
        import importCSG

        try:
            doc = importCSG.open(os.path.abspath(path))
            doc.recompute()
        except Exception as e:
            raise InputError(f"openscad could not convert {path} ({_message(e)}); fix the .scad file") from None
    return doc


def select_objects(doc, names=(), roots_only=False):
    """Objects to draw: those named (Name or Label), or every visible object with faces.

    roots_only: only objects no other object uses (an imported CSG tree shows only its result).
    Objects inside a visible PartDesign Body are drawn through the Body.
    """
    shaped = [o for o in doc.Objects if o.isDerivedFrom("Part::Feature") and not o.Shape.isNull()]
    if names:
        chosen = []
        for n in names:
            hit = doc.getObject(n) or next(iter(doc.getObjectsByLabel(n)), None)
            if hit is None or hit not in shaped:
                avail = ", ".join(o.Name for o in shaped if o.Shape.Faces) or "none"
                raise InputError(f"no object named {n!r} with a shape in {doc.FileName or doc.Name}; "
                                 f"objects: {avail}")
            if not hit.Shape.Faces:
                raise InputError(f"object {n!r} has no faces (only edges or points); select a solid or a surface")
            chosen.append(hit)
        return chosen
    chosen = []
    for o in shaped:
        if not o.Shape.Faces or not getattr(o, "Visibility", True):
            continue
        if roots_only and any(p.isDerivedFrom("Part::Feature") for p in o.InList):
            continue
        if _consumed(o):
            continue
        parent = o.getParentGeoFeatureGroup() if hasattr(o, "getParentGeoFeatureGroup") else None
        if parent is not None and parent.isDerivedFrom("PartDesign::Body"):
            continue
        chosen.append(o)
    if not chosen:
        raise InputError(f"{doc.FileName or doc.Name} has no visible solids or surfaces; "
                         "show some objects or name them with --object")
    return chosen


def _consumed(obj):
    """True if a visible feature with faces is built from obj (a Cut's base and tool): documents
    made by scripts leave such inputs visible, which the GUI would have hidden. Attachment to a
    support is not consumption."""
    for user in obj.InList:
        if not (user.isDerivedFrom("Part::Feature") and getattr(user, "Visibility", True)
                and not user.Shape.isNull() and user.Shape.Faces):
            continue
        support = getattr(user, "AttachmentSupport", None) or getattr(user, "Support", None) or []
        if any(link[0] is obj for link in support if isinstance(link, tuple)):
            continue
        return True
    return False
