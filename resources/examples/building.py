"""The paper's Figs. 3-5: a cardboard model of a building, an assembly of bare planes (sheets).

Run inside FreeCAD (or with FreeCAD importable): build(doc) adds one Part::Feature per wall, roof
slope and ground, each a bare face (a sheet, two-sided), with door and window openings cut out.
"""

import FreeCAD
import Part

V = FreeCAD.Vector

# The three views of the paper: two from eye level, one from high up (Fig. 5).
VIEWS = {
    "fig3": {"view_dir": (1.0, -1.4, 0.45), "up": (0, 0, 1)},
    "fig4": {"view_dir": (-1.2, -1.0, 0.35), "up": (0, 0, 1)},
    "fig5": {"view_dir": (0.8, -0.9, 1.6), "up": (0, 0, 1)},
}
LIGHTS = [{"direction": (0.6, -0.35, 0.75), "intensity": 1.0}]


def _face(points, holes=()):
    outer = Part.Face(Part.makePolygon([V(*p) for p in list(points) + [points[0]]]))
    for h in holes:
        outer = outer.cut(Part.Face(Part.makePolygon([V(*p) for p in list(h) + [h[0]]])))
    return outer.Faces[0] if outer.Faces else outer


def _rect_in_wall(origin, u, v, u0, v0, w, h):
    o, u, v = V(*origin), V(*u), V(*v)
    return [tuple(o + u * a + v * b) for a, b in ((u0, v0), (u0 + w, v0), (u0 + w, v0 + h), (u0, v0 + h))]


def build(doc=None, length=40.0, width=24.0, eave=14.0, ridge=22.0, ground=90.0):
    """Add the building's planes to doc (a new document if None); returns the list of objects."""
    doc = doc or FreeCAD.newDocument("Building")
    L, W, E, R = length, width, eave, ridge
    parts = {}
    # Long walls with a door and windows.
    front_holes = [_rect_in_wall((0, 0, 0), (1, 0, 0), (0, 0, 1), 6, 0.0001, 6, 10),
                   _rect_in_wall((0, 0, 0), (1, 0, 0), (0, 0, 1), 18, 5, 6, 5),
                   _rect_in_wall((0, 0, 0), (1, 0, 0), (0, 0, 1), 29, 5, 6, 5)]
    front_holes[0] = [(x, y, max(z, 0.5) if z < 1 else z) for x, y, z in front_holes[0]]
    parts["WallFront"] = _face([(0, 0, 0), (L, 0, 0), (L, 0, E), (0, 0, E)], front_holes)
    back_holes = [_rect_in_wall((0, W, 0), (1, 0, 0), (0, 0, 1), 8, 5, 8, 5),
                  _rect_in_wall((0, W, 0), (1, 0, 0), (0, 0, 1), 24, 5, 8, 5)]
    parts["WallBack"] = _face([(0, W, 0), (L, W, 0), (L, W, E), (0, W, E)], back_holes)
    # Gable ends.
    parts["GableLeft"] = _face([(0, 0, 0), (0, W, 0), (0, W, E), (0, W / 2, R), (0, 0, E)],
                               [_rect_in_wall((0, 0, 0), (0, 1, 0), (0, 0, 1), W / 2 - 3, 15, 6, 4)])
    parts["GableRight"] = _face([(L, 0, 0), (L, W, 0), (L, W, E), (L, W / 2, R), (L, 0, E)])
    # Roof slopes overhanging the walls a little.
    o = 1.5
    parts["RoofFront"] = _face([(-o, -o, E - o * (R - E) / (W / 2)), (L + o, -o, E - o * (R - E) / (W / 2)),
                                (L + o, W / 2, R), (-o, W / 2, R)])
    parts["RoofBack"] = _face([(-o, W / 2, R), (L + o, W / 2, R), (L + o, W + o, E - o * (R - E) / (W / 2)),
                               (-o, W + o, E - o * (R - E) / (W / 2))])
    # A chimney of four bare planes on the back slope.
    cx, cy = L * 0.7, W * 0.72
    zb = R - (cy - W / 2) / (W / 2) * (R - E) - 1
    zt = R + 4
    cw = 3.0
    for name, pts in {
        "ChimneyA": [(cx, cy, zb), (cx + cw, cy, zb), (cx + cw, cy, zt), (cx, cy, zt)],
        "ChimneyB": [(cx + cw, cy, zb), (cx + cw, cy + cw, zb), (cx + cw, cy + cw, zt), (cx + cw, cy, zt)],
        "ChimneyC": [(cx + cw, cy + cw, zb), (cx, cy + cw, zb), (cx, cy + cw, zt), (cx + cw, cy + cw, zt)],
        "ChimneyD": [(cx, cy + cw, zb), (cx, cy, zb), (cx, cy, zt), (cx, cy + cw, zt)],
    }.items():
        parts[name] = _face(pts)
    g = ground
    parts["Ground"] = _face([(L / 2 - g / 2, W / 2 - g / 2, 0), (L / 2 + g / 2, W / 2 - g / 2, 0),
                             (L / 2 + g / 2, W / 2 + g / 2, 0), (L / 2 - g / 2, W / 2 + g / 2, 0)])
    objs = []
    for name, shape in parts.items():
        obj = doc.addObject("Part::Feature", name)
        obj.Shape = shape
        objs.append(obj)
    doc.recompute()
    return objs
