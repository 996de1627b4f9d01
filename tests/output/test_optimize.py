"""Pen-path optimization: the same segments come out, duplicates go, touching strokes join, travel drops;
the compiled greedy order equals a plain-Python nearest-neighbour oracle."""

import numpy as np
import pytest

from AppelWorkbench.engine.optimize import (OptimizeSettings, Strokes, drop_duplicates, join_touching, optimize,
                                            order_strokes, path_stats)


def segset(polylines, q=1000):
    out = []
    for p in polylines:
        k = np.rint(np.asarray(p) * q).astype(int)
        for a, b in zip(map(tuple, k[:-1]), map(tuple, k[1:])):
            out.append((a, b) if a <= b else (b, a))
    return out


def random_strokes(n, seed):
    rng = np.random.default_rng(seed)
    c = rng.uniform(0, 200, (n, 2))
    a = rng.uniform(0, np.pi, n)
    d = 0.5 * rng.uniform(0.3, 3, n)[:, None] * np.c_[np.cos(a), np.sin(a)]
    return [np.array([p - e, p + e]) for p, e in zip(c, d)]


def greedy_oracle(polys, start):
    """Nearest neighbour with reversal, brute force: from the pen, the nearest end of any stroke left."""
    left = list(range(len(polys)))
    pos, out = np.asarray(start, float), []
    while left:
        best = min(((np.hypot(*(polys[s][k] - pos)), s, k) for s in left for k in (0, -1)))
        _, s, k = best
        left.remove(s)
        p = polys[s] if k == 0 else polys[s][::-1]
        out.append(p)
        pos = p[-1]
    return out


def test_greedy_order_equals_the_brute_force_oracle():
    polys = random_strokes(300, 1)
    ours, _ = order_strokes(Strokes.from_polylines(polys), (0.0, 0.0), two_opt_passes=0, tol=-1)
    oracle = greedy_oracle(polys, (0.0, 0.0))
    assert len(ours) == len(oracle)
    for a, b in zip(ours.polylines(), oracle):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("passes", [0, 1, 3])
def test_optimize_keeps_every_segment_and_cuts_travel(passes):
    polys = random_strokes(3000, 2)
    # Chains that touch (a polygon cut into segments) and exact duplicates, some reversed.
    t = np.linspace(0, 2 * np.pi, 61)
    ring = np.c_[100 + 40 * np.cos(t), 100 + 40 * np.sin(t)]
    polys += [ring[i:i + 2] for i in range(60)]
    polys += [p[::-1].copy() for p in polys[:40]] + [p.copy() for p in polys[40:50]]
    rng = np.random.default_rng(5)
    order = rng.permutation(len(polys))
    polys = [polys[i] for i in order]
    res = optimize(polys, OptimizeSettings(two_opt_passes=passes))
    assert sorted(set(segset(polys))) == sorted(segset(res.polylines))      # same segments, each once
    assert res.after.duplicates_dropped == 50
    assert res.after.joins >= 59                                            # the ring becomes one stroke
    assert res.after.pen_up_mm < 0.1 * res.before.pen_up_mm
    assert abs(res.after.pen_down_mm - path_stats(Strokes.from_polylines(res.polylines)).pen_down_mm) < 1e-6


def test_two_opt_never_lengthens_the_greedy_path():
    polys = random_strokes(5000, 3)
    s = Strokes.from_polylines(polys)
    greedy = path_stats(order_strokes(s, two_opt_passes=0)[0]).pen_up_mm
    better = path_stats(order_strokes(s, two_opt_passes=2)[0]).pen_up_mm
    assert better <= greedy


def test_duplicates_are_found_in_either_direction_and_joins_follow_shared_ends():
    a = np.array([[0.0, 0.0], [1.0, 0.0]])
    s = Strokes.from_polylines([a, a[::-1].copy(), a + 1e-5, np.array([[1.0, 0.0], [1.0, 1.0], [0, 1.0]])])
    out, dropped = drop_duplicates(s)
    assert dropped == 2 and len(out) == 2
    joined, joins = join_touching(out)
    assert joins == 1 and len(joined) == 1 and len(joined.pts) == 4


def test_join_touching_straight_pairs_the_ends_that_turn_least():
    # Three strokes meet at (1, 0): A ends there, B leaves upward, C runs on. In index order A pairs
    # with B (a turn); straight pairs A with C and leaves B alone.
    polys = [np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[1.0, 0.0], [1.0, 1.0]]), np.array([[1.0, 0.0], [2.0, 0.0]])]
    s = Strokes.from_polylines(polys)
    by_index, _ = join_touching(s)
    assert sorted(len(p) for p in by_index.polylines()) == [2, 3]
    corner = [p for p in by_index.polylines() if len(p) == 3][0]
    assert np.allclose(corner, [[0, 0], [1, 0], [1, 1]]) or np.allclose(corner, [[1, 1], [1, 0], [0, 0]])
    straight, joins = join_touching(s, straight=True)
    assert joins == 1
    got = [p for p in straight.polylines() if len(p) == 3][0]
    assert np.allclose(got[:, 1], 0) and sorted(got[:, 0]) == [0, 1, 2]
    # Four lines through one point (a cross): two straight lines, not two corners.
    cross = [np.array([[0.0, 0.0], [d[0], d[1]]]) for d in ((1, 0), (0, 1), (-1, 0), (0, -1))]
    two, _ = join_touching(Strokes.from_polylines(cross), straight=True)
    for p in two.polylines():
        assert len(p) == 3 and abs(np.cross(p[0] - p[1], p[2] - p[1])) < 1e-12
