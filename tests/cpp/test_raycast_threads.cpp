// Ray batches on any number of threads: every ray traced once, its answer the one-thread answer.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "appel/raycast.h"
#include "grid_cube.h"

namespace appel {
namespace {

TEST(RayThreads, EveryRayIsTracedOnceOnAnyNumberOfThreads) {
  // Batches of sizes around the chunk (256) and the least work worth a thread (4096), and a large
  // one that every thread count splits into regions with chunks left to take from another's back:
  // with the outputs filled with a sentinel first, every ray's hit count, first hit and shadow
  // answer is written and equals the one-thread batch's, and the first-hit batch reports the same
  // packets (the chunks are the same for any count). Fails when a region's last chunk or a stolen
  // chunk is skipped, or one is traced twice into another's place.
  GridCube cube(6);
  RayScene s = cube.Scene();
  std::mt19937_64 rng(0x9E3779B9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto next = [&] { return u(rng); };
  for (const size_t n : {size_t{1}, size_t{255}, size_t{257}, size_t{4095}, size_t{8193}, size_t{9000}, size_t{70001}}) {
    std::vector<double> o, d;
    for (size_t i = 0; i < n; ++i) {
      o.insert(o.end(), {3 * next() - 1, 3 * next() - 1, 3.5});
      d.insert(d.end(), {0.2 * next() - 0.1, 0.2 * next() - 0.1, -1});
    }
    std::vector<int32_t> count1(n), face1(n), tri1(n);
    std::vector<double> t1(n), p1(3 * n), e1(3 * n);
    std::vector<uint8_t> occ1(n);
    s.CountHitsBatch(o.data(), d.data(), nullptr, n, 1, count1.data());
    s.IntersectBatch(o.data(), d.data(), nullptr, n, 1, face1.data(), tri1.data(), t1.data(), p1.data(), e1.data());
    const int64_t packets1 = s.LastBatchPackets();
    s.OccludedBatch(o.data(), d.data(), false, nullptr, 0, nullptr, n, 1, occ1.data());
    size_t hits = 0;
    for (int32_t f : face1) hits += f >= 0;
    if (n > 1000) ASSERT_GT(hits, n / 4);  // and the rest miss
    for (const int threads : {2, 3, 4, 7}) {
      SCOPED_TRACE(std::to_string(n) + " rays, " + std::to_string(threads) + " threads");
      std::vector<int32_t> count(n, -7), face(n, -7), tri(n, -7);
      std::vector<double> t(n, -7), p(3 * n, -7), e(3 * n, -7);
      std::vector<uint8_t> occ(n, 7);
      s.CountHitsBatch(o.data(), d.data(), nullptr, n, threads, count.data());
      s.IntersectBatch(o.data(), d.data(), nullptr, n, threads, face.data(), tri.data(), t.data(), p.data(), e.data());
      EXPECT_EQ(s.LastBatchPackets(), packets1);
      s.OccludedBatch(o.data(), d.data(), false, nullptr, 0, nullptr, n, threads, occ.data());
      EXPECT_EQ(count, count1);
      EXPECT_EQ(face, face1);
      EXPECT_EQ(tri, tri1);
      // Misses carry NaN points: compared as bytes.
      EXPECT_EQ(0, std::memcmp(t.data(), t1.data(), n * sizeof(double)));
      EXPECT_EQ(0, std::memcmp(p.data(), p1.data(), 3 * n * sizeof(double)));
      EXPECT_EQ(0, std::memcmp(e.data(), e1.data(), 3 * n * sizeof(double)));
      EXPECT_EQ(occ, occ1);
    }
  }
}

}  // namespace
}  // namespace appel
