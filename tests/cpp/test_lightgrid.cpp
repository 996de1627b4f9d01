// The light-space grid of shadow rays toward a distant light: it lists every triangle the watertight test hits, and its batches answer as the BVH's do, bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "appel/lightgrid.h"
#include "appel/raycast.h"
#include "grid_cube.h"

namespace appel {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Mesh {
  std::vector<double> v;
  std::vector<int32_t> t, f;
  std::string name;
  size_t Triangles() const { return t.size() / 3; }
  Point3 V(int32_t k) const { return {v[3 * k], v[3 * k + 1], v[3 * k + 2]}; }
  std::vector<TriangleRecord> Records() const {
    std::vector<TriangleRecord> r;
    for (size_t i = 0; i < Triangles(); ++i)
      r.push_back({V(t[3 * i]), V(t[3 * i + 1]), V(t[3 * i + 2]), f[i], static_cast<int32_t>(i)});
    return r;
  }
  double MaxAbs() const {
    double m = 0;
    for (double x : v) m = std::max(m, std::fabs(x));
    return m;
  }
};

/// The grid cube (shared edges and vertices, faces along the axes: edge-on for axis directions).
Mesh CubeMesh() {
  const GridCube c(4);
  return {c.v, c.t, c.f, "cube"};
}

/// A UV sphere of 12 x 24 off the origin (silhouette edges in every direction), faces of 6 triangles.
Mesh SphereMesh() {
  Mesh m;
  m.name = "sphere";
  const int nLat = 12, nLon = 24;
  const Point3 c{1.5, -0.5, 2.0};
  for (int i = 0; i <= nLat; ++i)
    for (int j = 0; j < nLon; ++j) {
      const double th = M_PI * i / nLat, ph = 2 * M_PI * j / nLon;
      m.v.insert(m.v.end(), {c.x + std::sin(th) * std::cos(ph), c.y + std::sin(th) * std::sin(ph), c.z + std::cos(th)});
    }
  auto id = [&](int i, int j) { return i * nLon + (j % nLon); };
  for (int i = 0; i < nLat; ++i)
    for (int j = 0; j < nLon; ++j) {
      if (i > 0) m.t.insert(m.t.end(), {id(i, j), id(i + 1, j), id(i, j + 1)});
      if (i + 1 < nLat) m.t.insert(m.t.end(), {id(i, j + 1), id(i + 1, j), id(i + 1, j + 1)});
    }
  for (size_t k = 0; k < m.Triangles(); ++k) m.f.push_back(static_cast<int32_t>(k / 6));
  return m;
}

/// Random triangles in a 12 x 12 x 6 box, one face per three; every stretchEvery-th a sliver
/// stretched along x (as planar faces of CAD parts are cut); every flatEvery-th (0: none) flat at
/// z = 1.5, so those have equal far depths toward +z.
Mesh RandomMesh(const char* name, uint64_t seed, int count, int stretchEvery, double stretch, int flatEvery) {
  Mesh m;
  m.name = name;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-6, 6), S(-1, 1);
  for (int i = 0; i < count; ++i) {
    const bool flat = flatEvery > 0 && i % flatEvery == 0;
    const Point3 c{U(rng), U(rng), flat ? 1.5 : 0.5 * U(rng)};
    const double s = i % stretchEvery == 0 ? stretch : 1;
    for (int k = 0; k < 3; ++k)
      m.v.insert(m.v.end(), {c.x + s * S(rng), c.y + S(rng) / s, flat ? c.z : c.z + 0.3 * S(rng)});
    m.t.insert(m.t.end(), {3 * i, 3 * i + 1, 3 * i + 2});
    m.f.push_back(i / 3);
  }
  return m;
}

/// Random triangles, every fifth a long sliver.
Mesh SoupMesh() { return RandomMesh("soup", 214, 900, 5, 8, 0); }

std::vector<Vector3> Directions() {
  return {{0.35, -0.25, 0.9}, {0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {0, -1, 0}, {0.6, 0.8, 0},
          {-0.3, 0.5, -0.8}, {1, 1, 1}, {1e-3, 0, 1}, {-0.0, 0.0, 2.0}};
}

/// Ray origins that graze: every vertex and edge midpoint, and points behind them along -dir (the ray
/// passes exactly through a shared vertex or edge, or along a silhouette), centroids, and random
/// points on the triangles and in the scene's box. face[i]: the face the origin lies on (-1 none).
void GrazingOrigins(const Mesh& m, const Vector3& dir, std::vector<Point3>* o, std::vector<int32_t>* face) {
  std::mt19937_64 rng(1968);
  std::uniform_real_distribution<double> B(0, 1);
  for (size_t i = 0; i < m.Triangles(); ++i) {
    const Point3 a = m.V(m.t[3 * i]), b = m.V(m.t[3 * i + 1]), c = m.V(m.t[3 * i + 2]);
    for (const Point3& p : {a, (a + b) * 0.5, (a + c) * 0.5}) {
      for (double back : {0.0, 0.5, 3.0}) {
        o->push_back(p - dir * back);
        face->push_back(back == 0 ? m.f[i] : -1);
      }
    }
    o->push_back((a + b + c) * (1.0 / 3));
    face->push_back(m.f[i]);
    double u = B(rng), w = B(rng);
    if (u + w > 1) { u = 1 - u; w = 1 - w; }
    o->push_back(a + (b - a) * u + (c - a) * w);
    face->push_back(m.f[i]);
    o->push_back({12 * B(rng) - 6, 12 * B(rng) - 6, 6 * B(rng) - 2});
    face->push_back(-1);
  }
}

/// Candidates of the ray from o as the kernel scans them: the entries of its cell before the first
/// one no farther than the origin, whose box holds its projection.
std::vector<int32_t> Candidates(const LightGrid& g, const Point3& o) {
  const double* p = reinterpret_cast<const double*>(&o);
  const double x = g.ProjectX(p), y = g.ProjectY(p), depth = g.Depth(p);
  std::vector<int32_t> c;
  const int32_t cell = g.Cell(x, y);
  float last = std::numeric_limits<float>::infinity();
  for (const LightGridEntry* e = g.Begin(cell); e != g.End(cell); ++e) {
    EXPECT_LE(e->far, last) << "entries farthest first";
    last = e->far;
    if (!(e->far > depth)) break;
    if (x >= e->box[0] && y >= e->box[1] && x <= -e->box[2] && y <= -e->box[3]) c.push_back(e->tri);
  }
  return c;
}

TEST(LightGrid, ListsEveryTriangleTheWatertightTestHits) {
  // Fails when the grid drops a candidate: every (ray, triangle) pair that HitTriangle accepts must be
  // among the entries the scan reaches.
  int64_t pairs = 0;
  for (const Mesh& m : {CubeMesh(), SphereMesh(), SoupMesh()}) {
    const std::vector<TriangleRecord> tris = m.Records();
    for (const Vector3& dir : Directions()) {
      const ShearedRay setup(Point3(0, 0, 0), dir);
      LightGrid g;
      ASSERT_TRUE(g.Build(setup, tris.data(), tris.size(), m.MaxAbs())) << m.name;
      EXPECT_GT(g.EntryCount(), tris.size() - 1);
      std::vector<Point3> origins;
      std::vector<int32_t> faces;
      GrazingOrigins(m, dir, &origins, &faces);
      for (const Point3& o : origins) {
        const double* p = reinterpret_cast<const double*>(&o);
        ASSERT_TRUE(g.Covers(p));
        const ShearedRay ray(o, dir);
        const std::vector<int32_t> cand = Candidates(g, o);
        for (const TriangleRecord& tr : tris) {
          RayHit h;
          if (!IntersectTriangle(ray, tr.p0, tr.p1, tr.p2, kInf, &h)) continue;
          ++pairs;
          EXPECT_NE(std::find(cand.begin(), cand.end(), tr.tri), cand.end())
              << m.name << " dir (" << dir.x << ", " << dir.y << ", " << dir.z << ") origin (" << o.x << ", " << o.y
              << ", " << o.z << ") triangle " << tr.tri;
        }
      }
    }
  }
  EXPECT_GT(pairs, 100000);
}

TEST(LightGrid, RefusesDirectionsItCannotProject) {
  const Mesh m = CubeMesh();
  const std::vector<TriangleRecord> tris = m.Records();
  for (const Vector3& dir : {Vector3(0, 0, 0), Vector3(std::nan(""), 0, 1), Vector3(kInf, 0, 1)}) {
    LightGrid g;
    EXPECT_FALSE(g.Build(ShearedRay(Point3(0, 0, 0), dir), tris.data(), tris.size(), m.MaxAbs()));
  }
  LightGrid g;
  EXPECT_FALSE(g.Build(ShearedRay(Point3(0, 0, 0), Vector3(0, 0, 1)), tris.data(), 0, 0));
}

/// Shadow-ray answers by brute force: every triangle through the watertight test from the batch's own
/// origins (ShadowRayOrigins), start faces excluded.
std::vector<uint8_t> BruteForce(const RayScene& s, const Mesh& m, const std::vector<double>& o,
                                const std::vector<double>& d, const std::vector<int32_t>& ex, int cols,
                                const double* pError) {
  const size_t n = o.size() / 3;
  std::vector<double> starts(3 * n);
  s.ShadowRayOrigins(o.data(), d.data(), false, cols ? ex.data() : nullptr, cols, pError, n, starts.data());
  const std::vector<TriangleRecord> tris = m.Records();
  std::vector<uint8_t> out(n, 0);
  for (size_t i = 0; i < n; ++i) {
    const ShearedRay ray(Point3(starts[3 * i], starts[3 * i + 1], starts[3 * i + 2]),
                         Vector3(d[3 * i], d[3 * i + 1], d[3 * i + 2]));
    const int32_t a = cols > 0 ? ex[cols * i] : -1, b = cols > 1 ? ex[cols * i + 1] : -1;
    for (const TriangleRecord& tr : tris) {
      RayHit h;
      if (tr.face != a && tr.face != b && IntersectTriangle(ray, tr.p0, tr.p1, tr.p2, kInf, &h)) {
        out[i] = 1;
        break;
      }
    }
  }
  return out;
}

/// The bench's first scene: four UV spheres (32 x 64) on a ground quad, 15,874 triangles (many at one
/// far depth: the quad's two, each sphere's rings).
Mesh SpheresMesh() {
  Mesh m;
  m.name = "spheres";
  const int nLat = 32, nLon = 64;
  int32_t face = 0;
  for (const Point3 c : {Point3{-1.2, -1.2, 1}, Point3{1.2, -1.2, 1}, Point3{-1.2, 1.2, 1}, Point3{1.2, 1.2, 1}}) {
    const int32_t base = static_cast<int32_t>(m.v.size() / 3);
    for (int i = 0; i <= nLat; ++i)
      for (int j = 0; j < nLon; ++j) {
        const double th = M_PI * i / nLat, ph = 2 * M_PI * j / nLon;
        m.v.insert(m.v.end(), {c.x + std::sin(th) * std::cos(ph), c.y + std::sin(th) * std::sin(ph), c.z + std::cos(th)});
      }
    auto id = [&](int i, int j) { return base + i * nLon + (j % nLon); };
    for (int i = 0; i < nLat; ++i)
      for (int j = 0; j < nLon; ++j) {
        if (i > 0) m.t.insert(m.t.end(), {id(i, j), id(i + 1, j), id(i, j + 1)});
        if (i + 1 < nLat) m.t.insert(m.t.end(), {id(i, j + 1), id(i + 1, j), id(i + 1, j + 1)});
      }
    m.f.resize(m.Triangles(), face++);
  }
  const int32_t base = static_cast<int32_t>(m.v.size() / 3);
  m.v.insert(m.v.end(), {-4, -4, 0, 4, -4, 0, 4, 4, 0, -4, 4, 0});
  m.t.insert(m.t.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  m.f.resize(m.Triangles(), face);
  return m;
}

/// Many random triangles, every third a long sliver across much of the scene (as1's planar faces cut
/// into fans), coplanar runs at one height (equal far depths toward +z).
Mesh SliverMesh() { return RandomMesh("slivers", 1968214, 6000, 3, 5, 7); }

/// Whether two grids are the same bytes: cells, origin, scales, reach, cell starts, every entry.
::testing::AssertionResult SameGrid(const LightGrid& a, const LightGrid& b) {
  if (a.CellsX() != b.CellsX() || a.CellsY() != b.CellsY()) return ::testing::AssertionFailure() << "cell counts";
  if (a.X0() != b.X0() || a.Y0() != b.Y0() || a.InvX() != b.InvX() || a.InvY() != b.InvY())
    return ::testing::AssertionFailure() << "origin or cell scale";
  if (a.Reach() != b.Reach()) return ::testing::AssertionFailure() << "reach";
  if (a.Starts() != b.Starts()) return ::testing::AssertionFailure() << "cell starts";
  if (a.EntryCount() != b.EntryCount() || a.Bytes() != b.Bytes()) return ::testing::AssertionFailure() << "entry count";
  if (a.EntryCount() && std::memcmp(a.Entries(), b.Entries(), a.EntryCount() * sizeof(LightGridEntry)) != 0)
    return ::testing::AssertionFailure() << "entries";
  return ::testing::AssertionSuccess();
}

TEST(LightGrid, BuildsTheSameBytesOnAnyNumberOfThreads) {
  // Fails on any difference between the one-thread grid and one built by 2, 3, 4 or 7 threads: the
  // cells, every entry's bytes (box, far depth, triangle) and each cell's order; also a refused grid
  // (too many entries a triangle) is refused on every count.
  GridCube big(24);  // 6,912 triangles, faces along the axes: many equal far depths
  int builtGrids = 0, refusedGrids = 0;
  for (const Mesh& m : {SpheresMesh(), SliverMesh(), Mesh{big.v, big.t, big.f, "cube24"}}) {
    const std::vector<TriangleRecord> tris = m.Records();
    ASSERT_GE(tris.size(), 3 * LightGrid::kBuildTrianglesPerThread) << m.name << ": too few for 3 threads";
    for (const Vector3& dir : Directions()) {
      for (const double cells : {LightGrid::kCellsPerTriangle, 0.3, 4.0, 40.0}) {
        const ShearedRay setup(Point3(0, 0, 0), dir);
        LightGrid one;
        const bool built = one.Build(setup, tris.data(), tris.size(), m.MaxAbs(), cells, 1);
        ++(built ? builtGrids : refusedGrids);
        for (const int threads : {2, 3, 4, 7}) {
          SCOPED_TRACE(m.name + " dir (" + std::to_string(dir.x) + ", " + std::to_string(dir.y) + ", " +
                       std::to_string(dir.z) + ") cells " + std::to_string(cells) + " threads " +
                       std::to_string(threads));
          LightGrid g;
          ASSERT_EQ(g.Build(setup, tris.data(), tris.size(), m.MaxAbs(), cells, threads), built);
          ASSERT_TRUE(SameGrid(g, one));
          if (built) ASSERT_GT(g.EntryCount(), tris.size() / 2);
        }
      }
    }
  }
  EXPECT_GT(builtGrids, 0);
  EXPECT_GT(refusedGrids, 0);  // at 40 cells a triangle the slivers pass 24 entries a triangle
}

TEST(LightGrid, ABuildIntoAKeptGridIsAFreshGrid) {
  // One grid object built again and again (its arrays kept from the build before, as a RayScene keeps
  // them between batches): bigger and smaller scenes, other directions, cell densities and thread
  // counts, refused builds in between; after each build it holds the same bytes as a grid built
  // fresh with the same arguments. Fails with a cell count, a part's overflow flag or a slot array
  // left over from the build before.
  GridCube big(24), small(3);
  const Mesh meshes[] = {SliverMesh(), Mesh{small.v, small.t, small.f, "cube3"}, SpheresMesh(),
                         Mesh{big.v, big.t, big.f, "cube24"}};
  std::vector<std::vector<TriangleRecord>> records;
  for (const Mesh& m : meshes) records.push_back(m.Records());
  const std::vector<Vector3> dirs = Directions();
  LightGrid kept;
  int builds = 0, refused = 0;
  for (int step = 0; step < 40; ++step) {
    const size_t which = static_cast<size_t>((step * 7 + step / 5) % 4);
    const Mesh& m = meshes[which];
    const std::vector<TriangleRecord>& tris = records[which];
    const Vector3 dir = dirs[static_cast<size_t>(step) % dirs.size()];
    const double cells = step % 9 == 4 ? 40.0 : (step % 3 == 0 ? 0.3 : LightGrid::kCellsPerTriangle);
    const int threads = 1 + (step * 5) % 4;
    SCOPED_TRACE(m.name + " step " + std::to_string(step) + " cells " + std::to_string(cells) + " threads " +
                 std::to_string(threads));
    const ShearedRay setup(Point3(0, 0, 0), dir);
    LightGrid fresh;
    const bool built = fresh.Build(setup, tris.data(), tris.size(), m.MaxAbs(), cells, threads);
    ASSERT_EQ(kept.Build(setup, tris.data(), tris.size(), m.MaxAbs(), cells, threads), built);
    ++(built ? builds : refused);
    ASSERT_TRUE(SameGrid(kept, fresh));
    ASSERT_GE(kept.HeldBytes(), kept.Bytes());
  }
  EXPECT_GT(builds, 20);
  EXPECT_GT(refused, 0);
  kept.Release();
  EXPECT_EQ(kept.HeldBytes(), 0u);
  EXPECT_EQ(kept.EntryCount(), 0u);
}

TEST(LightGrid, ShadowBatchesAnswerAsTheBvhBitForBit) {
  // Rays starting on faces (own face excluded; with and without p_error; two excluded ids; none),
  // grazing shared edges and vertices and silhouettes, along axes (zero components) and from below,
  // some origins beyond the grid's reach (they take the BVH): the grid gives the BVH's bytes on
  // both instruction sets with 1 and 2 threads, and the brute force's.
  std::vector<RayIsa> isas{RayIsa::Sse2};
  if (RayScene::CpuHasAvx2()) isas.push_back(RayIsa::Avx2);
  int64_t blocked = 0, rays = 0;
  for (const Mesh& m : {CubeMesh(), SphereMesh(), SoupMesh()}) {
    RayScene s;
    ASSERT_EQ(s.Build(m.v.data(), m.v.size() / 3, m.t.data(), m.f.data(), m.Triangles()), Status::Ok);
    for (const Vector3& dir : Directions()) {
      std::vector<Point3> origins;
      std::vector<int32_t> faces;
      GrazingOrigins(m, dir, &origins, &faces);
      for (int k = 0; k < 20; ++k) {  // beyond 2 max |coordinate|: not covered
        origins.push_back(Point3(1e3 * m.MaxAbs() + k, 0.5, 0.25));
        faces.push_back(-1);
        origins.push_back(Point3(0.5, -0.25, -1e3 * m.MaxAbs()));
        faces.push_back(faces.size() % 7 == 0 ? m.f[0] : -1);
      }
      const size_t n = origins.size();
      std::vector<double> o, d, pe;
      std::vector<int32_t> ex2;
      for (size_t i = 0; i < n; ++i) {
        o.insert(o.end(), {origins[i].x, origins[i].y, origins[i].z});
        d.insert(d.end(), {dir.x, dir.y, dir.z});
        const double e = 1e-15 * (1 + i % 3);
        pe.insert(pe.end(), {e, 2 * e, e});
        ex2.insert(ex2.end(), {faces[i], faces[(i + 1) % n]});
      }
      struct Setting { const std::vector<int32_t>* ex; int cols; const double* pError; };
      const Setting settings[] = {{&faces, 1, nullptr}, {&faces, 1, pe.data()}, {&ex2, 2, pe.data()}, {&faces, 0, nullptr}};
      for (const Setting& st : settings) {
        const std::vector<uint8_t> brute = BruteForce(s, m, o, d, *st.ex, st.cols, st.pError);
        for (RayIsa isa : isas) {
          ASSERT_TRUE(s.SetIsa(isa));
          for (int threads : {1, 2}) {
            std::vector<uint8_t> bvh(n), grid(n);
            s.SetLightGrid(LightGridUse::Off);
            s.OccludedBatch(o.data(), d.data(), false, st.cols ? st.ex->data() : nullptr, st.cols, st.pError, n, threads,
                            bvh.data());
            EXPECT_FALSE(s.LastBatchUsedLightGrid());
            s.SetLightGrid(LightGridUse::Always);
            s.OccludedBatch(o.data(), d.data(), false, st.cols ? st.ex->data() : nullptr, st.cols, st.pError, n, threads,
                            grid.data());
            const bool zero = dir.x == 0 && dir.y == 0 && dir.z == 0;
            EXPECT_EQ(s.LastBatchUsedLightGrid(), !zero);
            const std::string what = m.name + " dir (" + std::to_string(dir.x) + ", " + std::to_string(dir.y) + ", " +
                                     std::to_string(dir.z) + ") cols " + std::to_string(st.cols) +
                                     (isa == RayIsa::Avx2 ? " avx2 " : " sse2 ") + std::to_string(threads) + "t";
            EXPECT_EQ(0, std::memcmp(grid.data(), bvh.data(), n)) << what;
            EXPECT_EQ(0, std::memcmp(grid.data(), brute.data(), n)) << what << " (brute force)";
          }
        }
        for (uint8_t b : brute) blocked += b;
        rays += static_cast<int64_t>(n);
      }
    }
  }
  EXPECT_GT(blocked, rays / 10);
  EXPECT_LT(blocked, rays - rays / 10);
}

TEST(LightGrid, OtherBatchesKeepTheBvh) {
  const Mesh m = SphereMesh();
  RayScene s;
  ASSERT_EQ(s.Build(m.v.data(), m.v.size() / 3, m.t.data(), m.f.data(), m.Triangles()), Status::Ok);
  std::vector<Point3> origins;
  std::vector<int32_t> faces;
  GrazingOrigins(m, {0.35, -0.25, 0.9}, &origins, &faces);
  const size_t n = origins.size();
  ASSERT_GT(n, m.Triangles());
  std::vector<double> o, d;
  for (size_t i = 0; i < n; ++i) {
    o.insert(o.end(), {origins[i].x, origins[i].y, origins[i].z});
    d.insert(d.end(), {0.35, -0.25, 0.9});
  }
  std::vector<uint8_t> a(n), b(n);
  auto run = [&](LightGridUse use, bool toTarget, const std::vector<double>& dd, size_t count, std::vector<uint8_t>* out) {
    s.SetLightGrid(use);
    s.OccludedBatch(o.data(), dd.data(), toTarget, faces.data(), 1, nullptr, count, 1, out->data());
    return s.LastBatchUsedLightGrid();
  };
  // Auto on the packet path: a batch of four rays a triangle or more takes the grid, a smaller one not.
  ASSERT_GE(n, 4 * m.Triangles());
  EXPECT_TRUE(run(LightGridUse::Auto, false, d, n, &a));
  EXPECT_FALSE(run(LightGridUse::Auto, false, d, 3 * m.Triangles(), &a));
  EXPECT_TRUE(run(LightGridUse::Always, false, d, m.Triangles() / 2, &a));
  // Auto on the reference traversals: the BVH.
  s.SetTraversal(RayTraversal::Wide);
  EXPECT_FALSE(run(LightGridUse::Auto, false, d, n, &a));
  s.SetTraversal(RayTraversal::Packet);
  // One ray of another direction by one bit, or -0 where the others have +0; target mode: the BVH,
  // and the same answers as with the grid off.
  std::vector<double> oneUlp = d, signedZero = d;
  oneUlp[3 * (n / 2) + 2] = std::nextafter(0.9, 1.0);
  for (size_t i = 0; i < n; ++i) signedZero[3 * i] = 0.0;
  signedZero[3 * 5] = -0.0;
  for (const std::vector<double>* mixed : {&oneUlp, &signedZero}) {
    EXPECT_FALSE(run(LightGridUse::Always, false, *mixed, n, &a));
    EXPECT_FALSE(run(LightGridUse::Off, false, *mixed, n, &b));
    EXPECT_EQ(a, b);
  }
  std::vector<double> targets;
  for (size_t i = 0; i < n; ++i) targets.insert(targets.end(), {o[3 * i] + 3.5, o[3 * i + 1] - 2.5, o[3 * i + 2] + 9});
  EXPECT_FALSE(run(LightGridUse::Always, true, targets, n, &a));
  EXPECT_FALSE(run(LightGridUse::Off, true, targets, n, &b));
  EXPECT_EQ(a, b);
}

TEST(LightGrid, ADirectionOffByABitAnywhereInALargeBatchKeepsTheBvh) {
  // A batch large enough for the direction check to run in two parts (2 x 65,536 rows and more):
  // one row different in its last bit, or -0 for +0, at the first row, at the last row of the first
  // part, at the first of the second, at the last; with 1 and 2 threads the batch takes the BVH and
  // answers as with the grid off. Fails when a part's comparison stops short of its last row or the
  // parts do not overlap by one row.
  const Mesh m = SphereMesh();
  RayScene s;
  ASSERT_EQ(s.Build(m.v.data(), m.v.size() / 3, m.t.data(), m.f.data(), m.Triangles()), Status::Ok);
  const size_t n = 140001;
  std::vector<double> o, d;
  std::mt19937_64 rng(88172645);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (size_t i = 0; i < n; ++i) {
    o.insert(o.end(), {4 * u(rng) - 2, 4 * u(rng) - 2, 4 * u(rng) - 3});
    d.insert(d.end(), {0.0, -0.25, 0.9});
  }
  std::vector<uint8_t> grid(n), bvh(n);
  for (const int threads : {1, 2}) {
    s.SetLightGrid(LightGridUse::Always);
    s.OccludedBatch(o.data(), d.data(), false, nullptr, 0, nullptr, n, threads, grid.data());
    ASSERT_TRUE(s.LastBatchUsedLightGrid());
    const size_t half = (n - 1 + 1) / 2;  // the check's rows 0..n-2 in two parts: [0, half), [half, n - 1)
    for (const size_t row : {size_t{1}, half, half + 1, n - 1}) {
      for (const bool signedZero : {false, true}) {
        std::vector<double> mixed = d;
        if (signedZero) mixed[3 * row] = -0.0;
        else mixed[3 * row + 2] = std::nextafter(0.9, 1.0);
        SCOPED_TRACE("row " + std::to_string(row) + (signedZero ? " -0" : " one ulp") + " threads " +
                     std::to_string(threads));
        s.SetLightGrid(LightGridUse::Always);
        s.OccludedBatch(o.data(), mixed.data(), false, nullptr, 0, nullptr, n, threads, grid.data());
        EXPECT_FALSE(s.LastBatchUsedLightGrid());
        s.SetLightGrid(LightGridUse::Off);
        s.OccludedBatch(o.data(), mixed.data(), false, nullptr, 0, nullptr, n, threads, bvh.data());
        EXPECT_EQ(grid, bvh);
      }
    }
  }
}

}  // namespace
}  // namespace appel
