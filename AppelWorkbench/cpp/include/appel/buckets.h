// Items bucketed by cell in one flat array (compressed rows), shared by the picture-plane and depth grids.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace appel {

/// Fills start (cells + 1 offsets) and items so that cell c lists items[start[c] .. start[c+1]).
/// forCells(i, put) calls put(c) for every cell c item i touches; it is called twice per item.
template <typename ForCells>
void FillBuckets(size_t n, size_t cells, ForCells&& forCells, std::vector<uint32_t>& start,
                 std::vector<uint32_t>& items) {
  std::vector<uint32_t> count(cells + 1, 0);
  for (size_t i = 0; i < n; ++i) forCells(i, [&](size_t c) { ++count[c]; });
  start.assign(count.size(), 0);
  for (size_t c = 1; c < count.size(); ++c) start[c] = start[c - 1] + count[c - 1];
  items.resize(start.back());
  std::vector<uint32_t> fill(start.begin(), start.end() - 1);
  for (size_t i = 0; i < n; ++i) forCells(i, [&](size_t c) { items[fill[c]++] = static_cast<uint32_t>(i); });
}

}  // namespace appel
