// Light-space grid: building the cells of triangles projected along one shadow-ray direction.
#include "appel/lightgrid.h"

#include <algorithm>
#include <cmath>
#include <limits>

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

}  // namespace

bool LightGrid::Build(const ShearedRay& ray, const TriangleRecord* tris, size_t nt, double maxAbs,
                      double cellsPerTriangle) {
  entries_.clear();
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

  // Project every triangle: corners, box, far depth; the grid's extent.
  std::vector<Projected> proj(nt);
  double lo[2] = {kInf, kInf}, hi[2] = {-kInf, -kInf};
  for (size_t i = 0; i < nt; ++i) {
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
      lo[a] = std::min(lo[a], p.lo[a]);
      hi[a] = std::max(hi[a], p.hi[a]);
    }
  }
  const double extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
  const double pad = 1e-12 * maxAbs + 1e-9 * extent + 1e-300;
  for (Projected& p : proj)
    for (int a = 0; a < 2; ++a) {
      p.lo[a] -= pad;
      p.hi[a] += pad;
    }
  x0_ = lo[0] - pad;
  y0_ = lo[1] - pad;
  const double w = hi[0] + pad - x0_, h = hi[1] + pad - y0_;
  if (!(w > 0 && h > 0 && std::isfinite(w) && std::isfinite(h))) return false;

  // Square cells, about cellsPerTriangle a triangle.
  const double cell = std::sqrt(w * h / (cellsPerTriangle * static_cast<double>(nt)));
  nx_ = static_cast<int32_t>(std::clamp(std::ceil(w / cell), 1.0, static_cast<double>(kMaxCellsPerAxis)));
  ny_ = static_cast<int32_t>(std::clamp(std::ceil(h / cell), 1.0, static_cast<double>(kMaxCellsPerAxis)));
  invX_ = nx_ / w;
  invY_ = ny_ / h;
  const double ch = h / ny_;

  // Triangles farthest toward the light first (far as ordered bits, then the index), so every cell
  // lists them in that order and a ray stops at the first entry no farther than its origin.
  std::vector<uint64_t> order(nt);
  for (size_t i = 0; i < nt; ++i) {
    uint32_t b;
    std::memcpy(&b, &proj[i].far, sizeof b);
    const uint32_t key = (b & 0x80000000u) ? ~b : (b | 0x80000000u);  // increasing with far
    order[i] = (static_cast<uint64_t>(~key) << 32) | static_cast<uint32_t>(i);
  }
  std::sort(order.begin(), order.end());

  // (cell, triangle) pairs: per row of cells, the cells the triangle's part in the row (its strip
  // widened by the pad) reaches, widened by twice the pad; then grouped by cell, keeping the order.
  struct Pair { int32_t cell, tri; };
  std::vector<Pair> pairs;
  pairs.reserve(4 * nt);
  const size_t maxPairs = kMaxEntriesPerTriangle * nt;
  for (const uint64_t key : order) {
    const int32_t i = static_cast<int32_t>(key & 0xffffffffu);
    const Projected& p = proj[i];
    const int32_t cx0 = CellX(p.lo[0]), cx1 = CellX(p.hi[0]), cy0 = CellY(p.lo[1]), cy1 = CellY(p.hi[1]);
    for (int32_t cy = cy0; cy <= cy1; ++cy) {
      int32_t a = cx0, b = cx1;
      if (cy0 != cy1 && cx0 != cx1) {
        double xa, xb;
        StripRange(p, y0_ + cy * ch - pad, y0_ + (cy + 1) * ch + pad, &xa, &xb);
        if (xa > xb) continue;  // the widened strip misses it: no ray of this row can hit it
        a = std::max(a, CellX(xa - 2 * pad));
        b = std::min(b, CellX(xb + 2 * pad));
      }
      for (int32_t cx = a; cx <= b; ++cx) pairs.push_back({cy * nx_ + cx, i});
    }
    if (pairs.size() > maxPairs) {
      nx_ = ny_ = 1;
      return false;
    }
  }
  const size_t cells = static_cast<size_t>(nx_) * static_cast<size_t>(ny_);
  start_.assign(cells + 1, 0);
  for (const Pair& q : pairs) ++start_[q.cell + 1];
  for (size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
  std::vector<int32_t> fill(start_.begin(), start_.end() - 1);
  entries_.resize(pairs.size());
  std::vector<LightGridEntry> made(nt);
  for (size_t i = 0; i < nt; ++i) {
    const Projected& p = proj[i];
    made[i] = {{FloatDown(p.lo[0]), FloatDown(p.lo[1]), -FloatUp(p.hi[0]), -FloatUp(p.hi[1])}, p.far,
               static_cast<int32_t>(i)};
  }
  for (const Pair& q : pairs) entries_[fill[q.cell]++] = made[q.tri];
  reach_ = 2 * maxAbs;
  return true;
}

}  // namespace appel
