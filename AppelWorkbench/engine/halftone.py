"""The roster of spots in staggered rows (Appel's Fig. 2) and the plus-sign and square symbols."""

import numpy as np

SYMBOL_PLUS = "plus"
SYMBOL_SQUARE = "square"
SYMBOLS = (SYMBOL_PLUS, SYMBOL_SQUARE)


def row_values(lo, hi, spacing):
    """Row coordinates (y) on the global lattice k*spacing within [lo, hi]; returns (k, y)."""
    k0 = int(np.ceil(lo / spacing - 1e-9))
    k1 = int(np.floor(hi / spacing + 1e-9))
    k = np.arange(k0, k1 + 1)
    return k, k * spacing


def row_sites(row_index, xlo, xhi, spacing):
    """x positions of the spots on row row_index: lattice i*spacing, odd rows offset by half a spacing."""
    off = 0.5 * spacing if (int(row_index) % 2) else 0.0
    i0 = int(np.ceil((xlo - off) / spacing - 1e-9))
    i1 = int(np.floor((xhi - off) / spacing + 1e-9))
    return off + np.arange(i0, i1 + 1) * spacing


def roster(bbox_min, bbox_max, spacing):
    """All spots (S,2) within the picture range bbox, in staggered rows; plus the row index of each."""
    ks, ys = row_values(bbox_min[1], bbox_max[1], spacing)
    pts, rows = [], []
    for k, y in zip(ks, ys):
        xs = row_sites(k, bbox_min[0], bbox_max[0], spacing)
        pts.append(np.stack([xs, np.full_like(xs, y)], axis=1))
        rows.append(np.full(len(xs), k))
    if not pts:
        return np.zeros((0, 2)), np.zeros(0, dtype=int)
    return np.concatenate(pts), np.concatenate(rows)


def symbol_strokes(center, size, symbol=SYMBOL_PLUS, clip_x=None):
    """Polylines of one symbol of full width `size` (page mm) at center.

    clip_x (lo, hi) clips horizontal extents (cutting planes stop tone exactly at interval ends).
    """
    x, y = center
    r = 0.5 * size
    if r <= 0:
        return []
    lo, hi = (x - r, x + r) if clip_x is None else (max(x - r, clip_x[0]), min(x + r, clip_x[1]))
    if symbol == SYMBOL_PLUS:
        out = []
        if hi > lo:
            out.append(np.array([[lo, y], [hi, y]]))
        if clip_x is None or clip_x[0] <= x <= clip_x[1]:
            out.append(np.array([[x, y - r], [x, y + r]]))
        return out
    if symbol == SYMBOL_SQUARE:
        if hi <= lo:
            return []
        return [np.array([[lo, y - r], [hi, y - r], [hi, y + r], [lo, y + r], [lo, y - r]])]
    raise ValueError(f"unknown symbol {symbol!r}")


def symbol_polylines(xy, size, symbol=SYMBOL_PLUS, clip_x=None):
    """All symbols at once: the polylines symbol_strokes gives site by site, in the same order.

    xy (S,2) page centres, size (S,) full widths, clip_x optional (S,2) horizontal limits.
    Returns one (n, k, 2) array of n polylines with k points each.
    """
    xy = np.asarray(xy, float).reshape(-1, 2)
    r = 0.5 * np.asarray(size, float).reshape(-1)
    keep = r > 0
    xy, r = xy[keep], r[keep]
    x, y = xy[:, 0], xy[:, 1]
    if clip_x is None:
        lo, hi, inside = x - r, x + r, np.ones(len(x), bool)
    else:
        c = np.asarray(clip_x, float).reshape(-1, 2)[keep]
        lo, hi = np.maximum(x - r, c[:, 0]), np.minimum(x + r, c[:, 1])
        inside = (c[:, 0] <= x) & (x <= c[:, 1])
    if symbol == SYMBOL_PLUS:
        horiz = np.stack([np.stack([lo, y], 1), np.stack([hi, y], 1)], 1)
        vert = np.stack([np.stack([x, y - r], 1), np.stack([x, y + r], 1)], 1)
        both = np.stack([horiz, vert], 1).reshape(-1, 2, 2)          # site order: horizontal, vertical
        ok = np.stack([hi > lo, inside], 1).reshape(-1)
        return both[ok]
    if symbol == SYMBOL_SQUARE:
        ok = hi > lo
        sq = np.stack([np.stack([lo, y - r], 1), np.stack([hi, y - r], 1), np.stack([hi, y + r], 1),
                       np.stack([lo, y + r], 1), np.stack([lo, y - r], 1)], 1)
        return sq[ok]
    raise ValueError(f"unknown symbol {symbol!r}")


def plus_signs_in_one_stroke(polylines):
    """Tone strokes for a pen plotter: each plus sign (a horizontal two-point stroke followed by a vertical
    one crossing it, as symbol_polylines lists them) as one stroke that draws the vertical arm out and
    back from the crossing: left end, crossing, top, bottom, crossing, right end. One pen lift a sign
    instead of two (a lift, ~0.06 s, is most of a halftone's plot time) for 2 r more pen-down travel,
    the same ink. Other strokes (squares, a sign clipped to one arm, outlines) pass unchanged; the order
    is kept."""
    P = list(polylines)
    n = len(P)
    if n < 2:
        return P
    two = np.fromiter((len(p) == 2 for p in P), bool, n)
    A = np.full((n, 2, 2), np.nan)
    if two.any():
        A[two] = np.stack([np.asarray(P[i], float) for i in np.nonzero(two)[0]])
    h, v = A[:-1], A[1:]
    cond = (two[:-1] & two[1:] & (h[:, 0, 1] == h[:, 1, 1]) & (v[:, 0, 0] == v[:, 1, 0])
            & (np.minimum(h[:, 0, 0], h[:, 1, 0]) <= v[:, 0, 0]) & (v[:, 0, 0] <= np.maximum(h[:, 0, 0], h[:, 1, 0]))
            & (np.minimum(v[:, 0, 1], v[:, 1, 1]) <= h[:, 0, 1]) & (h[:, 0, 1] <= np.maximum(v[:, 0, 1], v[:, 1, 1])))
    out, i = [], 0
    while i < n:
        if i < n - 1 and cond[i]:
            (l, r), (a, b) = A[i], A[i + 1]
            c = (a[0], l[1])
            top, bot = (a, b) if a[1] >= b[1] else (b, a)
            out.append(np.array([l, c, top, bot, c, r]))
            i += 2
        else:
            out.append(P[i])
            i += 1
    return out
