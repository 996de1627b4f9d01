"""Ear-clipping triangulation of planar polygons with holes (for faces given as polygons)."""

import numpy as np


def _signed_area2(p):
    x, y = p[:, 0], p[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _orient(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _bridge_holes(outer, holes, pts):
    """Join each hole to the outer ring by a zero-width bridge (Eberly's method, simplified)."""
    ring = list(outer)
    for hole in sorted(holes, key=lambda h: -max(pts[i][0] for i in h)):
        hole = list(hole)
        k = max(range(len(hole)), key=lambda i: pts[hole[i]][0])
        hx, hy = pts[hole[k]]
        # Closest ring vertex to the right that the bridge can reach without crossing the ring.
        best, best_d = None, np.inf
        for j, v in enumerate(ring):
            vx, vy = pts[v]
            d = (vx - hx) ** 2 + (vy - hy) ** 2
            if vx >= hx and d < best_d and _visible(pts, ring, hole, hx, hy, j):
                best, best_d = j, d
        if best is None:  # fall back to the nearest vertex at all
            best = min(range(len(ring)), key=lambda j: (pts[ring[j]][0] - hx) ** 2 + (pts[ring[j]][1] - hy) ** 2)
        hole_seq = hole[k:] + hole[:k] + [hole[k]]
        ring = ring[: best + 1] + hole_seq + ring[best:]
    return ring


def _segments_cross(p1, p2, p3, p4):
    d1, d2 = _orient(p3, p4, p1), _orient(p3, p4, p2)
    d3, d4 = _orient(p1, p2, p3), _orient(p1, p2, p4)
    return (d1 * d2 < 0) and (d3 * d4 < 0)


def _visible(pts, ring, hole, hx, hy, j):
    a, b = (hx, hy), pts[ring[j]]
    for loop in (ring, hole):
        n = len(loop)
        for i in range(n):
            p, q = pts[loop[i]], pts[loop[(i + 1) % n]]
            if _segments_cross(a, b, p, q):
                return False
    return True


def triangulate_polygon(points2d, loops, strict=False):
    """Triangulate a polygon given by 2D points and loops (outer first, CCW or not; holes after).

    Returns a list of (i, j, k) indices into points2d, counter-clockwise like the outer loop made CCW.
    A remainder with no ear left (collinear or self-touching) is fanned. strict: the outer loop must run
    counter-clockwise as given and every corner clipped must turn left, else None (no fan, no turning).
    """
    pts = [tuple(p) for p in np.asarray(points2d, dtype=float)]
    outer = list(loops[0])
    if _signed_area2(np.array([pts[i] for i in outer])) < 0:
        if strict:
            return None
        outer = outer[::-1]
    holes = []
    for h in loops[1:]:
        h = list(h)
        if len(h) < 3:
            continue
        if _signed_area2(np.array([pts[i] for i in h])) > 0:
            h = h[::-1]
        holes.append(h)
    ring = _bridge_holes(outer, holes, pts) if holes else outer
    tris = []
    idx = list(ring)
    guard = 0
    while len(idx) > 3 and guard < 10 * len(ring) ** 2:
        guard += 1
        n = len(idx)
        clipped = False
        for i in range(n):
            a, b, c = idx[i - 1], idx[i], idx[(i + 1) % n]
            pa, pb, pc = pts[a], pts[b], pts[c]
            if _orient(pa, pb, pc) <= 0:
                continue
            inside = False
            for v in idx:
                if v in (a, b, c):
                    continue
                pv = pts[v]
                if pv in (pa, pb, pc):
                    continue
                if _orient(pa, pb, pv) >= 0 and _orient(pb, pc, pv) >= 0 and _orient(pc, pa, pv) >= 0:
                    inside = True
                    break
            if not inside:
                tris.append((a, b, c))
                del idx[i]
                clipped = True
                break
        if not clipped:  # degenerate remainder (collinear or self-touching): fan it
            if strict:
                return None
            for i in range(1, len(idx) - 1):
                if _orient(pts[idx[0]], pts[idx[i]], pts[idx[i + 1]]) != 0:
                    tris.append((idx[0], idx[i], idx[i + 1]))
            idx = []
            break
    if len(idx) == 3:
        o = _orient(pts[idx[0]], pts[idx[1]], pts[idx[2]])
        if strict and not o > 0:
            return None
        if o != 0:
            tris.append(tuple(idx))
    return tris
