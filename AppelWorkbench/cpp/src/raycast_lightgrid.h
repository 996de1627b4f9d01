// Shadow rays toward a distant light traced through a LightGrid, compiled once per instruction set after raycast_kernel.h (the same origins, exclusions and triangle test as the BVH path).
// Before including: APPEL_RAY_ISA and APPEL_RAY_TARGET as for raycast_kernel.h.

namespace appel {
namespace APPEL_RAY_ISA {

#define APPEL_RAY_INLINE __attribute__((always_inline)) inline APPEL_RAY_TARGET

typedef float v4f __attribute__((vector_size(16)));
typedef int32_t v4i __attribute__((vector_size(16)));

/// Whether the ray (the grid's direction; okx, oky, okz its origin's components) hits a triangle of
/// tris on a face other than exA / exB. cell: its origin's cell; point: the origin's projection
/// (x, y) as floats, (x up, y up, -(x down), -(y down)); near: its depth rounded down. The entries of
/// the cell come farthest first: the scan stops at the first one no farther than the origin; an
/// entry whose box misses the point is passed over (floats rounded outward on both sides, so it
/// passes over nothing the double compare would keep). The rest go through HitTriangle with
/// tMax = inf, as AnyHitVisit does them: the BVH's answer.
APPEL_RAY_INLINE bool GridOccluded(const LightGrid& grid, const TriangleRecord* tris, const ShearedRay& ray,
                                   int32_t cell, __m128 point, float near, int32_t exA, int32_t exB) {
  for (const LightGridEntry *e = grid.Begin(cell), *end = grid.End(cell); e != end; ++e) {
    if (e->far <= near) break;
    if (_mm_movemask_ps(_mm_cmplt_ps(point, _mm_loadu_ps(e->box)))) continue;  // a box side misses
    const TriangleRecord& tri = tris[e->tri];
    if (tri.face == exA || tri.face == exB) continue;
    RayHit h;
    if (HitTriangle(ray, tri.p0, tri.p1, tri.p2, kInf, &h)) return true;
  }
  return false;
}

/// Floats no less (Up4) / no greater (Down4) than each lane of v (finite, |v| < 1e38): v moved out by
/// 2^-22 of itself and 1e-30, more than the conversion's rounding (half a float ulp, 2^-24 of v;
/// 2^-150 at the bottom of the float range).
APPEL_RAY_INLINE v4f Up4(v4d v) { return __builtin_convertvector(v + Abs4(v) * Splat(0x1p-22) + Splat(1e-30), v4f); }
APPEL_RAY_INLINE v4f Down4(v4d v) { return __builtin_convertvector(v - Abs4(v) * Splat(0x1p-22) - Splat(1e-30), v4f); }

/// LightGrid::Cell's index per axis for four coordinates (the same operations: monotone, clamped).
APPEL_RAY_INLINE v4i CellIndex4(v4d v, double origin, double inv, int32_t cells) {
  v4d c = (v - Splat(origin)) * Splat(inv);
  const v4d zero = Splat(0.0), last = Splat(static_cast<double>(cells - 1));
  c = c > zero ? c : zero;
  c = c < last ? c : last;
  return __builtin_convertvector(c, v4i);
}

/// Shadow rays [begin, end) in direction mode, every direction the grid's (bit for bit; dir its setup):
/// each origin moved off its start face four at a time (ShadowLanes4, as OccludedRays does), projected
/// four at a time, then through the grid; an origin the grid does not cover (Covers) goes through the
/// BVH alone.
template <int kCols>
APPEL_RAY_INLINE void OccludedGridRays(const RayTrees& trees, const LightGrid& grid, const TriangleRecord* prims,
                                       const ShearedRay& dir, const double* o, const double* d,
                                       const int32_t* exclude, const double* pError, int64_t begin, int64_t end,
                                       uint8_t* out) {
  ShearedRay ray = dir;  // the direction's setup; per ray only the origin changes
  const v4d sx = Splat(grid.Sx()), sy = Splat(grid.Sy()), reach = Splat(grid.Reach());
  const int kx = grid.Kx(), ky = grid.Ky(), kz = grid.Kz();
  const bool negZ = grid.NegZ();
  const v4d wx = Splat(d[0]), wy = Splat(d[1]), wz = Splat(d[2]);
  const uint32_t faceCount = static_cast<uint32_t>(trees.faceCount);
  const v4i nx = {grid.CellsX(), grid.CellsX(), grid.CellsX(), grid.CellsX()};
  for (int64_t i0 = begin; i0 < end; i0 += 4) {
    const int n = static_cast<int>(std::min<int64_t>(4, end - i0));
    int64_t index[4];
    for (int k = 0; k < 4; ++k) index[k] = i0 + (k < n ? k : n - 1);
    // ShadowLanes4 in direction mode, with the one direction splatted instead of gathered (the same bits).
    v4d p[3];
    int32_t exA[4], exB[4], normalOf[4];
    Gather3(o, index, p[0], p[1], p[2]);
    const int lanes = StartFaces4<kCols>(exclude, index, faceCount, exA, exB, normalOf);
    ShadowStarts4(trees, pError, index, lanes, normalOf, p[0], p[1], p[2], wx, wy, wz);
    // LightGrid::ProjectX / ProjectY / Depth / Cell and Covers, four lanes at once (the same operations).
    const v4d okx = p[kx], oky = p[ky], okz = p[kz];
    const v4d X = okx - sx * okz, Y = oky - sy * okz, Z = negZ ? -okz : okz;
    const v4l inside = (Abs4(p[0]) <= reach) & (Abs4(p[1]) <= reach) & (Abs4(p[2]) <= reach);
    const int covered = SignMask(inside);
    const v4i cell = CellIndex4(Y, grid.Y0(), grid.InvY(), grid.CellsY()) * nx +
                     CellIndex4(X, grid.X0(), grid.InvX(), grid.CellsX());
    // Per lane (x up, y up, -(x down), -(y down)): the four vectors transposed.
    __m128 pt[4] = {Up4(X), Up4(Y), -Down4(X), -Down4(Y)};
    _MM_TRANSPOSE4_PS(pt[0], pt[1], pt[2], pt[3]);
    const v4f near = Down4(Z);
    for (int k = 0; k < n; ++k) {
      ray.okx = okx[k];
      ray.oky = oky[k];
      ray.okz = okz[k];
      bool blocked;
      if (covered >> k & 1) {
        blocked = GridOccluded(grid, prims, ray, cell[k], pt[k], near[k], exA[k], exB[k]);
      } else {
        ray.o = Point3(p[0][k], p[1][k], p[2][k]);
        AnyHitVisit visit(exA[k], exB[k]);
        double tMax = kInf;
        Traverse<false>(trees, ray, tMax, visit);
        blocked = visit.blocked;
      }
      out[i0 + k] = blocked ? 1 : 0;
    }
  }
}

APPEL_RAY_TARGET void OccludedGridRange(const RayTrees& trees, const LightGrid& grid, const TriangleRecord* prims,
                                        const ShearedRay& dir, const double* o, const double* d,
                                        const int32_t* exclude, int excludeCols, const double* pError,
                                        int64_t begin, int64_t end, uint8_t* out) {
  if (excludeCols >= 2) OccludedGridRays<2>(trees, grid, prims, dir, o, d, exclude, pError, begin, end, out);
  else if (excludeCols == 1) OccludedGridRays<1>(trees, grid, prims, dir, o, d, exclude, pError, begin, end, out);
  else OccludedGridRays<0>(trees, grid, prims, dir, o, d, exclude, pError, begin, end, out);
}

#undef APPEL_RAY_INLINE

}  // namespace APPEL_RAY_ISA
}  // namespace appel
