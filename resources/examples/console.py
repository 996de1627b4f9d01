"""The paper's Fig. 1: a hollow sheet-metal electrical console and a bounded plane below and behind it.

build(doc, ...) adds two objects: "Console", one thin-walled solid (sides, kick panel, sloped
control panel with switch openings, instrument hutch with a meter window, top; open at the back and
the bottom, hollow as Appel's console), and "Floor", a bare rectangular face (a sheet) it stands on.
Every dimension is an argument (mm). Run inside FreeCAD, or with FreeCAD importable.
"""

import FreeCAD
import Part

V = FreeCAD.Vector

# A three-quarter view from the front left and above, as Fig. 1; light from the upper left, so the
# console casts its shadow on the plane to the right and behind.
VIEWS = {"fig1": {"view_dir": (-1.0, -1.6, 1.1), "up": (0, 0, 1)}}
LIGHTS = [{"direction": (-0.9, -0.35, 1.0), "intensity": 1.0}]


def side_profile(depth, kick_height, desk_depth, desk_height, hutch_height):
    """Outer side profile (y, z): front at y = 0, back at y = depth, clockwise seen from +x."""
    return [(0.0, 0.0), (0.0, kick_height), (desk_depth, desk_height), (desk_depth, hutch_height),
            (depth, hutch_height), (depth, 0.0)]


def _inset(profile, offsets):
    """Polygon whose edge k is moved inward by offsets[k] (negative: outward): the inside of the
    sheet metal. Corners are the intersections of consecutive moved edges."""
    n = len(profile)
    lines = []
    for k in range(n):
        (y0, z0), (y1, z1) = profile[k], profile[(k + 1) % n]
        dy, dz = y1 - y0, z1 - z0
        length = (dy * dy + dz * dz) ** 0.5
        # Inward normal of a clockwise polygon (seen with y right, z up) is to the right of the edge.
        ny, nz = dz / length, -dy / length
        d = offsets[k]
        lines.append(((y0 + ny * d, z0 + nz * d), (dy, dz)))
    out = []
    for k in range(n):
        (p, u), (q, w) = lines[k - 1], lines[k]
        det = u[0] * (-w[1]) - u[1] * (-w[0])
        t = ((q[0] - p[0]) * (-w[1]) - (q[1] - p[1]) * (-w[0])) / det
        out.append((p[0] + t * u[0], p[1] + t * u[1]))
    return out


def _prism(profile, x0, length):
    pts = [V(x0, y, z) for y, z in profile]
    return Part.Face(Part.makePolygon(pts + [pts[0]])).extrude(V(length, 0, 0))


def _panel_window(p0, p1, width, u0, u1, x0, x1, depth):
    """A box cutting a window through the flat panel from p0 to p1 (y, z): fractions u0..u1 along
    the panel, x0..x1 across, reaching depth on both sides of the sheet."""
    (y0, z0), (y1, z1) = p0, p1
    dy, dz = y1 - y0, z1 - z0
    length = (dy * dy + dz * dz) ** 0.5
    ey, ez = dy / length, dz / length
    ny, nz = ez, -ey
    a = (y0 + ey * u0 * length, z0 + ez * u0 * length)
    b = (y0 + ey * u1 * length, z0 + ez * u1 * length)
    quad = [(a[0] - ny * depth, a[1] - nz * depth), (b[0] - ny * depth, b[1] - nz * depth),
            (b[0] + ny * depth, b[1] + nz * depth), (a[0] + ny * depth, a[1] + nz * depth)]
    return _prism(quad, x0, x1 - x0)


def console_shape(width=1200.0, depth=800.0, kick_height=700.0, desk_depth=420.0, desk_height=950.0,
                  hutch_height=1350.0, sheet=12.0, switch_rows=2, meter_window=True):
    """The console as one hollow solid of sheet thickness `sheet`."""
    prof = side_profile(depth, kick_height, desk_depth, desk_height, hutch_height)
    outer = _prism(prof, 0.0, width)
    # Inside of the sheet metal: every wall moved in by the sheet thickness, except the bottom edge
    # (last) and the back edge (the one at y = depth), which move out so the cut opens them.
    t = sheet
    offsets = [t, t, t, t, -t, -t]
    inner = _prism(_inset(prof, offsets), t, width - 2 * t)
    shell = outer.cut(inner)
    holes = []
    desk = (prof[1], prof[2])
    for r in range(switch_rows):
        u0 = 0.18 + r * 0.4
        for c in range(3):
            x0 = width * (0.12 + 0.28 * c)
            holes.append(_panel_window(*desk, width, u0, u0 + 0.22, x0, x0 + width * 0.2, 3 * t))
    if meter_window:
        hutch = (prof[2], prof[3])
        holes.append(_panel_window(*hutch, width, 0.25, 0.75, width * 0.3, width * 0.7, 3 * t))
    for h in holes:
        shell = shell.cut(h)
    return shell.removeSplitter()


def floor_shape(width=1200.0, depth=800.0, margin=0.6, behind=2.6):
    """The bounded plane: a rectangle under the console reaching well behind it."""
    x0, y0 = -margin * width, -margin * depth
    return Part.makePlane(width * (1 + 2 * margin), depth * (margin + 1 + behind), V(x0, y0, 0), V(0, 0, 1))


def build(doc=None, width=1200.0, depth=800.0, kick_height=700.0, desk_depth=420.0, desk_height=950.0,
          hutch_height=1350.0, sheet=12.0, switch_rows=2, meter_window=True):
    """Add "Console" (hollow solid) and "Floor" (sheet) to doc (a new document if None); returns them."""
    doc = doc or FreeCAD.newDocument("Console")
    console = doc.addObject("Part::Feature", "Console")
    console.Shape = console_shape(width, depth, kick_height, desk_depth, desk_height, hutch_height, sheet,
                                  switch_rows, meter_window)
    floor = doc.addObject("Part::Feature", "Floor")
    floor.Shape = floor_shape(width, depth)
    doc.recompute()
    return [console, floor]
