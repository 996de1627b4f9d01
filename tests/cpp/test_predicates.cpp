// Exact predicates: the filter never returns a wrong sign, near-degenerate inputs reach the exact path.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "appel/predicates.h"

using appel::Orient2d;
using appel::Orient3d;
using appel::Point3;

TEST(Predicates, Orient2dBasicSigns) {
  EXPECT_EQ(Orient2d(0, 0, 1, 0, 0, 1), 1);
  EXPECT_EQ(Orient2d(0, 0, 0, 1, 1, 0), -1);
  EXPECT_EQ(Orient2d(0, 0, 1, 1, 2, 2), 0);
}

TEST(Predicates, Orient2dExactOnNearlyCollinearPoints) {
  // Points on the line y = x nudged by one ulp: the naive determinant is unreliable here.
  const double a = 0.5, b = 12.0, c = 24.0;
  const double up = std::nextafter(b, 1e9);
  EXPECT_EQ(Orient2d(a, a, b, b, c, c), 0);
  EXPECT_EQ(Orient2d(a, a, b, up, c, c), -1);  // a -> (b, b+ulp) -> c turns clockwise
  EXPECT_EQ(Orient2d(a, a, up, b, c, c), 1);
}

TEST(Predicates, Orient2dAgreesWithItselfUnderPermutation) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 20000; ++i) {
    // Third point on the segment between the first two, then nudged: the hard case.
    double ax = u(rng), ay = u(rng), bx = u(rng), by = u(rng), t = u(rng);
    double cx = ax + t * (bx - ax), cy = ay + t * (by - ay);
    int s = Orient2d(ax, ay, bx, by, cx, cy);
    EXPECT_EQ(Orient2d(bx, by, cx, cy, ax, ay), s);
    EXPECT_EQ(Orient2d(bx, by, ax, ay, cx, cy), -s);
  }
}

TEST(Predicates, Orient3dBasicSignsAndCoplanar) {
  Point3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_EQ(Orient3d(a, b, c, Point3(0, 0, -1)), 1);   // below
  EXPECT_EQ(Orient3d(a, b, c, Point3(0, 0, 1)), -1);   // above
  EXPECT_EQ(Orient3d(a, b, c, Point3(0.3, 0.7, 0)), 0);
  // Coplanar with large offsets: 1e6 + small features.
  Point3 o(1e6, 1e6, 1e6);
  EXPECT_EQ(Orient3d(o, o + Point3(1e-3, 0, 0), o + Point3(0, 1e-3, 0), o + Point3(3e-4, 2e-4, 0)), 0);
}

TEST(Predicates, Orient3dPermutationConsistency) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 5000; ++i) {
    Point3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    double s = u(rng), t = u(rng);
    Point3 d = a + (b - a) * s + (c - a) * t;  // (nearly) coplanar: rounding decides, the predicate must not
    int o = Orient3d(a, b, c, d);
    EXPECT_EQ(Orient3d(b, c, a, d), o);
    EXPECT_EQ(Orient3d(b, a, c, d), -o);
  }
}
