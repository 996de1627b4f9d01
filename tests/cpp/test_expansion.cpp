// Error-free expansions against GMP: the exact orientation sign and the double-double crossing parameter.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "appel/expansion.h"
#include "appel/predicates.h"

using namespace appel;

namespace {

/// Points on a line through two random points, moved by a few ulps or not at all: the cases the
/// float filter cannot decide.
TEST(Expansion, Orient2dSignAgreesWithGmpNearDegenerate) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> ulps(-3, 3), scale(-60, 60);
  int zeros = 0;
  for (int i = 0; i < 200000; ++i) {
    const double s = std::ldexp(1.0, scale(rng));
    const double ax = u(rng) * s, ay = u(rng) * s, bx = u(rng) * s, by = u(rng) * s;
    const double t = u(rng) * 2;
    double cx = ax + t * (bx - ax), cy = ay + t * (by - ay);
    for (int k = ulps(rng); k != 0; k += (k > 0 ? -1 : 1)) cx = std::nextafter(cx, k > 0 ? INFINITY : -INFINITY);
    if (i % 3 == 0) { cx = ax; cy = by; }        // shared coordinates
    if (i % 7 == 0) { cx = bx; cy = by; }        // repeated point
    const int want = Orient2d(ax, ay, bx, by, cx, cy);
    ASSERT_EQ(expansion::Orient2dSign(ax, ay, bx, by, cx, cy), want) << ax << " " << ay << " " << bx << " " << by << " " << cx << " " << cy;
    zeros += want == 0;
  }
  EXPECT_GT(zeros, 1000);  // the exact-zero case is exercised
}

TEST(Expansion, SignOfSumCancels) {
  const double big = 0x1p60, tiny = 0x1p-60;
  const double x[] = {big, tiny, -big, -tiny};
  EXPECT_EQ(expansion::SignOfSum(x, 4), 0);
  const double y[] = {big, tiny, -big};
  EXPECT_EQ(expansion::SignOfSum(y, 3), 1);
  const double z[] = {1.0, -0x1p-100, -1.0};
  EXPECT_EQ(expansion::SignOfSum(z, 3), -1);
}

/// fa / (fa - fb) with fa, fb the exact cross products (GMP) against the double-double quotient.
TEST(Expansion, DoubleDoubleCrossingParameterIsAccurate) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20000; ++i) {
    const double c0x = u(rng), c0y = u(rng), c1x = u(rng), c1y = u(rng);
    // a and b within ~1e-12 of the edge's line, on opposite sides: nearly parallel crossing.
    const double ta = u(rng), tb = u(rng);
    const double ax = c0x + ta * (c1x - c0x) + 1e-12 * u(rng), ay = c0y + ta * (c1y - c0y) + 1e-12 * u(rng);
    const double bx = c0x + tb * (c1x - c0x) + 1e-12 * u(rng), by = c0y + tb * (c1y - c0y) + 1e-12 * u(rng);
    using namespace expansion;
    const DD ex = DDFromDiff(c1x, c0x), ey = DDFromDiff(c1y, c0y);
    const DD ga = DDAdd(DDMul(ex, DDFromDiff(ay, c0y)), DDNeg(DDMul(ey, DDFromDiff(ax, c0x))));
    const DD gb = DDAdd(DDMul(ex, DDFromDiff(by, c0y)), DDNeg(DDMul(ey, DDFromDiff(bx, c0x))));
    const DD den = DDAdd(ga, DDNeg(gb));
    if (den.hi == 0) continue;
    const double t = DDDivToDouble(ga, den);
    // Reference in binary128 (differences of doubles of one magnitude are exact there).
    using Q = __float128;
    const Q qa = (Q(c1x) - Q(c0x)) * (Q(ay) - Q(c0y)) - (Q(c1y) - Q(c0y)) * (Q(ax) - Q(c0x));
    const Q qb = (Q(c1x) - Q(c0x)) * (Q(by) - Q(c0y)) - (Q(c1y) - Q(c0y)) * (Q(bx) - Q(c0x));
    const double ref = static_cast<double>(qa / (qa - qb));
    ASSERT_NEAR(t, ref, 4e-16 * std::max(1.0, std::fabs(ref)));
    // The sign of each cross product is the exact orientation.
    ASSERT_EQ(ga.hi > 0 ? 1 : (ga.hi < 0 ? -1 : 0), Orient2d(c0x, c0y, c1x, c1y, ax, ay));
  }
}

}  // namespace
