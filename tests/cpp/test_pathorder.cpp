// Pen-path order: every stroke exactly once, the greedy step always takes the nearest end, and the
// 2-opt/Or-opt pass never lengthens the pen-up travel.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "appel/pathorder.h"

namespace {

std::vector<double> RandomStrokes(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(0.0, 100.0), len(-1.0, 1.0);
  std::vector<double> ends;
  for (int i = 0; i < n; ++i) {
    const double x = pos(rng), y = pos(rng);
    ends.insert(ends.end(), {x, y, x + len(rng), y + len(rng)});
  }
  return ends;
}

}  // namespace

TEST(PathOrder, EveryStrokeOnceInGreedyAndImprovedOrders) {
  const auto ends = RandomStrokes(3000, 7);
  for (int passes : {0, 2}) {
    const auto p = appel::OrderStrokes(ends.data(), 3000, 0, 0, passes, 5000);
    std::vector<int32_t> seen(p.order);
    std::sort(seen.begin(), seen.end());
    for (int i = 0; i < 3000; ++i) ASSERT_EQ(seen[i], i);
  }
}

TEST(PathOrder, GreedyTakesTheNearestFreeEndEachTime) {
  const int n = 400;
  const auto ends = RandomStrokes(n, 11);
  const auto p = appel::OrderStrokes(ends.data(), n, 0, 0, 0, 0);
  std::vector<bool> used(n, false);
  double x = 0, y = 0;
  for (int k = 0; k < n; ++k) {
    double best = 1e300;
    for (int s = 0; s < n; ++s)
      for (int e = 0; e < 2 && !used[s]; ++e)
        best = std::min(best, std::hypot(ends[4 * s + 2 * e] - x, ends[4 * s + 2 * e + 1] - y));
    const int s = p.order[k];
    const int entry = p.reversed[k] ? 1 : 0;
    EXPECT_NEAR(std::hypot(ends[4 * s + 2 * entry] - x, ends[4 * s + 2 * entry + 1] - y), best, 1e-12);
    used[s] = true;
    x = ends[4 * s + 2 * (1 - entry)];
    y = ends[4 * s + 2 * (1 - entry) + 1];
  }
}

TEST(PathOrder, ImprovementPassNeverLengthensTravel) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const auto ends = RandomStrokes(5000, seed);
    const auto greedy = appel::OrderStrokes(ends.data(), 5000, 0, 0, 0, 0);
    const auto better = appel::OrderStrokes(ends.data(), 5000, 0, 0, 3, 5000);
    EXPECT_LE(appel::PenUpDistance(ends.data(), better, true, 0, 0),
              appel::PenUpDistance(ends.data(), greedy, true, 0, 0) + 1e-9);
    EXPECT_GT(better.twoOptMoves, 0);
  }
}
