"""Test oracle: a brute-force ray count in plain numpy (every triangle, no grid, no propagation),
with exact rational arithmetic (fractions) wherever a point is too near a triangle edge for floats."""

from fractions import Fraction

import numpy as np

from AppelWorkbench.engine.visibility import screen_points


def screen(scene, camera):
    """Screen-space vertices, as the core computes them (so both decide on the same numbers)."""
    return screen_points(camera, scene.vertices)[0]


def _exact_cross(u, v, w):
    ux, uy, vx, vy, wx, wy = (Fraction(float(c)) for c in (u[0], u[1], v[0], v[1], w[0], w[1]))
    return (vx - ux) * (wy - uy) - (vy - uy) * (wx - ux)


def _displaced_side(u, v):
    if u[1] != v[1]:
        return 1 if u[1] > v[1] else -1
    return 1 if v[0] > u[0] else -1


def _side_on_line(u, v, a, b, t):
    """The documented tie rule for the point a + t (b - a) of the line a-b, displaced by
    eps*(1,0) + eps^2*(0,1), against the directed line u -> v: the exact sides of the displaced ends,
    and where they differ, t against the exact crossing parameter."""
    def side(w):
        o = _exact_cross(u, v, w)
        return (1 if o > 0 else -1) if o != 0 else _displaced_side(u, v)
    oa, ob = side(a), side(b)
    if oa == ob:
        return oa
    fa, fb = _exact_cross(u, v, a), _exact_cross(u, v, b)
    tc = min(Fraction(1), max(Fraction(0), fa / (fa - fb)))
    return oa if Fraction(float(t)) < tc else ob


def ray_count(scene, camera, points_screen, exclude_faces, depth_tol, margin=1e-9, lines=None):
    """Hiding triangles strictly in front of each screen point; None where a point is within `margin`
    of a triangle's projected edge (ambiguous for a float oracle, so not counted), except where the
    point is decided exactly: lines[i] = (a, b) or (a, b, t), the screen ends of the point's line
    (and its parameter on it, else found by projection); then the documented displacement rule
    decides (the line moved by eps*(1,0) + eps^2*(0,1): exact sides of its ends, and where they differ
    the parameter against the crossing's)."""
    S = screen(scene, camera)
    T = scene.triangles.copy()
    n = scene.face_normal[scene.tri_face]
    P = scene.vertices
    flip = np.einsum("ij,ij->i", np.cross(P[T[:, 1]] - P[T[:, 0]], P[T[:, 2]] - P[T[:, 0]]), n) < 0
    T[flip] = T[flip][:, [0, 2, 1]]
    a, b, c = S[T[:, 0]], S[T[:, 1]], S[T[:, 2]]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    two = scene.face_two_sided()[scene.tri_face]
    hiding = np.where(two, area != 0, area > 0)
    sgn = np.sign(area)
    nrm = np.cross(b - a, c - a)
    out = []
    lines = [None] * len(points_screen) if lines is None else lines
    def line_t(ln):
        if len(ln) > 2:
            return float(ln[2])
        d = np.asarray(ln[1][:2], float) - np.asarray(ln[0][:2], float)
        return float(np.dot(p[:2] - np.asarray(ln[0][:2]), d) / max(float(np.dot(d, d)), 1e-300))

    for p, ex, ln in zip(points_screen, exclude_faces, lines):
        def side(u, v):
            e = v - u
            L = np.hypot(e[:, 0], e[:, 1])
            return ((e[:, 0] * (p[1] - u[:, 1]) - e[:, 1] * (p[0] - u[:, 0])) * sgn) / np.where(L > 0, L, 1)
        s1, s2, s3 = side(a, b), side(b, c), side(c, a)
        m = np.minimum(np.minimum(s1, s2), s3)
        cand = hiding & ~np.isin(scene.tri_face, ex)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = a[:, 2] - (nrm[:, 0] * (p[0] - a[:, 0]) + nrm[:, 1] * (p[1] - a[:, 1])) / nrm[:, 2]
        # A triangle with a vertex at an end of the line meets it there in space: it hides wherever it
        # is nearer at all (1e-12 of the largest |depth| of it and the line, rounding), no tolerance zone.
        tol = np.full(len(a), float(depth_tol))
        if ln is not None:
            at_end = np.zeros(len(a), bool)
            for q in (ln[0], ln[1]):
                q = np.asarray(q, float)
                at_end |= np.all(a == q, axis=1) | np.all(b == q, axis=1) | np.all(c == q, axis=1)
            zmax = np.maximum(np.maximum(np.abs(a[:, 2]), np.abs(b[:, 2])), np.maximum(np.abs(c[:, 2]), max(abs(float(ln[0][2])), abs(float(ln[1][2])))))
            tol[at_end] = np.minimum(float(depth_tol), 1e-12 * zmax[at_end])
        front = z - p[2] > tol
        if np.any(cand & np.isfinite(z) & (np.abs(z - p[2] - tol) < np.minimum(1e-9 * (1 + np.abs(tol)), 0.05 * tol))):
            out.append(None)
            continue
        count = int(np.sum(cand & front & (m > margin)))
        ambiguous = False
        for t in np.nonzero(cand & front & (np.abs(m) <= margin))[0]:
            # Near an edge: decide exactly on the core's numbers (the documented tie rule).
            inside = True
            tri = [a[t], b[t], c[t]] if sgn[t] > 0 else [a[t], c[t], b[t]]
            for k in range(3):
                u, v = tri[k], tri[(k + 1) % 3]
                if ln is not None:
                    o = _side_on_line(u, v, ln[0], ln[1], line_t(ln))
                else:
                    o = _exact_cross(u, v, p)
                    if o == 0:
                        ambiguous = True
                        break
                if o <= 0:
                    inside = False
                    break
            if ambiguous:
                break
            count += int(inside)
        out.append(None if ambiguous else count)
    return out
