"""Pen-path optimization before plotting: drop duplicates, join touching strokes, order to cut pen-up travel.

Strokes are kept flat (all points (P,2) plus offsets) so 200,000 of them cost a few numpy passes; the
nearest-neighbour order over a grid index and the 2-opt pass run in the compiled core.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .core import core, f64

DEFAULT_TOLERANCE_MM = 1e-3   # points closer than this are the same point (a plotter unit is 0.025 mm)


@dataclass(frozen=True)
class OptimizeSettings:
    dedupe: bool = True
    join: bool = True
    order: bool = True
    two_opt_passes: int = 1        # 0 = greedy nearest neighbour only
    max_block: int = 5000          # longest block a 2-opt move may reverse (bounds the work per move)
    two_opt_max_strokes: int | None = 100_000   # above this many strokes the 2-opt/Or-opt pass is skipped
                                                # (greedy alone: 200,000 strokes in under 2 s); None: always
    tolerance_mm: float = DEFAULT_TOLERANCE_MM
    start: tuple = (0.0, 0.0)      # where the pen starts (page mm)


@dataclass
class PathStats:
    strokes: int = 0
    pen_lifts: int = 0
    pen_down_mm: float = 0.0
    pen_up_mm: float = 0.0
    duplicates_dropped: int = 0
    joins: int = 0
    two_opt_moves: int = 0

    def as_dict(self):
        return {k: (round(v, 3) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


@dataclass
class OptimizeResult:
    polylines: list
    before: PathStats
    after: PathStats
    seconds: dict = field(default_factory=dict)


@dataclass
class Strokes:
    """Polylines stored flat: points (P,2) and offsets (n+1); stroke s is pts[off[s]:off[s+1]]."""

    pts: np.ndarray
    off: np.ndarray

    @staticmethod
    def from_polylines(polylines):
        if not polylines:
            return Strokes(np.zeros((0, 2)), np.zeros(1, np.int64))
        lengths = np.fromiter(map(len, polylines), np.int64, len(polylines))
        return Strokes(np.concatenate(polylines).reshape(-1, 2).astype(float, copy=False),
                       np.r_[0, np.cumsum(lengths)])

    def __len__(self):
        return len(self.off) - 1

    def lengths(self):
        return np.diff(self.off)

    def first(self):
        return self.pts[self.off[:-1]]

    def last(self):
        return self.pts[self.off[1:] - 1]

    def polylines(self):
        return np.split(self.pts, self.off[1:-1]) if len(self) else []

    def take(self, idx):
        return self.assemble(np.asarray(idx, np.int64), np.zeros(len(idx), bool), np.ones(len(idx), bool))

    def assemble(self, stroke, rev, new):
        """Strokes made of pieces: stroke[k] drawn reversed when rev[k]; new[k] False continues the previous one
        (its first point, equal to the previous piece's last, is dropped)."""
        L = self.lengths()[stroke]
        K = len(stroke)
        if K == 0:
            return Strokes(np.zeros((0, 2)), np.zeros(1, np.int64))
        piece = np.repeat(np.arange(K), L)
        local = np.arange(L.sum()) - np.repeat(np.cumsum(L) - L, L)
        idx = self.off[stroke][piece] + np.where(rev[piece], L[piece] - 1 - local, local)
        keep = ~((local == 0) & ~new[piece])
        idx, piece = idx[keep], piece[keep]
        starts = np.nonzero(np.r_[True, new[1:]] if K else [])[0]
        # A new polyline starts at the first kept point of each piece flagged new.
        first_pt = np.searchsorted(piece, starts)
        return Strokes(self.pts[idx], np.r_[first_pt, len(idx)].astype(np.int64))


def path_stats(strokes: Strokes, start=(0.0, 0.0), from_start=True):
    """Stroke count, pen lifts, pen-down length and pen-up travel (from start when from_start) of an order."""
    n = len(strokes)
    st = PathStats(strokes=n, pen_lifts=n)
    if n == 0:
        return st
    step = np.hypot(*np.diff(strokes.pts, axis=0).T)
    inside = np.ones(len(step), bool)
    inside[strokes.off[1:-1] - 1] = False             # the jump from one stroke's end to the next start
    st.pen_down_mm = float(step[inside].sum())
    first, last = strokes.first(), strokes.last()
    gaps = float(np.hypot(*(first[1:] - last[:-1]).T).sum()) if n > 1 else 0.0
    if from_start:
        gaps += float(np.hypot(*(first[0] - np.asarray(start, float))))
    st.pen_up_mm = gaps
    return st


def _groups(keys):
    """Group id of every row of an int64 array (n, k) (equal rows share an id) and the first row of each group."""
    order = np.lexsort(keys.T[::-1])
    k = keys[order]
    new = np.r_[True, np.any(k[1:] != k[:-1], axis=1)]
    group_sorted = np.cumsum(new) - 1
    group = np.empty(len(keys), np.int64)
    group[order] = group_sorted
    first = np.full(group_sorted[-1] + 1, len(keys), np.int64)
    np.minimum.at(first, group, np.arange(len(keys)))
    return group, first


def drop_duplicates(strokes: Strokes, tol=DEFAULT_TOLERANCE_MM):
    """Strokes without repeats (same points within tol, in either direction), first occurrences kept in order."""
    n = len(strokes)
    if n == 0:
        return strokes, 0
    q = 1.0 / tol
    L = strokes.lengths()
    keep = np.zeros(n, bool)
    two = np.nonzero(L == 2)[0]
    if len(two):
        # Segments, vectorized: canonical direction (lexicographically smaller end first), then equal rows.
        a = np.rint(strokes.pts[strokes.off[two]] * q).astype(np.int64)
        b = np.rint(strokes.pts[strokes.off[two] + 1] * q).astype(np.int64)
        swap = (a[:, 0] > b[:, 0]) | ((a[:, 0] == b[:, 0]) & (a[:, 1] > b[:, 1]))
        canon = np.where(swap[:, None], np.concatenate([b, a], 1), np.concatenate([a, b], 1))
        _, first = _groups(canon)
        keep[two[first]] = True
    seen = set()
    for i in np.nonzero(L != 2)[0].tolist():
        k = np.rint(strokes.pts[strokes.off[i]:strokes.off[i + 1]] * q).astype(np.int64)
        key = min(k.tobytes(), k[::-1].tobytes())
        if key not in seen:
            seen.add(key)
            keep[i] = True
    kept = np.nonzero(keep)[0]
    return (strokes if len(kept) == n else strokes.take(kept)), n - len(kept)


def join_touching(strokes: Strokes, tol=DEFAULT_TOLERANCE_MM, straight=False):
    """Chains of strokes whose ends meet (within tol) become single strokes; returns (strokes, joins).
    Where more than two ends meet they pair in index order, or with straight=True the pair that turns
    least first (a line runs on through a vertex where a third one leaves it: a dashed rim keeps its
    pattern past the edges that meet it)."""
    n = len(strokes)
    if n < 2:
        return strokes, 0
    ends = np.stack([strokes.first(), strokes.last()], axis=1).reshape(-1, 2)   # endpoint 2s start, 2s+1 end
    node, _ = _groups(np.rint(ends / tol).astype(np.int64))
    shared = np.bincount(node)[node] >= 2
    if not shared.any():
        return strokes, 0
    # Pair up the endpoints meeting at each node (in index order); ends of one stroke (a loop) are not paired.
    ids = np.nonzero(shared)[0]
    ids = ids[np.argsort(node[ids], kind="stable")]
    partner = np.full(2 * n, -1, np.int64)
    ns = node[ids]
    bounds = np.r_[0, np.nonzero(np.diff(ns))[0] + 1, len(ids)]
    for a, b in zip(bounds[:-1].tolist(), bounds[1:].tolist()):
        grp = ids[a:b].tolist()
        if straight and len(grp) > 2:
            # Each end's direction into its stroke; opposite directions (dot -1) continue straight.
            u = np.array([_inward(strokes, e) for e in grp])
            dots = u @ u.T
            pairs = sorted((dots[i, j], i, j) for i in range(len(grp)) for j in range(i + 1, len(grp))
                           if grp[i] // 2 != grp[j] // 2)
            taken = set()
            for _, i, j in pairs:
                if i not in taken and j not in taken:
                    taken |= {i, j}
                    partner[grp[i]], partner[grp[j]] = grp[j], grp[i]
            continue
        for k in range(0, len(grp) - 1, 2):
            e, f = grp[k], grp[k + 1]
            if e // 2 != f // 2:
                partner[e], partner[f] = f, e
    # Walk chains from strokes with a free end first, then whatever is left (closed loops).
    free = (partner[0::2] < 0) | (partner[1::2] < 0)
    involved = ~((partner[0::2] < 0) & (partner[1::2] < 0))
    used = np.zeros(n, bool)
    piece_s, piece_r, piece_new = [], [], []
    joins = 0
    pl = partner.tolist()
    for s0 in np.r_[np.nonzero(free & involved)[0], np.nonzero(involved)[0]].tolist():
        if used[s0]:
            continue
        rev = pl[2 * s0] >= 0 and pl[2 * s0 + 1] < 0    # start the chain at the free end
        s, exit_e = s0, (2 * s0 if rev else 2 * s0 + 1)
        piece_s.append(s); piece_r.append(rev); piece_new.append(True)
        used[s] = True
        while True:
            nxt = pl[exit_e]
            if nxt < 0 or used[nxt // 2]:
                break
            s, rev = nxt // 2, nxt % 2 == 1            # entered at its end: drawn reversed
            piece_s.append(s); piece_r.append(rev); piece_new.append(False)
            used[s] = True
            exit_e = 2 * s if rev else 2 * s + 1
            joins += 1
    alone = np.nonzero(~involved)[0]
    stroke = np.r_[alone, np.asarray(piece_s, np.int64)]
    rev = np.r_[np.zeros(len(alone), bool), np.asarray(piece_r, bool)]
    new = np.r_[np.ones(len(alone), bool), np.asarray(piece_new, bool)]
    return strokes.assemble(stroke, rev, new), joins


def _inward(strokes: Strokes, e):
    """Unit direction from endpoint e (2 s: stroke s's first point, 2 s + 1: its last) into its stroke."""
    s = e // 2
    a, b = strokes.off[s], strokes.off[s + 1]
    d = strokes.pts[a + 1] - strokes.pts[a] if e % 2 == 0 else strokes.pts[b - 2] - strokes.pts[b - 1]
    L = float(np.hypot(d[0], d[1]))
    return d / L if L > 0 else d


def order_strokes(strokes: Strokes, start=(0.0, 0.0), two_opt_passes=1, max_block=5000, tol=DEFAULT_TOLERANCE_MM):
    """Nearest-neighbour order with reversal over a grid index, then 2-opt (compiled core); strokes that end where
    the next begins are merged. Returns (strokes, 2-opt moves)."""
    n = len(strokes)
    if n < 2:
        return strokes, 0
    ends = f64(np.concatenate([strokes.first(), strokes.last()], axis=1), 4)
    order, reversed_, moves = core("order_strokes").order_strokes(ends, float(start[0]), float(start[1]),
                                                                  int(two_opt_passes), int(max_block))
    order = order.astype(np.int64)
    rev = reversed_.astype(bool)
    entry = np.where(rev[:, None], ends[order, 2:], ends[order, :2])
    exit_ = np.where(rev[:, None], ends[order, :2], ends[order, 2:])
    new = np.r_[True, ~np.all(np.abs(entry[1:] - exit_[:-1]) <= tol, axis=1)]
    return strokes.assemble(order, rev, new), int(moves)


def optimize(polylines, settings: OptimizeSettings = OptimizeSettings()):
    """The optimization pipeline: duplicates, joins, order (+2-opt); stats before and after."""
    strokes = Strokes.from_polylines([p for p in polylines if len(p) >= 2])
    before = path_stats(strokes, settings.start)
    seconds, t = {}, time.perf_counter()
    dropped = joins = moves = 0
    if settings.dedupe:
        strokes, dropped = drop_duplicates(strokes, settings.tolerance_mm)
        seconds["dedupe"], t = time.perf_counter() - t, time.perf_counter()
    if settings.join:
        strokes, joins = join_touching(strokes, settings.tolerance_mm)
        seconds["join"], t = time.perf_counter() - t, time.perf_counter()
    if settings.order:
        passes = settings.two_opt_passes
        if settings.two_opt_max_strokes is not None and len(strokes) > settings.two_opt_max_strokes:
            passes = 0
        strokes, moves = order_strokes(strokes, settings.start, passes, settings.max_block, settings.tolerance_mm)
        seconds["order"] = time.perf_counter() - t
    after = path_stats(strokes, settings.start)
    after.duplicates_dropped, after.joins, after.two_opt_moves = dropped, joins, moves
    return OptimizeResult(strokes.polylines(), before, after, seconds)


def plot_time_s(stats: PathStats, pen_down_mm_s, pen_up_mm_s, pen_lift_s):
    """Estimated plot time: pen-down length at drawing speed, pen-up travel at moving speed, a lift per stroke."""
    return stats.pen_down_mm / pen_down_mm_s + stats.pen_up_mm / pen_up_mm_s + stats.pen_lifts * pen_lift_s
