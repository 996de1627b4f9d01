// Light-space grid: building the cells of triangles projected along one shadow-ray direction.
#include "appel/lightgrid.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <memory>
#include <mutex>
#include <thread>

namespace appel {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int32_t kMaxCellsPerAxis = 4096;

/// A triangle's corners in light space.
struct Projected {
  double x[3], y[3];
  double lo[2], hi[2];  // padded box
  float far;            // largest depth, rounded up
};

/// The x range of the triangle's part in the strip ya <= y <= yb (the strip meets the triangle's y
/// range): the clipped ends of the edges that cross it. Each x is within a few ulps of the exact one.
void StripRange(const Projected& p, double ya, double yb, double* xa, double* xb) {
  double lo = kInf, hi = -kInf;
  for (int e = 0; e < 3; ++e) {
    const int f = e == 2 ? 0 : e + 1;
    const double py = p.y[e], qy = p.y[f], px = p.x[e], qx = p.x[f];
    const double ylo = std::min(py, qy), yhi = std::max(py, qy);
    if (yhi < ya || ylo > yb) continue;
    if (py == qy) {
      lo = std::min({lo, px, qx});
      hi = std::max({hi, px, qx});
      continue;
    }
    for (const double y : {std::max(ya, ylo), std::min(yb, yhi)}) {
      const double t = std::clamp((y - py) / (qy - py), 0.0, 1.0);
      const double x = px + t * (qx - px);
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  }
  *xa = lo;
  *xb = hi;
}

/// A barrier for the build's threads (C++17 has none): the last to arrive wakes the others. One
/// thread: nothing to wait for.
class Barrier {
 public:
  explicit Barrier(int n) : n_(n) {}
  void Wait() {
    if (n_ == 1) return;
    std::unique_lock<std::mutex> lock(m_);
    const uint64_t generation = generation_;
    if (++arrived_ == n_) {
      arrived_ = 0;
      ++generation_;
      cv_.notify_all();
      return;
    }
    cv_.wait(lock, [&] { return generation_ != generation; });
  }

 private:
  const int n_;
  int arrived_ = 0;
  uint64_t generation_ = 0;
  std::mutex m_;
  std::condition_variable cv_;
};

/// The (cell, triangle) pairs of one thread's part.
struct Pair {
  int32_t cell, tri;
};

/// One build thread's results, on cache lines of its own (the threads write theirs while the others
/// write theirs).
struct alignas(64) Part {
  double lo[2], hi[2];
  std::vector<Pair> pairs;
  std::vector<int32_t> fill;    // per cell: its count of pairs, then its end in `sorted`
  std::vector<int32_t> sorted;  // the pairs' triangles by cell (each cell's in pair order)
  bool over;                    // more pairs than the whole grid may have
};

}  // namespace

struct LightGrid::Work {
  std::vector<Projected> proj;
  std::vector<uint64_t> order, merged;
  std::vector<LightGridEntry> made;
  std::vector<Part> parts;

  size_t Bytes() const {
    size_t b = proj.capacity() * sizeof(Projected) + (order.capacity() + merged.capacity()) * sizeof(uint64_t) +
               made.capacity() * sizeof(LightGridEntry) + parts.capacity() * sizeof(Part);
    for (const Part& q : parts)
      b += q.pairs.capacity() * sizeof(Pair) + (q.fill.capacity() + q.sorted.capacity()) * sizeof(int32_t);
    return b;
  }
};

LightGrid::LightGrid() = default;
LightGrid::~LightGrid() = default;

size_t LightGrid::HeldBytes() const {
  return entryCapacity_ * sizeof(LightGridEntry) + start_.capacity() * sizeof(int32_t) + (work_ ? work_->Bytes() : 0);
}

void LightGrid::Release() {
  work_.reset();
  entries_.reset();
  entryCount_ = entryCapacity_ = 0;
  std::vector<int32_t>().swap(start_);
  reach_ = -1;
  nx_ = ny_ = 1;
}

bool LightGrid::Build(const ShearedRay& ray, const TriangleRecord* tris, size_t nt, double maxAbs,
                      double cellsPerTriangle, int threads) {
  entryCount_ = 0;
  start_.clear();
  reach_ = -1;
  nx_ = ny_ = 1;
  const double D[3] = {ray.d.x, ray.d.y, ray.d.z};
  // Poor or impossible grids: the caller keeps the BVH.
  if (nt == 0 || nt > static_cast<size_t>(std::numeric_limits<int32_t>::max() / 64)) return false;
  if (!(std::isfinite(D[0]) && std::isfinite(D[1]) && std::isfinite(D[2])) || D[ray.kz] == 0) return false;
  if (!(maxAbs < 1e37)) return false;  // boxes, and points within 2 maxAbs, as floats
  kx_ = ray.kx;
  ky_ = ray.ky;
  kz_ = ray.kz;
  sx_ = ray.sx;
  sy_ = ray.sy;
  negZ_ = D[kz_] < 0;

  // The work in contiguous parts, one a thread (parts of the triangle list, then of the far-depth
  // order), in phases with the serial steps between them on thread 0; every part's result lands where
  // the one-thread build puts it, so the grid is the same bytes for any thread count. Every array is
  // kept in work_ (and entries_) for the next build: sized here, never shrunk.
  const int T = static_cast<int>(std::clamp<size_t>(nt / kBuildTrianglesPerThread, 1, static_cast<size_t>(std::max(1, threads))));
  auto part = [&](int t) { return nt * static_cast<size_t>(t) / static_cast<size_t>(T); };
  if (!work_) work_.reset(new Work);
  Work& kept = *work_;
  kept.parts.resize(static_cast<size_t>(T));
  kept.proj.resize(nt);
  kept.order.resize(nt);
  if (T > 1) kept.merged.resize(nt);  // the parts' sorted orders merged through it
  kept.made.resize(nt);
  std::vector<Part>& parts = kept.parts;
  Projected* const proj = kept.proj.data();
  uint64_t* const order = kept.order.data();
  uint64_t* const merged = kept.merged.data();
  LightGridEntry* const made = kept.made.data();
  const size_t maxPairs = kMaxEntriesPerTriangle * nt;
  double pad = 0, ch = 0;
  bool ok = true;
  Barrier barrier(T);

  auto work = [&](int t) {
    Part& mine = parts[static_cast<size_t>(t)];
    mine.pairs.clear();
    mine.over = false;
    double partLo[2] = {kInf, kInf}, partHi[2] = {-kInf, -kInf};
    // 1. Project the part's triangles: corners, box, far depth; its extent. Their keys, sorted:
    // triangles farthest toward the light first (far as ordered bits, then the index), so every cell
    // lists them in that order and a ray stops at the first entry no farther than its origin.
    for (size_t i = part(t); i < part(t + 1); ++i) {
      Projected& p = proj[i];
      const Point3* corner[3] = {&tris[i].p0, &tris[i].p1, &tris[i].p2};
      double far = -kInf;
      for (int k = 0; k < 3; ++k) {
        const double* c = reinterpret_cast<const double*>(corner[k]);
        p.x[k] = ProjectX(c);
        p.y[k] = ProjectY(c);
        far = std::max(far, Depth(c));
      }
      p.lo[0] = std::min({p.x[0], p.x[1], p.x[2]});
      p.hi[0] = std::max({p.x[0], p.x[1], p.x[2]});
      p.lo[1] = std::min({p.y[0], p.y[1], p.y[2]});
      p.hi[1] = std::max({p.y[0], p.y[1], p.y[2]});
      p.far = FloatUp(far);
      for (int a = 0; a < 2; ++a) {
        partLo[a] = std::min(partLo[a], p.lo[a]);
        partHi[a] = std::max(partHi[a], p.hi[a]);
      }
      uint32_t b;
      std::memcpy(&b, &p.far, sizeof b);
      const uint32_t key = (b & 0x80000000u) ? ~b : (b | 0x80000000u);  // increasing with far
      order[i] = (static_cast<uint64_t>(~key) << 32) | static_cast<uint32_t>(i);
    }
    std::sort(order + part(t), order + part(t + 1));
    for (int a = 0; a < 2; ++a) {
      mine.lo[a] = partLo[a];
      mine.hi[a] = partHi[a];
    }
    barrier.Wait();
    if (t == 0) {
      // The extent, the pad, the cells; the sorted parts merged (the keys are distinct: one order).
      double lo[2] = {kInf, kInf}, hi[2] = {-kInf, -kInf};
      for (const Part& q : parts)
        for (int a = 0; a < 2; ++a) {
          lo[a] = std::min(lo[a], q.lo[a]);
          hi[a] = std::max(hi[a], q.hi[a]);
        }
      const double extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
      pad = 1e-12 * maxAbs + 1e-9 * extent + 1e-300;
      x0_ = lo[0] - pad;
      y0_ = lo[1] - pad;
      const double w = hi[0] + pad - x0_, h = hi[1] + pad - y0_;
      ok = w > 0 && h > 0 && std::isfinite(w) && std::isfinite(h);
      if (ok) {
        // Square cells, about cellsPerTriangle a triangle.
        const double cell = std::sqrt(w * h / (cellsPerTriangle * static_cast<double>(nt)));
        nx_ = static_cast<int32_t>(std::clamp(std::ceil(w / cell), 1.0, static_cast<double>(kMaxCellsPerAxis)));
        ny_ = static_cast<int32_t>(std::clamp(std::ceil(h / cell), 1.0, static_cast<double>(kMaxCellsPerAxis)));
        invX_ = nx_ / w;
        invY_ = ny_ / h;
        ch = h / ny_;
        // (std::merge into a kept array: inplace_merge takes a fresh buffer each time)
        for (int k = 1; k < T; ++k) {
          std::merge(order, order + part(k), order + part(k), order + part(k + 1), merged);
          std::copy(merged, merged + part(k + 1), order);
        }
      }
    }
    barrier.Wait();
    if (!ok) return;
    const size_t cells = static_cast<size_t>(nx_) * static_cast<size_t>(ny_);
    // 2. The (cell, triangle) pairs of the part of the order: per row of cells, the cells the
    // triangle's part in the row (its strip widened by the pad) reaches, widened by twice the pad;
    // counted per cell.
    mine.pairs.reserve(4 * (part(t + 1) - part(t)));
    for (size_t k = part(t); k < part(t + 1); ++k) {
      const int32_t i = static_cast<int32_t>(order[k] & 0xffffffffu);
      const Projected& p = proj[i];
      const int32_t cx0 = CellX(p.lo[0] - pad), cx1 = CellX(p.hi[0] + pad), cy0 = CellY(p.lo[1] - pad),
                    cy1 = CellY(p.hi[1] + pad);
      for (int32_t cy = cy0; cy <= cy1; ++cy) {
        int32_t a = cx0, b = cx1;
        if (cy0 != cy1 && cx0 != cx1) {
          double xa, xb;
          StripRange(p, y0_ + cy * ch - pad, y0_ + (cy + 1) * ch + pad, &xa, &xb);
          if (xa > xb) continue;  // the widened strip misses it: no ray of this row can hit it
          a = std::max(a, CellX(xa - 2 * pad));
          b = std::min(b, CellX(xb + 2 * pad));
        }
        for (int32_t cx = a; cx <= b; ++cx) {
          const int32_t c = cy * nx_ + cx;
          mine.pairs.push_back({c, i});
        }
      }
      if (mine.pairs.size() > maxPairs) {
        mine.over = true;
        break;
      }
    }
    if (!mine.over) {
      mine.fill.assign(cells, 0);
      for (const Pair& q : mine.pairs) ++mine.fill[static_cast<size_t>(q.cell)];
    }
    barrier.Wait();
    if (t == 0) {
      // Too many entries (the one-thread build's check after every triangle, on the total: the
      // count only grows); else where each cell's entries begin: part 0's pairs first, then part
      // 1's, ...
      size_t total = 0;
      for (const Part& q : parts) {
        ok = ok && !q.over;
        total += q.pairs.size();
      }
      ok = ok && total <= maxPairs;
      if (ok) {
        start_.resize(cells + 1);
        int32_t next = 0;
        for (size_t c = 0; c < cells; ++c) {
          start_[c] = next;
          for (const Part& q : parts) next += q.fill[c];
        }
        start_[cells] = next;
        if (total > entryCapacity_) {
          entries_.reset();  // the old block first: the new one may take its pages
          entries_.reset(new LightGridEntry[total]);
          entryCapacity_ = total;
        }
        entryCount_ = total;
      }
    }
    barrier.Wait();
    if (!ok) return;
    // 3. The part's entries (boxes widened by the pad); its pairs' triangles sorted by cell into an
    // array of its own (a counting sort: fill becomes each cell's end in it). No thread writes a
    // line another writes: scattering into the shared slots, the two threads' writes met in every
    // cell and took twice the time.
    for (size_t i = part(t); i < part(t + 1); ++i) {
      const Projected& p = proj[i];
      made[i] = {{FloatDown(p.lo[0] - pad), FloatDown(p.lo[1] - pad), -FloatUp(p.hi[0] + pad), -FloatUp(p.hi[1] + pad)},
                 p.far, static_cast<int32_t>(i)};
    }
    {
      int32_t* const fill = mine.fill.data();
      int32_t next = 0;
      for (size_t c = 0; c < cells; ++c) {
        const int32_t m = fill[c];
        fill[c] = next;
        next += m;
      }
      mine.sorted.resize(mine.pairs.size());
      int32_t* const sorted = mine.sorted.data();
      for (const Pair& q : mine.pairs) sorted[fill[static_cast<size_t>(q.cell)]++] = q.tri;
    }
    barrier.Wait();
    // 4. The entries of a run of cells (about a T-th of all entries), written in order: per cell each
    // part's run of triangles, part 0's first.
    LightGridEntry* const entries = entries_.get();
    const size_t total = entryCount_;
    auto firstCell = [&](int k) {
      const int32_t from = static_cast<int32_t>(total * static_cast<size_t>(k) / static_cast<size_t>(T));
      return k == 0 ? size_t{0} : static_cast<size_t>(std::lower_bound(start_.begin(), start_.end() - 1, from) - start_.begin());
    };
    const size_t c0 = firstCell(t), c1 = t + 1 == T ? cells : firstCell(t + 1);
    LightGridEntry* out = entries + start_[c0];
    for (size_t c = c0; c < c1; ++c)
      for (const Part& q : parts) {
        const int32_t* run = q.sorted.data();
        for (int32_t k = c == 0 ? 0 : q.fill[c - 1], end = q.fill[c]; k < end; ++k) *out++ = made[static_cast<size_t>(run[k])];
      }
  };

  if (T == 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(static_cast<size_t>(T - 1));
    for (int t = 1; t < T; ++t) pool.emplace_back(work, t);
    work(0);
    for (std::thread& th : pool) th.join();
  }
  if (!ok) {
    start_.clear();
    entryCount_ = 0;
    nx_ = ny_ = 1;
    return false;
  }
  reach_ = 2 * maxAbs;
  return true;
}

}  // namespace appel
