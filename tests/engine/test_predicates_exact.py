"""The core's orientation predicates against a pure-Python exact oracle (fractions.Fraction) on small and
adversarial inputs: near-collinear, near-coplanar, 1e6 offsets with 1e-3 features, 1e-300, subnormals."""

import math
import random
from fractions import Fraction

import numpy as np
import pytest

from AppelWorkbench.engine import core as core_facade

core = pytest.importorskip("AppelWorkbench._appel")

F = Fraction
TINY = 5e-324                       # smallest subnormal
SUB = 2.2250738585072014e-308 / 8   # a subnormal


def sign(x):
    return (x > 0) - (x < 0)


def exact_orient2d(a, b, c):
    ax, ay, bx, by, cx, cy = (F(v) for v in (*a, *b, *c))
    return sign((ax - cx) * (by - cy) - (ay - cy) * (bx - cx))


def exact_orient3d(a, b, c, d):
    """Shewchuk's convention: +1 when d lies below the plane through a, b, c (counter-clockwise from above)."""
    A = [F(x) - F(y) for x, y in zip(a, d)]
    B = [F(x) - F(y) for x, y in zip(b, d)]
    C = [F(x) - F(y) for x, y in zip(c, d)]
    det = (A[0] * (B[1] * C[2] - B[2] * C[1]) - A[1] * (B[0] * C[2] - B[2] * C[0])
           + A[2] * (B[0] * C[1] - B[1] * C[0]))
    return sign(det)


def check2(rows):
    a, b, c = (np.array([r[i] for r in rows], float) for i in range(3))
    got = core_facade.orient2d(a, b, c)
    want = np.array([exact_orient2d(*r) for r in rows])
    bad = np.nonzero(got != want)[0]
    assert len(bad) == 0, f"{len(bad)} of {len(rows)} wrong, first {rows[bad[0]]}: core {got[bad[0]]} exact {want[bad[0]]}"
    return want


def check3(rows):
    a, b, c, d = (np.array([r[i] for r in rows], float) for i in range(4))
    got = core_facade.orient3d(a, b, c, d)
    want = np.array([exact_orient3d(*r) for r in rows])
    bad = np.nonzero(got != want)[0]
    assert len(bad) == 0, f"{len(bad)} of {len(rows)} wrong, first {rows[bad[0]]}: core {got[bad[0]]} exact {want[bad[0]]}"
    return want


def nudge(x, k):
    for _ in range(abs(k)):
        x = math.nextafter(x, math.inf if k > 0 else -math.inf)
    return x


def test_orient2d_small_integer_cases():
    rows = [((0, 0), (1, 0), (0, 1)), ((0, 0), (0, 1), (1, 0)), ((0, 0), (1, 1), (2, 2)), ((1, 1), (1, 1), (1, 1))]
    assert check2(rows).tolist() == [1, -1, 0, 0]


def test_orient3d_small_integer_cases():
    o, x, y = (0, 0, 0), (1, 0, 0), (0, 1, 0)
    rows = [(o, x, y, (0, 0, -1)), (o, x, y, (0, 0, 1)), (o, x, y, (0.3, 0.7, 0)), (o, o, o, o)]
    assert check3(rows).tolist() == [1, -1, 0, 0]


def test_orient2d_near_collinear_ulp_nudges():
    rng = random.Random(1)
    rows = []
    for _ in range(3000):
        ax, ay, bx, by = (rng.uniform(-10, 10) for _ in range(4))
        t = rng.uniform(-2, 3)
        cx, cy = ax + t * (bx - ax), ay + t * (by - ay)
        rows.append(((ax, ay), (bx, by), (nudge(cx, rng.randint(-3, 3)), nudge(cy, rng.randint(-3, 3)))))
    want = check2(rows)
    assert np.sum(want == 0) + np.sum(want != 0) == len(rows)


def test_orient2d_naive_float_is_wrong_where_core_is_right():
    """The adversarial set really is adversarial: the naive determinant gets some signs wrong."""
    # Shewchuk's classic picture: a = (0.5 + i ulp, 0.5 + j ulp) against the line through (12,12), (24,24).
    ulp = 2.0 ** -53
    rows = [((0.5 + i * ulp, 0.5 + j * ulp), (12.0, 12.0), (24.0, 24.0)) for i in range(64) for j in range(64)]
    want = check2(rows)
    naive = np.array([sign((a[0] - c[0]) * (b[1] - c[1]) - (a[1] - c[1]) * (b[0] - c[0])) for a, b, c in rows])
    assert np.sum(naive != want) > 0


def test_orient3d_near_coplanar():
    rng = random.Random(3)
    rows = []
    for _ in range(2000):
        a, b, c = ([rng.uniform(-1, 1) for _ in range(3)] for _ in range(3))
        s, t = rng.uniform(-1, 2), rng.uniform(-1, 2)
        d = [a[i] + s * (b[i] - a[i]) + t * (c[i] - a[i]) for i in range(3)]
        d = [nudge(v, rng.randint(-2, 2)) for v in d]
        rows.append((tuple(a), tuple(b), tuple(c), tuple(d)))
    check3(rows)


def test_orient3d_naive_float_is_wrong_where_core_is_right():
    rng = random.Random(4)
    rows, naive = [], []
    for _ in range(3000):
        a, b, c = ([rng.uniform(-1, 1) for _ in range(3)] for _ in range(3))
        s, t = rng.random(), rng.random()
        d = tuple(a[i] + s * (b[i] - a[i]) + t * (c[i] - a[i]) for i in range(3))
        rows.append((tuple(a), tuple(b), tuple(c), d))
        A = np.array(a) - d
        B = np.array(b) - d
        C = np.array(c) - d
        naive.append(sign(float(np.dot(A, np.cross(B, C)))))
    want = check3(rows)
    assert np.sum(np.array(naive) != want) > 0


@pytest.mark.parametrize("offset", [1e6, -1e6, 3.3e6])
def test_huge_offset_with_small_features(offset):
    rng = random.Random(int(abs(offset)))
    rows2, rows3 = [], []
    for _ in range(1500):
        o = offset
        a = (o + rng.uniform(0, 1e-3), o + rng.uniform(0, 1e-3))
        b = (o + rng.uniform(0, 1e-3), o + rng.uniform(0, 1e-3))
        t = rng.uniform(-1, 2)
        c = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
        rows2.append((a, b, c))
        p = [tuple(o + rng.uniform(0, 1e-3) for _ in range(3)) for _ in range(3)]
        s, u = rng.random(), rng.random()
        d = tuple(p[0][i] + s * (p[1][i] - p[0][i]) + u * (p[2][i] - p[0][i]) for i in range(3))
        rows3.append((p[0], p[1], p[2], d))
    check2(rows2)
    check3(rows3)


@pytest.mark.parametrize("scale", [1e-300, 1e-155, SUB, TINY, 1e-160, 1e150, 1e300])
def test_tiny_and_huge_scales(scale):
    """1e-300 and subnormal coordinates: products underflow, so a filter without a guard returns 0."""
    rng = random.Random(5)
    rows2 = [((0.0, 0.0), (scale, 0.0), (0.0, scale)), ((0.0, 0.0), (0.0, scale), (scale, 0.0)),
             ((scale, scale), (2 * scale, 2 * scale), (3 * scale, 3 * scale))]
    rows3 = [((0.0, 0.0, 0.0), (scale, 0.0, 0.0), (0.0, scale, 0.0), (0.0, 0.0, -scale)),
             ((0.0, 0.0, 0.0), (scale, 0.0, 0.0), (0.0, scale, 0.0), (0.0, 0.0, scale))]
    for _ in range(300):
        k = [rng.randint(-8, 8) * scale for _ in range(12)]
        rows2.append(((k[0], k[1]), (k[2], k[3]), (k[4], k[5])))
        rows3.append(((k[0], k[1], k[2]), (k[3], k[4], k[5]), (k[6], k[7], k[8]), (k[9], k[10], k[11])))
    check2(rows2)
    check3(rows3)


def test_mixed_magnitudes():
    rng = random.Random(6)
    mags = [1e-300, SUB, 1e-20, 1.0, 1e6, 1e20, 1e200]
    rows2, rows3 = [], []
    for _ in range(1500):
        v = [rng.choice(mags) * rng.choice([-1, 1]) * rng.random() for _ in range(12)]
        rows2.append(((v[0], v[1]), (v[2], v[3]), (v[4], v[5])))
        rows3.append(((v[0], v[1], v[2]), (v[3], v[4], v[5]), (v[6], v[7], v[8]), (v[9], v[10], v[11])))
    check2(rows2)
    check3(rows3)


def test_permutation_and_translation_consistency_on_grid_points():
    """Points on a 2^-k grid: sums stay exact, so translating must not change any sign."""
    rng = random.Random(7)
    rows, moved = [], []
    for _ in range(1000):
        p = [(rng.randint(-50, 50) / 64, rng.randint(-50, 50) / 64) for _ in range(3)]
        rows.append(tuple(p))
        moved.append(tuple((x + 1024.0, y - 2048.0) for x, y in p))
    assert check2(rows).tolist() == check2(moved).tolist()


def test_non_finite_input_does_not_crash():
    """NaN and infinities never reach the core from the scene loader; if they do, no crash (sign 0)."""
    nan, inf = float("nan"), float("inf")
    a = np.array([[nan, 0.0], [inf, 0.0], [0.0, -inf]])
    b = np.array([[1.0, 0.0], [1.0, inf], [1.0, 0.0]])
    c = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]])
    got = core_facade.orient2d(a, b, c)
    assert got.shape == (3,)
    got3 = core_facade.orient3d(np.array([[nan, 0, 0]]), np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]),
                                np.array([[0, 0, inf]]))
    assert got3.shape == (1,)


def test_exact_fallback_is_used_and_counted():
    core.reset_predicate_stats()
    check2([((0.5, 0.5), (12.0, 12.0), (24.0, 24.0))])
    calls, exact, _, _ = core.predicate_stats()
    assert calls == 1 and exact == 1
