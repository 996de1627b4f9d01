// The ray kernels for the x86-64 baseline (SSE2), and the public single-triangle functions built on them.
// Each instruction set's kernels are a translation unit of their own, so the two compile in parallel
// (one file holding both took 9 minutes under ASan + UBSan, the longest step of CI).
#include "raycast_kernel_isa.h"

#define APPEL_RAY_ISA sse2
#define APPEL_RAY_TARGET
#include "raycast_entry.h"
#include "raycast_kernel.h"
#include "raycast_lightgrid.h"

namespace appel {

bool IntersectTriangle(const ShearedRay& r, const Point3& p0, const Point3& p1, const Point3& p2, double tMax,
                       RayHit* hit) {
  return sse2::HitTriangle(r, p0, p1, p2, tMax, hit);
}

Vector3 HitPointError(const TriangleRecord& tri, double b0, double b1, double b2) {
  return sse2::PointError(tri, b0, b1, b2);
}

Point3 OffsetRayOrigin(const Point3& p, const Vector3& pError, const Vector3& n, const Vector3& w) {
  return sse2::OffsetOrigin(p, pError, n, w);
}

}  // namespace appel
