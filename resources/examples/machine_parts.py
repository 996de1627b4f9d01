"""The paper's machine parts (Figs. 10-15): a stepped bracket, a block with a rectangular opening the
light passes through (Figs. 13-14), a base plate, and their assembly (Figs. 12, 15).

Run inside FreeCAD (or with FreeCAD importable). Every part is a closed solid, parametric in its
dimensions; build_assembly(doc) places the three parts on the base as in Fig. 15.
"""

import FreeCAD
import Part

V = FreeCAD.Vector

VIEWS = {
    "fig10a": {"view_dir": (1.0, -1.3, 0.9), "up": (0, 0, 1)},
    "fig10b": {"view_dir": (1.0, -1.3, 0.9), "up": (0, 0, 1)},
    "fig11": {"view_dir": (-1.0, -1.5, 1.0), "up": (0, 0, 1)},
    "fig13": {"view_dir": (1.2, -1.0, 0.8), "up": (0, 0, 1)},
    "fig14": {"view_dir": (1.2, -1.0, 0.8), "up": (0, 0, 1)},
    "fig12": {"view_dir": (1.0, -1.6, 1.1), "up": (0, 0, 1)},
    "fig15": {"view_dir": (1.3, -1.1, 1.0), "up": (0, 0, 1)},
}
# Fig. 10 and Figs. 13/14 show the same part with the light moved.
LIGHTS = {
    "fig10a": [{"direction": (0.5, -0.3, 0.8)}],
    "fig10b": [{"direction": (-0.7, -0.5, 0.5)}],
    "fig11": [{"direction": (0.4, -0.6, 0.7)}],
    "fig13": [{"direction": (0.7, 0.6, 0.4)}],     # low from behind: no light reaches the floor inside
    "fig14": [{"direction": (0.05, 0.35, 0.94)}],   # high behind: light through the opening
    "fig12": [{"direction": (0.5, -0.4, 0.75)}],
    "fig15": [{"direction": (0.5, -0.4, 0.75)}, {"direction": (-0.6, -0.2, 0.6), "intensity": 0.4}],
}


def stepped_bracket(length=30.0, width=16.0, base_h=5.0, step_h=12.0, step_len=10.0, slot_w=6.0):
    """An L-shaped bracket with a slot through its upright (Fig. 10)."""
    base = Part.makeBox(length, width, base_h)
    upright = Part.makeBox(step_len, width, step_h, V(0, 0, base_h))
    slot = Part.makeBox(step_len + 2, slot_w, step_h * 0.6, V(-1, (width - slot_w) / 2, base_h + step_h * 0.2))
    wedge = Part.makePolygon([V(step_len, 0, base_h), V(step_len + 8, 0, base_h), V(step_len, 0, base_h + 8),
                              V(step_len, 0, base_h)])
    rib = Part.Face(wedge).extrude(V(0, 3, 0))
    rib2 = rib.copy()
    rib2.translate(V(0, width - 3, 0))
    return base.fuse([upright, rib, rib2]).cut(slot).removeSplitter()


def block_with_opening(size=(24.0, 16.0, 18.0), opening=(10.0, 8.0), wall=3.0):
    """A hollow block with a rectangular opening in its top: light passes through onto the floor inside
    (Figs. 13-14). The side facing -y is open below so the lit patch inside can be seen."""
    sx, sy, sz = size
    outer = Part.makeBox(sx, sy, sz)
    inner = Part.makeBox(sx - 2 * wall, sy - 2 * wall, sz - 2 * wall, V(wall, wall, wall))
    ox, oy = opening
    hole = Part.makeBox(ox, oy, wall + 2, V((sx - ox) / 2, (sy - oy) / 2, sz - wall - 1))
    window = Part.makeBox(sx - 4 * wall, wall + 2, sz * 0.45, V(2 * wall, -1, wall))
    return outer.cut(inner).cut(hole).cut(window).removeSplitter()


def stepped_block(length=26.0, width=14.0, height=14.0, step=6.0, groove=5.0):
    """A block stepped down on one side with a V groove along its top (Fig. 11)."""
    body = Part.makeBox(length, width, height)
    stepcut = Part.makeBox(length * 0.45 + 1, width + 2, height - step, V(-1, -1, step))
    g = groove
    tri = Part.makePolygon([V(length * 0.45, width / 2 - g / 2, height + 0.01), V(length * 0.45, width / 2 + g / 2, height + 0.01),
                            V(length * 0.45, width / 2, height - g * 0.6), V(length * 0.45, width / 2 - g / 2, height + 0.01)])
    vcut = Part.Face(tri).extrude(V(length * 0.55 + 1, 0, 0))
    return body.cut(stepcut).cut(vcut).removeSplitter()


def _document(doc, name, parts):
    """Add (object name, shape) pairs to doc (a new document named name if None); returns the objects."""
    doc = doc or FreeCAD.newDocument(name)
    objs = []
    for obj_name, shape in parts:
        obj = doc.addObject("Part::Feature", obj_name)
        obj.Shape = shape
        objs.append(obj)
    doc.recompute()
    return objs


def _placed(shape, offset):
    shape.translate(V(*offset))
    return shape


def build_bracket(doc=None, **dims):
    """Fig. 10's part."""
    return _document(doc, "Bracket", [("Bracket", stepped_bracket(**dims))])


def build_block(doc=None, **dims):
    """Figs. 13-14's part."""
    return _document(doc, "Block", [("Block", block_with_opening(**dims))])


def build_stepped(doc=None, **dims):
    """Fig. 11's part."""
    return _document(doc, "Stepped", [("Stepped", stepped_block(**dims))])


def build_pair(doc=None):
    """The two parts of Figs. 10 and 11 assembled (Fig. 12)."""
    return _document(doc, "Pair", [("Bracket", stepped_bracket()), ("Stepped", _placed(stepped_block(), (32, 1, 0)))])


def build_assembly(doc=None):
    """The three machine parts on a base plate (Fig. 15)."""
    return _document(doc, "Assembly", [
        ("Base", Part.makeBox(80, 60, 4, V(-8, -12, -4))),
        ("Bracket", stepped_bracket()),
        ("Stepped", _placed(stepped_block(), (32, 1, 0))),
        ("Block", _placed(block_with_opening(), (8, 24, 0))),
    ])
