// A uniform 3D grid over item bounding boxes in screen space: which surfaces come near a line in depth.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "appel/buckets.h"

namespace appel {

struct Box3 {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  void Add(double x, double y, double z) {
    const double p[3] = {x, y, z};
    for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], p[k]); hi[k] = std::max(hi[k], p[k]); }
  }
  void Inflate(double d) { for (int k = 0; k < 3; ++k) { lo[k] -= d; hi[k] += d; } }
  bool Overlaps(const Box3& o) const {
    for (int k = 0; k < 3; ++k) if (lo[k] > o.hi[k] || o.lo[k] > hi[k]) return false;
    return true;
  }
};

/// Buckets items (by bounding box) into cubic-ish cells; a query visits the cells a box touches and
/// reports each item once (a stamp per item).
class Grid3D {
 public:
  void Build(const std::vector<Box3>& boxes, double perCell = 2.0) {
    bounds_ = Box3();
    for (const Box3& b : boxes)
      if (b.lo[0] <= b.hi[0]) { bounds_.Add(b.lo[0], b.lo[1], b.lo[2]); bounds_.Add(b.hi[0], b.hi[1], b.hi[2]); }
    const size_t n = boxes.size();
    stamp_.assign(n, 0);
    epoch_ = 0;
    if (n == 0 || bounds_.lo[0] > bounds_.hi[0]) { nc_[0] = nc_[1] = nc_[2] = 1; start_.assign(2, 0); items_.clear(); return; }
    double ext[3], vol = 1;
    for (int k = 0; k < 3; ++k) { ext[k] = std::max(bounds_.hi[k] - bounds_.lo[k], 1e-300); }
    const double big = std::max(ext[0], std::max(ext[1], ext[2]));
    for (int k = 0; k < 3; ++k) { ext[k] = std::max(ext[k], 1e-6 * big); vol *= ext[k]; }
    const double cells = std::max(1.0, std::min(8.0e6, n / perCell));
    const double cs = std::cbrt(vol / cells);
    size_t total = 1;
    for (int k = 0; k < 3; ++k) {
      nc_[k] = std::max(1, std::min(512, static_cast<int>(std::ceil(ext[k] / cs))));
      scale_[k] = nc_[k] / ext[k];
      total *= nc_[k];
    }
    FillBuckets(n, total, [&](size_t i, auto&& put) { ForCells(boxes[i], put); }, start_, items_);
  }

  /// Side of a cell (the smallest), to cut long query segments into cell-sized boxes.
  double CellSize() const { return 1.0 / std::max(scale_[0], std::max(scale_[1], scale_[2])); }

  /// Starts a query: items reported by Visit() after this are reported once until the next Begin().
  void Begin() {
    if (++epoch_ == 0) { std::fill(stamp_.begin(), stamp_.end(), 0); epoch_ = 1; }
  }
  /// Calls f(item) for every item not yet reported since Begin() in the cells `q` touches.
  template <typename F>
  void Visit(const Box3& q, F&& f) {
    if (items_.empty() || !q.Overlaps(bounds_)) return;
    ForCells(q, [&](size_t c) {
      for (uint32_t k = start_[c]; k < start_[c + 1]; ++k) {
        const uint32_t it = items_[k];
        if (stamp_[it] != epoch_) { stamp_[it] = epoch_; f(it); }
      }
    });
  }

 private:
  template <typename F>
  void ForCells(const Box3& b, F&& f) const {
    int i0[3], i1[3];
    for (int k = 0; k < 3; ++k) {
      i0[k] = Clamp(static_cast<int>(std::floor((b.lo[k] - bounds_.lo[k]) * scale_[k])), nc_[k]);
      i1[k] = Clamp(static_cast<int>(std::floor((b.hi[k] - bounds_.lo[k]) * scale_[k])), nc_[k]);
    }
    for (int z = i0[2]; z <= i1[2]; ++z)
      for (int y = i0[1]; y <= i1[1]; ++y)
        for (int x = i0[0]; x <= i1[0]; ++x) f((static_cast<size_t>(z) * nc_[1] + y) * nc_[0] + x);
  }
  static int Clamp(int v, int n) { return v < 0 ? 0 : (v >= n ? n - 1 : v); }

  Box3 bounds_;
  int nc_[3] = {1, 1, 1};
  double scale_[3] = {1, 1, 1};
  std::vector<uint32_t> start_, items_, stamp_;
  uint32_t epoch_ = 0;
};

}  // namespace appel
