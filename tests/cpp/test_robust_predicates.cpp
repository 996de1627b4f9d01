// Predicates on inputs the static filter was not proven for: underflow, overflow, non-finite, and
// SignOfDifferenceOfProducts against an independent exact oracle (128-bit integers).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "appel/predicates.h"

using appel::Orient2d;
using appel::Orient3d;
using appel::Point3;
using appel::SignOfDifferenceOfProducts;

namespace {
int Sign128(__int128 v) { return (v > 0) - (v < 0); }
}  // namespace

TEST(RobustPredicates, Orient2dTinyTriangleIsNotCollinear) {
  // (1e-300)^2 underflows to zero in double: an unguarded filter reports "collinear".
  for (double s : {1e-300, 1e-200, 4.9406564584124654e-324, 2.2250738585072014e-308}) {
    EXPECT_EQ(Orient2d(0, 0, s, 0, 0, s), 1) << s;
    EXPECT_EQ(Orient2d(0, 0, 0, s, s, 0), -1) << s;
    EXPECT_EQ(Orient2d(s, s, 2 * s, 2 * s, 3 * s, 3 * s), 0) << s;
  }
}

TEST(RobustPredicates, Orient3dTinyTetrahedronIsNotCoplanar) {
  for (double s : {1e-300, 1e-120, 4.9406564584124654e-324}) {
    EXPECT_EQ(Orient3d(Point3(0, 0, 0), Point3(s, 0, 0), Point3(0, s, 0), Point3(0, 0, -s)), 1) << s;
    EXPECT_EQ(Orient3d(Point3(0, 0, 0), Point3(s, 0, 0), Point3(0, s, 0), Point3(0, 0, s)), -1) << s;
  }
}

TEST(RobustPredicates, HugeCoordinatesDoNotOverflowToWrongSign) {
  const double h = 1e300;
  EXPECT_EQ(Orient2d(-h, -h, h, -h, 0, h), 1);
  EXPECT_EQ(Orient3d(Point3(-h, -h, 0), Point3(h, -h, 0), Point3(0, h, 0), Point3(0, 0, -h)), 1);
}

TEST(RobustPredicates, NonFiniteInputGivesZeroNotATrap) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Orient2d(nan, 0, 1, 0, 0, 1), 0);
  EXPECT_EQ(Orient2d(inf, 0, 1, inf, 0, 1), 0);
  EXPECT_EQ(Orient3d(Point3(nan, 0, 0), Point3(1, 0, 0), Point3(0, 1, 0), Point3(0, 0, 1)), 0);
  EXPECT_EQ(Orient3d(Point3(0, 0, 0), Point3(inf, 0, 0), Point3(0, 1, 0), Point3(0, 0, -inf)), 0);
  EXPECT_EQ(SignOfDifferenceOfProducts(nan, 1, 1, 1), 0);
}

TEST(RobustPredicates, SignOfDifferenceOfProductsMatchesInt128Oracle) {
  std::mt19937_64 rng(1968);
  std::uniform_int_distribution<int64_t> big(-(int64_t(1) << 52), int64_t(1) << 52);
  for (int i = 0; i < 200000; ++i) {
    int64_t a = big(rng), b = big(rng), c = big(rng), d = big(rng);
    if (i % 3 == 0) { c = a; d = b + (i % 7) - 3; }  // nearly equal products: the filter's hard case
    if (i % 5 == 0) { c = b; d = a; }                 // exactly equal products
    const __int128 want = static_cast<__int128>(a) * b - static_cast<__int128>(c) * d;
    ASSERT_EQ(SignOfDifferenceOfProducts(double(a), double(b), double(c), double(d)), Sign128(want))
        << a << " " << b << " " << c << " " << d;
    // Scaled by powers of two the sign must not change, down to the subnormal range.
    const double k = std::ldexp(1.0, -540);
    ASSERT_EQ(SignOfDifferenceOfProducts(a * k, b * k, c * k, d * k), Sign128(want));
  }
}

TEST(RobustPredicates, Orient2dMatchesInt128OracleOnIntegerGrids) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int64_t> u(-(int64_t(1) << 26), int64_t(1) << 26);
  for (int i = 0; i < 200000; ++i) {
    int64_t ax = u(rng), ay = u(rng), bx = u(rng), by = u(rng), cx, cy;
    if (i % 2) {  // c on the line through a and b, then nudged by at most one unit
      const int64_t t = (i % 11) - 5;
      cx = ax + t * (bx - ax) + (i % 3) - 1;
      cy = ay + t * (by - ay);
    } else {
      cx = u(rng);
      cy = u(rng);
    }
    const __int128 want = static_cast<__int128>(ax - cx) * (by - cy) - static_cast<__int128>(ay - cy) * (bx - cx);
    for (double k : {1.0, std::ldexp(1.0, -1000), std::ldexp(1.0, 900)}) {
      ASSERT_EQ(Orient2d(ax * k, ay * k, bx * k, by * k, cx * k, cy * k), Sign128(want)) << i << " scale " << k;
    }
  }
}
