// Ray engine: watertight hits through shared vertices and edges, no shadow acne, BVH equals brute force.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "appel/raycast.h"
#include "grid_cube.h"

namespace appel {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(RayCast, FirstHitOnUnitCubeTopFace) {
  GridCube cube(1);
  RayScene s = cube.Scene();
  RayHit h;
  ASSERT_TRUE(s.Intersect({0.3, 0.6, 5}, {0, 0, -1}, kInf, &h));
  EXPECT_EQ(h.face, 5);  // side 5 = +z
  EXPECT_NEAR(h.t, 4.0, 1e-15);
  EXPECT_FALSE(s.Intersect({3, 3, 5}, {0, 0, -1}, kInf, &h));
  EXPECT_FALSE(s.Intersect({0.3, 0.6, 5}, {0, 0, -1}, 3.9, &h));
}

TEST(RayCast, RayThroughSharedVertexOrEdgeNeverMissesNeverHitsTwice) {
  // Every grid vertex, edge midpoint and diagonal midpoint of a closed cube, each aimed at from
  // outside through several interior points: exact rays (integer and half-integer coordinates).
  GridCube cube(4);
  RayScene s = cube.Scene();
  std::vector<Point3> targets;
  for (size_t k = 0; k < cube.v.size() / 3; ++k) targets.push_back({cube.v[3 * k], cube.v[3 * k + 1], cube.v[3 * k + 2]});
  const size_t nv = targets.size();
  for (size_t k = 0; k < cube.t.size(); k += 3)
    for (int e = 0; e < 3; ++e) {
      const Point3 a = targets[cube.t[k + e]], b = targets[cube.t[k + (e + 1) % 3]];
      targets.push_back((a + b) * 0.5);
    }
  const Point3 inner[] = {{2, 2, 2}, {1, 2, 3}, {3, 1, 2}, {2, 3, 1}, {1, 1, 1}, {3, 3, 3}};
  int rays = 0;
  for (size_t k = 0; k < targets.size(); ++k) {
    const Point3& p = targets[k];
    for (const Point3& c : inner) {
      const Vector3 d = c - p;                 // exact: small integers and halves
      const Point3 o = p - d * 2.0;            // exact, outside (convex solid)
      ASSERT_EQ(s.CountHits(o, d, kInf), 2) << "target " << k << (k < nv ? " (vertex)" : " (edge)") << " p=("
                                             << p.x << "," << p.y << "," << p.z << ") via (" << c.x << "," << c.y
                                             << "," << c.z << ")";
      RayHit h;
      ASSERT_TRUE(s.Intersect(o, d, kInf, &h));
      EXPECT_NEAR(h.t, 2.0, 1e-12);
      ++rays;
    }
  }
  EXPECT_GT(rays, 3000);
}

TEST(RayCast, ShadowRaysFromATiltedFaceNeverHitItselfAtTenThousandSpots) {
  // A large tilted plane far from the origin made of a fan of triangles; spots from eye rays;
  // shadow rays offset only by the rounding error bound (no id exclusion) must never hit the plane.
  const double c0 = 1234.5678;
  const Vector3 n = Normalize({0.3, -0.2, 0.93});
  const Vector3 u = Normalize(Cross(n, {0, 0, 1}));
  const Vector3 w = Cross(n, u);
  std::vector<double> v;
  std::vector<int32_t> t, f;
  const Point3 centre{c0, -c0, 0.5 * c0};
  v.insert(v.end(), {centre.x, centre.y, centre.z});
  const int m = 24;
  for (int k = 0; k < m; ++k) {
    const double a = 2 * M_PI * k / m;
    const Point3 q = centre + u * (300 * std::cos(a)) + w * (300 * std::sin(a));
    v.insert(v.end(), {q.x, q.y, q.z});
  }
  for (int k = 0; k < m; ++k) { t.insert(t.end(), {0, 1 + k, 1 + (k + 1) % m}); f.push_back(0); }
  RayScene s;
  ASSERT_EQ(s.Build(v.data(), v.size() / 3, t.data(), f.data(), m), Status::Ok);
  std::mt19937_64 rng(1968);
  std::uniform_real_distribution<double> U(-200, 200);
  const Vector3 toLight = Normalize(n + u * 0.7 + w * -0.4);  // above the plane, oblique
  int acne = 0, misses = 0;
  for (int i = 0; i < 10000; ++i) {
    const Point3 target = centre + u * U(rng) + w * U(rng);
    const Vector3 d = Normalize(Vector3(-0.1, 0.25, -1.0));
    const Point3 o = target - d * 700.0;
    RayHit h;
    if (!s.Intersect(o, d, kInf, &h)) { ++misses; continue; }
    // The hit point and its error bound, as the batched query computes them.
    const Point3 p0{v[3 * t[3 * h.tri]], v[3 * t[3 * h.tri] + 1], v[3 * t[3 * h.tri] + 2]};
    const Point3 p1{v[3 * t[3 * h.tri + 1]], v[3 * t[3 * h.tri + 1] + 1], v[3 * t[3 * h.tri + 1] + 2]};
    const Point3 p2{v[3 * t[3 * h.tri + 2]], v[3 * t[3 * h.tri + 2] + 1], v[3 * t[3 * h.tri + 2] + 2]};
    const Point3 p = p0 * h.b0 + p1 * h.b1 + p2 * h.b2;
    const Vector3 err = HitPointError(TriangleRecord{p0, p1, p2, 0, h.tri}, h.b0, h.b1, h.b2);
    const Point3 start = OffsetRayOrigin(p, err, s.FaceNormal(0), toLight);
    if (s.Occluded(start, toLight, kInf, -1, -1)) ++acne;
  }
  EXPECT_EQ(misses, 0);
  EXPECT_EQ(acne, 0);
}

TEST(RayCast, BvhFirstHitEqualsBruteForceOnRandomTriangles) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-10, 10), S(-0.8, 0.8);
  std::vector<double> v;
  std::vector<int32_t> t, f;
  for (int i = 0; i < 3000; ++i) {
    const Point3 c{U(rng), U(rng), U(rng)};
    for (int k = 0; k < 3; ++k) v.insert(v.end(), {c.x + S(rng), c.y + S(rng), c.z + S(rng)});
    t.insert(t.end(), {3 * i, 3 * i + 1, 3 * i + 2});
    f.push_back(i);
  }
  RayScene s;
  ASSERT_EQ(s.Build(v.data(), v.size() / 3, t.data(), f.data(), 3000), Status::Ok);
  int hits = 0;
  for (int r = 0; r < 2000; ++r) {
    const Point3 o{U(rng), U(rng), U(rng)};
    const Vector3 d{U(rng), U(rng), U(rng)};
    const ShearedRay ray(o, d);
    int best = -1;
    double bestT = kInf;
    for (int i = 0; i < 3000; ++i) {
      RayHit h;
      const Point3 a{v[9 * i], v[9 * i + 1], v[9 * i + 2]}, b{v[9 * i + 3], v[9 * i + 4], v[9 * i + 5]},
          c{v[9 * i + 6], v[9 * i + 7], v[9 * i + 8]};
      if (IntersectTriangle(ray, a, b, c, bestT, &h)) { bestT = h.t; best = i; }
    }
    RayHit h;
    const bool found = s.Intersect(o, d, kInf, &h);
    ASSERT_EQ(found, best >= 0);
    if (found) {
      ++hits;
      EXPECT_EQ(h.face, best);
      EXPECT_EQ(h.t, bestT);
      EXPECT_EQ(s.Occluded(o, d, kInf, -1, -1), true);
      EXPECT_EQ(s.Occluded(o, d, kInf, best, -1), s.CountHits(o, d, kInf) > 1 ||
                                                      s.Intersect(o, d, kInf, &h) == false);
    }
  }
  EXPECT_GT(hits, 200);
}

TEST(RayCast, BatchedQueriesMatchSingleRaysWithTwoThreads) {
  GridCube cube(3);
  RayScene s = cube.Scene();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1, 4);
  const size_t n = 5000;
  std::vector<double> o(3 * n), d(3 * n);
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) { o[3 * i + k] = U(rng) + (k == 2 ? 6 : 0); d[3 * i + k] = U(rng) - (k == 2 ? 6 : 1.5); }
  std::vector<int32_t> face(n), tri(n), cnt(n);
  std::vector<double> t(n), p(3 * n), e(3 * n);
  s.IntersectBatch(o.data(), d.data(), nullptr, n, 2, face.data(), tri.data(), t.data(), p.data(), e.data());
  s.CountHitsBatch(o.data(), d.data(), nullptr, n, 2, cnt.data());
  int hits = 0;
  for (size_t i = 0; i < n; ++i) {
    RayHit h;
    const bool found = s.Intersect({o[3 * i], o[3 * i + 1], o[3 * i + 2]}, {d[3 * i], d[3 * i + 1], d[3 * i + 2]}, kInf, &h);
    ASSERT_EQ(found, face[i] >= 0);
    if (!found) continue;
    ++hits;
    EXPECT_EQ(face[i], h.face);
    EXPECT_EQ(t[i], h.t);
    EXPECT_EQ(cnt[i] % 2, 0);  // a closed mesh is crossed an even number of times from outside
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(p[3 * i + k], o[3 * i + k] + h.t * d[3 * i + k], 1e-9);
  }
  EXPECT_GT(hits, 500);
}

TEST(RayCast, OffsetRayOriginRoundsAwayExactlyLikeNextafter) {
  // The origin is rounded away with a bit step of its own; it must equal std::nextafter toward
  // +-inf on every component sign, zeros, subnormals and the largest finite values.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const double specials[] = {0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, -1.0, 1.0,
                             1.7976931348623157e308, -1.7976931348623157e308, 3.0e-200, -7.5e150};
  auto reference = [](const Point3& p, const Vector3& e, const Vector3& n, const Vector3& w) {
    Vector3 off = n * Dot(Abs(n), e);
    if (Dot(w, n) < 0) off = -off;
    Point3 po = p + off;
    for (int i = 0; i < 3; ++i) {
      if (off[i] > 0) po[i] = std::nextafter(po[i], kInf);
      else if (off[i] < 0) po[i] = std::nextafter(po[i], -kInf);
    }
    return po;
  };
  int checked = 0;
  for (int k = 0; k < 20000; ++k) {
    const double scale = std::ldexp(1.0, static_cast<int>(rng() % 200) - 100);
    Point3 p(u(rng) * scale, u(rng) * scale, u(rng) * scale);
    if (k % 4 == 0) p[static_cast<int>(rng() % 3)] = specials[rng() % (sizeof specials / sizeof specials[0])];
    const Vector3 e = k % 3 == 0 ? Vector3(0, 0, 0) : Abs(p) * Gamma(7);
    Vector3 n(u(rng), u(rng), u(rng));
    if (k % 5 == 0) n[static_cast<int>(rng() % 3)] = 0;
    const Vector3 w(u(rng), u(rng), u(rng));
    const Point3 got = OffsetRayOrigin(p, e, n, w), want = reference(p, e, n, w);
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(std::signbit(got[i]), std::signbit(want[i])) << k;
      ASSERT_EQ(got[i], want[i]) << k;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 20000);
}

TEST(RayCast, BuildRejectsBadInput) {
  const double v[] = {0, 0, 0, 1, 0, 0, std::nan(""), 1, 0};
  const int32_t t[] = {0, 1, 2}, f[] = {0};
  RayScene s;
  EXPECT_EQ(s.Build(v, 3, t, f, 1), Status::NonFiniteVertex);
  const double v2[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const int32_t t2[] = {0, 1, 3};
  EXPECT_EQ(s.Build(v2, 3, t2, f, 1), Status::BadIndex);
}

}  // namespace
}  // namespace appel
