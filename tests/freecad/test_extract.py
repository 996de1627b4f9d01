"""Extraction of real STEP models: one scene patch per B-rep face, areas, outward normals, provenance."""

import os

import numpy as np
import pytest

from AppelWorkbench.app.extract import ShapeItem, Tessellation, extract_shapes
from AppelWorkbench.engine.scene import EDGE_TANGENT, KIND_SOLID
from shared_models import MODELS

TESS = Tessellation(linear=0.01, angular=0.05)


def _read(name):
    import Part

    s = Part.Shape()
    s.read(os.path.join(MODELS, name))
    return s


@pytest.fixture(scope="module", params=["as1-oc-214.stp", "face_recognition_sample_part.stp"])
def model(request):
    shape = _read(request.param)
    return request.param, shape, extract_shapes([ShapeItem("Model", shape)], TESS)


def _straight(face):
    import Part

    return all(isinstance(e.Curve, Part.Line) for e in face.Edges)


def test_one_patch_per_brep_face(model):
    _, shape, scene = model
    patches = sorted({int(p) for p in scene.face_patch})
    assert patches == list(range(len(shape.Faces)))


def test_polygon_areas_match_brep_face_areas(model):
    import Part

    _, shape, scene = model
    area = np.bincount(scene.face_patch, weights=scene.face_areas(), minlength=len(shape.Faces))
    exact = curved = 0
    for i, f in enumerate(shape.Faces):
        if isinstance(f.Surface, Part.Plane) and _straight(f):
            # A planar face bounded by straight edges is the same polygon: equal to rounding.
            assert area[i] == pytest.approx(f.Area, rel=1e-9), i
            exact += 1
        else:
            # Chords of the mesher (angle step 0.05 rad: relative error <= 0.05^2/6, plus the 0.01 mm chord).
            assert abs(area[i] - f.Area) <= 1e-3 * f.Area + 0.01 * f.Length, (i, area[i], f.Area)
            curved += 1
    assert exact > 0 and curved > 0
    assert area.sum() == pytest.approx(sum(f.Area for f in shape.Faces), rel=1e-3)


def test_solids_have_outward_normals(model):
    _, shape, scene = model
    solids = [k for k, o in enumerate(scene.objects) if o.kind == KIND_SOLID]
    assert len(solids) == len(shape.Solids)
    brep = sorted(s.Volume for s in shape.Solids)
    ours = sorted(scene.signed_volume(k) for k in solids)
    assert all(v > 0 for v in ours)
    np.testing.assert_allclose(ours, brep, rtol=5e-3)


def test_every_face_maps_back_to_its_brep_face(model):
    import Part

    _, shape, scene = model
    assert {o.name for o in scene.objects} == {"Model"}
    rng = np.random.default_rng(1968)
    for f in rng.choice(scene.n_faces, size=min(150, scene.n_faces), replace=False):
        name, i = scene.face_provenance(f)
        c = scene.vertices[scene.face_loops(f)[0]].mean(axis=0)
        if len(scene.face_loops(f)[0]) > 3:       # a whole polygon: its centroid may be in a hole, use a vertex
            c = scene.vertices[scene.face_loops(f)[0][0]]
        d = shape.Faces[i].distToShape(Part.Vertex(*c))[0]
        assert d < 0.02, (f, i, d)


def test_no_duplicate_vertices_on_shared_edges(model):
    _, _, scene = model
    for k, o in enumerate(scene.objects):
        faces = np.nonzero(scene.face_object == k)[0]
        used = np.unique(np.concatenate([np.concatenate(scene.face_loops(f)) for f in faces]))
        coords = np.unique(scene.vertices[used], axis=0)
        assert len(coords) == len(used), o
    # Watertight: every edge of a solid has exactly two faces (none is a boundary).
    per_edge = np.diff(scene.edge_face_start)
    assert per_edge.min() >= 2


def test_tangent_edges_come_from_brep_continuity():
    import Part

    raw = Part.makeBox(20, 20, 10)
    box = raw.makeFillet(3, [e for e in raw.Edges if abs(e.Vertexes[0].Point.z - e.Vertexes[1].Point.z) > 1][:1])
    scene = extract_shapes([ShapeItem("Fillet", box)], Tessellation(linear=0.05, angular=0.2))
    tangent = np.nonzero(scene.edge_class == EDGE_TANGENT)[0]
    # The fillet meets its two planes tangentially; every other B-rep edge is sharp.
    pairs = {tuple(sorted(int(scene.face_patch[f]) for f in scene.faces_of_edge(e))) for e in tangent}
    cyl = [i for i, f in enumerate(box.Faces) if isinstance(f.Surface, Part.Cylinder)]
    assert len(cyl) == 1 and len(pairs) == 2 and all(cyl[0] in p for p in pairs)


def _axis_share(scene):
    """Share of the curved faces' triangles whose normal has an exact zero along some coordinate axis."""
    T = scene.triangles
    single = np.bincount(scene.tri_face, minlength=scene.n_faces) == 1     # curved patches: one face per triangle
    t = T[single[scene.tri_face]]
    V = scene.vertices
    n = np.cross(V[t[:, 1]] - V[t[:, 0]], V[t[:, 2]] - V[t[:, 0]])
    return float(np.mean((n == 0).any(axis=1))), len(t)


def test_prism_walls_stand_exactly_along_their_axis_and_the_mesh_stays_closed(model):
    """The models' cylinder walls (B-splines in as1-oc-214, whose two rims the mesher samples at other
    angles; half the walls in the other) come out with every triangle exactly along its axis (before:
    0.5 % and 51 % of the curved faces' triangles), and each solid's mesh still closed: every edge on
    exactly two of its triangles."""
    name, shape, scene = model
    plain = extract_shapes([ShapeItem("Model", shape)], Tessellation(linear=0.01, angular=0.05, align_walls=False))
    share, n = _axis_share(scene)
    share_plain, _ = _axis_share(plain)
    w = scene.walls
    assert set(w.skipped) <= {"already meshed along its axis"}, w
    assert w.aligned + w.skipped.get("already meshed along its axis", 0) == \
        {"as1-oc-214.stp": 70, "face_recognition_sample_part.stp": 6}[name]
    assert w.aligned > 0
    assert share_plain < 0.6 and share == 1.0, (share_plain, share)
    for o in range(len(scene.objects)):
        tri = scene.triangles[scene.face_object[scene.tri_face] == o]
        e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
        _, count = np.unique(e, axis=0, return_counts=True)
        assert np.all(count == 2), f"{name} object {o}: edges on {sorted(set(count.tolist()))} triangles"


def test_a_failing_wall_alignment_keeps_the_meshers_walls_with_a_warning(monkeypatch):
    """A fault in the alignment must not cost the user the drawing: the scene comes out with the
    mesher's walls, the same as with align_walls off, and says why."""
    import AppelWorkbench.app.extract as extract

    def broken(*args):
        raise RuntimeError("index out of range")

    shape = _read("as1-oc-214.stp")
    plain = extract_shapes([ShapeItem("Model", shape)], Tessellation(align_walls=False))
    monkeypatch.setattr(extract, "align_walls", broken)
    scene = extract_shapes([ShapeItem("Model", shape)], Tessellation())
    assert np.array_equal(scene.triangles, plain.triangles) and np.array_equal(scene.vertices, plain.vertices)
    assert any("cylinder walls kept as meshed" in w and "index out of range" in w for w in scene.warnings)
    assert scene.walls.aligned == 0
