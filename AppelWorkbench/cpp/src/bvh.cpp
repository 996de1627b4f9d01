// Binned SAH build of the double-precision BVH (Wald 2007 style binning, 16 bins per axis).
#include "appel/bvh.h"

#include <algorithm>
#include <array>

namespace appel {
namespace {

constexpr int kBins = 16;
constexpr double kTraversalCost = 1.0;   // relative to one triangle test
constexpr double kTriangleCost = 1.0;
constexpr int kMedianDepth = 200;
constexpr double kSliverRatio = 8;    // box half-area over piece area that makes a sliver
constexpr double kSliverStop = 64;    // slivers are cut down to maxExtent / kSliverStop  // depth <= 200 + log2(n) < the traversal stack

struct Task {
  int32_t node, begin, end, depth;
};

Point3 Centroid(const Bounds3& b) { return (b.lo + b.hi) * 0.5; }

// Sutherland-Hodgman: the part of polygon `in` with p[axis] <= c (keepBelow) or >= c.
int ClipPolygon(const Point3* in, int n, int axis, double c, bool keepBelow, Point3* out) {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const Point3& a = in[i];
    const Point3& b = in[(i + 1) % n];
    const double da = keepBelow ? c - a[axis] : a[axis] - c;
    const double db = keepBelow ? c - b[axis] : b[axis] - c;
    if (da >= 0) out[m++] = a;
    if ((da >= 0) != (db >= 0)) {
      const double s = da / (da - db);
      Point3 q = a + (b - a) * s;
      q[axis] = c;
      out[m++] = q;
    }
  }
  return m;
}

void SplitRef(const Point3* poly, int n, int32_t prim, double maxExtent, int depth, std::vector<PrimRef>& out) {
  Bounds3 box;
  double mag = 0;
  for (int i = 0; i < n; ++i) {
    box.Grow(poly[i]);
    mag = std::max(mag, MaxComponent(Abs(poly[i])));
  }
  const Vector3 ext = box.hi - box.lo;
  const int axis = MaxDimension(ext);
  // Split long pieces, and slivers whose box is much larger than the piece (fans of thin triangles).
  Vector3 areaVec;
  for (int i = 1; i + 1 < n; ++i) areaVec = areaVec + Cross(poly[i] - poly[0], poly[i + 1] - poly[0]);
  const double area = 0.5 * Length(areaVec);
  const bool sliver = box.HalfArea() > kSliverRatio * area && ext[axis] > maxExtent / kSliverStop;
  if (depth == 0 || (ext[axis] <= maxExtent && !sliver)) {
    // Clipped vertices carry interpolation rounding: grow the box by a bound of it.
    const double g = 4 * Gamma(4) * mag;
    box.lo = box.lo - Vector3(g, g, g);
    box.hi = box.hi + Vector3(g, g, g);
    out.push_back({box, prim});
    return;
  }
  const double c = 0.5 * (box.lo[axis] + box.hi[axis]);
  Point3 part[12];
  for (int side = 0; side < 2; ++side) {
    const int m = ClipPolygon(poly, n, axis, c, side == 0, part);
    if (m >= 3) SplitRef(part, m, prim, maxExtent, depth - 1, out);
  }
}

}  // namespace

std::vector<PrimRef> SplitTriangles(const std::vector<Point3>& corners, double maxExtent, int maxDepth) {
  std::vector<PrimRef> refs;
  const size_t n = corners.size() / 3;
  refs.reserve(n + n / 2);
  for (size_t i = 0; i < n; ++i) {
    Bounds3 box;
    for (int k = 0; k < 3; ++k) box.Grow(corners[3 * i + k]);
    const Vector3 ext = box.hi - box.lo;
    const double area = 0.5 * Length(Cross(corners[3 * i + 1] - corners[3 * i], corners[3 * i + 2] - corners[3 * i]));
    if (MaxComponent(ext) <= maxExtent && !(box.HalfArea() > kSliverRatio * area && MaxComponent(ext) > maxExtent / kSliverStop)) {
      refs.push_back({box, static_cast<int32_t>(i)});
      continue;
    }
    SplitRef(&corners[3 * i], 3, static_cast<int32_t>(i), maxExtent, maxDepth, refs);
  }
  return refs;
}

Bvh BuildBvh(const std::vector<Bounds3>& primBounds, int maxLeaf) {
  Bvh bvh;
  const int32_t n = static_cast<int32_t>(primBounds.size());
  bvh.order.resize(n);
  for (int32_t i = 0; i < n; ++i) bvh.order[i] = i;
  std::vector<Point3> centroid(n);
  for (int32_t i = 0; i < n; ++i) centroid[i] = Centroid(primBounds[i]);
  bvh.nodes.reserve(n > 0 ? 2 * n : 1);
  bvh.nodes.push_back(BvhNode{});
  std::vector<Task> stack{{0, 0, n, 1}};
  while (!stack.empty()) {
    Task task = stack.back();
    stack.pop_back();
    bvh.depth = std::max(bvh.depth, task.depth);
    Bounds3 box, cbox;
    for (int32_t i = task.begin; i < task.end; ++i) {
      box.Grow(primBounds[bvh.order[i]]);
      cbox.Grow(centroid[bvh.order[i]]);
    }
    BvhNode& node = bvh.nodes[task.node];
    for (int k = 0; k < 3; ++k) {
      node.bounds[k] = box.Empty() ? 0 : box.lo[k];
      node.bounds[3 + k] = box.Empty() ? -1 : box.hi[k];
    }
    const int32_t count = task.end - task.begin;
    auto makeLeaf = [&]() {
      BvhNode& leaf = bvh.nodes[task.node];
      leaf.first = task.begin;
      leaf.count = count;
    };
    if (count <= 2) { makeLeaf(); continue; }
    // Choose the split: the bin boundary with the lowest SAH cost over the three axes.
    double bestCost = 1e308;
    int bestAxis = -1, bestBin = -1;
    // Fewer bins for small nodes: the bin sweep, not the primitives, dominates there.
    const int nBins = std::min(kBins, std::max(4, static_cast<int>(count)));
    for (int axis = 0; axis < 3; ++axis) {
      const double extent = cbox.hi[axis] - cbox.lo[axis];
      if (!(extent > 0)) continue;
      std::array<Bounds3, kBins> bins;
      std::array<int32_t, kBins> binCount{};
      const double scale = nBins / extent;
      for (int32_t i = task.begin; i < task.end; ++i) {
        const int32_t p = bvh.order[i];
        // Clamp before converting: with extreme coordinates (1e308, subnormals) the product can be
        // inf or NaN, and converting those to int is undefined (fuzz_raycast found it).
        const double f = (centroid[p][axis] - cbox.lo[axis]) * scale;
        const int b = f > 0 ? (f < nBins - 1 ? static_cast<int>(f) : nBins - 1) : 0;
        bins[b].Grow(primBounds[p]);
        ++binCount[b];
      }
      std::array<double, kBins> leftArea{};
      std::array<int32_t, kBins> leftCount{};
      Bounds3 acc;
      int32_t cnt = 0;
      for (int b = 0; b < nBins - 1; ++b) {
        acc.Grow(bins[b]);
        cnt += binCount[b];
        leftArea[b] = acc.HalfArea();
        leftCount[b] = cnt;
      }
      acc = Bounds3{};
      cnt = 0;
      for (int b = nBins - 1; b > 0; --b) {
        acc.Grow(bins[b]);
        cnt += binCount[b];
        if (leftCount[b - 1] == 0 || cnt == 0) continue;
        const double cost = leftArea[b - 1] * leftCount[b - 1] + acc.HalfArea() * cnt;
        if (cost < bestCost) { bestCost = cost; bestAxis = axis; bestBin = b; }
      }
    }
    const double leafCost = kTriangleCost * count * box.HalfArea();
    const double splitCost = kTraversalCost * box.HalfArea() + kTriangleCost * bestCost;
    int32_t mid;
    if (task.depth >= kMedianDepth && count > maxLeaf) {
      // Deep, skewed trees: median splits from here keep the depth (and traversal stack) bounded.
      mid = task.begin + count / 2;
      const int axis = MaxDimension(cbox.hi - cbox.lo);
      std::nth_element(bvh.order.data() + task.begin, bvh.order.data() + mid, bvh.order.data() + task.end,
                       [&](int32_t a, int32_t b) { return centroid[a][axis] < centroid[b][axis]; });
    } else if (bestAxis < 0 || (count <= maxLeaf && splitCost >= leafCost)) {
      if (count <= maxLeaf || bestAxis >= 0) { makeLeaf(); continue; }
      // All centroids coincide: split the list in halves to bound leaf size.
      mid = task.begin + count / 2;
    } else {
      const double scale = nBins / (cbox.hi[bestAxis] - cbox.lo[bestAxis]);
      const double lo = cbox.lo[bestAxis];
      auto* it = std::partition(bvh.order.data() + task.begin, bvh.order.data() + task.end, [&](int32_t p) {
        const double f = (centroid[p][bestAxis] - lo) * scale;  // clamped as in the binning above
        const int b = f > 0 ? (f < nBins - 1 ? static_cast<int>(f) : nBins - 1) : 0;
        return b < bestBin;
      });
      mid = static_cast<int32_t>(it - bvh.order.data());
      if (mid == task.begin || mid == task.end) mid = task.begin + count / 2;
    }
    const int32_t left = static_cast<int32_t>(bvh.nodes.size());
    bvh.nodes.push_back(BvhNode{});
    bvh.nodes.push_back(BvhNode{});
    bvh.nodes[task.node].first = left;
    bvh.nodes[task.node].count = 0;
    stack.push_back({left + 1, mid, task.end, task.depth + 1});
    stack.push_back({left, task.begin, mid, task.depth + 1});
  }
  return bvh;
}

}  // namespace appel
