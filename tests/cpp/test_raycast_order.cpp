// TileOrder: batches in picture order become 4 x 4 (or 8 x 2) tiles; anything else keeps its order; always a permutation.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "appel/raycast.h"

namespace appel {
namespace {

/// Perspective eye rays through a cols x rows lattice (row spacing `across` times the column spacing),
/// in picture order; odd rows one ray longer and offset half a spacing when staggered.
void Roster(int cols, int rows, double across, bool staggered, std::vector<double>& o, std::vector<double>& d) {
  for (int r = 0; r < rows; ++r) {
    const int n = staggered && (r % 2) ? cols + 1 : cols;
    for (int c = 0; c < n; ++c) {
      const double x = (c - (staggered && (r % 2) ? 0.5 : 0.0)) * 0.01, y = r * 0.01 * across;
      o.insert(o.end(), {0.0, 0.0, 10.0});
      d.insert(d.end(), {x - 0.3, y - 0.2, -10.0});
    }
  }
}

bool IsPermutation(const std::vector<int32_t>& order, size_t n) {
  if (order.size() != n) return false;
  std::vector<int32_t> s = order;
  std::sort(s.begin(), s.end());
  for (size_t i = 0; i < n; ++i)
    if (s[i] != static_cast<int32_t>(i)) return false;
  return true;
}

TEST(RayTileOrder, SquareRosterBecomesFourByFourTiles) {
  std::vector<double> o, d;
  Roster(64, 40, 1.0, false, o, d);
  const std::vector<int32_t> order = TileOrder(o.data(), d.data(), o.size() / 3);
  ASSERT_TRUE(IsPermutation(order, o.size() / 3));
  for (int k = 0; k < 16; ++k) EXPECT_EQ(order[k], (k / 4) * 64 + k % 4) << k;           // first tile
  for (int k = 0; k < 16; ++k) EXPECT_EQ(order[16 + k], (k / 4) * 64 + 4 + k % 4) << k;  // its right neighbour
  EXPECT_EQ(order[64 * 4], 4 * 64);  // the next band of four rows
}

TEST(RayTileOrder, StaggeredRowsOfAlternatingLengthsAreTiled) {
  std::vector<double> o, d;
  Roster(63, 33, 0.866, true, o, d);
  const size_t n = o.size() / 3;
  const std::vector<int32_t> order = TileOrder(o.data(), d.data(), n);
  ASSERT_TRUE(IsPermutation(order, n));
  EXPECT_EQ(order[4], 63);  // the second row's first ray follows the first row's four
  EXPECT_EQ(order[8], 63 + 64);
}

TEST(RayTileOrder, RowsFarApartBecomeEightByTwoThenStayInOrder) {
  std::vector<double> o, d;
  Roster(64, 40, 4.0, false, o, d);
  const std::vector<int32_t> two = TileOrder(o.data(), d.data(), o.size() / 3);
  ASSERT_TRUE(IsPermutation(two, o.size() / 3));
  for (int k = 0; k < 16; ++k) EXPECT_EQ(two[k], (k / 8) * 64 + k % 8) << k;
  o.clear();
  d.clear();
  Roster(64, 40, 16.0, false, o, d);
  EXPECT_TRUE(TileOrder(o.data(), d.data(), o.size() / 3).empty());
}

TEST(RayTileOrder, ScatteredRaysAndUnevenRowsKeepTheirOrder) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<double> o, d;
  for (int i = 0; i < 5000; ++i) {
    o.insert(o.end(), {U(rng), U(rng), U(rng)});
    d.insert(d.end(), {U(rng), U(rng), U(rng)});
  }
  const std::vector<int32_t> scattered = TileOrder(o.data(), d.data(), o.size() / 3);
  EXPECT_TRUE(scattered.empty() || IsPermutation(scattered, o.size() / 3));
  // Rows of 20, 40, 60, ... rays (the compacted hits of a roster, say): not a roster.
  o.clear();
  d.clear();
  for (int r = 0; r < 12; ++r)
    for (int c = 0; c < 20 * (r + 1); ++c) {
      o.insert(o.end(), {0.0, 0.0, 10.0});
      d.insert(d.end(), {c * 0.01, r * 0.01, -10.0});
    }
  EXPECT_TRUE(TileOrder(o.data(), d.data(), o.size() / 3).empty());
}

TEST(RayTileOrder, RosterFollowedByScatteredRaysTilesTheRosterOnly) {
  std::vector<double> o, d;
  Roster(32, 16, 1.0, false, o, d);
  const size_t roster = o.size() / 3;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int i = 0; i < 300; ++i) {
    o.insert(o.end(), {U(rng), U(rng), U(rng)});
    d.insert(d.end(), {U(rng), U(rng), U(rng)});
  }
  const size_t n = o.size() / 3;
  const std::vector<int32_t> order = TileOrder(o.data(), d.data(), n);
  ASSERT_TRUE(IsPermutation(order, n));
  EXPECT_EQ(order[4], 32);
  EXPECT_EQ(order[n - 1], static_cast<int32_t>(n - 1));
  EXPECT_LT(*std::max_element(order.begin(), order.begin() + roster - 32), static_cast<int32_t>(roster));
}

TEST(RayTileOrder, BandsWrittenInPiecesGiveTheSameOrder) {
  // The batches write the order's bands on several threads: any split into runs of bands, in any
  // order, must give TileOrder's order (staggered rows, a cut last band, scattered rays after them).
  std::vector<double> o, d;
  Roster(63, 37, 0.866, true, o, d);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int i = 0; i < 50; ++i) {
    o.insert(o.end(), {U(rng), U(rng), U(rng)});
    d.insert(d.end(), {U(rng), U(rng), U(rng)});
  }
  const size_t n = o.size() / 3;
  const std::vector<int32_t> whole = TileOrder(o.data(), d.data(), n);
  ASSERT_TRUE(IsPermutation(whole, n));
  const TilePlan plan = PlanTiles(o.data(), d.data(), n);
  ASSERT_TRUE(plan.Tiled());
  ASSERT_EQ(plan.Bands(), 10u);  // 37 rows in bands of 4: the last band has one row
  for (size_t step : {1, 3, 4, 10}) {
    std::vector<int32_t> pieces(n, -1);
    std::vector<size_t> firsts;
    for (size_t b = 0; b < plan.Bands(); b += step) firsts.push_back(b);
    std::reverse(firsts.begin(), firsts.end());
    for (size_t b : firsts) WriteTileBands(plan, b, std::min(plan.Bands(), b + step), pieces.data());
    EXPECT_EQ(pieces, whole) << step;
  }
}

TEST(RayTileOrder, TooFewRaysOrRowsKeepTheirOrder) {
  std::vector<double> o, d;
  Roster(64, 3, 1.0, false, o, d);
  EXPECT_TRUE(TileOrder(o.data(), d.data(), o.size() / 3).empty());
  EXPECT_TRUE(TileOrder(o.data(), d.data(), 10).empty());
  EXPECT_TRUE(TileOrder(nullptr, nullptr, 0).empty());
}

}  // namespace
}  // namespace appel
