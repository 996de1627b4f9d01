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
from .scene import EDGE_BOUNDARY, EDGE_SHARP, EDGE_SMOOTH, EDGE_TANGENT, Camera, Scene

# Line modes for the core: 0 never, 1 always, 2 only where it is a contour line.
# Re-check every k-th piece by a direct ray count (Appel's propagation is seeded once per network of
# lines; the sample catches an error that travelled). 1 = every piece (the tests), 0 = none.
CHECK_EVERY = 16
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
    table = np.full(max(EDGE_SHARP, EDGE_SMOOTH, EDGE_BOUNDARY, EDGE_TANGENT) + 1, MODE_CONTOUR, dtype=np.uint8)
    table[[EDGE_SHARP, EDGE_BOUNDARY]] = MODE_ALWAYS
    if tangent:
        table[EDGE_TANGENT] = MODE_ALWAYS
    return table[np.asarray(scene.edge_class, dtype=np.intp)]


def smooth_contour_edges(scene: Scene, camera: Camera, tangent=False):
    """Edges not drawn for themselves (smooth; tangent unless asked) that are contour lines in this
    view: one adjacent face turned to the eye and one away (a cylinder's outline). Float test, for
    the planner's no-hidden-line path; the core decides the same exactly."""
    cls = scene.edge_class
    cand = (cls == EDGE_SMOOTH) | ((cls == EDGE_TANGENT) & (not tangent))
    two = np.diff(scene.edge_face_start) == 2
    ids = np.nonzero(cand & two)[0]
    if len(ids) == 0:
        return ids
    f0 = scene.edge_faces[scene.edge_face_start[ids]]
    f1 = scene.edge_faces[scene.edge_face_start[ids] + 1]
    mid = scene.vertices[scene.edges[ids]].mean(axis=1)
    to_eye = np.asarray(camera.view_dir)[None, :] if camera.distance is None else camera.eye[None, :] - mid
    s0 = np.einsum("ij,ij->i", scene.face_normal[f0], to_eye) > 0
    s1 = np.einsum("ij,ij->i", scene.face_normal[f1], to_eye) > 0
    return ids[s0 != s1]


def hidden_line_pieces(scene: Scene, camera: Camera, tangent=False, check_every=None, modes=None, depth_tolerance=None):
    """QI pieces of the drawn material lines: dict of edge (M,), t (M,2) along the projected edge,
    qi (M,), xy (M,4) picture-frame segments, edge_is_contour (E,), stats.

    check_every: re-check every k-th piece by a direct ray count (None = CHECK_EVERY, 1 = all, 0 = never);
    a disagreement sweeps that line, re-seeds its far vertex and checks the rest of its network fully.
    depth_tolerance: how much nearer a surface must be to hide (model mm); None = 1e-7 x the diagonal.
    Give the tessellation's deflection for assemblies whose parts touch on curved faces."""
    if scene.n_edges == 0 or len(scene.triangles) == 0:
        z = np.zeros(0)
        return {"edge": z.astype(np.int32), "t": z.reshape(0, 2), "qi": z.astype(np.int32), "xy": z.reshape(0, 4),
                "edge_is_contour": np.zeros(scene.n_edges, bool), "stats": {}}
    modes = line_modes(scene, tangent) if modes is None else np.ascontiguousarray(modes, dtype=np.uint8)
    check = int(CHECK_EVERY if check_every is None else check_every)
    from . import nearclip
    near = nearclip.near_depth(scene, camera)
    if near is not None:
        # Geometry at or behind a perspective eye: QI on the scene clipped to the frustum (engine/nearclip.py).
        return nearclip.hidden_line_pieces(scene, camera, near, modes, check,
                                           _tol(default_depth_tolerance(scene, depth_tolerance)))
    frame, dist = frame_arrays(camera)
    edge, t, qi, xy, contour, stats, status = core("hidden_lines").hidden_lines(
        *mesh_arrays(scene), i32(scene.edges, 2), np.ascontiguousarray(scene.edge_face_start, dtype=np.int64),
        i32(scene.edge_faces), modes, frame, dist, check, _tol(default_depth_tolerance(scene, depth_tolerance)))
    raise_for_status(status)
    return {"edge": edge, "t": t, "qi": qi, "xy": xy, "edge_is_contour": contour.astype(bool), "stats": stats}


def default_depth_tolerance(scene: Scene, depth_tolerance=None):
    """The depth tolerance to use: the one given, else the tessellation's deflection when the scene
    was meshed from CAD (parts touching on curved faces then never hide each other's lines), else
    None (the core's 1e-7 of the scene diagonal)."""
    if depth_tolerance is not None:
        return float(depth_tolerance)
    d = getattr(scene, "tessellation_deflection", None)
    return None if d is None else float(d)


def _tol(depth_tolerance):
    return -1.0 if depth_tolerance is None else float(depth_tolerance)


def direct_qi(scene: Scene, camera: Camera, points, exclude=None, depth_tolerance=None):
    """Direct ray count (the seeding count) at model points; exclude (P,K) faces carrying each point."""
    pts = f64(points, 3)
    ex = np.full((len(pts), 1), -1, np.int32) if exclude is None else i32(exclude, np.asarray(exclude).shape[1])
    frame, dist = frame_arrays(camera)
    counts, status = core("qi_count").qi_count(*mesh_arrays(scene), frame, dist, pts, ex,
                                               _tol(default_depth_tolerance(scene, depth_tolerance)))
    raise_for_status(status)
    return counts


def covered_once(segs, tol, rank=None):
    """Segments to keep so that collinear overlapping runs are drawn once (a box seen straight from
    above has its bottom edges exactly under its top edges; an unwelded box has every edge twice; the
    edges of a face seen edge-on all fall on one line). On each supporting line the parts of a segment
    already covered are dropped, and a part not longer than tol is dropped whole. With rank (M,) the
    lower rank is drawn first: pass the layer order (visible, hidden, hidden2) and a hidden line that
    coincides with a visible one is left out there (one line, solid if either is visible).
    Returns (segments (K,4), index (K,) of the segment each came from), in the input's order: a
    segment partly covered comes back trimmed, or in two pieces when covered in its middle."""
    segs = np.asarray(segs, float).reshape(-1, 4)
    if len(segs) == 0:
        return segs, np.zeros(0, int)
    rank = np.zeros(len(segs), int) if rank is None else np.asarray(rank, int)
    d = segs[:, 2:] - segs[:, :2]
    L = np.linalg.norm(d, axis=1)
    line = _supporting_lines(segs, d, L, tol)
    order = np.lexsort((rank, line))
    starts = np.concatenate([[0], np.nonzero(np.diff(line[order]))[0] + 1, [len(order)]])
    alone = np.diff(starts) == 1
    keep_i, keep_t = [order[starts[:-1][alone]]], [np.tile([0.0, 1.0], (int(alone.sum()), 1))]
    for g in np.nonzero(~alone)[0]:
        members = order[starts[g]:starts[g + 1]]
        i0 = members[0]
        u = d[i0] / L[i0] if L[i0] > 0 else np.array([1.0, 0.0])
        s0, s1 = (segs[members, :2] @ u).tolist(), (segs[members, 2:] @ u).tolist()
        one_rank = rank[members[0]] == rank[members[-1]]
        covered, reach = [], -np.inf   # what is drawn on this line: intervals (ranks mixed), or its reach
        got_i, got_t = [], []
        for k in sorted(range(len(members)), key=lambda k: (rank[members[k]], min(s0[k], s1[k]))):
            lo, hi = min(s0[k], s1[k]), max(s0[k], s1[k])
            if one_rank:
                # One layer, swept by lo: what is left of [lo, hi] is the part beyond the reach so far.
                parts, reach = [(max(lo, reach), hi)], max(reach, hi)
            else:
                parts, covered = _subtract(lo, hi, covered), _union(covered, lo, hi)
            for a, b in parts:
                if b - a > tol:
                    # The kept part as parameters on the segment itself (a piece never leaves its edge).
                    span = s1[k] - s0[k]
                    got_i.append(members[k]), got_t.append(sorted(((a - s0[k]) / span, (b - s0[k]) / span)))
        keep_i.append(np.asarray(got_i, int)), keep_t.append(np.asarray(got_t, float).reshape(-1, 2))
    idx, t = np.concatenate(keep_i), np.concatenate(keep_t)
    back = np.argsort(idx, kind="stable")
    idx, t = idx[back], t[back]
    out = np.concatenate([segs[idx, :2] + t[:, :1] * d[idx], segs[idx, :2] + t[:, 1:] * d[idx]], axis=1)
    # Untouched segments come back bit for bit.
    whole = (t[:, 0] == 0.0) & (t[:, 1] == 1.0)
    out[whole] = segs[idx[whole]]
    return out, idx


def _supporting_lines(segs, d, L, tol):
    """A label per segment, equal for segments on one line (both ends of each within tol of the line
    of the longest). Directions on the half circle [0, pi) (a segment and its reverse share one) go
    together where the shorter of two sorted neighbours, laid along the other, stays within tol (angle
    gap <= 2 tol / its length, between 1e-9 and 1e-6), then offsets along the normal within tol. Both
    are clustered at gaps between sorted neighbours, so no rounding boundary splits a line; angles
    just below pi join those just above 0. A member off its line's longest segment by more than tol
    gets a label of its own."""
    n_seg = len(segs)
    ang = np.where(L > 0, np.mod(np.arctan2(d[:, 1], d[:, 0]), np.pi), 0.0)
    by_ang = np.argsort(ang, kind="stable")
    a, La = ang[by_ang], L[by_ang]
    atol = lambda l0, l1: np.clip(2 * tol / np.maximum(np.minimum(l0, l1), 1e-300), 1e-9, 1e-6)  # noqa: E731
    group = np.empty(n_seg, np.int64)
    group[by_ang] = np.concatenate([[0], np.cumsum(np.diff(a) > atol(La[:-1], La[1:]))])
    if group.max() > 0 and a[0] + np.pi - a[-1] <= atol(La[0], La[-1]):
        group[group == group.max()] = 0
    # One reference direction per direction group: its longest member's (antiparallel members agree).
    u = d[_longest(group, L)] / np.maximum(L[_longest(group, L)], 1e-300)[:, None]
    u[L[_longest(group, L)] == 0] = (1.0, 0.0)
    mid = 0.5 * (segs[:, :2] + segs[:, 2:])
    c = -u[:, 1] * mid[:, 0] + u[:, 0] * mid[:, 1]
    by_c = np.lexsort((c, group))
    new = np.concatenate([[0], (np.diff(group[by_c]) != 0) | (np.diff(c[by_c]) > tol)])
    line = np.empty(n_seg, np.int64)
    line[by_c] = np.cumsum(new)
    # Check every member against its line's longest segment; a stray one stands alone.
    ref = _longest(line, L)
    p0, ur = segs[ref, :2], d[ref] / np.maximum(L[ref], 1e-300)[:, None]
    off = np.maximum(np.abs((segs[:, 0] - p0[:, 0]) * ur[:, 1] - (segs[:, 1] - p0[:, 1]) * ur[:, 0]),
                     np.abs((segs[:, 2] - p0[:, 0]) * ur[:, 1] - (segs[:, 3] - p0[:, 1]) * ur[:, 0]))
    stray = (off > tol) & (L[ref] > 0)
    line[stray] = line.max() + 1 + np.arange(int(stray.sum()))
    return line


def _longest(label, L):
    """(M,) index of the longest segment with the same label as each."""
    order = np.lexsort((-L, label))
    first = np.empty(label.max() + 1, np.int64)
    lab = label[order]
    head = np.concatenate([[True], lab[1:] != lab[:-1]])
    first[lab[head]] = order[head]
    return first[label]


def _subtract(a, b, covered):
    """Parts of [a, b] outside the disjoint sorted intervals covered."""
    parts = []
    for lo, hi in covered:
        if hi <= a or lo >= b:
            continue
        if lo > a:
            parts.append((a, lo))
        a = max(a, hi)
    if b > a:
        parts.append((a, b))
    return parts


def _union(covered, a, b):
    """covered with [a, b] added, still disjoint and sorted."""
    keep = [(lo, hi) for lo, hi in covered if hi < a or lo > b]
    for lo, hi in covered:
        if not (hi < a or lo > b):
            a, b = min(a, lo), max(b, hi)
    return sorted(keep + [(a, b)])


def drawn_once(lines, attrs, tol, order=(LAYER_OUTLINE, LAYER_HIDDEN, LAYER_HIDDEN_DEEP)):
    """(lines, attrs) (dict layer -> (M,4) segments, dict layer -> {name: (M,) array}) with coincident
    runs drawn once across the layers (covered_once), the earlier layer in order first: one line
    where drawn edges coincide, visible if either is visible there. Layers not in order are kept."""
    names = [n for n in order if n in lines]
    if not names:
        return lines, attrs
    segs = [np.asarray(lines[n], float).reshape(-1, 4) for n in names]
    rank = np.concatenate([np.full(len(sg), r) for r, sg in enumerate(segs)])
    start = np.concatenate([[0], np.cumsum([len(sg) for sg in segs])])
    kept, k = covered_once(np.concatenate(segs), tol, rank=rank)
    lines, attrs = dict(lines), dict(attrs)
    for r, n in enumerate(names):
        on = rank[k] == r
        lines[n] = kept[on]
        if n in attrs:
            attrs[n] = {key: np.asarray(v)[k[on] - start[r]] for key, v in attrs[n].items()}
    return lines, attrs


def screen_points(camera: Camera, points):
    """The screen-space coordinates the core decides on (view coordinates; perspective mapped
    projectively so the eye goes to +infinity), computed by the core itself."""
    frame, dist = frame_arrays(camera)
    xyz, ok = core("qi_screen").qi_screen(f64(points, 3), frame, dist)
    return xyz, ok.astype(bool)


def visible_lines(scene: Scene, camera: Camera, hidden=True, tangent=False, check_every=None, depth_tolerance=None):
    """dict layer -> (M,4) picture-frame segments: LAYER_OUTLINE (QI 0), and with hidden also
    LAYER_HIDDEN (QI 1) and LAYER_HIDDEN_DEEP (QI >= 2). The contract other methods use."""
    return layered_lines(scene, camera, hidden, tangent, check_every, depth_tolerance)[0]


def layered_lines(scene: Scene, camera: Camera, hidden=True, tangent=False, check_every=None, depth_tolerance=None):
    """(dict layer -> (M,4) segments, dict layer -> attrs {edge, qi}, core stats).
    Collinear overlapping runs are drawn once, on the layer of the least hidden (covered_once)."""
    p = hidden_line_pieces(scene, camera, tangent=tangent, check_every=check_every, depth_tolerance=depth_tolerance)
    lines, attrs = {}, {}
    layers = [(LAYER_OUTLINE, p["qi"] == 0)]
    if hidden:
        layers += [(LAYER_HIDDEN, p["qi"] == 1), (LAYER_HIDDEN_DEEP, p["qi"] >= 2)]
    for name, keep in layers:
        lines[name] = p["xy"][keep]
        attrs[name] = {"edge": p["edge"][keep], "qi": p["qi"][keep]}
    lines, attrs = drawn_once(lines, attrs, 1e-9 * max(1.0, 2.0 * scene.radius()))
    return lines, attrs, p["stats"]


def run(ctx):
    """Method "lines": Appel's hidden-line drawing, optionally with the shadow outlines."""
    st = ctx.settings
    with ctx.timed("hidden_lines"):
        # This method is hidden-line removal itself (the plan keeps hidden_lines on for it): the
        # hidden layer follows the settings and the plan's hidden_layer row only.
        hidden = bool(st.hidden_lines) and ctx.effect_on("hidden_layer")
        lines, attrs, stats = layered_lines(ctx.scene, ctx.camera, hidden=hidden, tangent=st.tangent_edges,
                                            depth_tolerance=st.depth_tolerance)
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
                                                          segment_length=st.segment_length,
                                                          depth_tolerance=st.depth_tolerance, notes=ctx.notes)
