"""Scenes for the cutting-plane tests: the paper's Fig. 14 (light through an opening) and a sheet in space."""

import numpy as np

from AppelWorkbench.engine.primitives import box_polygons, combine, quad_polygons
from AppelWorkbench.engine.scene import KIND_SHEET, KIND_SOLID, SceneObject


def plate_with_hole_polygons(outer=(-2.0, -1.5, 2.0, 1.5), hole=(-0.6, -0.4, 0.8, 0.5), z0=1.0, z1=1.25):
    """A closed solid plate with a rectangular hole through it: top and bottom faces with a hole loop,
    four outer and four inner side faces, normals pointing out of the material."""
    x0, y0, x1, y1 = outer
    hx0, hy0, hx1, hy1 = hole
    ring_o = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]          # counter-clockwise seen from +z
    ring_h = [(hx0, hy0), (hx0, hy1), (hx1, hy1), (hx1, hy0)]  # clockwise seen from +z
    v = []
    for (x, y) in ring_o + ring_h:
        v.append((x, y, z0))
        v.append((x, y, z1))
    bot = lambda i: 2 * i  # noqa: E731
    top = lambda i: 2 * i + 1  # noqa: E731
    o, h = range(4), range(4, 8)
    faces = [
        [[top(i) for i in o], [top(i) for i in h]],                                    # top (+z)
        [[bot(i) for i in reversed(o)], [bot(i) for i in reversed(h)]],                # bottom (-z)
    ]
    for ring in (list(o), list(h)):
        for k in range(4):
            a, b = ring[k], ring[(k + 1) % 4]
            faces.append([[bot(a), bot(b), top(b), top(a)]])
    return np.array(v, float), faces


def fig14_scene(floor=4.0):
    """A plate with a rectangular opening above a floor sheet (Appel's Fig. 14: light through the opening)."""
    pv, pf = plate_with_hole_polygons()
    fv, ff = quad_polygons([[-floor, -floor, 0], [floor, -floor, 0], [floor, floor, 0], [-floor, floor, 0]])
    return combine([(pv, pf, SceneObject("Plate", KIND_SOLID)), (fv, ff, SceneObject("Floor", KIND_SHEET, tone=0.8))])


def sheet_and_box_scene():
    """A tilted two-sided sheet (the paper's 'arbitrary plane in space') over a box on a floor."""
    bv, bf = box_polygons((-0.5, -0.5, 0.0), (0.5, 0.5, 1.0))
    sv, sf = quad_polygons([[-1.5, -1.0, 1.6], [1.2, -1.2, 2.1], [1.4, 1.1, 2.6], [-1.3, 1.3, 2.0]])
    fv, ff = quad_polygons([[-3, -3, 0], [3, -3, 0], [3, 3, 0], [-3, 3, 0]])
    return combine([(bv, bf, SceneObject("Box", KIND_SOLID)), (sv, sf, SceneObject("Sheet", KIND_SHEET)),
                    (fv, ff, SceneObject("Floor", KIND_SHEET))])
