"""Scene model: edges and classes, planes, areas, JSON round trip, cameras, one-line input errors."""

import json

import numpy as np
import pytest

from AppelWorkbench.engine import primitives
from AppelWorkbench.engine.errors import InputError
from AppelWorkbench.engine.render import RenderSettings, render
from AppelWorkbench.engine.scene import (EDGE_BOUNDARY, EDGE_SHARP, EDGE_SMOOTH, Camera, Light, Scene)


def test_unit_cube_has_12_sharp_edges_6_faces_outward_normals():
    s = primitives.box()
    assert s.n_faces == 6 and s.n_edges == 12
    assert np.all(s.edge_class == EDGE_SHARP)
    assert np.all(np.diff(s.edge_face_start) == 2)
    assert s.signed_volume() == pytest.approx(1.0)
    np.testing.assert_allclose(s.face_areas(), np.ones(6))
    # Outward: each face normal points away from the centre.
    centroid = np.array([0.5, 0.5, 0.5])
    for f in range(6):
        p = s.vertices[s.face_loops(f)[0]].mean(axis=0)
        assert (p - centroid) @ s.face_normal[f] > 0


def test_sheet_quad_edges_are_boundary():
    s = primitives.box_on_plate()
    plate = np.nonzero(s.face_object == 1)[0]
    assert len(plate) == 1
    pe = [e for e in range(s.n_edges) if plate[0] in s.faces_of_edge(e)]
    assert len(pe) == 4 and np.all(s.edge_class[pe] == EDGE_BOUNDARY)
    assert s.face_two_sided()[plate[0]] and not s.face_two_sided()[0]


def test_sphere_interior_edges_are_smooth():
    s = primitives.uv_sphere(n_lat=8, n_lon=12)
    assert np.all(s.edge_class == EDGE_SMOOTH)
    assert s.signed_volume() > 0


def test_polygon_with_hole_triangulates_to_its_area():
    v = np.array([[0, 0, 0], [4, 0, 0], [4, 3, 0], [0, 3, 0], [1, 1, 0], [2, 1, 0], [2, 2, 0], [1, 2, 0]], float)
    s = Scene.from_polygons(v, [[[0, 1, 2, 3], [4, 7, 6, 5]]])
    assert s.face_areas()[0] == pytest.approx(12 - 1)
    assert s.n_edges == 8


def test_strict_triangulation_refuses_what_the_lenient_one_repairs():
    """triangulate_polygon(strict=True) (used to fan a triangle split by new rim points,
    engine/prismwalls.py): the same ears as the lenient call for a counter-clockwise simple polygon;
    None for the loop given clockwise (the lenient call turns it round) and for a self-crossing loop
    whose last corner turns right (the lenient call keeps that triangle, clockwise)."""
    from AppelWorkbench.engine.triangulate import triangulate_polygon

    pts = np.array([[0, 0], [4, 0], [4, 3], [2, 1], [0, 3]], float)   # concave at (2, 1)
    ring = [list(range(5))]
    tris = triangulate_polygon(pts, ring, strict=True)
    assert tris == triangulate_polygon(pts, ring) and len(tris) == 3
    assert triangulate_polygon(pts, [ring[0][::-1]], strict=True) is None
    assert len(triangulate_polygon(pts, [ring[0][::-1]])) == 3
    bow = np.array([[0, 0], [2, 2], [2, 0], [0, 2], [-1, 1]], float)   # crosses itself, area > 0
    assert triangulate_polygon(bow, [list(range(5))], strict=True) is None
    lenient = triangulate_polygon(bow, [list(range(5))])
    turn = [(bow[b, 0] - bow[a, 0]) * (bow[c, 1] - bow[a, 1]) - (bow[b, 1] - bow[a, 1]) * (bow[c, 0] - bow[a, 0])
            for a, b, c in lenient]
    assert len(lenient) == 3 and min(turn) < 0


def test_json_round_trip_keeps_everything():
    s = primitives.box_on_plate()
    d = json.loads(json.dumps(s.to_json_dict()))
    t = Scene.from_json_dict(d)
    np.testing.assert_array_equal(t.edges, s.edges)
    np.testing.assert_array_equal(t.edge_class, s.edge_class)
    np.testing.assert_allclose(t.face_normal, s.face_normal)
    assert [o.kind for o in t.objects] == ["solid", "sheet"]


def test_nan_vertex_is_a_one_line_input_error():
    v = np.array([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]])
    with pytest.raises(InputError) as e:
        Scene.from_polygons(v, [[[0, 1, 2]]])
    assert "\n" not in str(e.value) and "vertex 2" in str(e.value)


def test_up_parallel_to_view_is_an_input_error():
    with pytest.raises(InputError, match="parallel"):
        Camera.orthographic((0, 0, 1), up=(0, 0, 2))


def test_camera_frame_matches_reflectlines_convention():
    c = Camera.orthographic((1, 1, 1), up=(0, 0, 1))
    o, x, y, z = c.frame()
    np.testing.assert_allclose(z, np.ones(3) / np.sqrt(3))
    np.testing.assert_allclose(x, np.cross([0, 0, 1], z) / np.linalg.norm(np.cross([0, 0, 1], z)))
    np.testing.assert_allclose(y, np.cross(z, x))


def test_perspective_projects_target_plane_unchanged_and_shrinks_far_points():
    c = Camera.perspective(eye=(0, 0, 10), target=(0, 0, 0), up=(0, 1, 0))
    p = c.project(np.array([[1.0, 2.0, 0.0], [1.0, 2.0, -10.0]]))
    np.testing.assert_allclose(p[0], [1, 2])
    np.testing.assert_allclose(p[1], [0.5, 1.0])


def test_cube_wireframe_from_111_gives_12_lines_at_hand_computed_positions():
    s = primitives.box()
    cam = Camera.orthographic((1, 1, 1), up=(0, 0, 1))
    r = render(s, cam, [], RenderSettings(method="wireframe"))
    seg = r.lines["outline"]
    assert seg.shape == (12, 4)
    # By hand: x = (up x z)/|.| = (-1, 1, 0)/sqrt2, y = z x x = (-1, -1, 2)/sqrt6.
    x = np.array([-1, 1, 0]) / np.sqrt(2)
    y = np.array([-1, -1, 2]) / np.sqrt(6)
    corners = {(i, j, k): np.array([i, j, k], float) for i in (0, 1) for j in (0, 1) for k in (0, 1)}
    expect = set()
    for a, pa in corners.items():
        for b, pb in corners.items():
            if a < b and sum(u != v for u, v in zip(a, b)) == 1:
                qa, qb = (pa @ x, pa @ y), (pb @ x, pb @ y)
                expect.add(tuple(np.round(sorted([qa, qb]), 9).ravel()))
    got = {tuple(np.round(sorted([tuple(s_[:2]), tuple(s_[2:])]), 9).ravel()) for s_ in seg}
    assert got == expect
    # The silhouette hexagon: the two corners on the view axis project to the centre.
    lj = r.lines_json()
    assert len(lj["visible"]) == 12 and lj["frame"]["z"] == pytest.approx(list(np.ones(3) / np.sqrt(3)))


def test_light_needs_exactly_one_of_direction_or_position():
    with pytest.raises(InputError):
        Light()
    assert Light(direction=(0, 0, 2)).direction == (0, 0, 1)
