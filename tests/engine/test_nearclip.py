"""Hidden lines with geometry at or behind a perspective eye (engine/nearclip.py): the clipper itself,
QI of every piece against a brute-force ray count from the eye, completeness, and the picture clip."""

import numpy as np
import pytest

import ray_oracle
from AppelWorkbench.engine import nearclip, primitives, visibility
from AppelWorkbench.engine.errors import InputError
from AppelWorkbench.engine.render import RenderSettings, picture_range, render
from AppelWorkbench.engine.scene import KIND_SHEET, KIND_SOLID, Camera, Light, SceneObject


def room_with_box():
    """A 10 x 10 x 4 room (a solid, the eye goes inside it) with a unit box on its floor."""
    rv, rf = primitives.box_polygons((-5, -5, 0), (5, 5, 4))
    bv, bf = primitives.box_polygons((0, 2, 0), (1, 3, 1))
    return primitives.combine([(rv, rf, SceneObject("Room", KIND_SOLID)), (bv, bf, SceneObject("Box", KIND_SOLID))])


EYE_IN_ROOM = Camera.perspective((0.3, -3.0, 2.0), (0.5, 2.5, 0.5))


def oracle_qi(scene, camera, p, own_faces, two_sided):
    """Faces the segment from p to the eye pierces (two_sided faces from both sides, others only from
    their spatial side), own faces left out: the direct count Appel's QI must equal."""
    d = camera.eye - p
    t = ray_oracle.ray_hits(p[None], d[None], ray_oracle.triangle_corners(scene))[0]
    hit = (t > 1e-9) & (t < 1 - 1e-9)
    faces = set(int(f) for f in scene.tri_face[hit]) - set(int(f) for f in own_faces)
    return sum(1 for f in faces if two_sided[f] or float(scene.face_normal[f] @ d) > 0)


def test_a_triangle_is_cut_into_one_or_two_and_cut_points_are_welded():
    V = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [2, 2, 0]], float)
    T = np.array([[0, 1, 2], [1, 3, 2]])
    E = np.array([[0, 1], [1, 2], [1, 3]])
    s = 1.0 - V[:, 0]                      # keep x <= 1
    V2, T2, tf2, E2, Eu2, k = nearclip._clip_one(V, T, np.array([0, 0]), E, np.tile([0.0, 1.0], (3, 1)), s)
    assert len(T2) == 3                    # triangle 0 (one vertex out) -> 2, triangle 1 (two out) -> 1
    assert len(V2) == 4 + 3                # cut points on 0-1, 3-2 and 1-2, the last shared by both triangles
    area = 0.5 * np.abs(np.cross(V2[T2[:, 1]] - V2[T2[:, 0]], V2[T2[:, 2]] - V2[T2[:, 0]])[:, 2]).sum()
    assert area == pytest.approx(2.0)      # the half of the square with x <= 1
    assert k.tolist() == [0, 1]            # edge 1-3 lies outside
    assert np.allclose(V2[E2[0]], [[0, 0, 0], [1, 0, 0]]) and np.allclose(Eu2[0], [0, 0.5])
    assert np.allclose(Eu2[1], [0.5, 1.0])


def test_every_piece_has_the_qi_of_a_direct_ray_count_from_the_eye_inside_the_room():
    scene = room_with_box()
    near = nearclip.near_depth(scene, EYE_IN_ROOM)
    assert near is not None                # part of the room is behind the eye
    p = visibility.hidden_line_pieces(scene, EYE_IN_ROOM, check_every=1)
    assert p["stats"]["near_clipped"] == 1 and p["stats"]["disagreements"] == 0
    assert np.all(np.isfinite(p["xy"]))
    lo, hi = picture_range(scene, EYE_IN_ROOM)
    tol = 1e-9 * float(np.max(hi - lo))
    assert np.all(p["xy"][:, [0, 2]] >= lo[0] - tol) and np.all(p["xy"][:, [0, 2]] <= hi[0] + tol)
    assert np.all(p["xy"][:, [1, 3]] >= lo[1] - tol) and np.all(p["xy"][:, [1, 3]] <= hi[1] + tol)
    two = scene.face_two_sided().copy()
    two[scene.face_object == 0] = True     # the room is opened by the near plane: seen from inside
    assert {0, 1} <= set(p["qi"].tolist())   # the box hides part of the room and of itself
    for e, (t0, t1), q, xy in zip(p["edge"], p["t"], p["qi"], p["xy"]):
        a, b = scene.vertices[scene.edges[e]]
        for s in (0.25, 0.5, 0.75):
            m3 = a + (t0 + s * (t1 - t0)) * (b - a)
            # t is the model parameter along the scene edge: its image lies on the piece.
            uv = EYE_IN_ROOM.project(m3[None])[0]
            d = xy[2:] - xy[:2]
            off = abs(d[0] * (uv[1] - xy[1]) - d[1] * (uv[0] - xy[0])) / np.linalg.norm(d)
            assert off <= 1e-9 * float(np.max(hi - lo))
            assert oracle_qi(scene, EYE_IN_ROOM, m3, scene.faces_of_edge(e), two) == q, (e, s, q)


def test_drawn_edges_are_covered_once_where_they_are_in_front_of_the_eye_and_in_the_picture():
    scene = room_with_box()
    p = visibility.hidden_line_pieces(scene, EYE_IN_ROOM, check_every=1)
    lo, hi = picture_range(scene, EYE_IN_ROOM)
    for e in scene.drawn_edges():
        a, b = scene.vertices[scene.edges[e]]
        ts = (np.arange(200) + 0.5) / 200
        pts = a + ts[:, None] * (b - a)
        depth = EYE_IN_ROOM.distance - EYE_IN_ROOM.to_view(pts)[:, 2]
        uv = EYE_IN_ROOM.project(pts)
        inside = (depth > 1e-3) & np.all(np.isfinite(uv), axis=1)
        inside &= np.all((uv > lo + 1e-6) & (uv < hi - 1e-6), axis=1)
        mine = p["t"][p["edge"] == e]
        lo_t, hi_t = np.minimum(mine[:, 0], mine[:, 1]), np.maximum(mine[:, 0], mine[:, 1])
        cover = ((ts[:, None] > lo_t[None]) & (ts[:, None] < hi_t[None])).sum(axis=1)
        assert np.all(cover[inside] == 1), f"edge {e}: {int((cover[inside] != 1).sum())} samples not covered once"
        assert np.all(cover[~inside & (depth <= 0)] == 0), f"edge {e}: a piece behind the eye"


def test_model_partly_behind_the_eye_renders_finite_lines_inside_the_page():
    scene = primitives.box_on_plate()
    cam = Camera.perspective((0.5, -0.5, 0.6), (0.5, 3.0, 0.0))   # standing on the plate beside the box
    r = render(scene, cam, [Light(direction=(0.3, 0.5, 1))], RenderSettings(method="lines", hidden_lines=True))
    segs = np.concatenate([np.asarray(s, float).reshape(-1, 4) for s in r.lines.values()])
    assert len(segs) and np.all(np.isfinite(segs))
    for layer in r.drawing.layers.values():
        for poly in layer.polylines:
            assert np.all(np.isfinite(poly))
            assert np.all(poly >= -1e-6) and np.all(poly <= np.array([r.drawing.width_mm, r.drawing.height_mm]) + 1e-6)


def test_the_eye_with_every_vertex_behind_it_is_a_one_line_input_error():
    with pytest.raises(InputError, match="every vertex is at or behind the eye") as ei:
        visibility.hidden_line_pieces(primitives.box(), Camera.perspective((0.5, 0.5, 2.0), (0.5, 0.5, 3.0), up=(0, 1, 0)))
    assert "\n" not in str(ei.value)


def test_points_and_cutting_planes_agree_site_by_site_with_the_eye_inside_a_closed_room():
    # The room is a closed solid: seen from inside, its faces are on their shadow side (unlit), the
    # box on the floor is lit by the lamp; both shading methods must say the same at every site.
    scene = room_with_box()
    lights = [Light(direction=(0.3, 0.5, 1)), Light(position=(2, 1, 3))]
    res = [render(scene, EYE_IN_ROOM, lights, RenderSettings(method=m, spacing_mm=6, threads=1))
           for m in ("points", "cutting-planes")]
    a, b = (r.sites for r in res)
    assert len(a["h"]) == len(b["h"]) > 100 and np.allclose(a["xy"], b["xy"])
    assert np.array_equal(a["face"], b["face"]) and np.array_equal(np.asarray(a["lit"]), np.asarray(b["lit"]))
    box_faces = np.nonzero(scene.face_object == 1)[0]
    on_box = np.isin(a["face"], box_faces)
    assert on_box.any() and np.asarray(a["lit"])[on_box, 1].any()
    assert not np.asarray(a["lit"])[~on_box].any()



def test_a_vertex_just_in_front_of_the_eye_does_not_shrink_the_picture():
    # A banner (a sheet) hangs from behind the eye to 1e-6 in front of its plane, 4 units to the side:
    # that vertex projects 4e6 away, and the range of the projected vertices would make the box on the
    # floor a dot. The picture is what lies within the field of view instead.
    eye, target = np.array([0.3, -3.0, 2.0]), np.array([0.5, 2.5, 0.5])
    cam = Camera.perspective(tuple(eye), tuple(target))
    _, x, _, z = cam.frame()                     # z points toward the eye
    a = eye + 1e-6 * -z + 4.0 * x
    corners = [a, a - 2.0 * -z, a - 2.0 * -z + [0, 0, 1.0], a + [0, 0, 1.0]]
    pv, pf = primitives.quad_polygons(np.array(corners))
    rv, rf = primitives.box_polygons((-5, -5, 0), (5, 5, 4))
    bv, bf = primitives.box_polygons((0, 2, 0), (1, 3, 1))
    scene = primitives.combine([(rv, rf, SceneObject("Room", KIND_SOLID)), (bv, bf, SceneObject("Box", KIND_SOLID)),
                                (pv, pf, SceneObject("Banner", KIND_SHEET))])
    lo, hi = picture_range(scene, cam)
    half = cam.distance * np.tan(np.radians(nearclip.FIELD_OF_VIEW_DEG / 2))
    assert np.all(lo >= -half - 1e-9) and np.all(hi <= half + 1e-9)
    box_verts = np.unique(scene.triangles[np.isin(scene.tri_face, np.nonzero(scene.face_object == 1)[0])])
    box = cam.project(scene.vertices[box_verts])
    assert np.max(box.max(axis=0) - box.min(axis=0)) > 0.05 * np.max(hi - lo)


def test_nothing_in_the_field_of_view_is_a_one_line_input_error():
    # Beside a unit box, looking past it: part of it is behind the eye, the rest far off to the side.
    cam = Camera.perspective((2.0, 0.5, 0.5), (2.0, 5.0, 0.5))
    with pytest.raises(InputError, match="field of view") as ei:
        picture_range(primitives.box(), cam)
    assert "\n" not in str(ei.value)
