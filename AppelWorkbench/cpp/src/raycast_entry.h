// The ray kernels' entry points for one instruction set: raycast.cpp declares them for SSE2 and for AVX2
// (APPEL_RAY_ISA names the namespace, APPEL_RAY_TARGET the target attribute) and dispatches to them at
// run time; raycast_kernel_sse2.cpp and raycast_kernel_avx2.cpp define them.
#include "appel/lightgrid.h"
#include "appel/raycast.h"

namespace appel {
namespace APPEL_RAY_ISA {

APPEL_RAY_TARGET bool Intersect(const RayTrees& trees, const Point3& o, const Vector3& d, double tMax, RayHit* hit);
APPEL_RAY_TARGET bool Occluded(const RayTrees& trees, const Point3& o, const Vector3& d, double tMax, int32_t excludeA,
                               int32_t excludeB);
APPEL_RAY_TARGET int32_t CountHits(const RayTrees& trees, const Point3& o, const Vector3& d, double tMax);
APPEL_RAY_TARGET int64_t IntersectRange(const RayTrees& trees, const double* o, const double* d, const double* tMax,
                                        const int32_t* order, int64_t begin, int64_t end, int32_t* face, int32_t* tri,
                                        double* t, double* point, double* pError);
APPEL_RAY_TARGET void ShadowOriginsRange(const RayTrees& trees, const double* o, const double* d, bool toTarget,
                                         const int32_t* exclude, int excludeCols, const double* pError, int64_t begin,
                                         int64_t end, double* starts);
APPEL_RAY_TARGET void ShearRaysRange(const double* o, const double* d, size_t n, ShearedRay* out);
APPEL_RAY_TARGET int64_t OccludedRange(const RayTrees& trees, const double* o, const double* d, bool toTarget,
                                       const int32_t* exclude, int excludeCols, const double* pError,
                                       const int32_t* order, int64_t begin, int64_t end, uint8_t* out);
APPEL_RAY_TARGET void CountHitsRange(const RayTrees& trees, const double* o, const double* d, const double* tMax,
                                     int64_t begin, int64_t end, int32_t* out);
APPEL_RAY_TARGET void OccludedGridRange(const RayTrees& trees, const LightGrid& grid, const TriangleRecord* prims,
                                        const ShearedRay& dir, const double* o, const double* d,
                                        const int32_t* exclude, int excludeCols, const double* pError,
                                        int64_t begin, int64_t end, uint8_t* out);

}  // namespace APPEL_RAY_ISA
}  // namespace appel
