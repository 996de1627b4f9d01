// The box grid is a conservative filter: every box that meets a query is reported, once, in a repeatable order.
#include <gtest/gtest.h>

#include <random>

#include "appel/grid2d.h"

using namespace appel;

namespace {

/// Boxes over the unit square with a crowd in one spot: 300 long thin boxes through (0.5, 0.5) among 300
/// small scattered ones, so some cells hold hundreds of items and a query meets cells in every state
/// (items reported from an earlier cell and not).
std::vector<Box2> CrowdedBoxes(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1), s(0.002, 0.05), l(0.05, 0.45);
  std::vector<Box2> boxes;
  for (int k = 0; k < 300; ++k) {
    Box2 b;
    const double w = s(rng), h = l(rng);
    if (k % 2) { b.Add(0.5 - h, 0.5 - w); b.Add(0.5 + h, 0.5 + w); }
    else { b.Add(0.5 - w, 0.5 - h); b.Add(0.5 + w, 0.5 + h); }
    boxes.push_back(b);
  }
  for (int k = 0; k < 300; ++k) {
    Box2 b;
    const double x = u(rng), y = u(rng);
    b.Add(x, y); b.Add(x + s(rng), y + s(rng));
    boxes.push_back(b);
  }
  return boxes;
}

TEST(Grid2D, QueryReportsEveryMeetingBoxOnceInARepeatableOrder) {
  std::mt19937_64 rng(11);
  const std::vector<Box2> boxes = CrowdedBoxes(rng);
  Grid2D g;
  g.Build(boxes, 2.0);
  std::uniform_real_distribution<double> u(-0.1, 1.1), s(0.0, 0.4);
  for (int qi = 0; qi < 300; ++qi) {
    Box2 q;
    const double x = u(rng), y = u(rng);
    q.Add(x, y); q.Add(x + s(rng), y + s(rng));
    std::vector<int> count(boxes.size(), 0);
    std::vector<uint32_t> first, second;
    g.Query(q, [&](uint32_t k) { ++count[k]; first.push_back(k); });
    g.Query(q, [&](uint32_t k) { second.push_back(k); });
    for (size_t k = 0; k < boxes.size(); ++k) {
      EXPECT_LE(count[k], 1) << "query " << qi << " box " << k;
      if (boxes[k].Overlaps(q)) EXPECT_EQ(count[k], 1) << "query " << qi << " box " << k;
    }
    EXPECT_EQ(first, second) << "query " << qi;
  }
}

TEST(Grid2D, SegmentsAfterOneBeginReportEachBoxOnce) {
  // A polyline of segments through the crowd after one Begin(): each box whose box a segment's box
  // meets is reported, none twice over the whole polyline (the stamp), the same ones in the same order
  // when walked again.
  std::mt19937_64 rng(12);
  const std::vector<Box2> boxes = CrowdedBoxes(rng);
  Grid2D g;
  g.Build(boxes, 2.0);
  std::uniform_real_distribution<double> u(0, 1);
  size_t reported = 0;
  for (int walk = 0; walk < 50; ++walk) {
    double pts[5][2];
    for (auto& p : pts) { p[0] = u(rng); p[1] = u(rng); }
    pts[2][0] = pts[2][1] = 0.5;  // through the crowd
    std::vector<uint32_t> runs[2];
    for (auto& run : runs) {
      std::vector<int> count(boxes.size(), 0);
      g.Begin();
      for (int i = 0; i < 4; ++i)
        g.VisitSegment(pts[i][0], pts[i][1], pts[i + 1][0], pts[i + 1][1], 1e-9, [&](uint32_t k) { ++count[k]; run.push_back(k); });
      std::vector<int> required(boxes.size(), 0);
      for (int i = 0; i < 4; ++i) {
        Box2 sb;
        sb.Add(pts[i][0], pts[i][1]); sb.Add(pts[i + 1][0], pts[i + 1][1]);
        // Sampled points of the segment: a box holding one is in a cell the segment passes.
        for (int k = 0; k <= 64; ++k) {
          const double t = k / 64.0, x = pts[i][0] + t * (pts[i + 1][0] - pts[i][0]), y = pts[i][1] + t * (pts[i + 1][1] - pts[i][1]);
          for (size_t b = 0; b < boxes.size(); ++b)
            if (boxes[b].x0 <= x && x <= boxes[b].x1 && boxes[b].y0 <= y && y <= boxes[b].y1) required[b] = 1;
        }
      }
      for (size_t b = 0; b < boxes.size(); ++b) {
        EXPECT_LE(count[b], 1) << "walk " << walk << " box " << b;
        if (required[b]) EXPECT_EQ(count[b], 1) << "walk " << walk << " box " << b;
      }
    }
    EXPECT_EQ(runs[0], runs[1]) << "walk " << walk;
    reported += runs[0].size();
  }
  EXPECT_GT(reported, 5000u);  // the walks pass the crowd: hundreds of boxes each
}

}  // namespace
