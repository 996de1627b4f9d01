"""Writes the named corpus of hard cases (one scene JSON per failure mode) and checks its expectations.

Run: .venv/bin/python tests/data/corpus/make_corpus.py   (rewrites tests/data/corpus/*.json)
Each file is a scene (engine/scene.py to_json_dict) plus "camera", "lights", "settings" and
"expect" (docs/robustness.md lists the keys). Expectations that are not degenerate are re-derived
here by the brute-force oracle (tests/engine/ray_oracle.py) before a file is written, so a wrong
hand value stops the script instead of landing in the corpus.
"""

import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests", "engine"))

from AppelWorkbench.engine.drawing import fit_transform  # noqa: E402
from AppelWorkbench.output.atomic import atomic_write  # noqa: E402
from AppelWorkbench.engine.primitives import box_polygons, combine, quad_polygons  # noqa: E402
from AppelWorkbench.engine.render import RenderSettings, picture_range  # noqa: E402
from AppelWorkbench.engine.scene import KIND_SHEET, KIND_SOLID, Camera, Light, Scene, SceneObject  # noqa: E402

import ray_oracle  # noqa: E402

SPACING_MM = 4.0
CASES = []


def case(fn):
    CASES.append(fn)
    return fn


def solid(name="Box", tone=1.0):
    return SceneObject(name, KIND_SOLID, tone=tone)


def sheet(name="Sheet"):
    return SceneObject(name, KIND_SHEET)


def ortho(view_dir, up=(0, 0, 1), target=(0, 0, 0)):
    return Camera.orthographic(view_dir, up, target)


def sun(d, intensity=1.0):
    return Light(direction=d, intensity=intensity)


def lamp(p, intensity=1.0):
    return Light(position=p, intensity=intensity)


def plate_part(z=0.0, half=3.0, name="Plate"):
    v, f = quad_polygons([[-half, -half, z], [half, -half, z], [half, half, z], [-half, half, z]])
    return v, f, sheet(name)


def box_part(lo=(0, 0, 0), hi=(1, 1, 1), name="Box"):
    v, f = box_polygons(lo, hi)
    return v, f, solid(name)


def cube_qi(base=0):
    """QI of the 12 cube edges (corner index bits x,y,z) seen from (+,+,+): hidden at corner 0."""
    edges = [(0, 1), (0, 2), (0, 4), (1, 3), (1, 5), (2, 3), (2, 6), (3, 7), (4, 5), (4, 6), (5, 7), (6, 7)]
    return [{"edge": [base + a, base + b], "t": 0.5, "qi": 1 if a == 0 else 0} for a, b in edges]


def spot(at, faces, lit=None, exact_site=False, h=None):
    """An expected classification at a model point: faces acceptable ([-1] = background)."""
    d = {"at": [float(x) for x in at], "faces": list(faces), "lit": lit, "exact_site": exact_site}
    if h is not None:
        d["h"] = h
    return d


def make(name, mode, scene, camera, lights=(), expect=None, settings=None, raw=None):
    return dict(name=name, mode=mode, scene=scene, camera=camera, lights=list(lights), expect=expect or {},
                settings=settings or {}, raw=raw)


# ---- contact and coincidence -----------------------------------------------------------------------
L_OBLIQUE = (-0.5, -0.3, 1.0)


@case
def box_on_plate_coplanar_contact():
    s = combine([box_part(), plate_part()])
    lo = np.array(L_OBLIQUE) / np.linalg.norm(L_OBLIQUE)
    hull = np.array([(0, 0), (1, 0), (1.5, 0.3), (1.5, 1.3), (0.5, 1.3), (0, 1)])
    area = 0.5 * abs(np.dot(hull[:, 0], np.roll(hull[:, 1], -1)) - np.dot(np.roll(hull[:, 0], -1), hull[:, 1]))
    perim = float(np.sum(np.linalg.norm(hull - np.roll(hull, -1, axis=0), axis=1))) + 4.0
    return make("box_on_plate_coplanar_contact", "a box resting exactly on a plate: coplanar contact",
                s, ortho((0, 0, 1), up=(0, 1, 0)), [sun(lo)], settings={"spacing_mm": 1.0}, expect={
                    "spots": [spot((1.25, 1.0, 0), [6], [False]), spot((2.5, -2.5, 0), [6], [True]),
                              spot((0.5, 0.5, 1), [5], [True])],
                    # Shadow on the plate seen from above: the hull of the footprint and its shadow, less the
                    # footprint the box hides. Bound: perimeter x spacing (every boundary cell).
                    "shadow_area": {"face": 6, "light": 0, "area": float(area - 1.0), "perimeter": perim},
                })


@case
def box_on_solid_plate_contact():
    s = combine([box_part(), box_part((-3, -3, -0.2), (3, 3, 0), "Plate")])
    return make("box_on_solid_plate_contact", "a box on a solid plate: the box's bottom face coincides with the plate top",
                s, ortho((1, -0.6, 0.9)), [sun((-1, -0.6, 1))], expect={
                    "qi": [{"edge": [0, 1], "t": 0.5, "qi": 0}, {"edge": [0, 2], "t": 0.5, "qi": 1},
                           {"edge": [2, 3], "t": 0.5, "qi": 1}, {"edge": [2, 6], "t": 0.5, "qi": 1},
                           {"edge": [1, 3], "t": 0.5, "qi": 0}, {"edge": [5, 7], "t": 0.5, "qi": 0},
                           {"edge": [8 + 0, 8 + 1], "t": 0.5, "qi": 0}],
                    "spots": [spot((1.5, 1.0, 0), [11], [False]), spot((2.5, -2.5, 0), [11], [True]),
                              spot((0.5, 0.5, 1), [5], [True])]})


@case
def coincident_faces():
    a = quad_polygons([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    s = combine([(*a, sheet("A")), (*a, sheet("B"))])
    return make("coincident_faces", "two coincident faces (two sheets at the same place)", s,
                ortho((0.3, -0.4, 1)), [sun((0.2, 0.1, 1))], expect={
                    "spots": [spot((0.5, 0.5, 0), [0, 1], [True])],
                    "qi": [{"edge": [0, 1], "t": 0.5, "qi": 0, "oracle": False}]})


@case
def coincident_boxes():
    s = combine([box_part(name="A"), box_part(name="B")])
    return make("coincident_boxes", "two identical solids at the same place (duplicated body)", s,
                ortho((1, 1, 1)), [sun((0.3, 0.5, 1))], expect={
                    "spots": [spot((0.5, 0.5, 1), [5, 11], [True])]})


@case
def faces_1e9_apart():
    v, f = quad_polygons([[-0.5, -0.5, 1 + 1e-9], [1.5, -0.5, 1 + 1e-9], [1.5, 1.5, 1 + 1e-9], [-0.5, 1.5, 1 + 1e-9]])
    s = combine([box_part(), (v, f, sheet("Lid"))])
    # 1e-9 is below the hidden lines' depth tolerance (1e-7 x the scene diagonal, 3e-7 here; OCCT's
    # Precision::Confusion is 1e-7 mm): the lid rests on the box top, as a box rests on a plate, and the
    # top's edges under it are drawn visible, the same along their whole length (QI 0). The float ray
    # oracle knows no tolerance (it would say 1), hence "oracle": False. faces_1e9_apart_tight_tolerance
    # is the same scene with a tolerance below the gap: there the lid hides them.
    return make("faces_1e9_apart", "parallel faces 1e-9 apart: a sheet hovering just above a box top", s,
                ortho((0.2, -0.3, 1)), [sun((0, 0, 1))], expect={
                    "spots": [spot((0.5, 0.5, 1 + 1e-9), [6], [True])],
                    "qi": [{"edge": [4, 5], "t": 0.5, "qi": 0, "oracle": False}, {"edge": [8, 9], "t": 0.5, "qi": 0}]})


@case
def faces_1e9_apart_tight_tolerance():
    c = faces_1e9_apart()
    c.update(name="faces_1e9_apart_tight_tolerance", settings={"depth_tolerance": 1e-10},
             mode="parallel faces 1e-9 apart with a depth tolerance of 1e-10: the lid hides the box top's edges")
    c["expect"] = dict(c["expect"], qi=[{"edge": [4, 5], "t": 0.5, "qi": 1}, {"edge": [8, 9], "t": 0.5, "qi": 0}])
    return c


@case
def duplicated_face():
    v, f = box_polygons((0, 0, 0), (1, 1, 1))
    f = f + [f[5]]
    s = combine([(v, f, solid())])
    return make("duplicated_face", "a face listed twice in one solid (same vertices)", s,
                ortho((1, 1, 1)), [sun((0.3, 0.5, 1))], expect={
                    "spots": [spot((0.5, 0.5, 1), [5, 6], [True])], "warnings": ["duplicates face 5"],
                    # (0,4) is hidden by the face and its copy: QI 1 or 2 depending on deduplication.
                    "qi": [q for q in cube_qi() if q["edge"] != [0, 4]]})


# ---- rays through shared vertices and along shared edges -------------------------------------------
@case
def eye_ray_through_shared_vertex():
    s = combine([box_part()])
    return make("eye_ray_through_shared_vertex", "an eye ray exactly through a vertex shared by three faces",
                s, ortho((1, 1, 1), target=(1, 1, 1)), [sun((0.3, 0.5, 1))], expect={
                    "spots": [spot((1, 1, 1), [1, 3, 5], None, exact_site=True)], "qi": cube_qi(),
                    "no_crack": True})


@case
def cube_along_diagonal():
    s = combine([box_part()])
    # Seen exactly along the diagonal the hidden corner (0,0,0) projects onto the front corner (1,1,1).
    return make("cube_along_diagonal", "hidden vertex exactly behind a visible one: QI walk through a contour vertex",
                s, ortho((1, 1, 1), up=(0, 0, 1), target=(0.5, 0.5, 0.5)), [sun((1, 0.2, 0.1))], expect={
                    "qi": cube_qi(), "spots": [spot((1, 0.5, 0.5), [1], [True])], "no_crack": True})


@case
def eye_ray_along_shared_edge():
    s = combine([box_part()])
    # view (1,0,1): picture x = model y; the top +x edge projects onto row 0, so row 0 runs along it.
    return make("eye_ray_along_shared_edge", "a row of eye rays exactly along an edge shared by two seen faces",
                s, ortho((1, 0, 1), target=(1, 0.5, 1)), [sun((0.5, 0.2, 1))], expect={
                    "spots": [spot((1, 0.5, 1), [1, 5], None, exact_site=True)], "no_crack": True,
                    "qi": [{"edge": [5, 7], "t": 0.5, "qi": 0, "oracle": False}, {"edge": [3, 7], "t": 0.5, "qi": 0},
                           # The ray from this midpoint leaves the box exactly through the shared edge:
                           # counted once (a naive count says 2).
                           {"edge": [0, 2], "t": 0.5, "qi": 1, "oracle": False}]})


@case
def cutting_plane_through_vertex():
    s = combine([box_part()])
    # Perspective: the cutting plane of row 0 passes through the eye and the box corner (1,0,1).
    return make("cutting_plane_through_vertex", "a perspective cutting plane through the eye and a box vertex",
                s, Camera.perspective((4, -3, 2.5), (1, 0, 1)), [sun((0.2, -0.5, 1))], expect={
                    "spots": [spot((1, 0, 1), [1, 2, 5], None, exact_site=True)], "no_crack": True})


@case
def cutting_plane_along_edge():
    s = combine([box_part()])
    # Perspective eye in the plane z=1 of the top face's +x edge and looking at its middle: row 0's
    # plane contains that edge and the whole top face (seen exactly edge-on).
    return make("cutting_plane_along_edge", "a cutting plane containing an edge and a face edge-on (perspective)",
                s, Camera.perspective((4, 0.5, 1), (1, 0.5, 1)), [sun((1, 0.3, 0.6))], expect={
                    # The site at the edge lies on the silhouette (the top face is edge-on): hit or miss.
                    "spots": [spot((1, 0.5, 1), [1, 5, -1], None, exact_site=True), spot((1, 0.5, 0.5), [1], [True])],
                    "no_crack": True})


@case
def face_seen_edge_on():
    s = combine([box_part()])
    # Front view: top, bottom and sides are seen exactly edge-on; the back edges project onto the front ones.
    return make("face_seen_edge_on", "faces seen exactly edge-on (front view of a box)", s,
                ortho((0, -1, 0), target=(0.5, 0, 0.5)), [sun((0.3, -1, 0.5))], expect={
                    "visible_picture": [[-0.5, -0.5, 0.5, -0.5], [0.5, -0.5, 0.5, 0.5],
                                        [0.5, 0.5, -0.5, 0.5], [-0.5, 0.5, -0.5, -0.5]],
                    "spots": [spot((0.5, 0, 0.5), [2], [True])], "no_crack": True})


@case
def shadow_ray_through_vertex():
    s = combine([box_part((1, 1, 1), (2, 2, 2)), plate_part()])
    # The shadow ray from the plate point at the origin runs along the box's diagonal: it enters at
    # the vertex (1,1,1) and leaves at (2,2,2): blocked, whatever the tie rule at the vertex.
    return make("shadow_ray_through_vertex", "a shadow ray exactly through a vertex (and the body's diagonal)", s,
                ortho((0.3, -1, 0.8), target=(0, 0, 0)), [sun((1, 1, 1))], expect={
                    "spots": [spot((0, 0, 0), [6], [False], exact_site=True), spot((-2, -2, 0), [6], [True])]})


@case
def shadow_ray_along_edge():
    s = combine([box_part((0, 0, 1), (1, 1, 2)), plate_part()])
    # Light straight above: the shadow ray from the origin runs along the floating box's vertical edge.
    return make("shadow_ray_along_edge", "a shadow ray exactly along a shared edge (the box corner above the spot)", s,
                ortho((-0.3, -1, 0.8), target=(0, 0, 0)), [sun((0, 0, 1))], expect={
                    "spots": [spot((0, 0, 0), [6], None, exact_site=True), spot((0.5, 0.5, 0), [6], [False]),
                              spot((-1.5, -1.5, 0), [6], [True])]})


@case
def shadow_ray_through_shared_edge_inside():
    s = combine([box_part((0, 0, 1), (1, 1, 2)), plate_part()])
    # Light along (1,0,1): the shadow ray from (-1, 0.5, 0) enters the box exactly through its edge
    # x=0, z=1 (shared by the -x and -z faces) and leaves through the edge x=1, z=2: blocked.
    return make("shadow_ray_through_shared_edge_inside", "a shadow ray entering a solid exactly through a shared edge", s,
                ortho((-0.2, -1, 0.9), target=(-1, 0.5, 0)), [sun((1, 0, 1))], expect={
                    "spots": [spot((-1, 0.5, 0), [6], [False], exact_site=True), spot((-2.5, -2.5, 0), [6], [True])]})


# ---- lights in and near planes ---------------------------------------------------------------------
@case
def light_grazing_face_plane():
    s = combine([box_part()])
    return make("light_grazing_face_plane", "a distant light exactly in the plane of the top face", s,
                ortho((0.6, -0.5, 1)), [sun((1, 0, 0))], expect={
                    "spots": [spot((0.5, 0.5, 1), [5], [False], h=1.0), spot((1, 0.5, 0.5), [1], [True], h=0.0)]})


@case
def light_just_beyond_grazing():
    s = combine([box_part()])
    return make("light_just_beyond_grazing", "a distant light 1e-9 rad above the top face's plane (no shadow acne)", s,
                ortho((0.6, -0.5, 1)), [sun((1, 0, 1e-9))], expect={
                    "spots": [spot((0.5, 0.5, 1), [5], [True]), spot((1, 0.5, 0.5), [1], [True], h=0.0)],
                    "uniform_lit_face": {"face": 5, "light": 0}})


@case
def light_just_behind_grazing():
    s = combine([box_part()])
    return make("light_just_behind_grazing", "a distant light 1e-9 rad below the top face's plane", s,
                ortho((0.6, -0.5, 1)), [sun((1, 0, -1e-9))], expect={
                    "spots": [spot((0.5, 0.5, 1), [5], [False], h=1.0)]})


@case
def point_light_inside_object():
    s = combine([box_part(), plate_part(-0.001)])
    return make("point_light_inside_object", "a point light inside a closed solid: nothing outside is lit", s,
                ortho((1, -0.7, 0.8)), [lamp((0.5, 0.5, 0.5))], expect={
                    "spots": [spot((0.5, 0.5, 1), [5], [False]), spot((1, 0.5, 0.5), [1], [False]),
                              spot((2.5, -2.5, -0.001), [6], [False])]})


@case
def point_light_on_surface():
    s = combine([box_part(), plate_part()])
    # The lamp sits on the top face's centre, which is also the picture origin: a site lies exactly at D = 0.
    return make("point_light_on_surface", "a point light exactly on a face (a spot at distance 0 from it)", s,
                ortho((0.3, -0.4, 1), target=(0.5, 0.5, 1)), [lamp((0.5, 0.5, 1))], expect={
                    "spots": [spot((0.5, 0.5, 1), [5], None, exact_site=True), spot((2.5, -2.5, 0), [6], [False])]})


@case
def point_light_in_face_plane():
    s = combine([box_part()])
    return make("point_light_in_face_plane", "a point light in the plane of the top face, beside the box", s,
                ortho((0.6, -0.5, 1)), [lamp((3, 0.5, 1))], expect={
                    "spots": [spot((0.5, 0.5, 1), [5], [False], h=1.0), spot((1, 0.5, 0.5), [1], [True])]})


# ---- thin, sliver, T-junction, non-manifold --------------------------------------------------------
@case
def sliver_triangles_aspect_1e6():
    v = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1e-6, 0], [0.5, 1, 0]], float)
    faces = [[[0, 1, 2]], [[0, 2, 3]], [[2, 1, 3]]]
    s = Scene.from_polygons(v, faces, [0, 0, 0], [0, 0, 0], (sheet(),))
    return make("sliver_triangles_aspect_1e6", "a sliver triangle of aspect ratio 1e6 inside a sheet", s,
                ortho((0, 0, 1), up=(0, 1, 0)), [sun((0.2, 0.1, 1))], expect={
                    "visible_picture": [[0, 0, 1, 0], [1, 0, 0.5, 1], [0.5, 1, 0, 0]],
                    "spots": [spot((0.5, 0.5, 0), [1, 2], [True])], "no_crack": True})


@case
def thin_plate_1e6():
    s = combine([box_part((0, 0, 0), (1, 1, 1e-6))])
    return make("thin_plate_1e6", "a box 1e-6 thick: side faces of aspect ratio 1e6", s,
                ortho((1, 1, 1)), [sun((0.3, 0.5, 1))], expect={
                    "qi": [q for q in cube_qi() if q["edge"] != [0, 4]], "spots": [spot((0.5, 0.5, 1e-6), [5], [True])]})


@case
def t_junction_sheet():
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 2, 0], [0, 2, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [2, 2, 0]], float)
    faces = [[[0, 1, 2, 3]], [[1, 4, 5, 6]], [[6, 5, 7, 2]]]
    s = Scene.from_polygons(v, faces, [0, 0, 0], [0, 1, 2], (sheet(),))
    return make("t_junction_sheet", "a T-junction: a vertex on another face's edge, no shared edge", s,
                ortho((0, 0, 1), up=(0, 1, 0), target=(1, 1, 0)), [sun((0.2, 0.1, 1))], expect={
                    "spots": [spot((1, 1, 0), [0, 1, 2], [True], exact_site=True), spot((0.5, 1, 0), [0], [True])],
                    "no_crack": True})


@case
def box_on_box_t_junction():
    s = combine([box_part((0, 0, 0), (2, 2, 1), "Base"), box_part((0.5, 0.5, 1), (1.5, 1.5, 2), "Top")])
    return make("box_on_box_t_junction", "parts touching: a box on a larger box (edges end on a face)", s,
                ortho((1, -0.8, 0.7)), [sun((0.4, -0.2, 1))], expect={
                    "qi": [{"edge": [8 + 0, 8 + 1], "t": 0.5, "qi": 0}, {"edge": [8 + 2, 8 + 3], "t": 0.5, "qi": 1},
                           {"edge": [4, 5], "t": 0.5, "qi": 0}, {"edge": [6, 7], "t": 0.95, "qi": 0}, {"edge": [6, 7], "t": 0.1, "qi": 1}],
                    "spots": [spot((1, 1, 2), [11], [True]), spot((1.8, 0.2, 1), [5], [True])]})


@case
def non_manifold_three_faces_one_edge():
    v = np.array([[0, 0, 0], [0, 0, 1], [1, 0, 0], [1, 0, 1], [-0.5, 0.8, 0], [-0.5, 0.8, 1],
                  [-0.5, -0.8, 0], [-0.5, -0.8, 1]], float)
    faces = [[[0, 2, 3, 1]], [[0, 1, 5, 4]], [[0, 6, 7, 1]]]
    s = Scene.from_polygons(v, faces, [0, 0, 0], [0, 1, 2], (sheet("Book"),))
    return make("non_manifold_three_faces_one_edge", "three faces on one edge (non-manifold spine)", s,
                ortho((0.3, -1, 0.2)), [sun((0.5, -1, 0.8))], expect={
                    "qi": [{"edge": [0, 1], "t": 0.5, "qi": 0}, {"edge": [4, 5], "t": 0.5, "qi": 1}],
                    "single_edge": [0, 1]})


@case
def open_box_sheet():
    v, f = box_polygons((0, 0, 0), (1, 1, 1))
    s = combine([(v, f[:5], sheet("Tray"))])
    return make("open_box_sheet", "an open shell as a two-sided sheet (a tray seen from above)", s,
                ortho((0.2, -1, 0.8)), [sun((0.1, -0.5, 1))], expect={
                    "spots": [spot((0.5, 1, 0.6), [3], [True])],
                    "qi": [{"edge": [2, 3], "t": 0.5, "qi": 1}, {"edge": [6, 7], "t": 0.5, "qi": 0}]})


@case
def open_shell_declared_solid():
    v, f = box_polygons((0, 0, 0), (1, 1, 1))
    s = combine([(v, f[:5], solid("OpenBox"))])
    return make("open_shell_declared_solid", "an open shell declared solid: inner faces seen from behind", s,
                ortho((0.2, -0.3, 1)), [sun((0, 0, 1))], expect={
                    "warnings": ["open"], "spots": [spot((0.5, 0.5, 0), [4], [False], h=1.0)]})


@case
def single_two_sided_face():
    s = combine([(*quad_polygons([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]), sheet())])
    return make("single_two_sided_face", "a single two-sided face lit from the eye's side and from behind", s,
                ortho((0.2, -0.3, 1)), [sun((0.1, 0.2, 1)), sun((0.1, 0.2, -1), 3.0)], expect={
                    "spots": [spot((0.5, 0.5, 0), [0], [True, False])],
                    "qi": [{"edge": [0, 1], "t": 0.5, "qi": 0}, {"edge": [2, 3], "t": 0.5, "qi": 0}]})


@case
def single_face_seen_from_below():
    s = combine([(*quad_polygons([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]), sheet())])
    return make("single_face_seen_from_below", "a sheet seen from its back side: the seen side decides", s,
                ortho((0.2, -0.3, -1)), [sun((0.1, 0.2, 1)), sun((0.1, 0.2, -1), 3.0)], expect={
                    "spots": [spot((0.5, 0.5, 0), [0], [False, True])]})


@case
def single_triangle():
    s = combine([(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float), [[[0, 1, 2]]], sheet("Tri"))])
    return make("single_triangle", "a single triangle", s, ortho((0, 0, 1), up=(0, 1, 0)), [sun((0, 0, 1))], expect={
        "visible_picture": [[0, 0, 1, 0], [1, 0, 0, 1], [0, 1, 0, 0]],
        "spots": [spot((0.25, 0.25, 0), [0], [True], h=0.0)], "no_crack": True})


# ---- normals and degenerate faces ------------------------------------------------------------------
@case
def inverted_normal_one_face():
    v, f = box_polygons((0, 0, 0), (1, 1, 1))
    f = [list(x) for x in f]
    f[5] = [list(reversed(f[5][0]))]
    s = combine([(v, f, solid())])
    return make("inverted_normal_one_face", "one face wound against its neighbours (inverted normal)", s,
                ortho((1, 1, 1)), [sun((0.3, 0.5, 1))], expect={"warnings": ["wound"]})


@case
def inside_out_box():
    v, f = box_polygons((0, 0, 0), (1, 1, 1))
    f = [[list(reversed(x[0]))] for x in f]
    s = combine([(v, f, solid())])
    return make("inside_out_box", "a solid with every normal inverted (negative volume)", s,
                ortho((1, 1, 1)), [sun((0.3, 0.5, 1))], expect={"warnings": ["inward"]})


@case
def zero_area_faces():
    v, f = box_polygons((0, 0, 0), (1, 1, 1))
    v = np.concatenate([v, [[0.5, 0, 1], [2, 2, 2]]])
    f = f + [[[4, 8, 5]], [[9, 9, 9]], [[0, 1]]]
    s = combine([(v, f, solid())])
    return make("zero_area_faces", "zero-area faces: collinear, one repeated vertex, two vertices", s,
                ortho((1, 1, 1)), [sun((0.3, 0.5, 1))], expect={
                    "warnings": ["zero area"], "qi": cube_qi(), "spots": [spot((0.5, 0.5, 1), [5], [True])]})


@case
def unwelded_box():
    v, f = box_polygons((0, 0, 0), (1, 1, 1))
    verts, faces = [], []
    for loop in f:
        faces.append([[len(verts) + k for k in range(4)]])
        verts.extend(v[loop[0]])
    s = combine([(np.array(verts), faces, solid())])
    return make("unwelded_box", "a box whose faces share no vertex (unwelded): no cracks between them", s,
                ortho((1, 1, 1), target=(1, 1, 1)), [sun((0.3, 0.5, 1))], expect={
                    "spots": [spot((1, 1, 1), [1, 3, 5], None, exact_site=True), spot((0.5, 0.5, 1), [5], [True])],
                    "no_crack": True})


@case
def coplanar_adjacent_faces():
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [0, 1, 0]], float)
    s = Scene.from_polygons(v, [[[0, 1, 4, 5]], [[1, 2, 3, 4]]], [0, 0], [0, 1], (sheet("Split"),))
    return make("coplanar_adjacent_faces", "two coplanar faces of different patches: their edge is no contour", s,
                ortho((0.3, -0.5, 1)), [sun((0.2, 0.1, 1))], expect={
                    "qi": [{"edge": [1, 4], "t": 0.5, "qi": 0}, {"edge": [0, 5], "t": 0.5, "qi": 0}],
                    "spots": [spot((0.5, 0.5, 0), [0], [True]), spot((1.5, 0.5, 0), [1], [True])]})


@case
def face_with_hole_light_through():
    outer = [[-2, -2, 1], [2, -2, 1], [2, 2, 1], [-2, 2, 1]]
    hole = [[-0.5, -0.5, 1], [-0.5, 0.5, 1], [0.5, 0.5, 1], [0.5, -0.5, 1]]
    v = np.array(outer + hole + [[-3, -3, 0], [3, -3, 0], [3, 3, 0], [-3, 3, 0]], float)
    faces = [[[0, 1, 2, 3], [4, 5, 6, 7]], [[8, 9, 10, 11]]]
    s = Scene.from_polygons(v, faces, [0, 1], [0, 0], (sheet("Screen"), sheet("Floor")))
    return make("face_with_hole_light_through", "light through an opening in a sheet (the paper's Fig. 14)", s,
                ortho((0.1, -0.25, 1)), [sun((0, 0, 1))], settings={"spacing_mm": 2.0}, expect={
                    "spots": [spot((0, 0, 0), [1], [True]), spot((1.2, 1.2, 1), [0], [True]),
                              spot((2.6, -2.6, 0), [1], [True])]})


# ---- scale and offset ------------------------------------------------------------------------------
@case
def offset_1e6_features_1e3():
    o = np.array([1e6, 1e6, 1e6])
    s = combine([box_part(o, o + 1e-3)])
    return make("offset_1e6_features_1e3", "coordinates offset by 1e6 with 1e-3 features", s,
                ortho((1, 1, 1), target=o + 5e-4), [sun((0.3, 0.5, 1))], expect={
                    "qi": cube_qi(), "spots": [spot(o + [5e-4, 5e-4, 1e-3], [5], [True])], "no_crack": True})


@case
def tiny_model_1e4():
    s = combine([box_part((0, 0, 0), (1e-4, 1e-4, 1e-4))])
    return make("tiny_model_1e4", "a model 1e-4 mm in size", s, ortho((1, 1, 1)), [sun((0.3, 0.5, 1))], expect={
        "qi": cube_qi(), "spots": [spot((5e-5, 5e-5, 1e-4), [5], [True])], "no_crack": True})


@case
def huge_model_1e5():
    s = combine([box_part((0, 0, 0), (1e5, 1e5, 1e5)), plate_part(0.0, 3e5)])
    return make("huge_model_1e5", "a model 1e5 mm in size on a plate, under a point light far away", s,
                ortho((1, -0.6, 0.9)), [lamp((-5e5, -3e5, 1e6))], expect={
                    "spots": [spot((5e4, 5e4, 1e5), [5], [True]), spot((2.5e5, -2.5e5, 0), [6], [True])],
                    "no_crack": True})


# ---- cameras ---------------------------------------------------------------------------------------
@case
def eye_inside_object():
    s = combine([box_part((-1, -1, -1), (1, 1, 1))])
    return make("eye_inside_object", "a perspective eye inside a solid: every face seen from inside", s,
                Camera.perspective((0, 0, 0.2), (0, 0, -1), up=(0, 1, 0)), [sun((0.3, 0.5, 1))], expect={
                    "spots": [spot((0, 0, -1), [4], [False], h=1.0, exact_site=True)]})


@case
def eye_near_face_perspective():
    s = combine([box_part()])
    return make("eye_near_face_perspective", "a perspective eye 1e-6 from a face it looks at", s,
                Camera.perspective((0.5, 0.5, 1 + 1e-6), (0.5, 0.5, 1), up=(0, 1, 0)), [sun((0.3, 0.5, 1))], expect={
                    "spots": [spot((0.5, 0.5, 1), [5], [True], exact_site=True)]})


@case
def eye_in_face_plane_perspective():
    s = combine([box_part()])
    return make("eye_in_face_plane_perspective", "a perspective eye exactly in the plane of the top face", s,
                Camera.perspective((4, -3, 1), (0.5, 0.5, 0.5)), [sun((0.3, -0.5, 1))], expect={
                    "spots": [spot((1, 0.5, 0.5), [1], [True])], "no_crack": True})


@case
def model_behind_eye():
    s = combine([box_part((-1, -1, 0), (1, 1, 1)), plate_part()])
    return make("model_behind_eye", "a perspective eye in the middle of a plate: half the model behind it", s,
                Camera.perspective((2, 0, 0.5), (3, 0, 0.3)), [sun((0.3, 0.5, 1))], expect={
                    "spots": [spot((3, 0, 0), [6], None)]})


@case
def up_parallel_to_view():
    s = combine([box_part()])
    raw_cam = {"view_dir": [0, 0, 1], "up": [0, 0, 2], "target": [0, 0, 0]}
    return make("up_parallel_to_view", "the up vector parallel to the view direction (an error)", s, raw_cam,
                [sun((0, 0, 1))], expect={"error": "parallel to the view"})


@case
def nan_vertex():
    return make("nan_vertex", "a NaN vertex coordinate (an error)", None, ortho((1, 1, 1)), [sun((0, 0, 1))],
                expect={"error": "NaN or infinite"}, raw=_raw_box(lambda v: v.__setitem__((3, 1), float("nan"))))


@case
def infinite_vertex():
    return make("infinite_vertex", "an infinite vertex coordinate (an error)", None, ortho((1, 1, 1)), [sun((0, 0, 1))],
                expect={"error": "NaN or infinite"}, raw=_raw_box(lambda v: v.__setitem__((5, 2), float("inf"))))


@case
def empty_scene():
    s = Scene.from_polygons(np.zeros((0, 3)), [], objects=(solid(),))
    return make("empty_scene", "an empty scene (an error that says what to select)", s, ortho((1, 1, 1)),
                [sun((0, 0, 1))], expect={"error": "empty"})


@case
def bad_vertex_index():
    return make("bad_vertex_index", "a face refers to a vertex that does not exist (an error)", None, ortho((1, 1, 1)),
                [sun((0, 0, 1))], expect={"error": "vertex index outside"},
                raw=_raw_box(None, lambda faces: faces[0]["loops"][0].__setitem__(0, 99)))


@case
def zero_light_direction():
    s = combine([box_part()])
    return make("zero_light_direction", "a distant light of zero direction (an error)", s, ortho((1, 1, 1)),
                [{"direction": [0, 0, 0], "intensity": 1.0}], expect={"error": "zero vector"})


@case
def eye_at_target():
    s = combine([box_part()])
    return make("eye_at_target", "a perspective eye exactly at its target (an error)", s,
                {"eye": [1, 1, 1], "target": [1, 1, 1], "up": [0, 0, 1]}, [sun((0, 0, 1))],
                expect={"error": "coincide"})


def _raw_box(edit_vertices=None, edit_faces=None):
    d = combine([box_part()]).to_json_dict()
    d.pop("triangles"), d.pop("tri_face")
    v = np.array(d["vertices"], float)
    if edit_vertices:
        edit_vertices(v)
    d["vertices"] = [[float(x) for x in r] for r in v]
    if edit_faces:
        edit_faces(d["faces"])
    return d


# ---- writing and self-checks -----------------------------------------------------------------------
def _json_camera(cam):
    return cam if isinstance(cam, dict) else cam.to_json()


def _json_light(L):
    return L if isinstance(L, dict) else L.to_json()


def spacing_model(scene, camera, settings):
    st = RenderSettings(**{k: v for k, v in settings.items() if k in ("spacing_mm",)})
    lo, hi = picture_range(scene, camera)
    tr, _, _ = fit_transform(lo, hi, st.scale, st.margin_mm, st.fit_to_mm)
    return st.spacing_mm / tr.scale


def check_expectations(c):
    """Re-derive the non-degenerate expectations with the oracle; raise on a wrong hand value."""
    scene, camera, lights = c["scene"], c["camera"], c["lights"]
    if c["expect"].get("error") or scene is None or isinstance(camera, dict):
        return
    if any(isinstance(L, dict) for L in lights):
        return
    s = spacing_model(scene, camera, c["settings"])
    for sp in c["expect"].get("spots", []):
        uv = camera.project(np.array([sp["at"]]))
        face, _, lit = ray_oracle.classify(scene, camera, lights, uv)
        assert int(face[0]) in sp["faces"] or sp["exact_site"], (c["name"], sp, face)
        if sp["lit"] is not None and not sp["exact_site"]:
            assert lit[0].tolist() == sp["lit"], (c["name"], sp, lit)
            # Away from face and shadow boundaries; a light in the face's plane is the case's point.
            assert ray_oracle.stable_sites(scene, camera, lights, uv, 1.5 * s, grazing_ok=True)[0], \
                (c["name"], "not interior", sp)
    for q in c["expect"].get("qi", []):
        if not q.get("oracle", True):
            continue
        a, b = q["edge"]
        p = scene.vertices[a] + q["t"] * (scene.vertices[b] - scene.vertices[a])
        e = _edge_index(scene, a, b)
        got = ray_oracle.qi_at(scene, camera, p, scene.faces_of_edge(e))
        assert got == q["qi"], (c["name"], q, got)


def _edge_index(scene, a, b):
    lo, hi = min(a, b), max(a, b)
    k = np.nonzero((scene.edges[:, 0] == lo) & (scene.edges[:, 1] == hi))[0]
    assert len(k) == 1, f"no edge {a}-{b}"
    return int(k[0])


def to_json(c):
    d = c["raw"] if c["raw"] is not None else c["scene"].to_json_dict()
    d = dict(d)
    d.update({"name": c["name"], "failure_mode": c["mode"], "camera": _json_camera(c["camera"]),
              "lights": [_json_light(L) for L in c["lights"]],
              "settings": {"spacing_mm": SPACING_MM, **c["settings"]}, "expect": c["expect"]})
    return d


def main():
    """Build and check every case first, then write them (each file atomically) and remove only the
    files of cases that no longer exist: a failing check leaves the corpus as it was."""
    texts = {}
    for fn in CASES:
        c = fn()
        c["settings"] = {"spacing_mm": SPACING_MM, **c["settings"]}
        check_expectations(c)
        texts[c["name"] + ".json"] = json.dumps(to_json(c), indent=None, separators=(",", ":"), allow_nan=True) + "\n"
    for name, text in texts.items():
        atomic_write(os.path.join(HERE, name), text)
    for old in os.listdir(HERE):
        if old.endswith(".json") and old not in texts:
            os.remove(os.path.join(HERE, old))
    print(f"corpus: {len(CASES)} cases written to {HERE}")


if __name__ == "__main__":
    main()
