"""Hidden lines by quantitative invisibility (Appel 1967): the facade over the core and method "lines".

Visible material lines (QI 0) go on LAYER_OUTLINE; hidden ones on LAYER_HIDDEN (QI 1) and
LAYER_HIDDEN_DEEP (QI >= 2) when settings.hidden_lines is on. The QI of every piece is kept in
ctx.line_attrs[layer]["qi"], with the edge id it came from. Smooth edges (inside one surface) and seams
are drawn only where they are contour lines (a cylinder's outline); tangent edges (a fillet meeting a
plane) are drawn only when asked (default off, as TechDraw's SmoothVisible: the contours already show
the shape and tangent edges clutter the halftone), and otherwise behave like smooth edges.
"""

from __future__ import annotations

import numpy as np

from .core import core, f64, i32
from .drawing import LAYER_HIDDEN, LAYER_HIDDEN_DEEP, LAYER_OUTLINE
from .errors import InputError, InternalError
from .scene import EDGE_BOUNDARY, EDGE_SHARP, EDGE_TANGENT, Camera, Scene

# Line modes for the core: 0 never, 1 always, 2 only where it is a contour line.
MODE_NEVER, MODE_ALWAYS, MODE_CONTOUR = 0, 1, 2

_STATUS_MESSAGES = {
    1: ("a vertex has a NaN or infinite coordinate; fix the model", InputError),
    2: ("part of the model is at or behind the eye; move the eye (or the point light) farther from the model", InputError),
    3: ("the scene refers to a vertex or face that does not exist (internal scene error)", InternalError),
}


def raise_for_status(status: int):
    if status:
        msg, cls = _STATUS_MESSAGES.get(status, (f"the core failed with status {status}", InternalError))
        raise cls(msg)


def mesh_arrays(scene: Scene):
    """The arrays every visibility call of the core takes (C-contiguous, typed)."""
    return (f64(scene.vertices, 3), i32(scene.triangles, 3), i32(scene.tri_face), f64(scene.face_normal, 3),
            np.ascontiguousarray(scene.face_two_sided(), dtype=np.uint8))


def frame_arrays(camera: Camera):
    o, x, y, z = camera.frame()
    return f64(np.stack([o, x, y, z]), 3), float(camera.distance or 0.0)


def line_modes(scene: Scene, tangent=False):
    """Mode per scene edge: sharp and boundary edges always; smooth (and tangent unless asked) as contours."""
    cls = scene.edge_class
    mode = np.full(len(cls), MODE_CONTOUR, dtype=np.uint8)
    mode[(cls == EDGE_SHARP) | (cls == EDGE_BOUNDARY)] = MODE_ALWAYS
    if tangent:
        mode[cls == EDGE_TANGENT] = MODE_ALWAYS
    return mode


def hidden_line_pieces(scene: Scene, camera: Camera, tangent=False, check_every=16, modes=None):
    """QI pieces of the drawn material lines: dict of edge (M,), t (M,2) along the projected edge,
    qi (M,), xy (M,4) picture-frame segments, edge_is_contour (E,), stats."""
    if scene.n_edges == 0 or len(scene.triangles) == 0:
        z = np.zeros(0)
        return {"edge": z.astype(np.int32), "t": z.reshape(0, 2), "qi": z.astype(np.int32), "xy": z.reshape(0, 4),
                "edge_is_contour": np.zeros(scene.n_edges, bool), "stats": {}}
    frame, dist = frame_arrays(camera)
    modes = line_modes(scene, tangent) if modes is None else np.ascontiguousarray(modes, dtype=np.uint8)
    edge, t, qi, xy, contour, stats, status = core("hidden_lines").hidden_lines(
        *mesh_arrays(scene), i32(scene.edges, 2), np.ascontiguousarray(scene.edge_face_start, dtype=np.int64),
        i32(scene.edge_faces), modes, frame, dist, int(check_every))
    raise_for_status(status)
    return {"edge": edge, "t": t, "qi": qi, "xy": xy, "edge_is_contour": contour.astype(bool), "stats": stats}


def direct_qi(scene: Scene, camera: Camera, points, exclude=None):
    """Direct ray count (the seeding count) at model points; exclude (P,K) faces carrying each point."""
    pts = f64(points, 3)
    ex = np.full((len(pts), 1), -1, np.int32) if exclude is None else i32(exclude, np.asarray(exclude).shape[1])
    frame, dist = frame_arrays(camera)
    counts, status = core("qi_count").qi_count(*mesh_arrays(scene), frame, dist, pts, ex)
    raise_for_status(status)
    return counts


def visible_lines(scene: Scene, camera: Camera, hidden=True, tangent=False, check_every=16):
    """dict layer -> (M,4) picture-frame segments, and dict layer -> attrs (edge, qi), and core stats."""
    p = hidden_line_pieces(scene, camera, tangent=tangent, check_every=check_every)
    lines, attrs = {}, {}
    layers = [(LAYER_OUTLINE, p["qi"] == 0)]
    if hidden:
        layers += [(LAYER_HIDDEN, p["qi"] == 1), (LAYER_HIDDEN_DEEP, p["qi"] >= 2)]
    for name, keep in layers:
        lines[name] = p["xy"][keep]
        attrs[name] = {"edge": p["edge"][keep], "qi": p["qi"][keep]}
    return lines, attrs, p["stats"]


def run(ctx):
    """Method "lines": Appel's hidden-line drawing, optionally with the shadow outlines."""
    st = ctx.settings
    with ctx.timed("hidden_lines"):
        hidden = bool(st.hidden_lines) and ctx.effect_on("hidden_lines") and ctx.effect_on("hidden_layer")
        lines, attrs, stats = visible_lines(ctx.scene, ctx.camera, hidden=hidden, tangent=st.tangent_edges)
    ctx.lines.update(lines)
    ctx.line_attrs.update(attrs)
    if stats.get("disagreements"):
        ctx.notes.append(f"QI re-check: {stats['disagreements']} lines disagreed with a direct ray count and were re-seeded")
    if st.shadow_outlines and ctx.lights:
        from .drawing import LAYER_SHADOW
        from .shadows import shadow_outlines
        with ctx.timed("shadow_outlines"):
            use = [L for i, L in enumerate(ctx.lights) if ctx.effect_on("shadow_outlines", light=i)]
            if use:
                ctx.lines[LAYER_SHADOW] = shadow_outlines(ctx.scene, ctx.camera, use, method=st.shadow_outlines,
                                                          segment_length=st.segment_length)
