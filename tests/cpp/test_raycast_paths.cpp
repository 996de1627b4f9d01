// Ray engine paths: packets, the 4-wide and the binary traversals, AVX2 and SSE2 kernels give bit-identical answers; APPEL_RAY_ISA=sse2 forces the baseline.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "appel/raycast.h"
#include "grid_cube.h"

namespace appel {
namespace {

struct Path {
  RayTraversal traversal;
  RayIsa isa;
  std::string Name() const {
    const char* t = traversal == RayTraversal::Packet ? "packet" : (traversal == RayTraversal::Wide ? "wide" : "binary");
    return std::string(t) + (isa == RayIsa::Avx2 ? "/avx2" : "/sse2");
  }
};

/// Every path this CPU runs; the first is the reference (binary tree, SSE2 baseline).
std::vector<Path> Paths() {
  std::vector<Path> p{{RayTraversal::Binary, RayIsa::Sse2}, {RayTraversal::Wide, RayIsa::Sse2},
                      {RayTraversal::Packet, RayIsa::Sse2}};
  if (RayScene::CpuHasAvx2()) {
    p.push_back({RayTraversal::Packet, RayIsa::Avx2});
    p.push_back({RayTraversal::Wide, RayIsa::Avx2});
    p.push_back({RayTraversal::Binary, RayIsa::Avx2});
  }
  return p;
}

/// All batched answers of one path, compared as bytes.
struct Answers {
  std::vector<int32_t> face, tri, count;
  std::vector<double> t, point, pError;
  std::vector<uint8_t> occluded, occludedTarget, occludedGrid;  // occludedGrid: one direction, light grid
  int64_t packets = 0, shadowPackets = 0;  // traced together (packet path only)
};

Answers Run(RayScene& s, const Path& path, const std::vector<double>& o, const std::vector<double>& d,
            const std::vector<int32_t>& exclude) {
  s.SetTraversal(path.traversal);
  EXPECT_TRUE(s.SetIsa(path.isa));
  const size_t n = o.size() / 3;
  Answers a;
  a.face.resize(n); a.tri.resize(n); a.count.resize(n); a.t.resize(n); a.point.resize(3 * n); a.pError.resize(3 * n);
  a.occluded.resize(n); a.occludedTarget.resize(n);
  s.IntersectBatch(o.data(), d.data(), nullptr, n, 2, a.face.data(), a.tri.data(), a.t.data(), a.point.data(),
                   a.pError.data());
  a.packets = s.LastBatchPackets();
  s.CountHitsBatch(o.data(), d.data(), nullptr, n, 2, a.count.data());
  // Shadow rays from the hit points (start face excluded, origin offset by the point's error bound),
  // toward the ray origins' mirror direction and toward a point target.
  std::vector<double> so(3 * n), sd(3 * n), target(3 * n);
  std::vector<int32_t> ex(n);
  for (size_t i = 0; i < n; ++i) {
    const bool hit = a.face[i] >= 0;
    for (int k = 0; k < 3; ++k) {
      so[3 * i + k] = hit ? a.point[3 * i + k] : o[3 * i + k];
      sd[3 * i + k] = k == 2 ? 0.9 : (k == 0 ? 0.35 : -0.25);
      target[3 * i + k] = o[3 * i + k];
    }
    ex[i] = hit ? a.face[i] : (exclude.empty() ? -1 : exclude[i]);
  }
  s.SetLightGrid(LightGridUse::Off);  // the BVH
  s.OccludedBatch(so.data(), sd.data(), false, ex.data(), 1, a.pError.data(), n, 2, a.occluded.data());
  a.shadowPackets = s.LastBatchPackets();
  EXPECT_FALSE(s.LastBatchUsedLightGrid());
  // The same batch through the light-space grid (every direction the same).
  a.occludedGrid.resize(n);
  s.SetLightGrid(LightGridUse::Always);
  s.OccludedBatch(so.data(), sd.data(), false, ex.data(), 1, a.pError.data(), n, 2, a.occludedGrid.data());
  EXPECT_TRUE(s.LastBatchUsedLightGrid());
  s.SetLightGrid(LightGridUse::Auto);
  s.OccludedBatch(so.data(), target.data(), true, ex.data(), 1, nullptr, n, 2, a.occludedTarget.data());
  return a;
}

template <typename T>
bool SameBytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

/// coherent: the rays come in coherent runs, so the packet path must trace most of them together.
void ExpectAllPathsAgree(RayScene& s, const std::vector<double>& o, const std::vector<double>& d, bool coherent = false) {
  const std::vector<Path> paths = Paths();
  // Coherent batches come in rows: the packet path traces them in tiles (TileOrder), the others in
  // the order given; the answers must not tell the difference.
  if (coherent) {
    EXPECT_EQ(TileOrder(o.data(), d.data(), o.size() / 3).size(), o.size() / 3);
  }
  const Answers ref = Run(s, paths[0], o, d, {});
  EXPECT_TRUE(SameBytes(ref.occludedGrid, ref.occluded)) << "light grid";
  int hits = 0;
  for (int32_t f : ref.face) hits += f >= 0;
  EXPECT_GT(hits, 0);
  for (size_t p = 1; p < paths.size(); ++p) {
    const Answers a = Run(s, paths[p], o, d, {});
    const std::string name = paths[p].Name();
    EXPECT_TRUE(SameBytes(a.face, ref.face)) << name;
    EXPECT_TRUE(SameBytes(a.tri, ref.tri)) << name;
    EXPECT_TRUE(SameBytes(a.t, ref.t)) << name;
    EXPECT_TRUE(SameBytes(a.point, ref.point)) << name;
    EXPECT_TRUE(SameBytes(a.pError, ref.pError)) << name;
    EXPECT_TRUE(SameBytes(a.count, ref.count)) << name;
    EXPECT_TRUE(SameBytes(a.occluded, ref.occluded)) << name;
    EXPECT_TRUE(SameBytes(a.occludedTarget, ref.occludedTarget)) << name;
    EXPECT_TRUE(SameBytes(a.occludedGrid, ref.occluded)) << name << " (light grid)";
    if (paths[p].traversal != RayTraversal::Packet) {
      EXPECT_EQ(a.packets, 0) << name;
    }
    if (coherent && paths[p].traversal == RayTraversal::Packet) {
      EXPECT_GT(a.packets, static_cast<int64_t>(o.size() / 3 / 16 / 2)) << name;
      EXPECT_GT(a.shadowPackets, 0) << name;
    }
  }
}


TEST(RayCastPaths, RaysThroughSharedEdgesAndVerticesGetBitIdenticalAnswersOnEveryPath) {
  const GridCube cube(6);
  const std::vector<double>& v = cube.v;
  const std::vector<int32_t>& t = cube.t;
  RayScene s = cube.Scene();
  // Rays aimed exactly at every grid vertex and edge midpoint through interior points (exact values).
  std::vector<Point3> targets;
  for (size_t k = 0; k < v.size() / 3; ++k) targets.push_back({v[3 * k], v[3 * k + 1], v[3 * k + 2]});
  for (size_t k = 0; k < t.size(); k += 3)
    for (int e = 0; e < 3; ++e) {
      const Point3 a{v[3 * t[k + e]], v[3 * t[k + e] + 1], v[3 * t[k + e] + 2]};
      const int32_t j = t[k + (e + 1) % 3];
      targets.push_back((a + Point3(v[3 * j], v[3 * j + 1], v[3 * j + 2])) * 0.5);
    }
  const Point3 inner[] = {{3, 3, 3}, {1, 2, 5}, {5, 1, 2}, {2, 5, 1}};
  std::vector<double> o, d;
  for (const Point3& p : targets)
    for (const Point3& c : inner) {
      const Vector3 dir = c - p;
      const Point3 org = p - dir * 2.0;
      o.insert(o.end(), {org.x, org.y, org.z});
      d.insert(d.end(), {dir.x, dir.y, dir.z});
    }
  ASSERT_GT(o.size() / 3, 5000u);
  ExpectAllPathsAgree(s, o, d);
}

TEST(RayCastPaths, CoherentRaysThroughSharedEdgesAndVerticesGetBitIdenticalAnswersInPackets) {
  // Packets: parallel and perspective rays in picture order through a lattice on the top face of the
  // grid cube (1/64 along rows, 1/8 between them) that holds every vertex of its triangles and points
  // on every edge and diagonal (exact values).
  const GridCube cube(6);
  RayScene s = cube.Scene();
  const Vector3 dir{0.125, 0.25, -1};
  const Point3 eye{3.0, 2.5, 20};
  for (int family = 0; family < 2; ++family) {
    std::vector<double> o, d;
    for (int l = 0; l <= 48; ++l)
      for (int k = 0; k <= 384; ++k) {
        const Point3 p{k / 64.0, l / 8.0, 6.0};
        const Vector3 w = family == 0 ? dir : p - eye;
        const Point3 org = family == 0 ? p - dir * 4.0 : eye;
        o.insert(o.end(), {org.x, org.y, org.z});
        d.insert(d.end(), {w.x, w.y, w.z});
      }
    ExpectAllPathsAgree(s, o, d, true);
  }
}

TEST(RayCastPaths, RandomTrianglesAndRaysGetBitIdenticalAnswersOnEveryPath) {
  std::mt19937_64 rng(1968);
  std::uniform_real_distribution<double> U(-10, 10), S(-1.5, 1.5);
  std::vector<double> v;
  std::vector<int32_t> t, f;
  const int nt = 4000;
  for (int i = 0; i < nt; ++i) {
    const Point3 c{U(rng), U(rng), 0.3 * U(rng)};
    for (int k = 0; k < 3; ++k) v.insert(v.end(), {c.x + S(rng), c.y + S(rng), c.z + 0.2 * S(rng)});
    t.insert(t.end(), {3 * i, 3 * i + 1, 3 * i + 2});
    f.push_back(i / 3);
  }
  RayScene s;
  ASSERT_EQ(s.Build(v.data(), v.size() / 3, t.data(), f.data(), nt), Status::Ok);
  // Coherent rows (as a roster's eye rays come) and scattered rays.
  std::vector<double> o, d;
  for (int r = 0; r < 96; ++r)
    for (int c = 0; c < 512; ++c) {
      o.insert(o.end(), {0.0, 0.0, 40.0});
      d.insert(d.end(), {-12 + 24 * c / 511.0, -12 + 24 * r / 95.0, -40.0});
    }
  for (int i = 0; i < 4000; ++i) {
    o.insert(o.end(), {U(rng), U(rng), U(rng)});
    d.insert(d.end(), {U(rng), U(rng), U(rng)});
  }
  ExpectAllPathsAgree(s, o, d);
  // The coherent rows alone: the packet path traces them together.
  o.resize(3 * 96 * 512);
  d.resize(3 * 96 * 512);
  ExpectAllPathsAgree(s, o, d, true);
}

TEST(RayCastPaths, EnvironmentForcesTheSse2Baseline) {
  const GridCube cube(2);
  ASSERT_EQ(setenv("APPEL_RAY_ISA", "sse2", 1), 0);
  RayScene forced = cube.Scene();
  unsetenv("APPEL_RAY_ISA");
  EXPECT_EQ(forced.Isa(), RayIsa::Sse2);
  RayScene normal = cube.Scene();
  EXPECT_EQ(normal.Isa(), RayScene::CpuHasAvx2() ? RayIsa::Avx2 : RayIsa::Sse2);
  EXPECT_EQ(normal.Traversal(), RayTraversal::Packet);
  // The forced scene answers (the baseline kernels run): a ray down onto the top face.
  RayHit h;
  ASSERT_TRUE(forced.Intersect({0.5, 0.7, 5}, {0, 0, -1}, 1e300, &h));
  EXPECT_EQ(h.face, 5);
  EXPECT_EQ(h.t, 3.0);
}

}  // namespace
}  // namespace appel
