// Hiding triangles bucketed by the picture-plane cells they overlap, each entry with the depth range the triangle spans there.
//
// A query along a line reports only the triangles whose depth range, in a cell the line passes, comes
// near the line's own depth there: a large tilted face spans a wide depth range over the whole
// picture but a narrow one per cell, so two comparisons per entry skip it where it is far in front of
// or behind the line. A float filter only: a reported triangle still goes through the exact tests.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "appel/grid2d.h"
#include "appel/vecmath.h"

namespace appel {

class DepthGrid {
 public:
  struct Entry {
    uint32_t item;
    float zlo, zhi;  // rounded outward from the double range, margin included
  };

  /// Buckets the triangles `ids` (screen triangles `tri` over vertices `sv`; `plane` = n.x, n.y, n.z, w
  /// of each, n.z >= 0 for counter-clockwise ones) into cells of about `perCell` triangles, each
  /// entry widened in depth by `margin` and in the picture plane by `pad` (rounding).
  void Build(const std::vector<Point3>& sv, const std::vector<std::array<int32_t, 3>>& tri,
             const std::vector<int32_t>& ids, const std::vector<std::array<double, 5>>& plane, double margin,
             double pad, double perCell = 2.0) {
    const size_t n = ids.size();
    Box2 bounds;
    for (int32_t t : ids)
      for (int k = 0; k < 3; ++k) bounds.Add(sv[tri[t][k]].x, sv[tri[t][k]].y);
    stamp_.assign(n, 0);
    epoch_ = 0;
    entries_.clear();
    if (n == 0) { g_.Single(bounds); start_.assign(2, 0); return; }
    bounds.x0 -= pad; bounds.y0 -= pad; bounds.x1 += pad; bounds.y1 += pad;
    g_.Fit(bounds, n, perCell);
    // One geometric pass into (cell, entry) pairs, then a counting sort by cell.
    std::vector<std::pair<uint32_t, Entry>> raw;
    raw.reserve(12 * n);  // ~9 cells per triangle on the as1 models: no regrowth
    for (size_t k = 0; k < n; ++k)
      ForTriangleCells(sv, tri[ids[k]], plane[ids[k]], margin, pad, true, [&](size_t c, double zlo, double zhi) {
        raw.push_back({static_cast<uint32_t>(c), Entry{static_cast<uint32_t>(k), Down(zlo), Up(zhi)}});
      });
    start_.assign(g_.Cells() + 1, 0);
    for (const auto& r : raw) ++start_[r.first + 1];
    for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    entries_.resize(raw.size());
    std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
    for (const auto& r : raw) entries_[fill[r.first]++] = r.second;
    uint32_t most = 0;
    for (size_t c = 0; c + 1 < start_.size(); ++c) most = std::max(most, start_[c + 1] - start_[c]);
    pass_.resize(most);
    // Each cell's entries stay in item order (a cell holds ~10; sorting them by depth to stop a scan
    // early cost more than the scan it saved: the windows of steep triangles overlap).
  }

  /// Starts a query: items reported after this are reported once until the next Begin().
  void Begin() {
    if (++epoch_ == 0) { std::fill(stamp_.begin(), stamp_.end(), 0); epoch_ = 1; }
  }

  /// Calls f(item) once (since Begin) for every triangle whose depth range, in a cell the segment
  /// a-b passes (widened by `pad`), meets [line depth there + zBelow, line depth there + zAbove].
  /// The cells are visited once each, slab by slab along the segment's major axis.
  template <typename F>
  void VisitSegment(const Point3& a, const Point3& b, double pad, double zBelow, double zAbove, F&& f) {
    if (entries_.empty()) return;
    const double dz = b.z - a.z;
    g_.ForSegmentCells(a.x, a.y, b.x, b.y, pad, [&](size_t cell, double s0, double s1) {
      const double za = a.z + s0 * dz, zb = a.z + s1 * dz;
      const double zl = std::min(za, zb) + zBelow, zh = std::max(za, zb) + zAbove;
      const Entry* e0 = entries_.data() + start_[cell];
      const Entry* e1 = entries_.data() + start_[cell + 1];
      // The window test without a branch (a fifth to a half of the entries pass, in no order a
      // predictor learns): the items that pass, in entry order, first; then the stamp and the callback.
      uint32_t* const pass = pass_.data();
      size_t np = 0;
      for (const Entry* ep = e0; ep < e1; ++ep) {
        pass[np] = ep->item;
        np += static_cast<size_t>(!(ep->zlo > zh) & !(ep->zhi < zl));
      }
      for (size_t i = 0; i < np; ++i) {
        const uint32_t item = pass[i];
        if (stamp_[item] != epoch_) { stamp_[item] = epoch_; f(item); }
      }
    });
  }

  /// Every triangle listed in the cell of (x, y) whose depth range there reaches zmin (a ray count: only
  /// triangles that may be in front of a point at depth zmin), in the cell's order, written to out (room
  /// for MaxPerCell()) without a branch on the depth test (a ray count's triangles pass it in no order a
  /// predictor learns); returns how many.
  size_t CollectPoint(double x, double y, double zmin, uint32_t* out) const {
    const Box2& bb = g_.bounds;
    if (entries_.empty() || x < bb.x0 || x > bb.x1 || y < bb.y0 || y > bb.y1) return 0;
    const size_t c = g_.Cell(g_.Col(x), g_.Row(y));
    size_t n = 0;
    for (uint32_t k = start_[c]; k < start_[c + 1]; ++k) {
      out[n] = entries_[k].item;
      n += static_cast<size_t>(entries_[k].zhi >= zmin);
    }
    return n;
  }

  /// The most entries one cell holds.
  size_t MaxPerCell() const { return pass_.size(); }

 private:
  // Outward rounding to float without a comparison: v moved away by |v| 2^-23 + 2^-126 in double,
  // then rounded to the nearest float. Rounding to nearest moves by at most half a float step (at
  // most |x| 2^-24, or 2^-150 below the normal floats), the two double roundings by ~2^-53 of that,
  // so the float stays on the far side of v. For finite v within the float range (screen depths:
  // the view rejects non-finite vertices). No branch and no select: which way the nearest float lies
  // is random (a ?: between two candidates compiled to a mispredicted branch; picking them by their
  // bit patterns was miscompiled by gcc 12.2's SLP vectorizer where Build inlines Down and Up side
  // by side, docs/performance.md QI rounds 5 and 6).
  static double Away(double v) { return std::fabs(v) * 0x1p-23 + 0x1p-126; }
  static float Down(double v) { return static_cast<float>(v - Away(v)); }
  static float Up(double v) { return static_cast<float>(v + Away(v)); }
  /// put(cell, zlo, zhi) for every cell the triangle may overlap (conservative: row by row, the
  /// triangle's x-range within the row's band, widened by pad), with its depth range over that
  /// part: the plane at the corners of the part when the plane is not steep, always within the
  /// range of its vertices' depths; widened by margin. withDepth false: zlo = zhi = 0.
  template <typename F>
  void ForTriangleCells(const std::vector<Point3>& sv, const std::array<int32_t, 3>& t, const std::array<double, 5>& pl,
                        double margin, double pad, bool withDepth, F&& put) const {
    const Point3* p[3] = {&sv[t[0]], &sv[t[1]], &sv[t[2]]};
    double by0 = p[0]->y, by1 = p[0]->y, zt0 = p[0]->z, zt1 = p[0]->z, bx0 = p[0]->x, bx1 = p[0]->x;
    for (int k = 1; k < 3; ++k) {
      by0 = std::min(by0, p[k]->y); by1 = std::max(by1, p[k]->y);
      bx0 = std::min(bx0, p[k]->x); bx1 = std::max(bx1, p[k]->x);
      zt0 = std::min(zt0, p[k]->z); zt1 = std::max(zt1, p[k]->z);
    }
    // The plane as z = al x + be y + ga (when not steep: its rounding stays far below the margin).
    const bool usePlane = withDepth && pl[2] > 0 && std::fabs(pl[0]) + std::fabs(pl[1]) <= 1e5 * pl[2];
    const double al = usePlane ? -pl[0] / pl[2] : 0, be = usePlane ? -pl[1] / pl[2] : 0, ga = usePlane ? pl[3] / pl[2] : 0;
    // Each edge as x(y) = x0 + (clamp(y) - y0) * slope over its y-range (horizontal edges: their x-range).
    double ey0[3], ey1[3], ex0[3], ey0u[3], slope[3], hx0[3], hx1[3];
    bool horiz[3];
    for (int k = 0; k < 3; ++k) {
      const Point3 &u = *p[k], &v = *p[(k + 1) % 3];
      ey0[k] = std::min(u.y, v.y); ey1[k] = std::max(u.y, v.y);
      horiz[k] = u.y == v.y;
      ex0[k] = u.x; ey0u[k] = u.y;
      slope[k] = horiz[k] ? 0 : (v.x - u.x) / (v.y - u.y);
      hx0[k] = std::min(u.x, v.x); hx1[k] = std::max(u.x, v.x);
    }
    const int j0 = g_.Row(by0 - pad), j1 = g_.Row(by1 + pad);
    for (int j = j0; j <= j1; ++j) {
      const double ylo = std::max(by0, g_.bounds.y0 + j * g_.wy) - pad, yhi = std::min(by1, g_.bounds.y0 + (j + 1) * g_.wy) + pad;
      double xlo = bx0, xhi = bx1;
      if (j0 != j1) {
        // The triangle's x-range within the band [ylo, yhi]: over each edge's part inside the band.
        xlo = 1e300; xhi = -1e300;
        for (int k = 0; k < 3; ++k) {
          if (ey1[k] < ylo || ey0[k] > yhi) continue;
          if (horiz[k]) { xlo = std::min(xlo, hx0[k]); xhi = std::max(xhi, hx1[k]); continue; }
          const double ya = std::min(ey1[k], std::max(ey0[k], ylo)), yb = std::min(ey1[k], std::max(ey0[k], yhi));
          const double xa = ex0[k] + (ya - ey0u[k]) * slope[k], xb = ex0[k] + (yb - ey0u[k]) * slope[k];
          xlo = std::min(xlo, std::min(xa, xb)); xhi = std::max(xhi, std::max(xa, xb));
        }
        if (xlo > xhi) continue;
        // Rounding of the interpolation: never narrower than the exact range by more than the pad.
        xlo = std::max(xlo, bx0); xhi = std::min(xhi, bx1);
      }
      xlo -= pad; xhi += pad;
      const int i0 = g_.Col(xlo), i1 = g_.Col(xhi);
      for (int i = i0; i <= i1; ++i) {
        double zlo = 0, zhi = 0;
        if (withDepth) {
          zlo = zt0; zhi = zt1;
          if (usePlane) {
            const double cx0 = std::max(xlo, g_.bounds.x0 + i * g_.wx), cx1 = std::min(xhi, g_.bounds.x0 + (i + 1) * g_.wx);
            const double ax0 = al * cx0, ax1 = al * cx1, by0v = be * ylo, by1v = be * yhi;
            zlo = std::max(zlo, ga + std::min(ax0, ax1) + std::min(by0v, by1v));
            zhi = std::min(zhi, ga + std::max(ax0, ax1) + std::max(by0v, by1v));
          }
          zlo -= margin; zhi += margin;
        }
        put(g_.Cell(i, j), zlo, zhi);
      }
    }
  }

  GridFrame g_;
  std::vector<uint32_t> start_, stamp_;
  std::vector<Entry> entries_;
  std::vector<uint32_t> pass_;  // VisitSegment's items passing a cell's depth window (the largest cell's size)
  uint32_t epoch_ = 0;
};

}  // namespace appel
