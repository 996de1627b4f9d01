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
  /// All four comparisons evaluated (no short-circuit branches: callers test candidates in no order a
  /// branch predictor learns).
  bool Overlaps(const Box2& o) const { return (x0 <= o.x1) & (o.x0 <= x1) & (y0 <= o.y1) & (o.y0 <= y1); }
};

/// The cell layout the picture-plane grids share (Grid2D, DepthGrid): square cells over a box, and the
/// cells a box or a segment covers.
struct GridFrame {
  Box2 bounds;
  int nx = 1, ny = 1;
  double sx = 1, sy = 1;  // cells per unit along x and y
  double wx = 1, wy = 1;  // cell width and height (1 / sx, 1 / sy): cell bounds by multiplication

  /// Cells over `b` (non-empty) for about n / perCell cells, at most 4096 a side.
  void Fit(const Box2& b, size_t n, double perCell) {
    bounds = b;
    const double w = std::max(b.x1 - b.x0, 1e-300), h = std::max(b.y1 - b.y0, 1e-300);
    const double cells = std::max(1.0, std::min(4.0e6, n / perCell));
    double cs = std::sqrt(w * h / cells);
    if (!(cs > 0)) cs = std::max(w, h);
    nx = std::max(1, std::min(4096, static_cast<int>(std::ceil(w / cs))));
    ny = std::max(1, std::min(4096, static_cast<int>(std::ceil(h / cs))));
    sx = nx / w; sy = ny / h;
    wx = 1 / sx; wy = 1 / sy;
  }
  /// One cell over `b` (an empty grid).
  void Single(const Box2& b) { bounds = b; nx = ny = 1; sx = sy = 1; wx = wy = 1; }
  size_t Cells() const { return static_cast<size_t>(nx) * ny; }
  size_t Cell(int col, int row) const { return static_cast<size_t>(row) * nx + col; }
  int Col(double x) const { return CellOf((x - bounds.x0) * sx, nx); }
  int Row(double y) const { return CellOf((y - bounds.y0) * sy, ny); }

  /// f(cell) for every cell the box b overlaps (clamped to the grid).
  template <typename F>
  void ForCells(const Box2& b, F&& f) const {
    const int i0 = Col(b.x0), i1 = Col(b.x1), j0 = Row(b.y0), j1 = Row(b.y1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) f(Cell(i, j));
  }

  /// f(cell, s0, s1) for every cell the segment (ax,ay)-(bx,by), widened by `pad`, passes through, with
  /// [s0, s1] the part of the segment in that cell's slab: slab by slab along its major axis, each
  /// cell once, so a long diagonal line visits a band of cells rather than its whole bounding box.
  template <typename F>
  void ForSegmentCells(double ax, double ay, double bx, double by, double pad, F&& f) const {
    const bool byX = std::fabs(bx - ax) * sx >= std::fabs(by - ay) * sy;
    // u: the major axis, v: the minor one.
    const double au = byX ? ax : ay, bu = byX ? bx : by, av = byX ? ay : ax, bv = byX ? by : bx;
    const double du = bu - au, dv = bv - av;
    const double u0 = std::min(au, bu) - pad, u1 = std::max(au, bu) + pad;
    const double origU = byX ? bounds.x0 : bounds.y0, scaleU = byX ? sx : sy, widthU = byX ? wx : wy;
    const double invDu = du != 0 ? 1 / du : 0;  // the slab ends' parameters by multiplication (a filter: the pad covers its rounding)
    const int nU = byX ? nx : ny;
    if (u1 < origU || u0 > (byX ? bounds.x1 : bounds.y1)) return;
    const int c0 = CellOf((u0 - origU) * scaleU, nU), c1 = CellOf((u1 - origU) * scaleU, nU);
    for (int c = c0; c <= c1; ++c) {
      // The part of the segment inside this slab (the first and last slabs reach to the ends).
      double s0 = 0, s1 = 1;
      if (du != 0) {
        const double lo = c == c0 ? u0 : origU + c * widthU, hi = c == c1 ? u1 : origU + (c + 1) * widthU;
        double r0 = (lo - au) * invDu, r1 = (hi - au) * invDu;
        if (r0 > r1) std::swap(r0, r1);
        s0 = std::max(0.0, r0); s1 = std::min(1.0, r1);
        if (s0 > s1) continue;
      }
      const double va = av + s0 * dv, vb = av + s1 * dv;
      const double vlo = std::min(va, vb) - pad, vhi = std::max(va, vb) + pad;
      if (byX ? (vhi < bounds.y0 || vlo > bounds.y1) : (vhi < bounds.x0 || vlo > bounds.x1)) continue;
      const int r0 = byX ? Row(vlo) : Col(vlo), r1 = byX ? Row(vhi) : Col(vhi);
      for (int r = r0; r <= r1; ++r) f(byX ? Cell(c, r) : Cell(r, c), s0, s1);
    }
  }

  /// floor(v) clamped to [0, n - 1] (NaN to 0), without a floor call.
  static int CellOf(double v, int n) {
    if (!(v >= 0)) return 0;
    return v >= n ? n - 1 : static_cast<int>(v);
  }
};

/// Buckets items (by conservative bounding box) into cells; a query visits the cells a box touches.
/// Items listed in several cells are reported once per query thanks to a stamp per item.
class Grid2D {
 public:
  /// Builds the grid over `boxes`, aiming at about `perCell` items per cell.
  void Build(const std::vector<Box2>& boxes, double perCell = 2.0) {
    Box2 bounds;
    for (const Box2& b : boxes) if (b.x0 <= b.x1) { bounds.Add(b.x0, b.y0); bounds.Add(b.x1, b.y1); }
    const size_t n = boxes.size();
    if (n == 0 || bounds.x0 > bounds.x1) { g_.Single(bounds); start_.assign(2, 0); items_.clear(); stamp_.assign(n, 0); return; }
    g_.Fit(bounds, n, perCell);
    FillBuckets(n, g_.Cells(), [&](size_t i, auto&& put) { g_.ForCells(boxes[i], put); }, start_, items_);
    stamp_.assign(n, 0);
    epoch_ = 0;
  }

  /// Calls f(item) once for every item whose cell range overlaps `q`.
  template <typename F>
  void Query(const Box2& q, F&& f) {
    if (items_.empty() || !q.Overlaps(g_.bounds)) return;
    Begin();
    g_.ForCells(q, [&](size_t c) { Report(c, f); });
  }

  /// Starts a multi-box query: VisitSegment reports each item once until the next Begin().
  void Begin() {
    if (++epoch_ == 0) { std::fill(stamp_.begin(), stamp_.end(), 0); epoch_ = 1; }
  }
  /// Calls f(item) once (since Begin) for every item in the cells the segment (x0,y0)-(x1,y1) passes
  /// through, widened by `pad` (GridFrame::ForSegmentCells).
  template <typename F>
  void VisitSegment(double x0, double y0, double x1, double y1, double pad, F&& f) {
    if (items_.empty()) return;
    g_.ForSegmentCells(x0, y0, x1, y1, pad, [&](size_t c, double, double) { Report(c, f); });
  }

  int nx() const { return g_.nx; }
  int ny() const { return g_.ny; }

 private:
  /// f(item) for the items of cell c not yet reported since Begin().
  template <typename F>
  void Report(size_t c, F& f) {
    for (uint32_t k = start_[c]; k < start_[c + 1]; ++k) {
      const uint32_t it = items_[k];
      if (stamp_[it] != epoch_) { stamp_[it] = epoch_; f(it); }
    }
  }

  GridFrame g_;
  std::vector<uint32_t> start_, items_, stamp_;
  uint32_t epoch_ = 0;
};

}  // namespace appel
