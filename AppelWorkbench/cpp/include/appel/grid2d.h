// A uniform 2D grid over item bounding boxes in the picture plane (Appel's contour search made near-linear).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "appel/buckets.h"

namespace appel {

struct Box2 {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  void Add(double x, double y) {
    x0 = std::min(x0, x); y0 = std::min(y0, y); x1 = std::max(x1, x); y1 = std::max(y1, y);
  }
  bool Overlaps(const Box2& o) const { return x0 <= o.x1 && o.x0 <= x1 && y0 <= o.y1 && o.y0 <= y1; }
};

/// Buckets items (by conservative bounding box) into cells; a query visits the cells a box touches.
/// Items listed in several cells are reported once per query thanks to a stamp per item.
class Grid2D {
 public:
  /// Builds the grid over `boxes`, aiming at about `perCell` items per cell.
  void Build(const std::vector<Box2>& boxes, double perCell = 2.0) {
    bounds_ = Box2();
    for (const Box2& b : boxes) if (b.x0 <= b.x1) { bounds_.Add(b.x0, b.y0); bounds_.Add(b.x1, b.y1); }
    const size_t n = boxes.size();
    if (n == 0 || bounds_.x0 > bounds_.x1) { nx_ = ny_ = 1; start_.assign(2, 0); items_.clear(); stamp_.assign(n, 0); return; }
    const double w = std::max(bounds_.x1 - bounds_.x0, 1e-300), h = std::max(bounds_.y1 - bounds_.y0, 1e-300);
    const double cells = std::max(1.0, std::min(4.0e6, n / perCell));
    double cs = std::sqrt(w * h / cells);
    if (!(cs > 0)) cs = std::max(w, h);
    nx_ = std::max(1, std::min(4096, static_cast<int>(std::ceil(w / cs))));
    ny_ = std::max(1, std::min(4096, static_cast<int>(std::ceil(h / cs))));
    sx_ = nx_ / w; sy_ = ny_ / h;
    FillBuckets(n, static_cast<size_t>(nx_) * ny_, [&](size_t i, auto&& put) { ForCells(boxes[i], put); }, start_, items_);
    stamp_.assign(n, 0);
    epoch_ = 0;
  }

  /// Calls f(item) once for every item whose cell range overlaps `q`.
  template <typename F>
  void Query(const Box2& q, F&& f) {
    if (items_.empty() || !q.Overlaps(bounds_)) return;
    if (++epoch_ == 0) { std::fill(stamp_.begin(), stamp_.end(), 0); epoch_ = 1; }
    ForCells(q, [&](size_t c) {
      for (uint32_t k = start_[c]; k < start_[c + 1]; ++k) {
        const uint32_t it = items_[k];
        if (stamp_[it] != epoch_) { stamp_[it] = epoch_; f(it); }
      }
    });
  }

  /// Starts a multi-box query: VisitSegment reports each item once until the next Begin().
  void Begin() {
    if (++epoch_ == 0) { std::fill(stamp_.begin(), stamp_.end(), 0); epoch_ = 1; }
  }
  /// Calls f(item) once (since Begin) for every item in the cells the segment (x0,y0)-(x1,y1) passes
  /// through, widened by `pad`: the segment is cut into cell-sized pieces, so a long diagonal line
  /// visits a band of cells rather than its whole bounding box.
  template <typename F>
  void VisitSegment(double x0, double y0, double x1, double y1, double pad, F&& f) {
    if (items_.empty()) return;
    const double len = std::max(std::fabs(x1 - x0) * sx_, std::fabs(y1 - y0) * sy_);
    const int n = std::max(1, std::min(1 << 16, static_cast<int>(std::ceil(len))));
    for (int i = 0; i < n; ++i) {
      const double s0 = static_cast<double>(i) / n, s1 = static_cast<double>(i + 1) / n;
      Box2 q;
      q.Add(x0 + (x1 - x0) * s0, y0 + (y1 - y0) * s0);
      q.Add(x0 + (x1 - x0) * s1, y0 + (y1 - y0) * s1);
      q.x0 -= pad; q.y0 -= pad; q.x1 += pad; q.y1 += pad;
      if (!q.Overlaps(bounds_)) continue;
      ForCells(q, [&](size_t c) {
        for (uint32_t k = start_[c]; k < start_[c + 1]; ++k) {
          const uint32_t it = items_[k];
          if (stamp_[it] != epoch_) { stamp_[it] = epoch_; f(it); }
        }
      });
    }
  }

  int nx() const { return nx_; }
  int ny() const { return ny_; }

 private:
  template <typename F>
  void ForCells(const Box2& b, F&& f) const {
    const int i0 = Clamp(static_cast<int>(std::floor((b.x0 - bounds_.x0) * sx_)) - 0, nx_);
    const int i1 = Clamp(static_cast<int>(std::floor((b.x1 - bounds_.x0) * sx_)) + 0, nx_);
    const int j0 = Clamp(static_cast<int>(std::floor((b.y0 - bounds_.y0) * sy_)) - 0, ny_);
    const int j1 = Clamp(static_cast<int>(std::floor((b.y1 - bounds_.y0) * sy_)) + 0, ny_);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) f(static_cast<size_t>(j) * nx_ + i);
  }
  static int Clamp(int v, int n) { return v < 0 ? 0 : (v >= n ? n - 1 : v); }

  Box2 bounds_;
  int nx_ = 1, ny_ = 1;
  double sx_ = 1, sy_ = 1;
  std::vector<uint32_t> start_, items_, stamp_;
  uint32_t epoch_ = 0;
};

}  // namespace appel
