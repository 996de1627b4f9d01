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
  /// through, widened by `pad`: slab by slab along its major axis, each cell visited once, so a long
  /// diagonal line visits a band of cells rather than its whole bounding box.
  template <typename F>
  void VisitSegment(double x0, double y0, double x1, double y1, double pad, F&& f) {
    if (items_.empty()) return;
    const bool byX = std::fabs(x1 - x0) * sx_ >= std::fabs(y1 - y0) * sy_;
    const double au = byX ? x0 : y0, bu = byX ? x1 : y1, av = byX ? y0 : x0, bv = byX ? y1 : x1;
    const double du = bu - au, dv = bv - av;
    const double u0 = std::min(au, bu) - pad, u1 = std::max(au, bu) + pad;
    const double origU = byX ? bounds_.x0 : bounds_.y0, scaleU = byX ? sx_ : sy_;
    const int nU = byX ? nx_ : ny_;
    if (u1 < origU || u0 > (byX ? bounds_.x1 : bounds_.y1)) return;
    const int c0 = CellOf((u0 - origU) * scaleU, nU), c1 = CellOf((u1 - origU) * scaleU, nU);
    for (int c = c0; c <= c1; ++c) {
      double s0 = 0, s1 = 1;
      if (du != 0) {
        const double lo = c == c0 ? u0 : origU + c / scaleU, hi = c == c1 ? u1 : origU + (c + 1) / scaleU;
        double r0 = (lo - au) / du, r1 = (hi - au) / du;
        if (r0 > r1) std::swap(r0, r1);
        s0 = std::max(0.0, r0); s1 = std::min(1.0, r1);
        if (s0 > s1) continue;
      }
      const double va = av + s0 * dv, vb = av + s1 * dv;
      const double vlo = std::min(va, vb) - pad, vhi = std::max(va, vb) + pad;
      int r0, r1;
      if (byX) {
        if (vhi < bounds_.y0 || vlo > bounds_.y1) continue;
        r0 = CellOf((vlo - bounds_.y0) * sy_, ny_); r1 = CellOf((vhi - bounds_.y0) * sy_, ny_);
      } else {
        if (vhi < bounds_.x0 || vlo > bounds_.x1) continue;
        r0 = CellOf((vlo - bounds_.x0) * sx_, nx_); r1 = CellOf((vhi - bounds_.x0) * sx_, nx_);
      }
      for (int r = r0; r <= r1; ++r) {
        const size_t cell = byX ? static_cast<size_t>(r) * nx_ + c : static_cast<size_t>(c) * nx_ + r;
        for (uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) {
          const uint32_t it = items_[k];
          if (stamp_[it] != epoch_) { stamp_[it] = epoch_; f(it); }
        }
      }
    }
  }

  int nx() const { return nx_; }
  int ny() const { return ny_; }

 private:
  template <typename F>
  void ForCells(const Box2& b, F&& f) const {
    const int i0 = CellOf((b.x0 - bounds_.x0) * sx_, nx_), i1 = CellOf((b.x1 - bounds_.x0) * sx_, nx_);
    const int j0 = CellOf((b.y0 - bounds_.y0) * sy_, ny_), j1 = CellOf((b.y1 - bounds_.y0) * sy_, ny_);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) f(static_cast<size_t>(j) * nx_ + i);
  }
  /// floor(v) clamped to [0, n - 1] (NaN to 0), without a floor call.
  static int CellOf(double v, int n) {
    if (!(v >= 0)) return 0;
    return v >= n ? n - 1 : static_cast<int>(v);
  }

  Box2 bounds_;
  int nx_ = 1, ny_ = 1;
  double sx_ = 1, sy_ = 1;
  std::vector<uint32_t> start_, items_, stamp_;
  uint32_t epoch_ = 0;
};

}  // namespace appel
