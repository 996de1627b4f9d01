// Pen-path ordering for plotters: greedy nearest-neighbour over a uniform grid with stroke reversal,
// then an optional 2-opt pass on neighbour lists. Only pen-up travel is minimised; strokes never change.
#pragma once

#include <cstdint>
#include <vector>

namespace appel {

struct PathOrder {
  std::vector<int32_t> order;     // stroke indices in drawing order
  std::vector<uint8_t> reversed;  // 1 when the stroke is drawn from its end to its start
  int64_t twoOptMoves = 0;
};

/// ends: n rows of (start x, start y, end x, end y). Starts at (startX, startY) (the pen's home).
/// twoOptPasses: 0 = greedy only. maxBlock bounds the length of a reversed block (work per move).
PathOrder OrderStrokes(const double* ends, int64_t n, double startX, double startY, int twoOptPasses,
                       int64_t maxBlock);

/// Pen-up travel of an order: sum of gaps between consecutive strokes (and from the start when given).
double PenUpDistance(const double* ends, const PathOrder& p, bool fromStart, double startX, double startY);

}  // namespace appel
