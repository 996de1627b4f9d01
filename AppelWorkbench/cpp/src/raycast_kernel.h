// Ray kernels compiled once per instruction set (raycast.cpp includes this file for SSE2 and for AVX2): the watertight triangle test, the hit rules and the BVH traversals.
// Before including: APPEL_RAY_ISA names the namespace, APPEL_RAY_TARGET is the function attribute
// (empty for the baseline, __attribute__((target("avx2"))) for AVX2). The arithmetic is the same
// IEEE double arithmetic in both (no FMA, -ffp-contract=off), so both give bit-identical answers.

namespace appel {
namespace APPEL_RAY_ISA {

#define APPEL_RAY_INLINE __attribute__((always_inline)) inline APPEL_RAY_TARGET
#ifdef APPEL_RAY_STATS  // profiling builds only (the callgrind harness): node visits and triangle tests
extern long long rayStatNodes, rayStatTris;
#define APPEL_RAY_COUNT(c) ++(c)
#else
#define APPEL_RAY_COUNT(c) (void)0
#endif

// Tie-break for a zero edge function: the ray is perturbed symbolically by (eps, eps^2) in the sheared
// plane; the triangle owns the edge F->T when the perturbed ray passes on its interior side. The two
// triangles sharing an edge traverse it in opposite directions, so exactly one owns it; around a
// vertex exactly one triangle of a fan that covers it owns it. s is the sign of the edge functions
// inside the triangle (s > 0: interior to the right of each directed edge).
APPEL_RAY_INLINE bool OwnsEdge(double fx, double fy, double tx, double ty, int s) {
  const double o = s > 0 ? -1.0 : 1.0;
  const double ex = (tx - fx) * o, ey = (ty - fy) * o;
  return ey < 0 || (ey == 0 && ex > 0);
}

APPEL_RAY_INLINE double Max3(double a, double b, double c) {
  const double m = a > b ? a : b;
  return m > c ? m : c;
}

APPEL_RAY_INLINE bool HitTriangle(const ShearedRay& r, const Point3& p0, const Point3& p1, const Point3& p2,
                                  double tMax, RayHit* hit) {
  APPEL_RAY_COUNT(rayStatTris);
  // Translate to the ray origin, permute and shear so the ray runs along +z from (0,0,0) (WBW 2013).
  // Only the permuted components are formed (the same subtractions, no per-triangle arrays).
  static_assert(sizeof(Point3) == 3 * sizeof(double), "Point3 is three packed doubles");
  const double* P0 = reinterpret_cast<const double*>(&p0);
  const double* P1 = reinterpret_cast<const double*>(&p1);
  const double* P2 = reinterpret_cast<const double*>(&p2);
  const double Bx = P1[r.kx] - r.okx, By = P1[r.ky] - r.oky, Bz = P1[r.kz] - r.okz;
  const double Cx = P2[r.kx] - r.okx, Cy = P2[r.ky] - r.oky, Cz = P2[r.kz] - r.okz;
  const double bx = Bx - r.sx * Bz, by = By - r.sy * Bz;
  const double cx = Cx - r.sx * Cz, cy = Cy - r.sy * Cz;
  // 2D edge functions; their signs decide, exactly: a sign is certain when the value exceeds its
  // rounding-error bound, otherwise exact arithmetic decides. Reject as soon as two certain signs differ.
  const double u1 = cx * by, u2 = cy * bx;
  double U = u1 - u2;
  const double gu = Gamma(3) * (std::fabs(u1) + std::fabs(u2));
  const int cu = U > gu ? 1 : (U < -gu ? -1 : 0);
  const double Ax = P0[r.kx] - r.okx, Ay = P0[r.ky] - r.oky, Az = P0[r.kz] - r.okz;
  const double ax = Ax - r.sx * Az, ay = Ay - r.sy * Az;
  const double v1 = ax * cy, v2 = ay * cx;
  double V = v1 - v2;
  const double gv = Gamma(3) * (std::fabs(v1) + std::fabs(v2));
  const int cv = V > gv ? 1 : (V < -gv ? -1 : 0);
  if (cu * cv < 0) return false;
  const double w1 = bx * ay, w2 = by * ax;
  double W = w1 - w2;
  const double gw = Gamma(3) * (std::fabs(w1) + std::fabs(w2));
  const int cw = W > gw ? 1 : (W < -gw ? -1 : 0);
  if (cw * cu < 0 || cw * cv < 0) return false;
  const int sU = cu ? cu : SignOfDifferenceOfProducts(cx, by, cy, bx);
  const int sV = cv ? cv : SignOfDifferenceOfProducts(ax, cy, ay, cx);
  const int sW = cw ? cw : SignOfDifferenceOfProducts(bx, ay, by, ax);
  if ((sU < 0 || sV < 0 || sW < 0) && (sU > 0 || sV > 0 || sW > 0)) return false;
  const int s = sU != 0 ? sU : (sV != 0 ? sV : sW);
  if (s == 0) return false;  // the triangle is seen edge-on
  // Fixed tie-break on edges and vertices the ray passes exactly through.
  if (sU == 0 && !OwnsEdge(bx, by, cx, cy, s)) return false;  // edge B->C
  if (sV == 0 && !OwnsEdge(cx, cy, ax, ay, s)) return false;  // edge C->A
  if (sW == 0 && !OwnsEdge(ax, ay, bx, by, s)) return false;  // edge A->B
  if (sU * U <= 0) U = 0;
  if (sV * V <= 0) V = 0;
  if (sW * W <= 0) W = 0;
  const double det = U + V + W;
  if (det == 0) return false;
  // Scaled hit distance, compared without dividing; then the rounding-error bound of t (pbrt-v4).
  const double az = r.sz * Az, bz = r.sz * Bz, cz = r.sz * Cz;
  const double T = U * az + V * bz + W * cz;
  if (det < 0 && (T >= 0 || T < tMax * det)) return false;
  if (det > 0 && (T <= 0 || T > tMax * det)) return false;
  const double invDet = 1.0 / det;
  const double t = T * invDet;
  if (!(t < tMax)) return false;
  const double maxZt = Max3(std::fabs(az), std::fabs(bz), std::fabs(cz));
  const double maxXt = Max3(std::fabs(ax), std::fabs(bx), std::fabs(cx));
  const double maxYt = Max3(std::fabs(ay), std::fabs(by), std::fabs(cy));
  const double deltaZ = Gamma(3) * maxZt;
  const double deltaX = Gamma(5) * (maxXt + maxZt), deltaY = Gamma(5) * (maxYt + maxZt);
  const double deltaE = 2 * (Gamma(2) * maxXt * maxYt + deltaY * maxXt + deltaX * maxYt);
  const double maxE = Max3(std::fabs(U), std::fabs(V), std::fabs(W));
  const double deltaT = 3 * (Gamma(3) * maxE * maxZt + deltaE * maxZt + deltaZ * maxE) * std::fabs(invDet);
  if (t <= deltaT) return false;
  hit->t = t;
  hit->tErr = deltaT;
  hit->b0 = U * invDet;
  hit->b1 = V * invDet;
  hit->b2 = W * invDet;
  return true;
}

// ---- What a query does at each triangle a traversal reaches (return true: stop) ----------------------

/// The nearest hit. Hits whose t agree within their error bounds (a ray through an edge where a front
/// and a back face meet, i.e. a contour) resolve to the front-facing one; equal t and sides: the lower
/// triangle index (so the answer does not depend on the order the traversal meets them).
struct FirstHitVisit {
  const ShearedRay& ray;
  const TriangleRecord* tris;
  bool found = false;
  RayHit best;
  FirstHitVisit(const ShearedRay& r, const TriangleRecord* t) : ray(r), tris(t) {}
  APPEL_RAY_INLINE bool operator()(const TriangleRecord& tri, double& tm) {
    RayHit h;
    if (!HitTriangle(ray, tri.p0, tri.p1, tri.p2, tm, &h)) return false;
    h.front = Dot(Cross(tri.p1 - tri.p0, tri.p2 - tri.p0), ray.d) < 0;
    bool take = !found;
    if (found) {
      const double tol = h.tErr + best.tErr;
      if (h.t < best.t - tol) take = true;
      else if (h.t <= best.t + tol)
        take = (h.front && !best.front) ||
               (h.front == best.front && (h.t < best.t || (h.t == best.t && tri.tri < best.tri)));
    }
    if (take) {
      h.slot = static_cast<int32_t>(&tri - tris);
      h.tri = tri.tri;
      h.face = tri.face;
      best = h;
      found = true;
      // Keep looking just past the hit for a coincident front face (the tie above).
      const double reach = best.t + 2 * best.tErr;
      tm = reach < tm ? reach : tm;
    }
    return false;
  }
};

/// Any hit on a face other than the excluded ones.
struct AnyHitVisit {
  const ShearedRay& ray;
  int32_t excludeA, excludeB;
  bool blocked = false;
  AnyHitVisit(const ShearedRay& r, int32_t a, int32_t b) : ray(r), excludeA(a), excludeB(b) {}
  APPEL_RAY_INLINE bool operator()(const TriangleRecord& tri, double& tm) {
    if (tri.face == excludeA || tri.face == excludeB) return false;
    RayHit h;
    if (HitTriangle(ray, tri.p0, tri.p1, tri.p2, tm, &h)) { blocked = true; return true; }
    return false;
  }
};

/// Every crossing, each triangle once (a split triangle sits in several leaves).
struct CountVisit {
  const ShearedRay& ray;
  int32_t small[32];
  int32_t nSmall = 0;
  std::vector<int32_t> more;
  explicit CountVisit(const ShearedRay& r) : ray(r) {}
  APPEL_RAY_INLINE bool operator()(const TriangleRecord& tri, double& tm) {
    RayHit h;
    if (!HitTriangle(ray, tri.p0, tri.p1, tri.p2, tm, &h)) return false;
    if (std::find(small, small + nSmall, tri.tri) != small + nSmall) return false;
    if (std::find(more.begin(), more.end(), tri.tri) != more.end()) return false;
    if (nSmall < 32) small[nSmall++] = tri.tri;
    else more.push_back(tri.tri);
    return false;
  }
  int32_t Count() const { return nSmall + static_cast<int32_t>(more.size()); }
};

// ---- Traversals ------------------------------------------------------------------------------------

typedef double v2d __attribute__((vector_size(16)));
typedef double v4d __attribute__((vector_size(32)));
typedef long long v4l __attribute__((vector_size(32)));

constexpr double kGrow = 1 + 2 * Gamma(3);  // Ize 2013: robust slab test in floating point

/// Binary BVH (PairNode: both children in one 2-wide test), nearer child first. The reference path.
template <typename Visitor>
APPEL_RAY_INLINE void TraverseBinary(const PairNode* nodes, const TriangleRecord* tris, const ShearedRay& ray,
                                     double& tMax, Visitor& visit) {
  const v2d ox = {ray.o.x, ray.o.x}, oy = {ray.o.y, ray.o.y}, oz = {ray.o.z, ray.o.z};
  const v2d ix = {ray.invD.x, ray.invD.x}, iy = {ray.invD.y, ray.invD.y}, iz = {ray.invD.z, ray.invD.z};
  const v2d ixf = ix * kGrow, iyf = iy * kGrow, izf = iz * kGrow;
  const v2d zero = {0.0, 0.0};
  // Per ray, the byte offsets of the near and far slab planes of each axis inside a PairNode.
  const size_t loOff = offsetof(PairNode, lo), hiOff = offsetof(PairNode, hi), axisBytes = sizeof(v2d);
  const size_t nx = (ray.negX ? hiOff : loOff), fx = (ray.negX ? loOff : hiOff);
  const size_t ny = (ray.negY ? hiOff : loOff) + axisBytes, fy = (ray.negY ? loOff : hiOff) + axisBytes;
  const size_t nz = (ray.negZ ? hiOff : loOff) + 2 * axisBytes, fz = (ray.negZ ? loOff : hiOff) + 2 * axisBytes;
  struct Entry { ChildRef ref; double tNear; };
  Entry stack[kMaxStack];
  int sp = 0;
  int32_t idx = 0, child, count;
  for (;;) {
    const PairNode& n = nodes[idx];
    APPEL_RAY_COUNT(rayStatNodes);
    // Both children's slabs at once. NaN (origin on the slab plane of a zero direction component)
    // leaves the interval unchanged: max/min below return their second operand on NaN.
    const char* base = reinterpret_cast<const char*>(&n);
    const v2d txn = (*reinterpret_cast<const v2d*>(base + nx) - ox) * ix;
    const v2d txf = (*reinterpret_cast<const v2d*>(base + fx) - ox) * ixf;
    const v2d tyn = (*reinterpret_cast<const v2d*>(base + ny) - oy) * iy;
    const v2d tyf = (*reinterpret_cast<const v2d*>(base + fy) - oy) * iyf;
    const v2d tzn = (*reinterpret_cast<const v2d*>(base + nz) - oz) * iz;
    const v2d tzf = (*reinterpret_cast<const v2d*>(base + fz) - oz) * izf;
    const v2d tm = {tMax, tMax};
    v2d tn = txn > zero ? txn : zero;
    tn = tyn > tn ? tyn : tn;
    tn = tzn > tn ? tzn : tn;
    v2d tf = txf < tm ? txf : tm;
    tf = tyf < tf ? tyf : tf;
    tf = tzf < tf ? tzf : tf;
    // An absent child has an inverted box (lo = +inf, hi = -inf): it is never hit. Bit k of the
    // mask: child k is hit (the same ordered compare as tn[k] <= tf[k]).
    const int mask = _mm_movemask_pd(_mm_cmple_pd(tn, tf));
    ChildRef next;
    if (mask == 3) {
      // Nearer child next, the farther one waits on the stack.
      const int nearK = tn[1] < tn[0];
      stack[sp++] = {n.ref[1 - nearK], tn[1 - nearK]};
      next = n.ref[nearK];
    } else if (mask) {
      next = n.ref[mask >> 1];
    } else {
      goto pop;
    }
    child = next.child;
    count = next.count;
    for (;;) {
      if (count == 0) { idx = child; break; }
      // A leaf: test its triangles, then take the next waiting child.
      for (int32_t q = child; q < child + count; ++q)
        if (visit(tris[q], tMax)) return;
    pop:
      for (;;) {
        if (sp == 0) return;
        const Entry e = stack[--sp];
        if (e.tNear <= tMax) { child = e.ref.child; count = e.ref.count; break; }
      }
    }
  }
}

/// Bit k set: lane k of a <= b (ordered: false on NaN), as tn[k] <= tf[k] in the binary path.
APPEL_RAY_INLINE int LessEqualMask(v4d a, v4d b) {
#ifdef APPEL_RAY_AVX2
  return _mm256_movemask_pd(_mm256_cmp_pd(a, b, _CMP_LE_OQ));
#else
  const __m128d a0 = {a[0], a[1]}, a1 = {a[2], a[3]}, b0 = {b[0], b[1]}, b1 = {b[2], b[3]};
  return _mm_movemask_pd(_mm_cmple_pd(a0, b0)) | (_mm_movemask_pd(_mm_cmple_pd(a1, b1)) << 2);
#endif
}

/// 4-wide BVH (WideNode: four children's boxes in one 4-wide test). kOrdered: the hit children are
/// visited nearest first (first-hit queries); otherwise in node order (any-hit and counting queries).
template <bool kOrdered, typename Visitor>
APPEL_RAY_INLINE void TraverseWide(const WideNode* nodes, const TriangleRecord* tris, const ShearedRay& ray,
                                   double& tMax, Visitor& visit) {
  const v4d ox = {ray.o.x, ray.o.x, ray.o.x, ray.o.x};
  const v4d oy = {ray.o.y, ray.o.y, ray.o.y, ray.o.y};
  const v4d oz = {ray.o.z, ray.o.z, ray.o.z, ray.o.z};
  const v4d ix = {ray.invD.x, ray.invD.x, ray.invD.x, ray.invD.x};
  const v4d iy = {ray.invD.y, ray.invD.y, ray.invD.y, ray.invD.y};
  const v4d iz = {ray.invD.z, ray.invD.z, ray.invD.z, ray.invD.z};
  const v4d ixf = ix * kGrow, iyf = iy * kGrow, izf = iz * kGrow;
  const v4d zero = {0.0, 0.0, 0.0, 0.0};
  const size_t loOff = offsetof(WideNode, lo), hiOff = offsetof(WideNode, hi), axisBytes = sizeof(v4d);
  const size_t nx = (ray.negX ? hiOff : loOff), fx = (ray.negX ? loOff : hiOff);
  const size_t ny = (ray.negY ? hiOff : loOff) + axisBytes, fy = (ray.negY ? loOff : hiOff) + axisBytes;
  const size_t nz = (ray.negZ ? hiOff : loOff) + 2 * axisBytes, fz = (ray.negZ ? loOff : hiOff) + 2 * axisBytes;
  struct Entry { ChildRef ref; double tNear; };
  Entry stack[3 * kMaxStack + 4];  // at most 3 waiting children per level
  int sp = 0;
  ChildRef cur = {0, 0};
  for (;;) {
    if (cur.count == 0) {
      // An interior node: the four children's slabs at once (the same formulas as the binary path).
      APPEL_RAY_COUNT(rayStatNodes);
      const char* base = reinterpret_cast<const char*>(&nodes[cur.child]);
      const ChildRef* ref = nodes[cur.child].ref;
      const v4d txn = (*reinterpret_cast<const v4d*>(base + nx) - ox) * ix;
      const v4d txf = (*reinterpret_cast<const v4d*>(base + fx) - ox) * ixf;
      const v4d tyn = (*reinterpret_cast<const v4d*>(base + ny) - oy) * iy;
      const v4d tyf = (*reinterpret_cast<const v4d*>(base + fy) - oy) * iyf;
      const v4d tzn = (*reinterpret_cast<const v4d*>(base + nz) - oz) * iz;
      const v4d tzf = (*reinterpret_cast<const v4d*>(base + fz) - oz) * izf;
      const v4d tm = {tMax, tMax, tMax, tMax};
      v4d tn = txn > zero ? txn : zero;
      tn = tyn > tn ? tyn : tn;
      tn = tzn > tn ? tzn : tn;
      v4d tf = txf < tm ? txf : tm;
      tf = tyf < tf ? tyf : tf;
      tf = tzf < tf ? tzf : tf;
      int mask = LessEqualMask(tn, tf);
      if (mask == 0) goto pop;
      int k = __builtin_ctz(mask);
      mask &= mask - 1;
      if (mask == 0) { cur = ref[k]; continue; }
      if (!kOrdered) {
        cur = ref[k];
        do {
          k = __builtin_ctz(mask);
          mask &= mask - 1;
          stack[sp++] = {ref[k], tn[k]};
        } while (mask);
        continue;
      }
      // Two to four children hit: the farther ones wait on the stack, farthest deepest.
      Entry e[4];
      int m = 0;
      e[m++] = {ref[k], tn[k]};
      do {
        k = __builtin_ctz(mask);
        mask &= mask - 1;
        Entry x = {ref[k], tn[k]};
        int j = m++;
        while (j > 0 && e[j - 1].tNear < x.tNear) { e[j] = e[j - 1]; --j; }
        e[j] = x;
      } while (mask);
      for (int i = 0; i + 1 < m; ++i) stack[sp++] = e[i];
      cur = e[m - 1].ref;
      continue;
    }
    // A leaf: test its triangles, then take the next waiting child.
    for (int32_t q = cur.child; q < cur.child + cur.count; ++q)
      if (visit(tris[q], tMax)) return;
  pop:
    for (;;) {
      if (sp == 0) return;
      const Entry e = stack[--sp];
      if (e.tNear <= tMax) { cur = e.ref; break; }
    }
  }
}

template <bool kOrdered, typename Visitor>
APPEL_RAY_INLINE void Traverse(const RayTrees& trees, const ShearedRay& ray, double& tMax, Visitor& visit) {
  if (trees.wide) TraverseWide<kOrdered>(trees.wide, trees.tris, ray, tMax, visit);
  else if (trees.pairs) TraverseBinary(trees.pairs, trees.tris, ray, tMax, visit);
}

// ---- Queries -----------------------------------------------------------------------------------------

APPEL_RAY_TARGET bool Intersect(const RayTrees& trees, const Point3& o, const Vector3& d, double tMax, RayHit* hit) {
  const ShearedRay ray(o, d);
  FirstHitVisit visit(ray, trees.tris);
  Traverse<true>(trees, ray, tMax, visit);
  if (visit.found) *hit = visit.best;
  return visit.found;
}

APPEL_RAY_TARGET bool Occluded(const RayTrees& trees, const Point3& o, const Vector3& d, double tMax, int32_t excludeA,
                               int32_t excludeB) {
  const ShearedRay ray(o, d);
  AnyHitVisit visit(ray, excludeA, excludeB);
  Traverse<false>(trees, ray, tMax, visit);
  return visit.blocked;
}

APPEL_RAY_TARGET int32_t CountHits(const RayTrees& trees, const Point3& o, const Vector3& d, double tMax) {
  const ShearedRay ray(o, d);
  CountVisit visit(ray);
  Traverse<false>(trees, ray, tMax, visit);
  return visit.Count();
}

APPEL_RAY_TARGET void IntersectRange(const RayTrees& trees, const double* o, const double* d, const double* tMax,
                                     int64_t begin, int64_t end, int32_t* face, int32_t* tri, double* t,
                                     double* point, double* pError) {
  for (int64_t i = begin; i < end; ++i) {
    const Point3 org(o[3 * i], o[3 * i + 1], o[3 * i + 2]);
    const Vector3 dir(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
    const ShearedRay ray(org, dir);
    double tm = tMax ? tMax[i] : kInf;
    FirstHitVisit visit(ray, trees.tris);
    Traverse<true>(trees, ray, tm, visit);
    if (visit.found) {
      const RayHit& h = visit.best;
      const TriangleRecord& rec = trees.tris[h.slot];
      const Point3 p = rec.p0 * h.b0 + rec.p1 * h.b1 + rec.p2 * h.b2;
      const Vector3 e = HitPointError(rec, h.b0, h.b1, h.b2);
      face[i] = rec.face;
      tri[i] = rec.tri;
      t[i] = h.t;
      for (int k = 0; k < 3; ++k) { point[3 * i + k] = p[k]; pError[3 * i + k] = e[k]; }
    } else {
      face[i] = -1;
      tri[i] = -1;
      t[i] = kInf;
      for (int k = 0; k < 3; ++k) { point[3 * i + k] = std::nan(""); pError[3 * i + k] = 0; }
    }
  }
}

APPEL_RAY_TARGET void OccludedRange(const RayTrees& trees, const double* o, const double* d, bool toTarget,
                                    const int32_t* exclude, int excludeCols, const double* pError, int64_t begin,
                                    int64_t end, uint8_t* out) {
  for (int64_t i = begin; i < end; ++i) {
    const Point3 p(o[3 * i], o[3 * i + 1], o[3 * i + 2]);
    const Vector3 v(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
    const int32_t exA = excludeCols > 0 ? exclude[excludeCols * i] : -1;
    const int32_t exB = excludeCols > 1 ? exclude[excludeCols * i + 1] : -1;
    const Vector3 w = toTarget ? v - p : v;
    Point3 start = p;
    if (exA >= 0 && exA < trees.faceCount) {
      const Vector3 err = pError ? Vector3(pError[3 * i], pError[3 * i + 1], pError[3 * i + 2]) : Abs(p) * Gamma(7);
      start = OffsetRayOrigin(p, err, trees.faceNormal[exA], w);
    }
    const Vector3 dir = toTarget ? v - start : v;
    const ShearedRay ray(start, dir);
    double tm = toTarget ? 1.0 : kInf;
    AnyHitVisit visit(ray, exA, exB);
    Traverse<false>(trees, ray, tm, visit);
    out[i] = visit.blocked ? 1 : 0;
  }
}

APPEL_RAY_TARGET void CountHitsRange(const RayTrees& trees, const double* o, const double* d, const double* tMax,
                                     int64_t begin, int64_t end, int32_t* out) {
  for (int64_t i = begin; i < end; ++i) {
    const Point3 org(o[3 * i], o[3 * i + 1], o[3 * i + 2]);
    const Vector3 dir(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
    out[i] = CountHits(trees, org, dir, tMax ? tMax[i] : kInf);
  }
}

#undef APPEL_RAY_INLINE
#undef APPEL_RAY_COUNT

}  // namespace APPEL_RAY_ISA
}  // namespace appel
