// The depth grid is a conservative filter: every triangle that a segment passes within its depth window must be reported.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "appel/depthgrid.h"

using namespace appel;

namespace {

/// Triangles for the grid (counter-clockwise in xy; zero-area ones dropped) with the plane records the
/// walk gives it, and the brute-force answers the grid's reports are checked against.
struct Soup {
  std::vector<Point3> sv;
  std::vector<std::array<int32_t, 3>> tri;
  std::vector<std::array<double, 5>> plane;
  std::vector<int32_t> ids;

  void Add(Point3 p0, Point3 p1, Point3 p2) {
    const double area = (p1.x - p0.x) * (p2.y - p0.y) - (p1.y - p0.y) * (p2.x - p0.x);
    if (area == 0) return;
    if (area < 0) std::swap(p1, p2);
    const int32_t b = static_cast<int32_t>(sv.size());
    sv.push_back(p0); sv.push_back(p1); sv.push_back(p2);
    tri.push_back({b, b + 1, b + 2});
    const Vector3 n = Cross(p1 - p0, p2 - p0);
    plane.push_back({n.x, n.y, n.z, Dot(n, p0 - Point3()), std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z)});
    ids.push_back(static_cast<int32_t>(tri.size() - 1));
  }
  /// p inside item k in xy (edges included).
  bool Inside(size_t k, const Point3& p) const {
    const auto& t = tri[ids[k]];
    auto side = [&](const Point3& u0, const Point3& u1) { return (u1.x - u0.x) * (p.y - u0.y) - (u1.y - u0.y) * (p.x - u0.x); };
    return side(sv[t[0]], sv[t[1]]) >= 0 && side(sv[t[1]], sv[t[2]]) >= 0 && side(sv[t[2]], sv[t[0]]) >= 0;
  }
  /// Item k's plane depth at (p.x, p.y).
  double Depth(size_t k, const Point3& p) const {
    const auto& pl = plane[ids[k]];
    return (pl[3] - pl[0] * p.x - pl[1] * p.y) / pl[2];
  }
  /// Segment ab passes over item k within [below, above] of its depth (sampled at 401 points).
  bool Meets(size_t k, const Point3& a, const Point3& b, double below, double above) const {
    for (int i = 0; i <= 400; ++i) {
      const Point3 p = a + (b - a) * (i / 400.0);
      if (!Inside(k, p)) continue;
      const double zt = Depth(k, p);
      if (zt >= p.z + below && zt <= p.z + above) return true;
    }
    return false;
  }
};

TEST(DepthGrid, ReportsEveryTriangleTheSegmentMeetsWithinTheWindow) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 10.0), w(-1.0, 1.0);
  Soup m;
  for (int i = 0; i < 400; ++i) {
    // Large and small, flat and steep triangles.
    const double sz = (i % 5 == 0) ? 8.0 : 1.0;
    Point3 p0(u(rng), u(rng), w(rng) * 5), p1 = p0 + Vector3(sz * w(rng), sz * w(rng), w(rng) * (i % 3 == 0 ? 50 : 2)),
                                         p2 = p0 + Vector3(sz * w(rng), sz * w(rng), w(rng) * 2);
    m.Add(p0, p1, p2);
  }
  DepthGrid g;
  g.Build(m.sv, m.tri, m.ids, m.plane, 1e-9, 1e-9, 1.0);
  std::vector<uint8_t> seen(m.ids.size());
  int required = 0;
  for (int q = 0; q < 300; ++q) {
    const Point3 a(u(rng), u(rng), w(rng) * 5), b = (q % 4 == 0) ? Point3(a.x, u(rng), w(rng) * 5) : Point3(u(rng), u(rng), w(rng) * 5);
    const double below = -0.5, above = 0.5;
    std::fill(seen.begin(), seen.end(), 0);
    g.Begin();
    g.VisitSegment(a, b, 1e-9, below, above, [&](uint32_t k) { seen[k] = 1; });
    for (size_t k = 0; k < m.ids.size(); ++k) {
      const bool need = m.Meets(k, a, b, below, above);
      required += need;
      if (need) {
        ASSERT_TRUE(seen[k]) << "query " << q << " triangle " << k;
      }
    }
    // Point queries: every triangle containing the point and reaching its depth.
    const Point3 p = a;
    std::fill(seen.begin(), seen.end(), 0);
    std::vector<uint32_t> at(g.MaxPerCell());
    for (size_t i = 0, n = g.CollectPoint(p.x, p.y, p.z, at.data()); i < n; ++i) seen[at[i]] = 1;
    for (size_t k = 0; k < m.ids.size(); ++k) {
      if (m.Inside(k, p) && m.Depth(k, p) >= p.z) {
        ASSERT_TRUE(seen[k]) << "point " << q << " triangle " << k;
      }
    }
  }
  EXPECT_GT(required, 300);  // the window catches a fair number of triangles
}

TEST(DepthGrid, ReportsEachTriangleOnceFromItsMostCrowdedCell) {
  // A fan of 600 slivers through one small region (the most crowded cell holds hundreds of entries,
  // the buffer VisitSegment collects a cell's window into is sized by it) beside 200 small scattered
  // triangles; queries through the fan and around it: every triangle the segment meets within the
  // window is reported, none twice, and a repeated query reports the same items in the same order.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 10.0), w(-1.0, 1.0);
  Soup m;
  for (int i = 0; i < 600; ++i) {
    const double ang = 3.14159 * i / 600, c = std::cos(ang), s = std::sin(ang);
    const Point3 mid(5 + 0.05 * w(rng), 5 + 0.05 * w(rng), w(rng));
    m.Add(mid + Vector3(-4 * c, -4 * s, w(rng) * 3), mid + Vector3(4 * c, 4 * s, w(rng) * 3), mid + Vector3(-0.02 * s, 0.02 * c, w(rng)));
  }
  for (int i = 0; i < 200; ++i) {
    const Point3 p0(u(rng), u(rng), w(rng) * 3);
    m.Add(p0, p0 + Vector3(0.3 * w(rng), 0.3 * w(rng), w(rng)), p0 + Vector3(0.3 * w(rng), 0.3 * w(rng), w(rng)));
  }
  DepthGrid g;
  g.Build(m.sv, m.tri, m.ids, m.plane, 1e-9, 1e-9, 1.0);
  std::vector<int> count(m.ids.size());
  std::vector<uint32_t> first, second;
  int required = 0;
  for (int q = 0; q < 200; ++q) {
    const Point3 a = (q % 2 == 0) ? Point3(5 + w(rng), 5 + w(rng), w(rng)) : Point3(u(rng), u(rng), w(rng) * 3);
    const Point3 b = (q % 3 == 0) ? Point3(u(rng), u(rng), w(rng) * 3) : a + Vector3(0.5 * w(rng), 0.5 * w(rng), w(rng));
    const double below = -0.3, above = 0.3;
    std::fill(count.begin(), count.end(), 0);
    first.clear(); second.clear();
    g.Begin();
    g.VisitSegment(a, b, 1e-9, below, above, [&](uint32_t k) { ++count[k]; first.push_back(k); });
    g.Begin();
    g.VisitSegment(a, b, 1e-9, below, above, [&](uint32_t k) { second.push_back(k); });
    ASSERT_EQ(first, second) << "query " << q;
    for (size_t k = 0; k < m.ids.size(); ++k) {
      ASSERT_LE(count[k], 1) << "query " << q << " triangle " << k;
      const bool need = m.Meets(k, a, b, below, above);
      required += need;
      if (need) {
        ASSERT_EQ(count[k], 1) << "query " << q << " triangle " << k;
      }
    }
  }
  EXPECT_GT(required, 2000);  // the fan's slivers meet most queries through it
}

/// A flat triangle at depth zt over (0, 0)-(4, 0)-(0, 4), gridded with no margin, into g.
void FlatTriangleGrid(double zt, DepthGrid* g) {
  const std::vector<Point3> sv = {Point3(0, 0, zt), Point3(4, 0, zt), Point3(0, 4, zt)};
  const std::vector<std::array<int32_t, 3>> tri = {{0, 1, 2}};
  const Vector3 n = Cross(sv[1] - sv[0], sv[2] - sv[0]);
  const std::vector<std::array<double, 5>> plane = {{n.x, n.y, n.z, Dot(n, sv[0] - Point3()), std::fabs(n.z)}};
  g->Build(sv, tri, {0}, plane, 0.0, 1e-9, 1.0);
}

/// How many times a flat triangle at depth zt, gridded with no margin, is reported by a window ending
/// at zt, by one starting at zt and by a point query at zt (each must be once: its float range reaches zt).
std::array<int, 3> FlatTriangleReports(double zt) {
  DepthGrid g;
  FlatTriangleGrid(zt, &g);
  const Point3 a(0.5, 0.5, zt), b(1.5, 1.0, zt);
  std::array<int, 3> r = {0, 0, 0};
  const double w = std::max(1e-3, 1e-3 * std::fabs(zt));
  g.Begin();
  g.VisitSegment(a, b, 1e-9, -w, 0.0, [&](uint32_t) { ++r[0]; });  // window [zt - w, zt]: needs zlo <= zt
  g.Begin();
  g.VisitSegment(a, b, 1e-9, 0.0, w, [&](uint32_t) { ++r[1]; });   // window [zt, zt + w]: needs zhi >= zt
  std::vector<uint32_t> at(g.MaxPerCell());
  r[2] = static_cast<int>(g.CollectPoint(1.0, 1.0, zt, at.data()));  // reaches depth zt: needs zhi >= zt
  return r;
}

TEST(DepthGrid, APointQueryReachesAnEntryAtItsTopExactly) {
  // CollectPoint keeps the triangles whose depth range "reaches zmin", equality included. For a flat
  // triangle the deepest point query that still reports it is then at the entry's top, a float, and the
  // next double above that float reports nothing. Were the test zhi > zmin, the deepest query reporting
  // it would be the double just below the float (this fails so).
  for (const double zt : {0.3, 0.7, 1.0, -2.5, 1e-3, 123.456, -7e-5}) {
    DepthGrid g;
    FlatTriangleGrid(zt, &g);
    std::vector<uint32_t> out(g.MaxPerCell() + 1);
    auto reports = [&](double z) { return g.CollectPoint(1.0, 1.0, z, out.data()) == 1; };
    ASSERT_TRUE(reports(zt)) << zt;
    // The floats from just below zt upward: the last one reported is the entry's top.
    float f = std::nextafter(static_cast<float>(zt), -std::numeric_limits<float>::infinity());
    float top = f;
    bool seen = false;
    for (int k = 0; k < 12; ++k, f = std::nextafter(f, std::numeric_limits<float>::infinity()))
      if (reports(f)) {
        top = f;
        seen = true;
      }
    ASSERT_TRUE(seen) << zt;
    EXPECT_GE(static_cast<double>(top), zt);
    EXPECT_FALSE(reports(std::nextafter(static_cast<double>(top), std::numeric_limits<double>::infinity()))) << zt;
    EXPECT_FALSE(reports(static_cast<double>(std::nextafter(top, std::numeric_limits<float>::infinity())))) << zt;
  }
}

TEST(DepthGrid, RoundsEachEntrysDepthOutwardToFloat) {
  // A flat triangle at a depth no float represents, once where the nearest float is above it (0.3) and
  // once below (0.7), queried with no margin by windows that end or start exactly at that depth: the
  // entry's range, rounded to floats, must still reach it (rounded to nearest it misses one of them).
  for (const double zt : {0.3, 0.7}) {
    ASSERT_NE(static_cast<double>(static_cast<float>(zt)), zt);
    EXPECT_EQ(FlatTriangleReports(zt), (std::array<int, 3>{1, 1, 1})) << zt;
  }
}

TEST(DepthGrid, RoundsEveryDepthOutwardToFloat) {
  // The same at depths that stress the rounding's step: just above and below floats at the bottom and
  // top of their binades (where a float step is 2^-23 and 2^-24 of the value), exact floats, zero,
  // depths far below the smallest normal float of either sign, and random ones over 40 binades.
  std::vector<double> depths = {0.0, -0.0, 1e-50, -1e-50, 1e-40, -1e-40, 0x1p-126, -0x1p-126};
  for (int e = -20; e <= 20; e += 3)
    for (const double m : {1.0, 1.0 + 0x1p-23, 2.0 - 0x1p-23, 1.5})
      for (const double frac : {0.0, 0.25, 0.5, 0.75, -0.25, -0.5, -0.75})
        for (const double sign : {1.0, -1.0}) {
          const double f = sign * std::ldexp(m, e);  // a float
          depths.push_back(f + frac * std::ldexp(0x1p-23, e));
        }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mant(1.0, 2.0);
  std::uniform_int_distribution<int> ex(-20, 20);
  for (int k = 0; k < 2000; ++k) depths.push_back((k % 2 ? -1 : 1) * std::ldexp(mant(rng), ex(rng)));
  int bad = 0;
  for (const double zt : depths) {
    const std::array<int, 3> r = FlatTriangleReports(zt);
    if (r != std::array<int, 3>{1, 1, 1} && ++bad <= 5) ADD_FAILURE() << "depth " << zt << ": " << r[0] << r[1] << r[2];
  }
  EXPECT_EQ(bad, 0) << "of " << depths.size();
}

}  // namespace
