// Light-space grid: the triangles projected along one shadow-ray direction into a 2D uniform grid, the candidate filter for shadow rays toward a distant light.
#pragma once
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "appel/raycast.h"

namespace appel {

/// One triangle in one cell: its padded projected box as floats rounded outward, stored as
/// (lo x, lo y, -hi x, -hi y) so that one 4-wide compare tests a point against it (BoxMisses), its
/// farthest depth toward the light rounded up, and its index in the triangle list.
struct LightGridEntry {
  float box[4];
  float far;
  int32_t tri;
};

/// The next float above (up) or below a finite float f.
inline float FloatStep(float f, bool up) {
  if (f == 0) return up ? std::numeric_limits<float>::denorm_min() : -std::numeric_limits<float>::denorm_min();
  uint32_t b;
  std::memcpy(&b, &f, sizeof b);
  b = (f > 0) == up ? b + 1 : b - 1;
  std::memcpy(&f, &b, sizeof f);
  return f;
}
/// x as a float no greater (FloatDown) / no less (FloatUp) than x, for finite x below FLT_MAX.
inline float FloatDown(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) > x ? FloatStep(f, false) : f;
}
inline float FloatUp(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) < x ? FloatStep(f, true) : f;
}

/// Triangles seen along one direction d (every shadow ray of a batch toward a distant light). A point
/// P projects with the watertight test's own axis order and shear (ShearedRay::Set for d):
/// x = P[kx] - sx P[kz], y = P[ky] - sy P[kz]; its depth toward the light is P[kz] (d[kz] > 0) or
/// -P[kz]. Each cell lists the triangles whose padded footprint may cover it, farthest depth first.
///
/// Conservative: a ray from O along d for which HitTriangle accepts a triangle finds it among the
/// entries of O's cell whose box holds O's projection and whose far depth exceeds O's depth. Why:
/// HitTriangle accepts only when O's sheared point (0, 0) lies in the closed triangle of its own
/// rounded sheared corners (exact signs of edge functions on them), whose coordinates differ from the
/// exact projections of P - O by at most ~15 u M (u = 2^-53, M the largest |coordinate| of the scene,
/// origins within 2M: Covers; |sx|, |sy| <= 1); our projections of a corner and of the origin differ
/// from exact by at most 3 u M and 6 u M. So O's projection lies within 24 u M of our projected
/// triangle; boxes, footprints and cell bounds are padded by 1e-12 M (over 100 times that, and far
/// more than the cells' own rounding) plus 1e-9 of the projected extent. The depth needs no pad:
/// HitTriangle's t > 0 needs a corner with sz (P[kz] - O[kz]) > 0, a sign that the subtraction and
/// the product keep exactly. Tests: test_lightgrid.cpp (with the pad at zero they fail).
class LightGrid {
 public:
  LightGrid();
  ~LightGrid();
  LightGrid(const LightGrid&) = delete;
  LightGrid& operator=(const LightGrid&) = delete;

  /// The grid for rays of direction ray.d (ray: ShearedRay::Set for it, the origin unused) over
  /// triangles tris[0..nt). maxAbs: the largest |coordinate| of the triangles. Returns false (the
  /// caller keeps the BVH) when the grid would be poor: a direction that is not finite or has no
  /// nonzero component, no triangles, or more than kMaxEntriesPerTriangle entries a triangle.
  /// threads: up to this many threads build it (one a kBuildTrianglesPerThread triangles), each over
  /// contiguous parts of the work; the grid is the same bytes for any count (test_lightgrid.cpp).
  bool Build(const ShearedRay& ray, const TriangleRecord* tris, size_t nt, double maxAbs,
             double cellsPerTriangle = kCellsPerTriangle, int threads = 1);

  /// Origin components within 2M (finite; the bound the padding assumes). Other rays take the BVH.
  bool Covers(const double* o) const {
    return std::fabs(o[0]) <= reach_ && std::fabs(o[1]) <= reach_ && std::fabs(o[2]) <= reach_;
  }
  int Kx() const { return kx_; }
  int Ky() const { return ky_; }
  int Kz() const { return kz_; }
  bool NegZ() const { return negZ_; }
  double Sx() const { return sx_; }
  double Sy() const { return sy_; }
  double Reach() const { return reach_; }
  double X0() const { return x0_; }
  double Y0() const { return y0_; }
  double InvX() const { return invX_; }
  double InvY() const { return invY_; }
  double ProjectX(const double* p) const { return p[kx_] - sx_ * p[kz_]; }
  double ProjectY(const double* p) const { return p[ky_] - sy_ * p[kz_]; }
  double Depth(const double* p) const { return negZ_ ? -p[kz_] : p[kz_]; }
  /// The cell of a projected point (clamped to the grid; monotone in x and y, so a point inside a box
  /// falls into one of the cells the box's corners fall into).
  int32_t Cell(double x, double y) const { return CellY(y) * nx_ + CellX(x); }
  const LightGridEntry* Begin(int32_t cell) const { return entries_.get() + start_[cell]; }
  const LightGridEntry* End(int32_t cell) const { return entries_.get() + start_[cell + 1]; }

  size_t EntryCount() const { return entryCount_; }
  /// Every cell's entries, cell after cell ([0, EntryCount())), and where each cell's begin
  /// (CellsX() * CellsY() + 1 of them; empty when Build returned false).
  const LightGridEntry* Entries() const { return entries_.get(); }
  const std::vector<int32_t>& Starts() const { return start_; }
  int32_t CellsX() const { return nx_; }
  int32_t CellsY() const { return ny_; }
  /// Bytes the grid holds (cells and entries).
  size_t Bytes() const { return entryCount_ * sizeof(LightGridEntry) + start_.size() * sizeof(int32_t); }
  /// Bytes kept for the next Build: the entries' and cells' capacity and the build's work arrays. A
  /// grid built again reuses them, so a batch after the first takes no fresh pages (on the bench
  /// scenes the build's ~5 MB of fresh pages were up to 1.8 ms of page faults a batch, more than the
  /// build's own work, and two threads faulting contend in the kernel).
  size_t HeldBytes() const;
  /// Gives every byte back; the grid is empty (as after a failed Build).
  void Release();

  static constexpr double kCellsPerTriangle = 1;  // tuned on the bench scenes (Round 6)
  static constexpr size_t kMaxEntriesPerTriangle = 24;
  static constexpr size_t kBuildTrianglesPerThread = 1024;  // fewer: fewer build threads

 private:
  int32_t CellX(double x) const { return Clamp((x - x0_) * invX_, nx_); }
  int32_t CellY(double y) const { return Clamp((y - y0_) * invY_, ny_); }
  static int32_t Clamp(double c, int32_t n) {
    c = c > 0 ? c : 0;  // NaN-free here: coordinates are finite
    c = c < n - 1 ? c : n - 1;
    return static_cast<int32_t>(c);
  }

  int kx_ = 0, ky_ = 1, kz_ = 2;
  bool negZ_ = false;
  double sx_ = 0, sy_ = 0;
  double reach_ = -1;  // Covers: |origin component| <= reach_ (negative: nothing covered)
  double x0_ = 0, y0_ = 0, invX_ = 0, invY_ = 0;
  int32_t nx_ = 1, ny_ = 1;
  std::vector<int32_t> start_;  // cell c's entries: [start_[c], start_[c + 1])
  std::unique_ptr<LightGridEntry[]> entries_;  // not zeroed first: every slot is written
  size_t entryCount_ = 0, entryCapacity_ = 0;
  struct Work;                   // the build's arrays, kept for the next build (lightgrid.cpp)
  std::unique_ptr<Work> work_;
};

}  // namespace appel
