// Watertight ray casting in double precision: first-hit, any-hit (shadow) and hit-count queries over the BVH.
#include "appel/raycast.h"

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#include "appel/lightgrid.h"
#include "appel/predicates.h"

namespace appel {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSplitFraction = 32;  // references no longer than 1/32 of the scene diagonal

}  // namespace
}  // namespace appel

// The kernels' entry points, defined once for the x86-64 baseline (raycast_kernel_sse2.cpp) and once
// for AVX2 (raycast_kernel_avx2.cpp), chosen at run time.
#define APPEL_RAY_ISA sse2
#define APPEL_RAY_TARGET
#include "raycast_entry.h"
#undef APPEL_RAY_ISA
#undef APPEL_RAY_TARGET
#define APPEL_RAY_ISA avx2
#define APPEL_RAY_TARGET __attribute__((target("avx2")))
#include "raycast_entry.h"
#undef APPEL_RAY_ISA
#undef APPEL_RAY_TARGET

namespace appel {

void ShearRays(const double* origins, const double* directions, size_t n, RayIsa isa, ShearedRay* out) {
  if (isa == RayIsa::Avx2 && RayScene::CpuHasAvx2()) avx2::ShearRaysRange(origins, directions, n, out);
  else sse2::ShearRaysRange(origins, directions, n, out);
}

Status RayScene::Build(const double* vertices, size_t nv, const int32_t* triangles, const int32_t* triFace,
                       size_t nt) {
  for (size_t i = 0; i < 3 * nv; ++i)
    if (!std::isfinite(vertices[i])) return Status::NonFiniteVertex;
  int32_t maxFace = -1;
  for (size_t i = 0; i < nt; ++i) {
    for (int k = 0; k < 3; ++k)
      if (triangles[3 * i + k] < 0 || static_cast<size_t>(triangles[3 * i + k]) >= nv) return Status::BadIndex;
    if (triFace[i] < 0) return Status::BadIndex;
    maxFace = std::max(maxFace, triFace[i]);
  }
  auto V = [&](int32_t k) { return Point3(vertices[3 * k], vertices[3 * k + 1], vertices[3 * k + 2]); };
  std::vector<Point3> corners(3 * nt);
  faceNormal_.assign(static_cast<size_t>(maxFace + 1), Vector3());
  Bounds3 all;
  prims_.resize(nt);
  maxAbs_ = 0;
  for (size_t i = 0; i < 3 * nv; ++i) maxAbs_ = std::max(maxAbs_, std::fabs(vertices[i]));
  for (size_t i = 0; i < nt; ++i) {
    const Point3 a = V(triangles[3 * i]), b = V(triangles[3 * i + 1]), c = V(triangles[3 * i + 2]);
    prims_[i] = TriangleRecord{a, b, c, triFace[i], static_cast<int32_t>(i)};
    corners[3 * i] = a;
    corners[3 * i + 1] = b;
    corners[3 * i + 2] = c;
    all.Grow(a);
    all.Grow(b);
    all.Grow(c);
    faceNormal_[triFace[i]] = faceNormal_[triFace[i]] + Cross(b - a, c - a);
  }
  for (auto& n : faceNormal_) {
    const double len = Length(n);
    if (len > 0) n = n / len;
  }
  // Long triangles become several clipped references (a triangle may sit in more than one leaf).
  const double diag = nt ? Length(all.hi - all.lo) : 0;
  sceneDiag_ = diag;
  const std::vector<PrimRef> refs = SplitTriangles(corners, diag / kSplitFraction);
  std::vector<Bounds3> boxes(refs.size());
  for (size_t k = 0; k < refs.size(); ++k) boxes[k] = refs[k].box;
  bvh_ = BuildBvh(boxes);
  tris_.resize(refs.size());
  for (size_t k = 0; k < refs.size(); ++k) {
    const int32_t i = refs[bvh_.order[k]].prim;
    tris_[k] = TriangleRecord{corners[3 * i], corners[3 * i + 1], corners[3 * i + 2], triFace[i], i};
  }
  triangleCount_ = nt;
  BuildPairNodes();
  BuildWideNodes();
  const char* isa = std::getenv("APPEL_RAY_ISA");
  isa_ = CpuHasAvx2() && !(isa && std::strcmp(isa, "sse2") == 0) ? RayIsa::Avx2 : RayIsa::Sse2;
  return Status::Ok;
}

void RayScene::BuildPairNodes() {
  pairs_.clear();
  if (bvh_.nodes.empty() || tris_.empty()) return;
  // Map each interior binary node to one PairNode holding its two children (root: a node whose
  // child 0 is the whole tree, so a one-leaf tree works the same way).
  const std::vector<BvhNode>& bin = bvh_.nodes;
  auto setChild = [&](PairNode& p, int k, int32_t b, int32_t pairIndex) {
    for (int a = 0; a < 3; ++a) {
      p.lo[a][k] = bin[b].bounds[a];
      p.hi[a][k] = bin[b].bounds[3 + a];
    }
    p.ref[k].count = bin[b].count;
    p.ref[k].child = bin[b].count > 0 ? bin[b].first : pairIndex;
  };
  auto emptyChild = [](PairNode& p, int k) {
    for (int a = 0; a < 3; ++a) { p.lo[a][k] = kInf; p.hi[a][k] = -kInf; }
    p.ref[k] = {-1, -1};
  };
  pairs_.reserve(bin.size() / 2 + 2);
  pairs_.push_back(PairNode{});
  emptyChild(pairs_[0], 1);
  struct Item { int32_t bin, pair; };  // binary interior node -> its PairNode
  std::vector<Item> todo;
  if (bin[0].count > 0) {
    setChild(pairs_[0], 0, 0, -1);
    return;
  }
  pairs_.push_back(PairNode{});
  setChild(pairs_[0], 0, 0, 1);
  todo.push_back({0, 1});
  while (!todo.empty()) {
    const Item it = todo.back();
    todo.pop_back();
    for (int k = 0; k < 2; ++k) {
      const int32_t c = bin[it.bin].first + k;
      int32_t pairIndex = -1;
      if (bin[c].count == 0) {
        pairIndex = static_cast<int32_t>(pairs_.size());
        pairs_.push_back(PairNode{});
        todo.push_back({c, pairIndex});
      }
      setChild(pairs_[it.pair], k, c, pairIndex);
    }
  }
}

void RayScene::BuildWideNodes() {
  wide_.clear();
  if (bvh_.nodes.empty() || tris_.empty()) return;
  // Collapse the binary tree: each wide node takes a binary node's children and opens the largest
  // interior one (by surface area) until it has four (Wald et al. 2008, "getting rid of packets").
  const std::vector<BvhNode>& bin = bvh_.nodes;
  auto halfArea = [&](int32_t b) {
    const double* x = bin[b].bounds;
    const double dx = x[3] - x[0], dy = x[4] - x[1], dz = x[5] - x[2];
    return dx * dy + dy * dz + dz * dx;
  };
  auto emptyNode = [] {
    WideNode w;
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < 4; ++k) { w.lo[a][k] = kInf; w.hi[a][k] = -kInf; }
    for (int k = 0; k < 4; ++k) w.ref[k] = {-1, -1};
    return w;
  };
  auto setChild = [&](int32_t w, int k, int32_t b, int32_t wideIndex) {
    for (int a = 0; a < 3; ++a) {
      wide_[w].lo[a][k] = bin[b].bounds[a];
      wide_[w].hi[a][k] = bin[b].bounds[3 + a];
    }
    wide_[w].ref[k].count = bin[b].count;
    wide_[w].ref[k].child = bin[b].count > 0 ? bin[b].first : wideIndex;
  };
  wide_.reserve(bin.size() / 3 + 2);
  wide_.push_back(emptyNode());
  if (bin[0].count > 0) {  // one leaf: a root whose only child it is
    setChild(0, 0, 0, -1);
    return;
  }
  struct Item { int32_t bin, wide; };
  std::vector<Item> todo{{0, 0}};
  while (!todo.empty()) {
    const Item it = todo.back();
    todo.pop_back();
    int32_t kids[4] = {bin[it.bin].first, bin[it.bin].first + 1, -1, -1};
    int m = 2;
    while (m < 4) {
      int open = -1;
      double openArea = -1;
      for (int k = 0; k < m; ++k)
        if (bin[kids[k]].count == 0 && halfArea(kids[k]) > openArea) { open = k; openArea = halfArea(kids[k]); }
      if (open < 0) break;
      const int32_t c = kids[open];
      kids[open] = bin[c].first;
      kids[m++] = bin[c].first + 1;
    }
    for (int k = 0; k < m; ++k) {
      int32_t wideIndex = -1;
      if (bin[kids[k]].count == 0) {
        wideIndex = static_cast<int32_t>(wide_.size());
        wide_.push_back(emptyNode());
        todo.push_back({kids[k], wideIndex});
      }
      setChild(it.wide, k, kids[k], wideIndex);
    }
  }
}

bool RayScene::CpuHasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

bool RayScene::SetIsa(RayIsa isa) {
  if (isa == RayIsa::Avx2 && !CpuHasAvx2()) return false;
  isa_ = isa;
  return true;
}

RayTrees RayScene::Trees() const {
  RayTrees t;
  if (!tris_.empty()) {
    if (traversal_ == RayTraversal::Binary) t.pairs = pairs_.data();
    else t.wide = wide_.data();
    t.packets = traversal_ == RayTraversal::Packet && !wide_.empty();
  }
  t.tris = tris_.data();
  t.faceNormal = faceNormal_.data();
  t.faceCount = FaceCount();
  t.sceneDiag = sceneDiag_;
  return t;
}

bool RayScene::Intersect(const Point3& o, const Vector3& d, double tMax, RayHit* hit) const {
  return isa_ == RayIsa::Avx2 ? avx2::Intersect(Trees(), o, d, tMax, hit) : sse2::Intersect(Trees(), o, d, tMax, hit);
}

bool RayScene::Occluded(const Point3& o, const Vector3& d, double tMax, int32_t excludeA, int32_t excludeB) const {
  return isa_ == RayIsa::Avx2 ? avx2::Occluded(Trees(), o, d, tMax, excludeA, excludeB)
                              : sse2::Occluded(Trees(), o, d, tMax, excludeA, excludeB);
}

int32_t RayScene::CountHits(const Point3& o, const Vector3& d, double tMax) const {
  return isa_ == RayIsa::Avx2 ? avx2::CountHits(Trees(), o, d, tMax) : sse2::CountHits(Trees(), o, d, tMax);
}

// Batches: chunks of rays to the kernels of the chosen instruction set, chunks shared out dynamically
// among std::threads started for the call (OpenMP's idle workers spin-wait ~16 ms after each parallel
// region, CPU taken from whatever runs next on a 2-core machine).
constexpr int64_t kChunk = 256;
constexpr int64_t kRaysPerThread = 4096;  // smaller batches: fewer threads (starting one costs ~30 us)
// Auto: a light-space grid for batches of at least this many rays a triangle (its build costs about
// what tracing 1-3 rays a triangle through the BVH does on the bench scenes: Round 6).
constexpr size_t kGridRaysPerTriangle = 4;

namespace {

/// Calls run(begin, end) for chunks of [0, count), on up to `threads` threads; returns the sum of
/// what the calls return.
/// (chunk and perThread: the chunk size and the least work worth a thread, in the caller's units.)
///
/// The chunks are shared out in n contiguous regions, one a thread, each taken from its front by its
/// thread; a thread done with its own takes chunks from the back of the others' (one atomic word a
/// region: chunks taken from the front in its low half, from the back in its high half). So each
/// thread reads its rays and writes its answers as one stream while the others keep out of its
/// lines until the end; the chunks are the same for any n.
template <typename Run>
int64_t ForChunks(int64_t count, int threads, const Run& run, int64_t chunk = kChunk,
                  int64_t perThread = kRaysPerThread) {
  const int64_t useful = std::max<int64_t>(1, count / perThread);
  const int n = static_cast<int>(std::min<int64_t>(std::max(1, threads), useful));
  const int64_t chunks = (count + chunk - 1) / chunk;
  if (n == 1) {
    int64_t sum = 0;
    for (int64_t c = 0; c < count; c += chunk) sum += run(c, std::min(count, c + chunk));
    return sum;
  }
  struct alignas(64) Region {
    int64_t first = 0, size = 0;       // its chunks: [first, first + size)
    std::atomic<uint64_t> taken{0};    // (from the back << 32) | from the front
  };
  std::vector<Region> regions(static_cast<size_t>(n));
  for (int r = 0; r < n; ++r) {
    regions[r].first = chunks * r / n;
    regions[r].size = chunks * (r + 1) / n - regions[r].first;
  }
  // The next chunk of region r, from its front (its own thread) or its back (the others); -1 when
  // none is left.
  auto claim = [](Region& r, bool fromBack) -> int64_t {
    const uint64_t t = r.taken.fetch_add(fromBack ? uint64_t{1} << 32 : 1, std::memory_order_relaxed);
    const int64_t front = static_cast<int64_t>(t & 0xffffffffu), back = static_cast<int64_t>(t >> 32);
    if (front + back >= r.size) return -1;
    return fromBack ? r.first + r.size - 1 - back : r.first + front;
  };
  auto work = [&](int self) {
    int64_t sum = 0;
    for (int step = 0; step < n; ++step) {
      Region& r = regions[static_cast<size_t>((self + step) % n)];
      for (int64_t k; (k = claim(r, step != 0)) >= 0;) sum += run(k * chunk, std::min(count, (k + 1) * chunk));
    }
    return sum;
  };
  std::vector<int64_t> sums(n, 0);
  std::vector<std::thread> pool;
  pool.reserve(n - 1);
  for (int k = 1; k < n; ++k) pool.emplace_back([&, k] { sums[k] = work(k); });
  sums[0] = work(0);
  for (std::thread& th : pool) th.join();
  int64_t total = 0;
  for (int64_t s : sums) total += s;
  return total;
}

/// A batch's tile order (TileOrder), its bands written by up to `threads` threads (a 1M-ray batch's
/// 4 MB order was 4-5 ms of serial work before the threads started); null when not in rows.
class BatchOrder {
 public:
  BatchOrder(const double* o, const double* d, size_t n, int threads) {
    const TilePlan plan = PlanTiles(o, d, n);
    if (!plan.Tiled()) return;
    order_ = static_cast<int32_t*>(AllocateRayOutput(n * sizeof(int32_t)));
    if (!order_) return;  // out of memory: the given order (the same answers)
    const int64_t bands = static_cast<int64_t>(plan.Bands());
    const int64_t bandRays = static_cast<int64_t>(plan.start[std::min(plan.Rows(), plan.tileRows)]);
    const int64_t perThread = std::max<int64_t>(1, kRaysPerThread / std::max<int64_t>(1, bandRays));
    ForChunks(bands, threads, [&](int64_t b, int64_t e) {
      WriteTileBands(plan, static_cast<size_t>(b), static_cast<size_t>(e), order_);
      return int64_t{0};
    }, 4, perThread);
  }
  ~BatchOrder() { FreeRayOutput(order_); }
  BatchOrder(const BatchOrder&) = delete;
  BatchOrder& operator=(const BatchOrder&) = delete;
  const int32_t* data() const { return order_; }

 private:
  int32_t* order_ = nullptr;
};

}  // namespace

void RayScene::IntersectBatch(const double* o, const double* d, const double* tMax, size_t n, int threads,
                              int32_t* face, int32_t* tri, double* t, double* point, double* pError) const {
  const RayTrees trees = Trees();
  auto* range = isa_ == RayIsa::Avx2 ? &avx2::IntersectRange : &sse2::IntersectRange;
  // Packets: rays given in rows (a roster's eye rays) are traced in 4 x 4 tiles.
  const BatchOrder order(trees.packets ? o : nullptr, d, trees.packets ? n : 0, threads);
  const int32_t* ord = order.data();
  lastPackets_ = ForChunks(static_cast<int64_t>(n), threads, [&](int64_t b, int64_t e) {
    return range(trees, o, d, tMax, ord, b, e, face, tri, t, point, pError);
  });
}

struct LightGridKeep {
  std::mutex mu;
  LightGrid grid;
};

RayScene::RayScene() : gridKeep_(new LightGridKeep) {}
RayScene::~RayScene() = default;
RayScene::RayScene(RayScene&&) noexcept = default;
RayScene& RayScene::operator=(RayScene&&) noexcept = default;

namespace {

/// Whether rows 1..n-1 of the n x 3 directions hold row 0's bits (signed zeros and NaNs apart): then,
/// and only then, every row equals the one before it, i.e. the array equals itself shifted by a row.
/// Compared in parts on up to `threads` threads (a 1M-ray batch's 24 MB took ~1 ms on one).
bool SameDirections(const double* d, size_t n, int threads) {
  if (n < 2) return true;
  const int64_t rows = static_cast<int64_t>(n - 1);
  threads = std::max(1, threads);
  const int64_t part = std::max<int64_t>(kChunk, (rows + threads - 1) / threads);
  return ForChunks(rows, threads, [&](int64_t b, int64_t e) {
    return static_cast<int64_t>(std::memcmp(d + 3 * (b + 1), d + 3 * b, 3 * static_cast<size_t>(e - b) * sizeof(double)) != 0);
  }, part, 16 * kRaysPerThread) == 0;
}

}  // namespace

void RayScene::OccludedBatch(const double* o, const double* d, bool toTarget, const int32_t* exclude,
                             int excludeCols, const double* pError, size_t n, int threads, uint8_t* out) const {
  const RayTrees trees = Trees();
  lastGrid_ = false;
  // A distant light (one direction, bit for bit): a light-space grid for this call instead of the BVH,
  // when the batch is worth building it for (Auto: the packet path, kGridRaysPerTriangle rays a
  // triangle). Mixed directions, target mode, and a grid that would be poor (LightGrid::Build says
  // when) take the BVH below.
  const bool gridWanted =
      lightGrid_ == LightGridUse::Always ||
      (lightGrid_ == LightGridUse::Auto && trees.packets && n >= kGridRaysPerTriangle * prims_.size());
  if (!toTarget && n > 0 && gridWanted && SameDirections(d, n, threads)) {
    const ShearedRay dir(Point3(0, 0, 0), Vector3(d[0], d[1], d[2]));
    // The scene's kept grid memory, or (another batch has it; a moved-from scene) a grid of this call's own.
    std::unique_lock<std::mutex> keep;
    if (gridKeep_) keep = std::unique_lock<std::mutex>(gridKeep_->mu, std::try_to_lock);
    LightGrid own;
    LightGrid& grid = keep.owns_lock() ? gridKeep_->grid : own;
    const bool built = grid.Build(dir, prims_.data(), prims_.size(), maxAbs_, LightGrid::kCellsPerTriangle, threads);
    if (built) {
      auto* gridRange = isa_ == RayIsa::Avx2 ? &avx2::OccludedGridRange : &sse2::OccludedGridRange;
      ForChunks(static_cast<int64_t>(n), threads, [&](int64_t b, int64_t e) {
        gridRange(trees, grid, prims_.data(), dir, o, d, exclude, excludeCols, pError, b, e, out);
        return int64_t{0};
      });
    }
    if (keep.owns_lock() && grid.HeldBytes() > kLightGridKeepBytes) grid.Release();  // (a call's own grid goes anyway)
    if (built) {
      lastPackets_ = 0;
      lastGrid_ = true;
      return;
    }
  }
  auto* range = isa_ == RayIsa::Avx2 ? &avx2::OccludedRange : &sse2::OccludedRange;
  const bool tiles = trees.packets && !toTarget;
  const BatchOrder order(tiles ? o : nullptr, d, tiles ? n : 0, threads);
  const int32_t* ord = order.data();
  lastPackets_ = ForChunks(static_cast<int64_t>(n), threads, [&](int64_t b, int64_t e) {
    return range(trees, o, d, toTarget, exclude, excludeCols, pError, ord, b, e, out);
  });
}

void RayScene::ShadowRayOrigins(const double* o, const double* d, bool toTarget, const int32_t* exclude,
                                int excludeCols, const double* pError, size_t n, double* starts) const {
  const RayTrees trees = Trees();
  auto* range = isa_ == RayIsa::Avx2 ? &avx2::ShadowOriginsRange : &sse2::ShadowOriginsRange;
  range(trees, o, d, toTarget, exclude, excludeCols, pError, 0, static_cast<int64_t>(n), starts);
}

void RayScene::CountHitsBatch(const double* o, const double* d, const double* tMax, size_t n, int threads,
                              int32_t* out) const {
  const RayTrees trees = Trees();
  auto* range = isa_ == RayIsa::Avx2 ? &avx2::CountHitsRange : &sse2::CountHitsRange;
  ForChunks(static_cast<int64_t>(n), threads, [&](int64_t b, int64_t e) {
    range(trees, o, d, tMax, b, e, out);
    return int64_t{0};
  });
}

}  // namespace appel
