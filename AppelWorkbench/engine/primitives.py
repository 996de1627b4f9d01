"""Small scenes built in plain Python (boxes, plates, quads) for tests, the corpus and examples."""

import numpy as np

from .scene import KIND_SHEET, KIND_SOLID, Scene, SceneObject

# Box faces as loops over corners indexed by bits (x, y, z); counter-clockwise seen from outside.
_BOX_FACES = [
    [0, 4, 6, 2],  # -x
    [1, 3, 7, 5],  # +x
    [0, 1, 5, 4],  # -y
    [2, 6, 7, 3],  # +y
    [0, 2, 3, 1],  # -z
    [4, 5, 7, 6],  # +z
]


def box_polygons(lo, hi):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    corners = np.array([[hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2]]
                        for i in range(8)])
    return corners, [[list(f)] for f in _BOX_FACES]


def quad_polygons(corners):
    """One two-sided quad (a sheet) from 4 corners in order."""
    return np.asarray(corners, float), [[[0, 1, 2, 3]]]


def combine(parts, tangent_pairs=()):
    """Scene from parts [(vertices, faces, SceneObject)], one object each, faces keep their order."""
    verts, faces, fobj, patch, objects = [], [], [], [], []
    base = 0
    for k, (v, fs, obj) in enumerate(parts):
        verts.append(np.asarray(v, float))
        for j, loops in enumerate(fs):
            faces.append([[base + i for i in loop] for loop in loops])
            fobj.append(k)
            patch.append(j)
        objects.append(obj)
        base += len(v)
    return Scene.from_polygons(np.concatenate(verts) if verts else np.zeros((0, 3)), faces, fobj, patch, objects,
                               tangent_pairs=tangent_pairs)


def box(lo=(0, 0, 0), hi=(1, 1, 1), name="Box", tone=1.0):
    v, f = box_polygons(lo, hi)
    return combine([(v, f, SceneObject(name, KIND_SOLID, tone=tone))])


def box_on_plate(box_lo=(0, 0, 0), box_hi=(1, 1, 1), plate=((-3, -3), (3, 3)), plate_z=0.0, plate_as_sheet=True):
    """A box resting on a plate (the plate a two-sided sheet at plate_z, or a thin solid below it)."""
    bv, bf = box_polygons(box_lo, box_hi)
    (x0, y0), (x1, y1) = plate
    if plate_as_sheet:
        pv, pf = quad_polygons([[x0, y0, plate_z], [x1, y0, plate_z], [x1, y1, plate_z], [x0, y1, plate_z]])
        pobj = SceneObject("Plate", KIND_SHEET)
    else:
        pv, pf = box_polygons((x0, y0, plate_z - 0.1), (x1, y1, plate_z))
        pobj = SceneObject("Plate", KIND_SOLID)
    return combine([(bv, bf, SceneObject("Box", KIND_SOLID)), (pv, pf, pobj)])


def uv_sphere(center=(0, 0, 0), radius=1.0, n_lat=16, n_lon=32, name="Sphere"):
    """A closed triangulated sphere; all triangles belong to one smooth patch (patch 0)."""
    c = np.asarray(center, float)
    verts = [c + [0, 0, radius]]
    for i in range(1, n_lat):
        th = np.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * np.pi * j / n_lon
            verts.append(c + radius * np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)]))
    verts.append(c + [0, 0, -radius])
    south = len(verts) - 1

    def ring(i, j):
        return 1 + (i - 1) * n_lon + (j % n_lon)

    faces = []
    for j in range(n_lon):
        faces.append([[0, ring(1, j), ring(1, j + 1)]])
    for i in range(1, n_lat - 1):
        for j in range(n_lon):
            a, b, cc, d = ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j + 1)
            faces.append([[a, b, cc]])
            faces.append([[a, cc, d]])
    for j in range(n_lon):
        faces.append([[ring(n_lat - 1, j), south, ring(n_lat - 1, j + 1)]])
    scene = Scene.from_polygons(np.array(verts), faces, np.zeros(len(faces), np.int32),
                                np.zeros(len(faces), np.int32), (SceneObject(name, KIND_SOLID),))
    return scene
