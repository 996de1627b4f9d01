// Tile order for ray batches given in picture order: packets of 4 x 4 neighbouring rays instead of 16 of one row.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "appel/raycast.h"

namespace appel {
namespace {

constexpr size_t kPacketRays = 16;    // a packet: 4 rays of each of 4 neighbouring rows (or 8 x 2)
constexpr double kRowJump = 4;        // a step this many times both neighbouring steps ends a row
constexpr size_t kMinRow = 8;         // shorter rows: not worth reordering
constexpr size_t kRowSpread = 2;      // row lengths may differ by this much (staggered rosters)
constexpr size_t kFirstScan = 1 << 18;  // rays scanned for the first rows

/// Steps from ray i to ray i+1, of the origins and of the directions (L1). Along a roster's row they
/// are small and even; at its end they jump back.
struct Steps {
  const double* o;
  const double* d;
  void At(size_t i, double* so, double* sd) const {
    const double* a = o + 3 * i;
    const double* u = d + 3 * i;
    *so = std::fabs(a[3] - a[0]) + std::fabs(a[4] - a[1]) + std::fabs(a[5] - a[2]);
    *sd = std::fabs(u[3] - u[0]) + std::fabs(u[4] - u[1]) + std::fabs(u[5] - u[2]);
  }
  /// Ray i is the last of a row: step i exceeds both neighbouring steps kRowJump times (in origins or
  /// in directions). Needs 1 <= i and i + 2 < n.
  bool RowEnd(size_t i) const {
    double a0, b0, a1, b1, a2, b2;
    At(i - 1, &a0, &b0);
    At(i, &a1, &b1);
    At(i + 1, &a2, &b2);
    return a1 > kRowJump * std::max(a0, a2) || b1 > kRowJump * std::max(b0, b2);
  }
};

}  // namespace

TilePlan PlanTiles(const double* o, const double* d, size_t n) {
  TilePlan plan;
  plan.n = n;
  if (n < 4 * kMinRow || n > static_cast<size_t>(std::numeric_limits<int32_t>::max())) return plan;
  const Steps steps{o, d};
  // The first three rows by a scan; their lengths say how long a row may be.
  std::vector<size_t> start{0};
  const size_t scanEnd = std::min(n - 2, kFirstScan);
  for (size_t i = 1; i < scanEnd && start.size() < 4; ++i)
    if (steps.RowEnd(i)) start.push_back(i + 1);
  if (start.size() < 4) return plan;
  size_t shortest = n, longest = 0;
  for (size_t r = 0; r + 1 < start.size(); ++r) {
    shortest = std::min(shortest, start[r + 1] - start[r]);
    longest = std::max(longest, start[r + 1] - start[r]);
  }
  if (shortest < kMinRow || longest - shortest > kRowSpread) return plan;
  // The tile's shape from the spacing of rays along a row and between rows (the same L1 measure):
  // square tiles for a square roster; 8 x 2 when rows lie 2-8 times farther apart than columns;
  // beyond that a row's 16 rays are the tighter beam and the order stays.
  const size_t c = shortest / 2;
  double so, sd;
  steps.At(start[1] + c, &so, &sd);
  const double along = so + sd;
  double across = 0;
  for (int k = 0; k < 3; ++k)
    across += std::fabs(o[3 * (start[2] + c) + k] - o[3 * (start[1] + c) + k]) +
              std::fabs(d[3 * (start[2] + c) + k] - d[3 * (start[1] + c) + k]);
  if (!(across <= 8 * along)) return plan;
  const size_t tileRows = across <= 2 * along ? 4 : 2, tileCols = kPacketRays / tileRows;
  const size_t lo = longest - kRowSpread, hi = shortest + kRowSpread;
  // Later rows: the end is looked for only where a row of such a length would end. Where none is
  // found the rows stop; the rest of the batch keeps its order (any order gives the same answers).
  size_t tail = n;
  for (;;) {
    const size_t last = start.back();
    if (n - last <= hi) break;  // the last row (it may be cut short)
    size_t next = 0;
    for (size_t len = lo; len <= hi && !next; ++len)
      if (last + len + 1 < n && steps.RowEnd(last + len - 1)) next = last + len;
    if (!next) { tail = last; break; }
    start.push_back(next);
  }
  if (tail == n) start.push_back(n);
  plan.start = std::move(start);
  plan.tileRows = tileRows;
  plan.tileCols = tileCols;
  return plan;
}

void WriteTileBands(const TilePlan& plan, size_t band0, size_t band1, int32_t* order) {
  // Bands of tileRows rows, tileCols columns at a time; rows shorter than the band's longest leave gaps
  // that the next tile fills (the packet test decides whether such a mixed packet is coherent). A band
  // holds all rays of its rows, so band b starts at its first row's start.
  const size_t rows = plan.Rows();
  const size_t* start = plan.start.data();
  for (size_t b = band0; b < band1; ++b) {
    const size_t r0 = b * plan.tileRows, r1 = std::min(rows, r0 + plan.tileRows);
    size_t k = start[r0];
    size_t width = 0;
    for (size_t r = r0; r < r1; ++r) width = std::max(width, start[r + 1] - start[r]);
    for (size_t c0 = 0; c0 < width; c0 += plan.tileCols)
      for (size_t r = r0; r < r1; ++r)
        for (size_t c = c0; c < c0 + plan.tileCols && start[r] + c < start[r + 1]; ++c)
          order[k++] = static_cast<int32_t>(start[r] + c);
    if (b + 1 == plan.Bands())  // the rays after the last row keep their order
      for (size_t i = start[rows]; i < plan.n; ++i) order[k++] = static_cast<int32_t>(i);
  }
}

std::vector<int32_t> TileOrder(const double* o, const double* d, size_t n) {
  const TilePlan plan = PlanTiles(o, d, n);
  std::vector<int32_t> order;
  if (!plan.Tiled()) return order;
  order.resize(n);
  WriteTileBands(plan, 0, plan.Bands(), order.data());
  return order;
}

}  // namespace appel
