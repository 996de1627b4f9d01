// Ray batch output buffers: freed large ones are kept and handed back to the next request of their size (bounded), and a batch writes every element of a reused buffer.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <set>
#include <thread>
#include <vector>

#include "appel/raycast.h"
#include "grid_cube.h"

namespace appel {
namespace {

constexpr size_t kMB = size_t{1} << 20;

/// Empties the kept list (tests run together share the process's cache): a freed block larger than
/// the cap pushes out every older kept block and then itself.
void DrainKept() {
  void* over = AllocateRayOutput(kRayOutputKeepBytes + 2 * kMB);
  ASSERT_NE(over, nullptr);
  FreeRayOutput(over);
  ASSERT_EQ(KeptRayOutputBytes(), 0u);
}

TEST(RayOutputBuffer, AFreedLargeBufferIsHandedBackToTheNextRequestOfItsSize) {
  DrainKept();
  char* p = static_cast<char*>(AllocateRayOutput(24 * kMB));
  ASSERT_NE(p, nullptr);
  std::memset(p, 0x5a, 24 * kMB);
  FreeRayOutput(p);
  EXPECT_EQ(KeptRayOutputBytes(), 24 * kMB);
  // More than twice smaller or larger: fresh memory, the kept block stays.
  void* small = AllocateRayOutput(8 * kMB);
  void* large = AllocateRayOutput(50 * kMB);
  EXPECT_NE(small, p);
  EXPECT_NE(large, p);
  EXPECT_EQ(KeptRayOutputBytes(), 24 * kMB);
  // Same size (rounded to 2 MB) or down to half of it: the kept block, writable end to end.
  char* q = static_cast<char*>(AllocateRayOutput(23 * kMB + 5));
  EXPECT_EQ(q, p);
  EXPECT_EQ(KeptRayOutputBytes(), 0u);
  std::memset(q, 0x33, 23 * kMB + 5);
  EXPECT_EQ(q[23 * kMB + 4], 0x33);
  FreeRayOutput(q);
  FreeRayOutput(small);
  FreeRayOutput(large);
  void* r = AllocateRayOutput(12 * kMB);  // the smallest kept block that fits: `small` (8 MB) does not
  EXPECT_EQ(r, p);
  FreeRayOutput(r);
}

TEST(RayOutputBuffer, SmallBuffersAreNotKept) {
  DrainKept();
  void* p = AllocateRayOutput(1 * kMB);
  ASSERT_NE(p, nullptr);
  std::memset(p, 1, kMB);
  FreeRayOutput(p);
  EXPECT_EQ(KeptRayOutputBytes(), 0u);
  FreeRayOutput(AllocateRayOutput(0));
  FreeRayOutput(nullptr);
  EXPECT_EQ(KeptRayOutputBytes(), 0u);
}

TEST(RayOutputBuffer, KeptBytesStayUnderTheCapOldestReleasedFirst) {
  DrainKept();
  const size_t block = 24 * kMB, fit = kRayOutputKeepBytes / block;  // 5 of them under 128 MB
  std::vector<void*> blocks;
  for (size_t k = 0; k < fit + 2; ++k) blocks.push_back(AllocateRayOutput(block));
  for (void* b : blocks) FreeRayOutput(b);
  EXPECT_EQ(KeptRayOutputBytes(), fit * block);
  // The ones freed last are the ones kept.
  std::set<void*> got, newest(blocks.end() - static_cast<std::ptrdiff_t>(fit), blocks.end());
  for (size_t k = 0; k < fit; ++k) got.insert(AllocateRayOutput(block));
  EXPECT_EQ(got, newest);
  EXPECT_EQ(KeptRayOutputBytes(), 0u);
  for (void* b : got) FreeRayOutput(b);
}

TEST(RayOutputBuffer, ThreadsAllocatingAndFreeingAtOnceKeepTheBookkeeping) {
  DrainKept();
  std::vector<std::thread> pool;
  for (int w = 0; w < 4; ++w)
    pool.emplace_back([w] {
      std::mt19937 rng(w);
      for (int it = 0; it < 40; ++it) {
        const size_t bytes = (4 + rng() % 20) * kMB;
        char* p = static_cast<char*>(AllocateRayOutput(bytes));
        ASSERT_NE(p, nullptr);
        p[0] = static_cast<char>(it);
        p[bytes - 1] = static_cast<char>(w);
        ASSERT_EQ(p[bytes - 1], static_cast<char>(w));
        FreeRayOutput(p);
      }
    });
  for (std::thread& t : pool) t.join();
  EXPECT_LE(KeptRayOutputBytes(), kRayOutputKeepBytes);
  EXPECT_GT(KeptRayOutputBytes(), 0u);
}

TEST(RayOutputBuffer, AFirstHitBatchWritesEveryElementOfAReusedBuffer) {
  // A batch of hits and misses (4 x 4 tiles: a roster in rows), large enough for kept buffers,
  // into buffers full of garbage from an earlier use: the same bytes as into zeroed vectors.
  GridCube cube(3);
  RayScene s = cube.Scene();
  const int cols = 1024, rows = 256;
  const size_t n = static_cast<size_t>(cols) * rows;
  std::vector<double> o(3 * n), d(3 * n);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const size_t i = static_cast<size_t>(r) * cols + c;
      o[3 * i] = -1.0; o[3 * i + 1] = -2.0; o[3 * i + 2] = 8.0;
      d[3 * i] = 0.006 * c - 1.6; d[3 * i + 1] = 0.02 * r - 0.8; d[3 * i + 2] = -8.0;
    }
  std::vector<int32_t> face(n), tri(n);
  std::vector<double> t(n), p(3 * n), e(3 * n);
  s.IntersectBatch(o.data(), d.data(), nullptr, n, 2, face.data(), tri.data(), t.data(), p.data(), e.data());
  const long misses = std::count(face.begin(), face.end(), -1);
  EXPECT_GT(misses, 1000);
  EXPECT_LT(misses, static_cast<long>(n) - 1000);
  for (int round = 0; round < 2; ++round) {
    auto* f = static_cast<int32_t*>(AllocateRayOutput(n * sizeof(int32_t)));
    auto* g = static_cast<int32_t*>(AllocateRayOutput(n * sizeof(int32_t)));
    auto* tt = static_cast<double*>(AllocateRayOutput(n * sizeof(double)));
    auto* pp = static_cast<double*>(AllocateRayOutput(3 * n * sizeof(double)));
    auto* ee = static_cast<double*>(AllocateRayOutput(3 * n * sizeof(double)));
    std::memset(f, 0xab, n * sizeof(int32_t));
    std::memset(g, 0xab, n * sizeof(int32_t));
    std::memset(tt, 0xab, n * sizeof(double));
    std::memset(pp, 0xab, 3 * n * sizeof(double));
    std::memset(ee, 0xab, 3 * n * sizeof(double));
    s.IntersectBatch(o.data(), d.data(), nullptr, n, 1 + round, f, g, tt, pp, ee);
    EXPECT_EQ(std::memcmp(f, face.data(), n * sizeof(int32_t)), 0);
    EXPECT_EQ(std::memcmp(g, tri.data(), n * sizeof(int32_t)), 0);
    EXPECT_EQ(std::memcmp(tt, t.data(), n * sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(pp, p.data(), 3 * n * sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(ee, e.data(), 3 * n * sizeof(double)), 0);
    for (void* b : {static_cast<void*>(f), static_cast<void*>(g), static_cast<void*>(tt), static_cast<void*>(pp),
                    static_cast<void*>(ee)})
      FreeRayOutput(b);
    if (round == 0) EXPECT_GT(KeptRayOutputBytes(), 0u);
  }
}

}  // namespace
}  // namespace appel
