// Bounding-volume hierarchy over triangles in double precision, built with the binned surface-area heuristic.
#pragma once
#include <cstdint>
#include <vector>

#include "appel/vecmath.h"

namespace appel {

/// Axis-aligned box. Built from exact vertex coordinates (min/max round nothing), so it is conservative.
struct Bounds3 {
  Point3 lo{1e308, 1e308, 1e308}, hi{-1e308, -1e308, -1e308};
  void Grow(const Point3& p) {  // plain compares (std::fmin is a libm call without -ffast-math)
    lo = {p.x < lo.x ? p.x : lo.x, p.y < lo.y ? p.y : lo.y, p.z < lo.z ? p.z : lo.z};
    hi = {p.x > hi.x ? p.x : hi.x, p.y > hi.y ? p.y : hi.y, p.z > hi.z ? p.z : hi.z};
  }
  void Grow(const Bounds3& b) { Grow(b.lo); Grow(b.hi); }
  bool Empty() const { return lo.x > hi.x; }
  double HalfArea() const {
    if (Empty()) return 0;
    Vector3 d = hi - lo;
    return d.x * d.y + d.y * d.z + d.z * d.x;
  }
};

/// One node in 64 bytes. Interior: children at first and first+1 (count == 0). Leaf: count triangles
/// starting at `first` in the leaf-ordered triangle list.
struct alignas(64) BvhNode {
  double bounds[6];  // lo x, y, z then hi x, y, z
  int32_t first;
  int32_t count;
};

/// Build result: nodes (root at 0) and the triangle index of each leaf slot.
struct Bvh {
  std::vector<BvhNode> nodes;
  std::vector<int32_t> order;
  int depth = 0;
};

/// A BVH reference: a (possibly clipped) box around one triangle.
struct PrimRef {
  Bounds3 box;
  int32_t prim;
};

/// Early split clipping (Ernst & Greiner 2007): long triangles (CAD slivers across a whole face) are
/// cut into references whose boxes are the bounds of the triangle clipped to halves of its box, until
/// no box is longer than maxExtent (or maxDepth halvings). The boxes are grown by their rounding
/// error, so together they always cover the triangle.
std::vector<PrimRef> SplitTriangles(const std::vector<Point3>& corners, double maxExtent, int maxDepth = 6);

/// Binned SAH build over triangle boxes; leaves of at most maxLeaf (2 measured best here: fewer
/// triangle tests outweigh the deeper tree).
Bvh BuildBvh(const std::vector<Bounds3>& primBounds, int maxLeaf = 2);

}  // namespace appel
