// First-hit batches write their answers through an L1 stage, whole 64-byte lines by streaming stores:
// every ray's answer is the one it gets alone, whatever the runs of its output indices (rows that
// start on a line, rows that start mid-line, rows too short for the stage's runs, arrays that start
// mid-line), on one and two threads, and nothing outside the output arrays is written.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "appel/raycast.h"
#include "grid_cube.h"

namespace appel {
namespace {

struct Out {
  std::vector<int32_t> face, tri;
  std::vector<double> t, point, pError;
  explicit Out(size_t n) : face(n), tri(n), t(n), point(3 * n), pError(3 * n) {
    // Garbage everywhere, so an element the batch does not write is seen.
    std::memset(face.data(), 0x5a, n * sizeof(int32_t));
    std::memset(tri.data(), 0x5a, n * sizeof(int32_t));
    std::memset(t.data(), 0x5a, n * sizeof(double));
    std::memset(point.data(), 0x5a, 3 * n * sizeof(double));
    std::memset(pError.data(), 0x5a, 3 * n * sizeof(double));
  }
};

template <typename T>
bool Same(const T* a, const T* b, size_t n) { return std::memcmp(a, b, n * sizeof(T)) == 0; }

/// Parallel rays in picture order (rows of rowLen) onto the grid cube's top; the batch's answers,
/// written `offset` elements into garbage-filled arrays, against each ray traced as a batch of one.
void ExpectBatchEqualsRaysAlone(RayScene& s, size_t rowLen, size_t rows, size_t offset, int threads) {
  const size_t n = rowLen * rows, guard = 20;
  std::vector<double> o, d;
  const double h = 5.9 / static_cast<double>(std::max(rowLen, rows));  // one spacing along and across rows
  for (size_t l = 0; l < rows; ++l)
    for (size_t k = 0; k < rowLen; ++k) {
      o.insert(o.end(), {0.01 + h * k, 0.01 + h * l, 10.0});
      d.insert(d.end(), {0.01, 0.02, -1.0});
    }
  ASSERT_EQ(TileOrder(o.data(), d.data(), n).size(), n);  // in rows: traced in tiles, stored in row runs
  Out batch(offset + n + guard), fresh(offset + n + guard);
  s.IntersectBatch(o.data(), d.data(), nullptr, n, threads, batch.face.data() + offset, batch.tri.data() + offset,
                   batch.t.data() + offset, batch.point.data() + 3 * offset, batch.pError.data() + 3 * offset);
  EXPECT_GT(s.LastBatchPackets(), 0);
  Out alone(1);
  int hits = 0;
  for (size_t i = 0; i < n; ++i) {
    s.IntersectBatch(&o[3 * i], &d[3 * i], nullptr, 1, 1, alone.face.data(), alone.tri.data(), alone.t.data(),
                     alone.point.data(), alone.pError.data());
    const size_t j = offset + i;
    hits += alone.face[0] >= 0;
    ASSERT_EQ(batch.face[j], alone.face[0]) << "ray " << i << " of rows of " << rowLen << ", offset " << offset;
    ASSERT_EQ(batch.tri[j], alone.tri[0]) << "ray " << i;
    ASSERT_TRUE(Same(&batch.t[j], &alone.t[0], 1)) << "ray " << i;
    ASSERT_TRUE(Same(&batch.point[3 * j], &alone.point[0], 3)) << "ray " << i;
    ASSERT_TRUE(Same(&batch.pError[3 * j], &alone.pError[0], 3)) << "ray " << i;
  }
  EXPECT_GT(hits, static_cast<int>(n / 2));
  // Before and after the batch's arrays: untouched.
  for (size_t j : {size_t{0}, offset + n}) {
    const size_t m = j == 0 ? offset : guard;
    EXPECT_TRUE(Same(&batch.face[j], &fresh.face[j], m)) << "face outside the batch, at " << j;
    EXPECT_TRUE(Same(&batch.tri[j], &fresh.tri[j], m)) << "tri outside the batch, at " << j;
    EXPECT_TRUE(Same(&batch.t[j], &fresh.t[j], m)) << "t outside the batch, at " << j;
    EXPECT_TRUE(Same(&batch.point[3 * j], &fresh.point[3 * j], 3 * m)) << "point outside the batch, at " << j;
    EXPECT_TRUE(Same(&batch.pError[3 * j], &fresh.pError[3 * j], 3 * m)) << "pError outside the batch, at " << j;
  }
}

TEST(RayCastStage, FirstHitBatchesEqualTheirRaysAloneWhateverTheRunsOfTheirOutput) {
  const GridCube cube(6);
  RayScene s = cube.Scene();
  const RayIsa isas[2] = {RayIsa::Sse2, RayIsa::Avx2};
  for (RayIsa isa : isas) {
    if (isa == RayIsa::Avx2 && !RayScene::CpuHasAvx2()) continue;
    ASSERT_TRUE(s.SetIsa(isa));
    for (int threads : {1, 2}) {
      // (>= 8192 rays: two threads take chunks.)
      ExpectBatchEqualsRaysAlone(s, 1024, 12, 0, threads);  // a chunk is four row runs of 64
      ExpectBatchEqualsRaysAlone(s, 61, 140, 0, threads);   // runs starting mid-line
      ExpectBatchEqualsRaysAlone(s, 333, 30, 5, threads);   // and arrays starting mid-line
      ExpectBatchEqualsRaysAlone(s, 20, 420, 1, threads);   // a chunk spans 13 rows: more runs than the stage keeps
    }
  }
}

}  // namespace
}  // namespace appel
