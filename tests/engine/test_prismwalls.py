"""Prism walls re-meshed along their axis (engine/prismwalls.py): on meshes built here the way a mesher
builds them (each rim sampled on its own, so the top and bottom vertices of a wall stand at other
angles), the aligned mesh stays closed and consistently oriented, keeps every vertex on its circle,
stands every wall triangle exactly along the axis, makes all rims on one circle the same polyline seen
along the axis, leaves walls it must not touch alone with a reason, and turns the top view's thousands
of sliver contours into the rims alone, with QI still equal to a direct ray count."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qi_oracle
from wall_meshes import Mesh, arc, cylinder, scene_of, strip
from AppelWorkbench.engine import visibility
from AppelWorkbench.engine.prismwalls import align_walls
from AppelWorkbench.engine.scene import Camera


def directed_edges(face_tris):
    t = np.concatenate(face_tris)
    return np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])


def assert_closed_and_oriented(face_tris):
    """Each directed edge once and its reverse once: a closed, consistently oriented mesh."""
    e = directed_edges(face_tris)
    fwd = {tuple(x) for x in e.tolist()}
    assert len(fwd) == len(e), "a directed edge used twice (a fold or a duplicate triangle)"
    assert all((b, a) in fwd for a, b in fwd), "an edge used once (a hole)"


def test_a_staggered_cylinder_comes_out_closed_with_walls_exactly_along_the_axis():
    m = Mesh()
    walls = cylinder(m)
    v0, f0 = m.verts, [t.copy() for t in m.faces]
    assert_closed_and_oriented(f0)
    v, f, rep = align_walls(v0, f0, walls, deflection=0.2)
    assert rep.aligned == 2 and not rep.skipped
    assert rep.inserted + rep.moved > 0
    assert_closed_and_oriented(f)
    for w in walls:
        n = np.cross(v[f[w][:, 1]] - v[f[w][:, 0]], v[f[w][:, 2]] - v[f[w][:, 0]])
        assert np.all(n[:, 2] == 0.0), "a wall triangle not exactly along the axis"
        assert np.all(np.linalg.norm(n, axis=1) > 0)
    # Seen along the axis, top and bottom rims are one polyline: the same cross-axis coordinates.
    wv = np.unique(np.concatenate([f[w] for w in walls]))
    top = {tuple(x) for x in v[wv][v[wv, 2] == 10.0][:, :2].tolist()}
    bot = {tuple(x) for x in v[wv][v[wv, 2] == 0.0][:, :2].tolist()}
    assert top == bot
    # Every vertex still on its circle (moved ones slid along it, new ones copy a vertex on it).
    rim = np.abs(np.hypot(v[wv, 0], v[wv, 1]) - 5.0)
    assert rim.max() < 1e-12
    # The solid barely changes: the new points lie on the circle, outside the old chords.
    assert abs(scene_of(v, f).signed_volume() - scene_of(v0, f0).signed_volume()) < 2 * np.pi * 5.0 * 10.0 * 0.2


def test_a_cylinder_meshed_aligned_already_is_left_as_it_was():
    m = Mesh()
    walls = cylinder(m, n_top=(14, 14), n_bot=(14, 14), phase=(0.0, 0.0))
    v0, f0 = m.verts, [t.copy() for t in m.faces]
    v, f, rep = align_walls(v0, f0, walls, deflection=0.2)
    assert rep.aligned == 0 and rep.skipped == {"already meshed along its axis": 2}
    assert np.array_equal(v, v0) and all(np.array_equal(a, b) for a, b in zip(f, f0))


def test_a_pin_in_a_hole_of_the_same_radius_shares_one_polyline_seen_along_the_axis():
    """Two cylinders on one circle, one above the other, each rim sampled differently and their
    halves cut at different angles: afterwards every rim on that circle has the same vertex positions
    across the axis within the angles it spans."""
    m = Mesh()
    a = cylinder(m, z0=0.0, z1=4.0, n_top=(13, 14), n_bot=(14, 15), phase=(0.5, 0.2))
    b = cylinder(m, z0=6.0, z1=12.0, n_top=(12, 13), n_bot=(13, 12), phase=(0.3, 0.0),
                 cuts=(np.pi / 2, 3 * np.pi / 2))
    v, f, rep = align_walls(m.verts, [t.copy() for t in m.faces], a + b, deflection=0.2)
    assert rep.aligned == 4 and not rep.skipped
    assert_closed_and_oriented(f)
    wv = np.unique(np.concatenate([f[w] for w in a + b]))
    levels = [{tuple(x) for x in v[wv][v[wv, 2] == z][:, :2].tolist()} for z in (0.0, 4.0, 6.0, 12.0)]
    assert all(lv == levels[0] for lv in levels), [len(lv) for lv in levels]


@pytest.mark.parametrize("axis", [0, 1])
def test_walls_along_the_other_coordinate_axes_are_aligned_too(axis):
    m = Mesh()
    walls = cylinder(m, axis=axis)
    v, f, rep = align_walls(m.verts, [t.copy() for t in m.faces], walls, deflection=0.2)
    assert rep.aligned == 2
    assert_closed_and_oriented(f)
    for w in walls:
        n = np.cross(v[f[w][:, 1]] - v[f[w][:, 0]], v[f[w][:, 2]] - v[f[w][:, 0]])
        assert np.all(n[:, axis] == 0.0)


def test_a_tilted_cylinder_and_a_cone_are_left_as_meshed_with_a_reason():
    m = Mesh()
    walls = cylinder(m)
    v0 = m.verts
    rot = np.array([[1, 0, 0], [0, np.cos(0.3), -np.sin(0.3)], [0, np.sin(0.3), np.cos(0.3)]])
    v, f, rep = align_walls(v0 @ rot.T, [t.copy() for t in m.faces], walls, deflection=0.2)
    assert rep.aligned == 0 and rep.skipped == {"not along a coordinate axis": 2}
    assert np.array_equal(v, v0 @ rot.T)
    # A cone, tapered by less than the deflection: its rims are circles of different radii.
    c = Mesh()
    tp, tt = arc((0, 0), 4.9, 10.0, 0, np.pi, 13, phase=0.5)
    bp, tb = arc((0, 0), 5.0, 0.0, 0, np.pi, 14)
    top, bot = [c.vid(p) for p in tp], [c.vid(p) for p in bp]
    w = c.face(strip(c, top, tt, bot, tb))
    v, f, rep = align_walls(c.verts, list(c.faces), [w], deflection=0.2)
    assert rep.aligned == 0 and rep.skipped == {"its rims are not on one circle": 1}
    assert np.array_equal(v, c.verts) and np.array_equal(f[w], c.faces[w])


def test_a_prism_of_another_profile_is_left_as_meshed():
    """An extruded ellipse: not told apart from a slightly tapered wall without the B-rep, so untouched."""
    m = Mesh()
    t_top = np.linspace(0, np.pi, 14)
    t_bot = np.linspace(0, np.pi, 13)
    t_top[1:-1] += 0.5 * np.pi / 13
    ell = lambda t, z: np.stack([6 * np.cos(t), 3 * np.sin(t), np.full_like(t, z)], axis=1)  # noqa: E731
    top = [m.vid(p) for p in ell(t_top, 8.0)]
    bot = [m.vid(p) for p in ell(t_bot, 0.0)]
    w = m.face(strip(m, top, t_top, bot, t_bot))
    v, f, rep = align_walls(m.verts, list(m.faces), [w], deflection=0.2)
    assert rep.aligned == 0 and rep.skipped == {"its rims are not on one circle": 1}
    assert np.array_equal(f[w], m.faces[w])


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.integers(6, 30), st.integers(6, 30), st.integers(6, 30), st.integers(6, 30),
       st.floats(0.0, 0.9), st.floats(0.0, 0.9), st.floats(0.5, 50.0), st.floats(0.0, 3.0))
def test_property_any_staggered_sampling_aligns_closed_and_exact(nt0, nt1, nb0, nb1, ph0, ph1, r, cut):
    m = Mesh()
    walls = cylinder(m, r=r, z1=2 * r, n_top=(nt0, nt1), n_bot=(nb0, nb1), phase=(ph0, ph1),
                     cuts=(cut, cut + np.pi))
    v0, f0 = m.verts, [t.copy() for t in m.faces]
    v, f, rep = align_walls(v0, f0, walls, deflection=r * (1 - np.cos(np.pi / 6)))
    assert rep.aligned + sum(rep.skipped.values()) == 2
    assert_closed_and_oriented(f)
    if rep.aligned == 2:
        for w in walls:
            n = np.cross(v[f[w][:, 1]] - v[f[w][:, 0]], v[f[w][:, 2]] - v[f[w][:, 0]])
            assert np.all(n[:, 2] == 0.0) and np.all(np.linalg.norm(n, axis=1) > 0)
        wv = np.unique(np.concatenate([f[w] for w in walls]))
        assert np.abs(np.hypot(v[wv, 0], v[wv, 1]) - r).max() < 1e-9 * r


def test_seen_from_above_the_sliver_contours_go_and_qi_still_equals_a_ray_count():
    """A staggered cylinder seen along its axis: before, the walls' slivers face alternately toward and
    away from the eye, so nearly every edge between two of them is a contour; after, only the rim is."""
    m = Mesh()
    walls = cylinder(m, n_top=(27, 26), n_bot=(26, 27), phase=(0.5, 0.0))
    cam = Camera.orthographic((0, 0, 1), up=(0, 1, 0))
    before = scene_of(m.verts, m.faces)
    v, f, rep = align_walls(m.verts, [t.copy() for t in m.faces], walls, deflection=0.2)
    after = scene_of(v, f)
    pb = visibility.hidden_line_pieces(before, cam)
    pa = visibility.hidden_line_pieces(after, cam)
    wv = np.unique(np.concatenate([f[w] for w in walls]))
    top_rim = int(np.sum(v[wv, 2] == 10.0))        # a closed ring: as many edges as vertices
    assert pb["stats"]["contours"] > 1.8 * top_rim
    assert pa["stats"]["contours"] == top_rim
    assert pa["stats"]["crossings"] < pb["stats"]["crossings"] / 10
    for scene, p in ((after, pa), (before, pb)):
        S = qi_oracle.screen(scene, cam)
        e = scene.edges[p["edge"]]
        mid = S[e[:, 0]] + p["t"].mean(axis=1)[:, None] * (S[e[:, 1]] - S[e[:, 0]])
        counts = qi_oracle.ray_count(scene, cam, mid, [scene.faces_of_edge(k) for k in p["edge"]], 1e-9,
                                     lines=list(zip(S[e[:, 0]], S[e[:, 1]], p["t"].mean(axis=1))))
        wrong = [(k, c, int(p["qi"][k])) for k, c in enumerate(counts) if c is not None and c != p["qi"][k]]
        assert not wrong


@pytest.mark.parametrize("lens_at,n_top,n_bot", [(10.0, 12, 13), (0.0, 13, 13)], ids=["new-points", "moves-only"])
def test_a_wall_whose_neighbour_would_fold_is_left_as_meshed(lens_at, n_top, n_bot):
    """A bore (the cap outside its circle) whose cap at one rim has a vertex in every lens between a
    rim chord and the arc: a rim vertex moved along the arc, or a point inserted onto it, lands beyond
    that vertex and turns a cap triangle over, so the group is left as meshed, with the reason, and the
    mesh is unchanged. new-points: that rim gets new points and moves (the other rim has more
    vertices); moves-only: the same count on both rims, the other rim's angles the references."""
    m = Mesh()
    walls, rings = [], {0.0: [], 10.0: []}
    for h, (a0, a1) in enumerate([(0.0, np.pi), (np.pi, 2 * np.pi)]):
        tp, tt = arc((0, 0), 5.0, 10.0, a0, a1, n_top, phase=0.5)
        bp, tb = arc((0, 0), 5.0, 0.0, a0, a1, n_bot)
        if h == 0:
            first = tp[0], bp[0]
        else:
            tp[-1], bp[-1] = first
        top, bot = [m.vid(p) for p in tp], [m.vid(p) for p in bp]
        rings[10.0] += top[:-1]
        rings[0.0] += bot[:-1]
        walls.append(m.face(strip(m, top, tt, bot, tb, outward=False)))
    # The cap (only its triangles on the rim matter here): each rim edge's triangle to an outer corner,
    # split at a vertex a quarter of the way from the chord into the lens.
    ring = rings[lens_at]
    corners = [m.vid((x, y, lens_at)) for x, y in ((9, -9), (9, 9), (-9, 9), (-9, -9))]
    cap = []
    for i in range(len(ring)):
        a, b = ring[i], ring[(i + 1) % len(ring)]
        mid = (m.verts[a] + m.verts[b]) / 2
        c = m.vid(mid * (1 + 0.25 * (5.0 / np.linalg.norm(mid[:2]) - 1)))
        q = corners[int(((np.arctan2(mid[1], mid[0]) + np.pi / 4) % (2 * np.pi)) // (np.pi / 2))]
        cap += [(b, a, c), (a, q, c), (q, b, c)]
    m.face(cap)
    v0, f0 = m.verts, [t.copy() for t in m.faces]
    v, f, rep = align_walls(v0, f0, walls, deflection=0.2)
    assert rep.aligned == 0 and rep.skipped == {"the faces across its rims could not take the new points": 2}
    assert np.array_equal(v, v0) and all(np.array_equal(a, b) for a, b in zip(f, f0))
