// Exact geometric predicates: a floating-point filter with a proven error bound, then exact
// rational arithmetic (GMP) when the filter cannot decide. Every topological decision uses these.
#pragma once
#include <cstdint>

#include "appel/vecmath.h"

namespace appel {

/// Sign of the 2x2 determinant |b-a, c-a|: +1 if a,b,c turn counter-clockwise, -1 clockwise, 0 collinear.
int Orient2d(double ax, double ay, double bx, double by, double cx, double cy);

/// Sign of the determinant |a-d, b-d, c-d|: +1 if d lies below the plane through a,b,c
/// (a,b,c counter-clockwise seen from above), -1 above, 0 coplanar. Shewchuk's convention.
int Orient3d(const Point3& a, const Point3& b, const Point3& c, const Point3& d);

/// Sign of the exact value a*b - c*d for doubles.
int SignOfDifferenceOfProducts(double a, double b, double c, double d);

/// How many predicate calls needed the exact fallback since the last reset (for reports and tests).
struct PredicateStats {
  uint64_t orient2dCalls = 0, orient2dExact = 0, orient3dCalls = 0, orient3dExact = 0;
};
PredicateStats GetPredicateStats();
void ResetPredicateStats();

}  // namespace appel
