// Pen-path ordering: greedy nearest neighbour on a uniform grid with lazy removal and rebuilds, then 2-opt.
#include "appel/pathorder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace appel {
namespace {

/// Uniform grid over stroke endpoints (2 per stroke: id 2s = start, 2s+1 = end) with O(1) removal.
class EndpointGrid {
 public:
  void Build(const double* ends, const std::vector<int32_t>& strokes) {
    ends_ = ends;
    double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
    for (int32_t s : strokes)
      for (int k = 0; k < 2; ++k) {
        const double x = ends[4 * s + 2 * k], y = ends[4 * s + 2 * k + 1];
        x0 = std::min(x0, x); y0 = std::min(y0, y); x1 = std::max(x1, x); y1 = std::max(y1, y);
      }
    const double w = std::max(x1 - x0, 1e-9), h = std::max(y1 - y0, 1e-9);
    const double count = std::max<double>(1.0, static_cast<double>(strokes.size()));
    // About two endpoints per cell; at most 2048 cells a side.
    cell_ = std::max(std::sqrt(w * h / count), std::max(w, h) / 2048.0);
    x0_ = x0; y0_ = y0;
    nx_ = std::max<int64_t>(1, static_cast<int64_t>(w / cell_) + 1);
    ny_ = std::max<int64_t>(1, static_cast<int64_t>(h / cell_) + 1);
    start_.assign(nx_ * ny_ + 1, 0);
    count_.assign(nx_ * ny_, 0);
    for (int32_t s : strokes)
      for (int k = 0; k < 2; ++k) ++start_[CellOf(2 * s + k) + 1];
    for (int64_t c = 0; c < nx_ * ny_; ++c) start_[c + 1] += start_[c];
    items_.assign(start_.back(), 0);
    if (pos_.size() < 2 * static_cast<size_t>(maxStroke(strokes) + 1)) pos_.resize(2 * (maxStroke(strokes) + 1));
    for (int32_t s : strokes)
      for (int k = 0; k < 2; ++k) {
        const int32_t e = 2 * s + k;
        const int64_t c = CellOf(e);
        pos_[e] = start_[c] + count_[c];
        items_[pos_[e]] = e;
        ++count_[c];
      }
    live_ = static_cast<int64_t>(strokes.size());
    built_ = live_;
  }

  void RemoveStroke(int32_t s) {
    for (int k = 0; k < 2; ++k) {
      const int32_t e = 2 * s + k;
      const int64_t c = CellOf(e);
      const int64_t last = start_[c] + count_[c] - 1;
      const int32_t moved = items_[last];
      items_[pos_[e]] = moved;
      pos_[moved] = pos_[e];
      --count_[c];
    }
    --live_;
  }

  /// Nearest live endpoint to (x, y); -1 when none is left.
  int32_t Nearest(double x, double y) const {
    if (live_ == 0) return -1;
    double best = std::numeric_limits<double>::infinity();
    int32_t bestE = -1;
    SearchRings(x, y, [&](int32_t e, double d) {
      if (d < best || (d == best && e < bestE)) { best = d; bestE = e; }
    }, [&](double reach) { return bestE >= 0 && std::sqrt(best) <= reach; });
    return bestE;
  }

  /// The k nearest endpoints to (x, y) not on stroke `skip`, nearest first, written to out (-1 padded).
  void KNearest(double x, double y, int k, int32_t skip, int32_t* out) {
    std::vector<std::pair<double, int32_t>>& best = scratch_;
    best.clear();
    SearchRings(x, y, [&](int32_t e, double d) {
      if (e / 2 == skip) return;
      best.emplace_back(d, e);
      std::push_heap(best.begin(), best.end());
      if (static_cast<int>(best.size()) > k) { std::pop_heap(best.begin(), best.end()); best.pop_back(); }
    }, [&](double reach) { return static_cast<int>(best.size()) == k && std::sqrt(best.front().first) <= reach; });
    std::sort_heap(best.begin(), best.end());
    for (int q = 0; q < k; ++q) out[q] = q < static_cast<int>(best.size()) ? best[q].second : -1;
  }

  int64_t live() const { return live_; }
  int64_t built() const { return built_; }

 private:
  /// Visits the live endpoints ring by ring of cells around (x, y): visit(endpoint, squared distance);
  /// after each ring, done(reach) may stop the search, reach being the distance within which every
  /// endpoint has been visited (those outside ring r are at least r cells from the query's cell border).
  template <typename Visit, typename Done>
  void SearchRings(double x, double y, Visit&& visit, Done&& done) const {
    const int64_t cx = Clamp(static_cast<int64_t>(std::floor((x - x0_) / cell_)), nx_);
    const int64_t cy = Clamp(static_cast<int64_t>(std::floor((y - y0_) / cell_)), ny_);
    const int64_t maxR = std::max(nx_, ny_);
    for (int64_t r = 0; r <= maxR; ++r) {
      for (int64_t j = cy - r; j <= cy + r; ++j) {
        if (j < 0 || j >= ny_) continue;
        const bool edgeRow = (j == cy - r || j == cy + r);
        const int64_t step = (edgeRow || r == 0) ? 1 : 2 * r;
        for (int64_t i = cx - r; i <= cx + r; i += step) {
          if (i < 0 || i >= nx_) continue;
          const int64_t c = j * nx_ + i;
          for (int64_t q = start_[c], qe = start_[c] + count_[c]; q < qe; ++q) {
            const int32_t e = items_[q];
            const double dx = ends_[2 * e] - x, dy = ends_[2 * e + 1] - y;
            visit(e, dx * dx + dy * dy);
          }
        }
      }
      if (done(r * cell_)) break;
    }
  }

  static int32_t maxStroke(const std::vector<int32_t>& s) { return s.empty() ? 0 : *std::max_element(s.begin(), s.end()); }
  static int64_t Clamp(int64_t v, int64_t n) { return v < 0 ? 0 : (v >= n ? n - 1 : v); }
  int64_t CellOf(int32_t e) const {
    const int64_t i = Clamp(static_cast<int64_t>(std::floor((ends_[2 * e] - x0_) / cell_)), nx_);
    const int64_t j = Clamp(static_cast<int64_t>(std::floor((ends_[2 * e + 1] - y0_) / cell_)), ny_);
    return j * nx_ + i;
  }

  const double* ends_ = nullptr;
  double x0_ = 0, y0_ = 0, cell_ = 1;
  int64_t nx_ = 1, ny_ = 1, live_ = 0, built_ = 0;
  std::vector<int64_t> start_, count_, pos_;
  std::vector<int32_t> items_;
  std::vector<std::pair<double, int32_t>> scratch_;
};

inline double Dist(const double* a, const double* b) { return std::hypot(a[0] - b[0], a[1] - b[1]); }

/// 2-opt and Or-opt on an open path of reversible strokes. 2-opt: reversing block i+1..j replaces the links
/// (exit_i, entry_{i+1}) and (exit_j, entry_{j+1}) by (exit_i, exit_j) and (entry_{i+1}, entry_{j+1}).
/// Candidate links come from the K nearest endpoints of each endpoint (neighbour lists).
int64_t TwoOpt(const double* ends, int64_t n, const double* home, PathOrder& p, int passes, int64_t maxBlock) {
  if (n < 3) return 0;
  const int K = 5;
  std::vector<int32_t> nbr(2 * n * K, -1);
  {
    std::vector<int32_t> all(n);
    for (int64_t s = 0; s < n; ++s) all[s] = static_cast<int32_t>(s);
    EndpointGrid g;
    g.Build(ends, all);
    for (int64_t e = 0; e < 2 * n; ++e)
      g.KNearest(ends[2 * e], ends[2 * e + 1], K, static_cast<int32_t>(e / 2), &nbr[e * K]);
  }
  std::vector<int32_t>& seq = p.order;
  std::vector<uint8_t>& rev = p.reversed;
  std::vector<int64_t> pos(n);
  for (int64_t i = 0; i < n; ++i) pos[seq[i]] = i;
  auto entryE = [&](int64_t i) { return 2 * seq[i] + (rev[i] ? 1 : 0); };
  auto exitE = [&](int64_t i) { return 2 * seq[i] + (rev[i] ? 0 : 1); };
  auto pt = [&](int64_t e) { return ends + 2 * e; };
  auto exitP = [&](int64_t i) { return i < 0 ? home : pt(exitE(i)); };
  // Cost of the link after position i (0 past the end of the open path).
  auto linkCost = [&](int64_t i) { return i + 1 >= n ? 0.0 : Dist(exitP(i), pt(entryE(i + 1))); };
  auto tryMove = [&](int64_t i, int64_t j) -> bool {
    if (i > j) std::swap(i, j);
    if (i < -1 || j >= n || j <= i + 1 || j - i > maxBlock) return false;
    const double before = linkCost(i) + linkCost(j);
    double after = Dist(exitP(i), pt(exitE(j)));
    if (j + 1 < n) after += Dist(pt(entryE(i + 1)), pt(entryE(j + 1)));
    if (after >= before - 1e-9) return false;
    std::reverse(seq.begin() + (i + 1), seq.begin() + (j + 1));
    std::reverse(rev.begin() + (i + 1), rev.begin() + (j + 1));
    for (int64_t q = i + 1; q <= j; ++q) {
      rev[q] ^= 1;
      pos[seq[q]] = q;
    }
    return true;
  };
  // Or-opt: take the stroke at position i out and put it between q and q+1 (either way round) when that
  // saves travel; candidate places come from the neighbour lists of its two ends.
  auto dist = [&](const double* a, const double* b) { return Dist(a, b); };
  auto tryRelocate = [&](int64_t i) -> bool {
    const double* a = pt(entryE(i));
    const double* b = pt(exitE(i));
    const double* prev = exitP(i - 1);
    const bool hasNext = i + 1 < n;
    const double* next = hasNext ? pt(entryE(i + 1)) : nullptr;
    const double removeGain = dist(prev, a) + (hasNext ? dist(b, next) - dist(prev, next) : 0.0);
    if (removeGain <= 1e-9) return false;
    double bestGain = 1e-9;
    int64_t bestQ = -2;
    bool bestFlip = false;
    for (int side = 0; side < 2; ++side) {
      const int64_t e = side == 0 ? entryE(i) : exitE(i);
      for (int k = 0; k < K; ++k) {
        const int32_t f = nbr[e * K + k];
        if (f < 0) break;
        const int64_t q0 = pos[f / 2];
        // f is an exit: insert after q0; f is an entry: insert before q0 (after q0 - 1).
        const int64_t q = (f == exitE(q0)) ? q0 : q0 - 1;
        if (q == i || q == i - 1 || q < -1 || std::abs(q - i) > maxBlock) continue;
        const double* left = exitP(q);
        const bool hasRight = q + 1 < n;
        const double* right = hasRight ? pt(entryE(q + 1)) : nullptr;
        const double base = hasRight ? dist(left, right) : 0.0;
        const double keep = dist(left, a) + (hasRight ? dist(b, right) : 0.0) - base;
        const double flip = dist(left, b) + (hasRight ? dist(a, right) : 0.0) - base;
        if (removeGain - keep > bestGain) { bestGain = removeGain - keep; bestQ = q; bestFlip = false; }
        if (removeGain - flip > bestGain) { bestGain = removeGain - flip; bestQ = q; bestFlip = true; }
      }
    }
    if (bestQ < -1) return false;
    // Move position i to just after bestQ by rotating the range between them.
    const int32_t s = seq[i];
    const uint8_t r = static_cast<uint8_t>(rev[i] ^ (bestFlip ? 1 : 0));
    int64_t lo, hi, dest;
    if (bestQ > i) {
      std::rotate(seq.begin() + i, seq.begin() + i + 1, seq.begin() + bestQ + 1);
      std::rotate(rev.begin() + i, rev.begin() + i + 1, rev.begin() + bestQ + 1);
      lo = i; hi = bestQ; dest = bestQ;
    } else {
      std::rotate(seq.begin() + bestQ + 1, seq.begin() + i, seq.begin() + i + 1);
      std::rotate(rev.begin() + bestQ + 1, rev.begin() + i, rev.begin() + i + 1);
      lo = bestQ + 1; hi = i; dest = bestQ + 1;
    }
    seq[dest] = s;
    rev[dest] = r;
    for (int64_t q = lo; q <= hi; ++q) pos[seq[q]] = q;
    return true;
  };
  int64_t moves = 0;
  for (int pass = 0; pass < passes; ++pass) {
    int64_t improved = 0;
    for (int64_t i = -1; i + 1 < n; ++i) {
      // New link (exit_i, exit_j): j is where a neighbour of exit_i is an exit.
      if (i >= 0) {
        const int64_t e = exitE(i);
        for (int k = 0; k < K; ++k) {
          const int32_t f = nbr[e * K + k];
          if (f < 0) break;
          const int64_t q = pos[f / 2];
          if (f == exitE(q) && tryMove(i, q)) { ++improved; break; }
        }
      }
      // New link (entry_{i+1}, entry_{j+1}): j + 1 is where a neighbour of entry_{i+1} is an entry.
      const int64_t e = entryE(i + 1);
      for (int k = 0; k < K; ++k) {
        const int32_t f = nbr[e * K + k];
        if (f < 0) break;
        const int64_t q = pos[f / 2];
        if (f == entryE(q) && tryMove(i, q - 1)) { ++improved; break; }
      }
    }
    for (int64_t i = 0; i < n; ++i)
      if (tryRelocate(i)) ++improved;
    moves += improved;
    if (improved == 0) break;
  }
  return moves;
}

}  // namespace

PathOrder OrderStrokes(const double* ends, int64_t n, double startX, double startY, int twoOptPasses,
                       int64_t maxBlock) {
  PathOrder out;
  out.order.reserve(n);
  out.reversed.reserve(n);
  std::vector<int32_t> remaining(n);
  for (int64_t s = 0; s < n; ++s) remaining[s] = static_cast<int32_t>(s);
  std::vector<uint8_t> used(n, 0);
  EndpointGrid grid;
  if (n > 0) grid.Build(ends, remaining);
  double x = startX, y = startY;
  for (int64_t k = 0; k < n; ++k) {
    // Rebuild the grid over what is left when three quarters of it are gone (empty cells cost scans).
    if (grid.live() * 4 < grid.built() && grid.live() > 64) {
      remaining.clear();
      for (int64_t s = 0; s < n; ++s)
        if (!used[s]) remaining.push_back(static_cast<int32_t>(s));
      grid.Build(ends, remaining);
    }
    const int32_t e = grid.Nearest(x, y);
    const int32_t s = e / 2;
    const bool rev = (e & 1) != 0;
    used[s] = 1;
    grid.RemoveStroke(s);
    out.order.push_back(s);
    out.reversed.push_back(rev ? 1 : 0);
    const int32_t exitE = rev ? 2 * s : 2 * s + 1;
    x = ends[2 * exitE];
    y = ends[2 * exitE + 1];
  }
  const double home[2] = {startX, startY};
  if (twoOptPasses > 0) out.twoOptMoves = TwoOpt(ends, n, home, out, twoOptPasses, maxBlock);
  return out;
}

double PenUpDistance(const double* ends, const PathOrder& p, bool fromStart, double startX, double startY) {
  double total = 0;
  const double* prev = nullptr;
  const double home[2] = {startX, startY};
  if (fromStart) prev = home;
  for (size_t k = 0; k < p.order.size(); ++k) {
    const int32_t s = p.order[k];
    const double* entry = ends + 4 * s + (p.reversed[k] ? 2 : 0);
    const double* exit = ends + 4 * s + (p.reversed[k] ? 0 : 2);
    if (prev) total += Dist(prev, entry);
    prev = exit;
  }
  return total;
}

}  // namespace appel
