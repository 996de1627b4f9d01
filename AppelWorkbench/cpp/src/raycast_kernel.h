// Ray kernels compiled once per instruction set (raycast_kernel_sse2.cpp and raycast_kernel_avx2.cpp include this file, each once): the watertight triangle test, the hit rules and the BVH traversals.
// Before including: APPEL_RAY_ISA names the namespace, APPEL_RAY_TARGET is the function attribute
// (empty for the baseline, __attribute__((target("avx2"))) for AVX2). The arithmetic is the same
// IEEE double arithmetic in both (no FMA, -ffp-contract=off), so both give bit-identical answers.

namespace appel {
namespace APPEL_RAY_ISA {

#define APPEL_RAY_INLINE __attribute__((always_inline)) inline APPEL_RAY_TARGET
#ifdef APPEL_RAY_STATS  // profiling builds only (the callgrind harness): node visits and triangle tests
extern long long rayStatNodes, rayStatTris, rayStatLeaves, rayStatPackets;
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

// ---- Hit points and shadow-ray origins (inlined here: a call from AVX code into SSE code that the
// dirty upper register halves slow down, e.g. after glibc's AVX-512 memcpy, cost 2x on shadow rays) --

/// Conservative rounding error of a point interpolated from barycentrics (pbrt-v4: gamma(7) |b_i p_i|).
APPEL_RAY_INLINE Vector3 PointError(const TriangleRecord& tri, double b0, double b1, double b2) {
  const Vector3 s = Abs(tri.p0 * b0) + Abs(tri.p1 * b1) + Abs(tri.p2 * b2);
  return s * Gamma(7);
}

/// std::nextafter(v, +-inf) without the libm call (bit for bit the same, NaN and infinities included).
APPEL_RAY_INLINE double NextUp(double v) {
  if (std::isinf(v) && v > 0) return v;
  if (v != v) return v;
  if (v == 0) return std::numeric_limits<double>::denorm_min();
  uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  b = v > 0 ? b + 1 : b - 1;
  std::memcpy(&v, &b, sizeof b);
  return v;
}
APPEL_RAY_INLINE double NextDown(double v) { return -NextUp(-v); }

/// The origin moved off its surface by the rounding-error bound along the normal, to the side of w,
/// rounded away (pbrt-v4 OffsetRayOrigin).
APPEL_RAY_INLINE Point3 OffsetOrigin(const Point3& p, const Vector3& pError, const Vector3& n, const Vector3& w) {
  const double dist = Dot(Abs(n), pError);
  Vector3 offset = n * dist;
  if (Dot(w, n) < 0) offset = -offset;
  Point3 po = p + offset;
  for (int i = 0; i < 3; ++i) {
    if (offset[i] > 0) po[i] = NextUp(po[i]);
    else if (offset[i] < 0) po[i] = NextDown(po[i]);
  }
  return po;
}

// ---- What a query does at each triangle a traversal reaches (return true: stop) ----------------------

/// The last few triangles a ray tested (a split triangle sits in several leaves; a ray often meets
/// two or three of its references in a row). Testing one again would give the same answer: a miss
/// stays a miss (tMax only shrinks) and a kept hit would tie with itself.
struct Mailbox {
  int32_t id[4] = {-1, -1, -1, -1};
  int next = 0;
  APPEL_RAY_INLINE bool Seen(int32_t tri) {
    if (id[0] == tri || id[1] == tri || id[2] == tri || id[3] == tri) return true;
    id[next] = tri;
    next = (next + 1) & 3;
    return false;
  }
};

/// The nearest hit. Hits whose t agree within their error bounds (a ray through an edge where a front
/// and a back face meet, i.e. a contour) resolve to the front-facing one; equal t and sides: the lower
/// triangle index (so the answer does not depend on the order the traversal meets them).
struct FirstHitVisit {
  const TriangleRecord* tris = nullptr;
  bool found = false;
  RayHit best;
  Mailbox seen;
  FirstHitVisit() = default;
  explicit FirstHitVisit(const TriangleRecord* t) : tris(t) {}
  APPEL_RAY_INLINE void Reset(const TriangleRecord* t) {
    tris = t;
    found = false;
    seen = Mailbox();
  }
  APPEL_RAY_INLINE bool operator()(const ShearedRay& ray, const TriangleRecord& tri, double& tm) {
    RayHit h;
    if (seen.Seen(tri.tri)) return false;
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
  int32_t excludeA = -1, excludeB = -1;
  bool blocked = false;
  Mailbox seen;
  AnyHitVisit() = default;
  AnyHitVisit(int32_t a, int32_t b) : excludeA(a), excludeB(b) {}
  APPEL_RAY_INLINE void Reset(int32_t a, int32_t b) {
    excludeA = a;
    excludeB = b;
    blocked = false;
    seen = Mailbox();
  }
  APPEL_RAY_INLINE bool operator()(const ShearedRay& ray, const TriangleRecord& tri, double& tm) {
    if (tri.face == excludeA || tri.face == excludeB || seen.Seen(tri.tri)) return false;
    RayHit h;
    if (HitTriangle(ray, tri.p0, tri.p1, tri.p2, tm, &h)) { blocked = true; return true; }
    return false;
  }
};

/// Every crossing, each triangle once (a split triangle sits in several leaves).
struct CountVisit {
  int32_t small[32];
  int32_t nSmall = 0;
  std::vector<int32_t> more;
  APPEL_RAY_INLINE bool operator()(const ShearedRay& ray, const TriangleRecord& tri, double& tm) {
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
constexpr double kPacketSpread = 1.0 / 32;  // packets whose beam is wider than this share of the scene go ray by ray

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
        if (visit(ray, tris[q], tMax)) return;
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

/// Bit k set: lane k of a < b (ordered).
APPEL_RAY_INLINE int LessMask(v4d a, v4d b) {
#ifdef APPEL_RAY_AVX2
  return _mm256_movemask_pd(_mm256_cmp_pd(a, b, _CMP_LT_OQ));
#else
  const __m128d a0 = {a[0], a[1]}, a1 = {a[2], a[3]}, b0 = {b[0], b[1]}, b1 = {b[2], b[3]};
  return _mm_movemask_pd(_mm_cmplt_pd(a0, b0)) | (_mm_movemask_pd(_mm_cmplt_pd(a1, b1)) << 2);
#endif
}

/// Any-hit traversals (the visitors leave tMax as it is, so no waiting child is ever culled): a
/// node's hit children that wait are one entry, the node and a mask of them, taken lowest first.
struct Waiting { int32_t node, mask; };
struct WaitingChild { int32_t node; int slot; };

/// The lowest waiting child of the top entry (waiting[sp - 1], sp > 0), removed from it; the entry
/// is popped when it was its last child.
APPEL_RAY_INLINE WaitingChild TakeWaiting(Waiting* waiting, int& sp) {
  Waiting& w = waiting[sp - 1];
  const int k = __builtin_ctz(w.mask);
  w.mask &= w.mask - 1;
  sp -= w.mask == 0;
  return {w.node, k};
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
  Entry stack[kOrdered ? 3 * kMaxStack + 4 : 1];  // at most 3 waiting children per level
  Waiting waiting[kOrdered ? 1 : kMaxStack + 1];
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
      if (!kOrdered) {
        waiting[sp] = {cur.child, mask};
        sp += mask != 0;
        cur = ref[k];
        continue;
      }
      if (mask == 0) { cur = ref[k]; continue; }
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
      if (visit(ray, tris[q], tMax)) return;
  pop:
    if (!kOrdered) {
      if (sp == 0) return;
      const WaitingChild next = TakeWaiting(waiting, sp);
      cur = nodes[next.node].ref[next.slot];
      continue;
    }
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

// ---- Packets: coherent rays traced together (Wald et al. 2001; interval culling, Boulos et al. 2006) --

constexpr int kPacket = 16;  // 8 and 32 measured worse (callgrind, bench scenes)

/// A batch's rays, sixteen at a time, structure of arrays (lanes of 4): every ray's own setup (as
/// ShearedRay::Set computes it, four rays per vector operation) and, for a packet traced together,
/// the bounds over the sixteen.
struct alignas(32) PacketRays {
  double ox[kPacket], oy[kPacket], oz[kPacket];
  double dx[kPacket], dy[kPacket], dz[kPacket];
  double ix[kPacket], iy[kPacket], iz[kPacket];
  double ixf[kPacket], iyf[kPacket], izf[kPacket];
  double tMax[kPacket];
  // The watertight test's per-ray shear (okx.. in each ray's own axis order).
  double okx[kPacket], oky[kPacket], okz[kPacket], sx[kPacket], sy[kPacket], sz[kPacket];
  int64_t rkx[kPacket], rky[kPacket], rkz[kPacket];
  // Per lane group of four, the axis order when all four share it (kx[g] < 0: they differ; the group
  // is tested ray by ray), and the sign bits of the group's inverse directions (bit k: lane k < 0).
  int kx[kPacket / 4], ky[kPacket / 4], kz[kPacket / 4];
  int signX[kPacket / 4], signY[kPacket / 4], signZ[kPacket / 4];
  int negX, negY, negZ;
  bool sameDir;  // every ray of the packet has the same inverse direction
  bool dirSet[kPacket / 4];  // lane group set up before (SetRays4 may keep what its directions gave)
  // Bounds over the packet: origins, inverse directions (near planes) and grown ones (far planes).
  double olo[3], ohi[3], ilo[3], ihi[3], iflo[3], ifhi[3];
};

APPEL_RAY_INLINE v4d Min4(v4d a, v4d b) { return a < b ? a : b; }
APPEL_RAY_INLINE v4d Max4(v4d a, v4d b) { return a > b ? a : b; }
APPEL_RAY_INLINE v4d Splat(double x) { return v4d{x, x, x, x}; }
APPEL_RAY_INLINE v4d Load4(const double* p) { v4d v; std::memcpy(&v, p, sizeof v); return v; }
APPEL_RAY_INLINE void Store4(double* p, v4d v) { std::memcpy(p, &v, sizeof v); }

APPEL_RAY_INLINE v4d Abs4(v4d x) {
  const v4l m = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
  v4l b;
  std::memcpy(&b, &x, sizeof b);
  b &= m;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

/// Bit k set: the sign bit of lane k is set (for a compare's mask: lane k true).
APPEL_RAY_INLINE int SignMask(v4d a) {
#ifdef APPEL_RAY_AVX2
  return _mm256_movemask_pd(a);
#else
  const __m128d a0 = {a[0], a[1]}, a1 = {a[2], a[3]};
  return _mm_movemask_pd(a0) | (_mm_movemask_pd(a1) << 2);
#endif
}
APPEL_RAY_INLINE int SignMask(v4l m) {
  v4d a;
  std::memcpy(&a, &m, sizeof a);  // the same bits (no type-punned reference)
  return SignMask(a);
}

/// The three doubles at a + 3 * idx[k] as lanes k of x, y, z (rays come as n x 3 arrays).
APPEL_RAY_INLINE void Gather3(const double* a, const int64_t* idx, v4d& x, v4d& y, v4d& z) {
  const double *p0 = a + 3 * idx[0], *p1 = a + 3 * idx[1], *p2 = a + 3 * idx[2], *p3 = a + 3 * idx[3];
  x = v4d{p0[0], p1[0], p2[0], p3[0]};
  y = v4d{p0[1], p1[1], p2[1], p3[1]};
  z = v4d{p0[2], p1[2], p2[2], p3[2]};
}

/// True when every lane of a holds the same bits as b's (a NaN equals the same NaN, -0 is not +0).
APPEL_RAY_INLINE bool SameBits4(v4d a, v4d b) {
  v4l x, y;
  std::memcpy(&x, &a, sizeof x);
  std::memcpy(&y, &b, sizeof y);
  const v4l differ = x != y;
  return SignMask(differ) == 0;
}

/// Rays g..g+3 of P from origins o and directions d: exactly what ShearedRay::Set computes for each
/// (the same IEEE operations lane by lane; the axis choices as compare masks and blends). A group
/// whose four directions are, bit for bit, the ones it was set up with before (shadow rays toward a
/// distant light: every packet) keeps what they gave (the divisions would give the same bits).
APPEL_RAY_INLINE void SetRays4(PacketRays& P, int g, v4d ox, v4d oy, v4d oz, v4d dx, v4d dy, v4d dz) {
  Store4(P.ox + g, ox); Store4(P.oy + g, oy); Store4(P.oz + g, oz);
  const bool again = P.dirSet[g / 4] && SameBits4(dx, Load4(P.dx + g)) && SameBits4(dy, Load4(P.dy + g)) &&
                     SameBits4(dz, Load4(P.dz + g));
  // kz = MaxDimension(|d|): x when |x| > |y| and |x| > |z|, y when not |x| > |y| but |y| > |z|, else z.
  const v4d ax = Abs4(dx), ay = Abs4(dy), az = Abs4(dz);
  const v4l xy = ax > ay, z0 = xy & (ax > az), z1 = ~xy & (ay > az);
  const v4d dkz = z0 ? dx : (z1 ? dy : dz);
  const v4d okx = z0 ? oy : (z1 ? oz : ox), oky = z0 ? oz : (z1 ? ox : oy);
  const v4l swap = dkz < Splat(0.0);  // keep the winding: kx and ky exchanged
  Store4(P.okx + g, swap ? oky : okx);
  Store4(P.oky + g, swap ? okx : oky);
  Store4(P.okz + g, z0 ? ox : (z1 ? oy : oz));
  if (again) return;
  P.dirSet[g / 4] = true;
  Store4(P.dx + g, dx); Store4(P.dy + g, dy); Store4(P.dz + g, dz);
  const v4d one = Splat(1.0), grow = Splat(kGrow);
  const v4d ix = one / dx, iy = one / dy, iz = one / dz;
  Store4(P.ix + g, ix); Store4(P.iy + g, iy); Store4(P.iz + g, iz);
  Store4(P.ixf + g, ix * grow); Store4(P.iyf + g, iy * grow); Store4(P.izf + g, iz * grow);
  const v4d dkx = z0 ? dy : (z1 ? dz : dx), dky = z0 ? dz : (z1 ? dx : dy);
  const v4d Dkx = swap ? dky : dkx, Dky = swap ? dkx : dky;
  Store4(P.sx + g, Dkx / dkz);
  Store4(P.sy + g, Dky / dkz);
  Store4(P.sz + g, z0 ? ix : (z1 ? iy : iz));
  // The axis order per lane: kz = 0 -> (1, 2), 1 -> (2, 0), 2 -> (0, 1), kx and ky exchanged on swap.
  const v4l c0 = {0, 0, 0, 0}, c1 = {1, 1, 1, 1}, c2 = {2, 2, 2, 2};
  const v4l kx0 = z0 ? c1 : (z1 ? c2 : c0), ky0 = z0 ? c2 : (z1 ? c0 : c1);
  const v4l kz = z0 ? c0 : (z1 ? c1 : c2), kx = swap ? ky0 : kx0, ky = swap ? kx0 : ky0;
  std::memcpy(P.rkx + g, &kx, sizeof kx);
  std::memcpy(P.rky + g, &ky, sizeof ky);
  std::memcpy(P.rkz + g, &kz, sizeof kz);
  const int m0 = SignMask(z0), m1 = SignMask(z1), ms = SignMask(swap);
  const bool same = (m0 == 0 || m0 == 15) && (m1 == 0 || m1 == 15) && (ms == 0 || ms == 15);
  P.kx[g / 4] = same ? static_cast<int>(kx[0]) : -1;
  P.ky[g / 4] = static_cast<int>(ky[0]);
  P.kz[g / 4] = static_cast<int>(kz[0]);
  P.signX[g / 4] = SignMask(ix);
  P.signY[g / 4] = SignMask(iy);
  P.signZ[g / 4] = SignMask(iz);
}

/// Ray r of P as the single-ray traversals and the triangle test take it (the fields Set computes).
APPEL_RAY_INLINE ShearedRay Lane(const PacketRays& P, int r) {
  ShearedRay s;
  s.o = Point3(P.ox[r], P.oy[r], P.oz[r]);
  s.d = Vector3(P.dx[r], P.dy[r], P.dz[r]);
  s.invD = Vector3(P.ix[r], P.iy[r], P.iz[r]);
  s.negX = std::signbit(P.ix[r]);
  s.negY = std::signbit(P.iy[r]);
  s.negZ = std::signbit(P.iz[r]);
  s.kx = static_cast<int>(P.rkx[r]);
  s.ky = static_cast<int>(P.rky[r]);
  s.kz = static_cast<int>(P.rkz[r]);
  s.sx = P.sx[r];
  s.sy = P.sy[r];
  s.sz = P.sz[r];
  s.okx = P.okx[r];
  s.oky = P.oky[r];
  s.okz = P.okz[r];
  return s;
}

/// Lanes that are zero, infinite or NaN (where a bit step needs NextUp's special cases).
APPEL_RAY_INLINE v4l NotFiniteNonzero(v4d v) { return (v == Splat(0.0)) | ~(Abs4(v) < Splat(kInf)); }

/// v moved one bit step toward +inf where off > 0 and toward -inf where off < 0, for finite nonzero v
/// and finite off: bits + 1 (away from zero) when v and off have the same sign, bits - 1 otherwise
/// (NextUp / NextDown bit for bit there).
APPEL_RAY_INLINE v4d StepFinite4(v4d v, v4d off) {
  typedef unsigned long long v4u __attribute__((vector_size(32)));
  v4l b, o;
  std::memcpy(&b, &v, sizeof b);
  std::memcpy(&o, &off, sizeof o);
  const v4l moves = off != Splat(0.0);
  const v4u signs = reinterpret_cast<v4u>(b ^ o) >> 63;
  const v4l differ = reinterpret_cast<v4l>(signs);  // 1 where the signs differ
  const v4l one = {1, 1, 1, 1};
  const v4l r = b + ((one - differ - differ) & moves);
  std::memcpy(&v, &r, sizeof v);
  return v;
}

/// The same step for any v, lane by lane with the scalar NextUp / NextDown (zeros, infinities, NaN).
APPEL_RAY_INLINE v4d StepAnyScalar4(v4d v, v4d off) {
  for (int k = 0; k < 4; ++k) v[k] = off[k] > 0 ? NextUp(v[k]) : (off[k] < 0 ? NextDown(v[k]) : v[k]);
  return v;
}

/// OffsetOrigin for four points lane by lane (the same IEEE operations, the same bit steps).
APPEL_RAY_INLINE void OffsetOrigin4(v4d& px, v4d& py, v4d& pz, v4d ex, v4d ey, v4d ez, v4d nx, v4d ny, v4d nz,
                                    v4d wx, v4d wy, v4d wz) {
  const v4d dist = Abs4(nx) * ex + Abs4(ny) * ey + Abs4(nz) * ez;
  v4d offX = nx * dist, offY = ny * dist, offZ = nz * dist;
  const v4l flip = wx * nx + wy * ny + wz * nz < Splat(0.0);
  offX = flip ? -offX : offX;
  offY = flip ? -offY : offY;
  offZ = flip ? -offZ : offZ;
  const v4d vx = px + offX, vy = py + offY, vz = pz + offZ;
  const v4l special = NotFiniteNonzero(vx) | NotFiniteNonzero(vy) | NotFiniteNonzero(vz);
  if (SignMask(special) == 0) {
    px = StepFinite4(vx, offX);
    py = StepFinite4(vy, offY);
    pz = StepFinite4(vz, offZ);
  } else {  // rare: a component at zero, infinite or NaN
    px = StepAnyScalar4(vx, offX);
    py = StepAnyScalar4(vy, offY);
    pz = StepAnyScalar4(vz, offZ);
  }
}

/// True when rays g0 .. g0 + lanes - 1 of P (lanes 16 or 4) are coherent enough to trace together, and
/// then their bounds and signs are set: false when direction signs differ, a direction component is
/// zero (its inverse infinite) or an origin is not finite, or the beam (origin spread plus direction
/// spread over the scene) is wider than a fraction of the scene.
APPEL_RAY_INLINE bool PacketCoherent(PacketRays& P, double sceneDiag, int g0, int lanes) {
  const int q0 = g0 / 4, q1 = (g0 + lanes) / 4;
  const int sx = P.signX[q0], sy = P.signY[q0], sz = P.signZ[q0];
  if ((sx != 0 && sx != 15) || (sy != 0 && sy != 15) || (sz != 0 && sz != 15)) return false;
  for (int q = q0 + 1; q < q1; ++q)
    if (P.signX[q] != sx || P.signY[q] != sy || P.signZ[q] != sz) return false;
  P.negX = sx & 1;
  P.negY = sy & 1;
  P.negZ = sz & 1;
  // Bounds over the rays, four lanes at a time; when every direction is the same (as bits: equal
  // values of one sign), the direction and inverse bounds are that ray's.
  const double* src[3][3] = {{P.ox, P.oy, P.oz}, {P.ix, P.iy, P.iz}, {P.dx, P.dy, P.dz}};
  double lo[3][3], hi[3][3];
  v4l differ = {0, 0, 0, 0};
  for (int g = g0; g < g0 + lanes; g += 4)
    differ |= (Load4(P.dx + g) != Splat(P.dx[g0])) | (Load4(P.dy + g) != Splat(P.dy[g0])) |
              (Load4(P.dz + g) != Splat(P.dz[g0]));
  const bool sameDir = SignMask(differ) == 0;
  if (sameDir) {
    for (int w = 1; w < 3; ++w)
      for (int a = 0; a < 3; ++a) lo[w][a] = hi[w][a] = src[w][a][g0];
  }
  for (int w = 0; w < (sameDir ? 1 : 3); ++w)
    for (int a = 0; a < 3; ++a) {
      v4d l = Load4(src[w][a] + g0), h = l;
      for (int g = g0 + 4; g < g0 + lanes; g += 4) {
        const v4d x = Load4(src[w][a] + g);
        l = Min4(l, x);
        h = Max4(h, x);
      }
      const double l01 = l[0] < l[1] ? l[0] : l[1], l23 = l[2] < l[3] ? l[2] : l[3];
      const double h01 = h[0] > h[1] ? h[0] : h[1], h23 = h[2] > h[3] ? h[2] : h[3];
      lo[w][a] = l01 < l23 ? l01 : l23;
      hi[w][a] = h01 > h23 ? h01 : h23;
    }
  double dmax = 0, spread = 0;
  for (int a = 0; a < 3; ++a) {
    if (!(lo[0][a] > -kInf && hi[0][a] < kInf && lo[1][a] > -kInf && hi[1][a] < kInf)) return false;
    P.olo[a] = lo[0][a]; P.ohi[a] = hi[0][a];
    P.ilo[a] = lo[1][a]; P.ihi[a] = hi[1][a];
    // The grown inverses are monotone in the inverses: their bounds are the grown bounds.
    P.iflo[a] = lo[1][a] * kGrow; P.ifhi[a] = hi[1][a] * kGrow;
    dmax = std::max(dmax, std::max(std::fabs(lo[2][a]), std::fabs(hi[2][a])));
  }
  P.sameDir = sameDir;
  // The beam's width across the scene: origin spread plus direction spread (relative to the longest
  // direction component) times the scene diagonal.
  for (int a = 0; a < 3; ++a)
    spread = std::max(spread, (P.ohi[a] - P.olo[a]) + sceneDiag * (hi[2][a] - lo[2][a]) / dmax);
  return spread <= sceneDiag * kPacketSpread;
}

template <int kLanes>
APPEL_RAY_INLINE double PacketMax(const double* tMax) {
  v4d m = Load4(tMax);
  for (int g = 4; g < kLanes; g += 4) m = Max4(m, Load4(tMax + g));
  const double a = m[0] > m[1] ? m[0] : m[1], b = m[2] > m[3] ? m[2] : m[3];
  return a > b ? a : b;
}

/// Bounds of a slab's t over the packet. Every ray's t = (plane - o) * inv, as that ray computes it,
/// lies in [lo, hi]: with the packet's inverse directions of one sign, the extreme products are at
/// known corners of the bounds (oNear = the origin bound that makes plane - o smallest on the near
/// side, oFar largest on the far side), and rounding is monotone, so the rounded corners enclose it.
/// Which inverse bound gives the extreme depends on the sign of plane - o; with iLo <= iHi of one sign
/// the smaller (larger) of the two products is that one, so a min (max) picks it without a compare.
APPEL_RAY_INLINE v4d NearLo(v4d plane, v4d oNear, v4d iLo, v4d iHi) {
  const v4d x = plane - oNear;
  return Min4(x * iLo, x * iHi);
}
APPEL_RAY_INLINE v4d FarHi(v4d plane, v4d oFar, v4d iLo, v4d iHi) {
  const v4d x = plane - oFar;
  return Max4(x * iHi, x * iLo);
}

/// Bit k set: HitTriangle rejects ray g + k of the packet at its first step (two certain edge-function
/// signs differ). The four rays share the axis order P.kx[g], P.ky[g], P.kz[g].
APPEL_RAY_INLINE int EdgeSignReject(const TriangleRecord& tri, const PacketRays& P, int g) {
  const int kx = P.kx[g / 4], ky = P.ky[g / 4], kz = P.kz[g / 4];
  const double* P0 = reinterpret_cast<const double*>(&tri.p0);
  const double* P1 = reinterpret_cast<const double*>(&tri.p1);
  const double* P2 = reinterpret_cast<const double*>(&tri.p2);
  const v4d okx = Load4(P.okx + g), oky = Load4(P.oky + g), okz = Load4(P.okz + g);
  const v4d sx = Load4(P.sx + g), sy = Load4(P.sy + g);
  const v4d Bx = Splat(P1[kx]) - okx, By = Splat(P1[ky]) - oky, Bz = Splat(P1[kz]) - okz;
  const v4d Cx = Splat(P2[kx]) - okx, Cy = Splat(P2[ky]) - oky, Cz = Splat(P2[kz]) - okz;
  const v4d Ax = Splat(P0[kx]) - okx, Ay = Splat(P0[ky]) - oky, Az = Splat(P0[kz]) - okz;
  const v4d bx = Bx - sx * Bz, by = By - sy * Bz;
  const v4d cx = Cx - sx * Cz, cy = Cy - sy * Cz;
  const v4d ax = Ax - sx * Az, ay = Ay - sy * Az;
  const v4d g3 = Splat(Gamma(3));
  const v4d u1 = cx * by, u2 = cy * bx, U = u1 - u2, gu = g3 * (Abs4(u1) + Abs4(u2));
  const v4d v1 = ax * cy, v2 = ay * cx, V = v1 - v2, gv = g3 * (Abs4(v1) + Abs4(v2));
  const v4d w1 = bx * ay, w2 = by * ax, W = w1 - w2, gw = g3 * (Abs4(w1) + Abs4(w2));
  const int uPos = LessMask(gu, U), uNeg = LessMask(U, -gu);
  const int vPos = LessMask(gv, V), vNeg = LessMask(V, -gv);
  const int wPos = LessMask(gw, W), wNeg = LessMask(W, -gw);
  return (uPos & vNeg) | (uNeg & vPos) | (wPos & (uNeg | vNeg)) | (wNeg & (uPos | vPos));
}

/// The packet through the 4-wide BVH: a node's children are culled when no ray of the packet can meet
/// them (interval test, conservative for every ray), a leaf is tested per ray with each ray's own slab
/// test (the same formulas as the single-ray path) and then its triangles. visit[r] sees ray r's
/// triangles; P.tMax[r] is ray r's tMax (a visitor that returns true ends ray r).
/// kSameDir: every ray of the packet has the same direction (shadow rays toward a distant light), so
/// the inverse bounds are equal and one product per slab is the interval's end (the same value the
/// min / max of the two equal products gives).
/// The packet is rays g0 .. g0 + kLanes - 1 of P (kLanes 16, or 4: a coherent group of an incoherent
/// packet).
template <bool kOrdered, bool kSameDir, int kLanes, typename Visitor>
APPEL_RAY_INLINE void TracePacket(const WideNode* nodes, const TriangleRecord* tris, PacketRays& P, int g0,
                                  Visitor* visit) {
  const size_t loOff = offsetof(WideNode, lo), hiOff = offsetof(WideNode, hi), axisBytes = sizeof(v4d);
  const size_t nx = (P.negX ? hiOff : loOff), fx = (P.negX ? loOff : hiOff);
  const size_t ny = (P.negY ? hiOff : loOff) + axisBytes, fy = (P.negY ? loOff : hiOff) + axisBytes;
  const size_t nz = (P.negZ ? hiOff : loOff) + 2 * axisBytes, fz = (P.negZ ? loOff : hiOff) + 2 * axisBytes;
  const v4d zero = Splat(0.0);
  double tFar = PacketMax<kLanes>(P.tMax + g0);
  APPEL_RAY_COUNT(rayStatPackets);
  // Per axis: near planes take the smallest t over the packet, far planes the largest. With inv > 0
  // the near t is smallest at the largest origin (ohi) and the far t largest at olo; with inv < 0
  // the other way round.
  const int neg[3] = {P.negX, P.negY, P.negZ};
  v4d oN[3], oF[3], iL[3], iH[3], fL[3], fH[3];
  for (int a = 0; a < 3; ++a) {
    oN[a] = Splat(neg[a] ? P.olo[a] : P.ohi[a]);
    oF[a] = Splat(neg[a] ? P.ohi[a] : P.olo[a]);
    iL[a] = Splat(P.ilo[a]);
    iH[a] = Splat(P.ihi[a]);
    fL[a] = Splat(P.iflo[a]);
    fH[a] = Splat(P.ifhi[a]);
  }
  struct Entry { ChildRef ref; double tNear; int32_t node, slot; };
  Entry stack[kOrdered ? 3 * kMaxStack + 4 : 1];
  // Any order: waiting children as (node, mask) entries (no branch on how many were hit, none on the
  // depth of the waiting ones).
  Waiting waiting[kOrdered ? 1 : kMaxStack + 1];
  int sp = 0;
  Entry cur = {{0, 0}, 0, -1, -1};
  for (;;) {
    if (cur.ref.count == 0) {
      const char* base = reinterpret_cast<const char*>(&nodes[cur.ref.child]);
      const ChildRef* ref = nodes[cur.ref.child].ref;
      APPEL_RAY_COUNT(rayStatNodes);
      v4d txn, txf, tyn, tyf, tzn, tzf;
      if (kSameDir) {
        txn = (*reinterpret_cast<const v4d*>(base + nx) - oN[0]) * iL[0];
        txf = (*reinterpret_cast<const v4d*>(base + fx) - oF[0]) * fL[0];
        tyn = (*reinterpret_cast<const v4d*>(base + ny) - oN[1]) * iL[1];
        tyf = (*reinterpret_cast<const v4d*>(base + fy) - oF[1]) * fL[1];
        tzn = (*reinterpret_cast<const v4d*>(base + nz) - oN[2]) * iL[2];
        tzf = (*reinterpret_cast<const v4d*>(base + fz) - oF[2]) * fL[2];
      } else {
        txn = NearLo(*reinterpret_cast<const v4d*>(base + nx), oN[0], iL[0], iH[0]);
        txf = FarHi(*reinterpret_cast<const v4d*>(base + fx), oF[0], fL[0], fH[0]);
        tyn = NearLo(*reinterpret_cast<const v4d*>(base + ny), oN[1], iL[1], iH[1]);
        tyf = FarHi(*reinterpret_cast<const v4d*>(base + fy), oF[1], fL[1], fH[1]);
        tzn = NearLo(*reinterpret_cast<const v4d*>(base + nz), oN[2], iL[2], iH[2]);
        tzf = FarHi(*reinterpret_cast<const v4d*>(base + fz), oF[2], fL[2], fH[2]);
      }
      const v4d tn = Max4(Max4(Max4(txn, zero), tyn), tzn);
      const v4d tf = Min4(Min4(Min4(txf, Splat(tFar)), tyf), tzf);
      int mask = LessEqualMask(tn, tf);
      if (mask == 0) goto pop;
      if (!kOrdered) {  // any order: the lowest hit child next, the others wait
        const int32_t node = cur.ref.child;
        const int k = __builtin_ctz(mask), rest = mask & (mask - 1);
        waiting[sp] = {node, rest};
        sp += rest != 0;
        cur = {ref[k], tn[k], node, k};
        continue;
      }
      Entry e[4];
      int m = 0;
      do {
        const int k = __builtin_ctz(mask);
        mask &= mask - 1;
        Entry x = {ref[k], tn[k], cur.ref.child, k};
        int j = m++;
        while (j > 0 && e[j - 1].tNear < x.tNear) { e[j] = e[j - 1]; --j; }
        e[j] = x;
      } while (mask);
      for (int i = 0; i + 1 < m; ++i) stack[sp++] = e[i];
      cur = e[m - 1];
      continue;
    }
    {
      // A leaf: each ray's own slab test against its box, then that ray's triangle tests.
      const WideNode& parent = nodes[cur.node];
      APPEL_RAY_COUNT(rayStatLeaves);
      const int k = cur.slot;
      const v4d nX = Splat(P.negX ? parent.hi[0][k] : parent.lo[0][k]), fX = Splat(P.negX ? parent.lo[0][k] : parent.hi[0][k]);
      const v4d nY = Splat(P.negY ? parent.hi[1][k] : parent.lo[1][k]), fY = Splat(P.negY ? parent.lo[1][k] : parent.hi[1][k]);
      const v4d nZ = Splat(P.negZ ? parent.hi[2][k] : parent.lo[2][k]), fZ = Splat(P.negZ ? parent.lo[2][k] : parent.hi[2][k]);
      for (int g = g0; g < g0 + kLanes; g += 4) {
        const v4d ox = Load4(P.ox + g), oy = Load4(P.oy + g), oz = Load4(P.oz + g);
        v4d tn = Max4((nX - ox) * Load4(P.ix + g), zero);
        tn = Max4((nY - oy) * Load4(P.iy + g), tn);
        tn = Max4((nZ - oz) * Load4(P.iz + g), tn);
        v4d tf = Min4((fX - ox) * Load4(P.ixf + g), Load4(P.tMax + g));
        tf = Min4((fY - oy) * Load4(P.iyf + g), tf);
        tf = Min4((fZ - oz) * Load4(P.izf + g), tf);
        int mask = LessEqualMask(tn, tf);
        if (mask == 0) continue;
        if ((mask & (mask - 1)) == 0 || P.kx[g / 4] < 0) {
          // One ray (or mixed axis orders): ray by ray.
          while (mask) {
            const int r = g + __builtin_ctz(mask);
            mask &= mask - 1;
            for (int32_t q = cur.ref.child; q < cur.ref.child + cur.ref.count; ++q)
              if (visit[r](Lane(P, r), tris[q], P.tMax[r])) { P.tMax[r] = -1; break; }  // ray r is done
          }
          continue;
        }
        // Several rays: the first step of the watertight test for the four at once (the same IEEE
        // operations as HitTriangle, lane by lane); rays it rejects are the ones HitTriangle rejects
        // there, the others go through the full test.
        for (int32_t q = cur.ref.child; q < cur.ref.child + cur.ref.count && mask; ++q) {
          const int live = mask & ~EdgeSignReject(tris[q], P, g);
          for (int bits = live; bits; bits &= bits - 1) {
            const int r = g + __builtin_ctz(bits);
            if (visit[r](Lane(P, r), tris[q], P.tMax[r])) { P.tMax[r] = -1; mask &= ~(1 << (r - g)); }
          }
        }
      }
      tFar = PacketMax<kLanes>(P.tMax + g0);
      if (tFar < 0) return;
    }
  pop:
    if (!kOrdered) {
      // (tFar only falls when rays end, which the leaves above already saw: no cull by tNear here.)
      if (sp == 0) return;
      const WaitingChild next = TakeWaiting(waiting, sp);
      cur = {nodes[next.node].ref[next.slot], 0, next.node, next.slot};
      continue;
    }
    for (;;) {
      if (sp == 0) return;
      cur = stack[--sp];
      if (cur.tNear <= tFar) break;
    }
  }
}

// ---- Queries -----------------------------------------------------------------------------------------

APPEL_RAY_TARGET bool Intersect(const RayTrees& trees, const Point3& o, const Vector3& d, double tMax, RayHit* hit) {
  const ShearedRay ray(o, d);
  FirstHitVisit visit(trees.tris);
  Traverse<true>(trees, ray, tMax, visit);
  if (visit.found) *hit = visit.best;
  return visit.found;
}

APPEL_RAY_TARGET bool Occluded(const RayTrees& trees, const Point3& o, const Vector3& d, double tMax, int32_t excludeA,
                               int32_t excludeB) {
  const ShearedRay ray(o, d);
  AnyHitVisit visit(excludeA, excludeB);
  Traverse<false>(trees, ray, tMax, visit);
  return visit.blocked;
}

APPEL_RAY_TARGET int32_t CountHits(const RayTrees& trees, const Point3& o, const Vector3& d, double tMax) {
  const ShearedRay ray(o, d);
  CountVisit visit;
  Traverse<false>(trees, ray, tMax, visit);
  return visit.Count();
}

APPEL_RAY_INLINE void StoreFirstHit(const RayTrees& trees, const FirstHitVisit& visit, int64_t i, int32_t* face,
                                    int32_t* tri, double* t, double* point, double* pError) {
  if (visit.found) {
    const RayHit& h = visit.best;
    const TriangleRecord& rec = trees.tris[h.slot];
    const Point3 p = rec.p0 * h.b0 + rec.p1 * h.b1 + rec.p2 * h.b2;
    const Vector3 e = PointError(rec, h.b0, h.b1, h.b2);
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

/// Rays g0 .. g0 + kLanes - 1 of P traced together (P's bounds set by PacketCoherent for them).
template <bool kOrdered, int kLanes, typename Visitor>
APPEL_RAY_INLINE void TraceTogether(const RayTrees& trees, PacketRays& P, int g0, Visitor* visit) {
  if (P.sameDir) TracePacket<kOrdered, true, kLanes>(trees.wide, trees.tris, P, g0, visit);
  else TracePacket<kOrdered, false, kLanes>(trees.wide, trees.tris, P, g0, visit);
}

/// The n rays of P: as one packet when they are coherent; else each group of four that is coherent
/// on its own as a packet of four (a silhouette or a shadow edge crossing a packet's beam leaves the
/// others coherent), the rest ray by ray. Returns 1 when the sixteen went together.
template <bool kOrdered, typename Visitor>
APPEL_RAY_INLINE int64_t TraceRays(const RayTrees& trees, PacketRays& P, int n, Visitor* visit) {
  if (trees.packets && n == kPacket) {
    if (PacketCoherent(P, trees.sceneDiag, 0, kPacket)) {
      TraceTogether<kOrdered, kPacket>(trees, P, 0, visit);
      return 1;
    }
    for (int h = 0; h < kPacket; h += 8) {
      if (PacketCoherent(P, trees.sceneDiag, h, 8)) {
        TraceTogether<kOrdered, 8>(trees, P, h, visit);
        continue;
      }
      for (int g = h; g < h + 8; g += 4) {
        if (PacketCoherent(P, trees.sceneDiag, g, 4)) {
          TraceTogether<kOrdered, 4>(trees, P, g, visit);
        } else {
          for (int r = g; r < g + 4; ++r) Traverse<kOrdered>(trees, Lane(P, r), P.tMax[r], visit[r]);
        }
      }
    }
    return 0;
  }
  for (int r = 0; r < n; ++r) Traverse<kOrdered>(trees, Lane(P, r), P.tMax[r], visit[r]);
  return 0;
}

/// The indices of the rays of the packet starting at i0 (order null: i0, i0 + 1, ..); lanes past n
/// repeat the last ray, so every lane group of four computes on real rays. Returns n.
APPEL_RAY_INLINE int PacketIndices(const int32_t* order, int64_t i0, int64_t end, int64_t* index) {
  const int n = static_cast<int>(std::min<int64_t>(kPacket, end - i0));
  for (int r = 0; r < kPacket; ++r) {
    const int64_t j = i0 + (r < n ? r : n - 1);
    index[r] = order ? order[j] : j;
  }
  return n;
}

/// The output lines of the packet starting at j0 fetched for writing ahead of its stores (a 1M-ray batch
/// writes 64 MB of answers, lines not in any cache). Its rays come as runs of four consecutive indices
/// (the rows of a 4 x 4 tile; in the given order, the whole packet): each run's first and last element
/// of every array, and the middle of the 96-byte point and error runs.
APPEL_RAY_INLINE void PrefetchFirstHits(const int32_t* order, int64_t j0, int64_t end, const int32_t* face,
                                        const int32_t* tri, const double* t, const double* point,
                                        const double* pError) {
  const int64_t m = std::min<int64_t>(kPacket, end - j0);
  for (int64_t r = 0; r < m; r += 4) {
    const int64_t last = std::min<int64_t>(r + 3, m - 1);
    const int64_t a = order ? order[j0 + r] : j0 + r, z = order ? order[j0 + last] : j0 + last;
    __builtin_prefetch(face + a, 1);
    __builtin_prefetch(tri + a, 1);
    __builtin_prefetch(t + a, 1);
    __builtin_prefetch(t + z, 1);
    __builtin_prefetch(point + 3 * a, 1);
    __builtin_prefetch(point + 3 * a + 6, 1);
    __builtin_prefetch(point + 3 * z + 2, 1);
    __builtin_prefetch(pError + 3 * a, 1);
    __builtin_prefetch(pError + 3 * a + 6, 1);
    __builtin_prefetch(pError + 3 * z + 2, 1);
  }
}

/// A block of first-hit answers staged in L1 before they go out: the rays of a chunk, grouped in runs of
/// consecutive output indices (a 4 x 4 tile order's chunk is four row runs; rays in the given order one run).
constexpr int kStageRays = 256;  // ForChunks' chunk: 16 KB of answers
constexpr int kStageRuns = 8;    // more runs (an order with no rows): stored in place, ray by ray
struct FirstHitStage {
  int32_t face[kStageRays], tri[kStageRays];
  double t[kStageRays], point[3 * kStageRays], pError[3 * kStageRays];
  int16_t slot[kStageRays];  // each ray's place in the stage, by its position in the block
  int64_t lo[kStageRuns], hi[kStageRuns];
  int16_t start[kStageRuns];
  int runs = 0;

  /// The runs of rays order[b0..b1) (null: b0..b1, one run) and each ray's slot; false if more than kStageRuns.
  bool Plan(const int32_t* order, int64_t b0, int64_t b1) {
    runs = 0;
    int8_t runOf[kStageRays];
    for (int64_t j = b0; j < b1; ++j) {
      const int64_t i = order ? order[j] : j;
      int r = 0;
      while (r < runs && hi[r] + 1 != i) ++r;
      if (r == runs) {
        if (runs == kStageRuns) return false;
        lo[r] = i;
        ++runs;
      }
      hi[r] = i;
      runOf[j - b0] = static_cast<int8_t>(r);
    }
    int16_t next = 0;
    for (int r = 0; r < runs; ++r) { start[r] = next; next = static_cast<int16_t>(next + (hi[r] - lo[r] + 1)); }
    for (int64_t j = b0; j < b1; ++j) {
      const int r = runOf[j - b0], i = static_cast<int>((order ? order[j] : j) - lo[r]);
      slot[j - b0] = static_cast<int16_t>(start[r] + i);
    }
    return true;
  }
};

/// dst[0..n) = src[0..n): the 64-byte lines that lie wholly inside dst with streaming stores (written to
/// memory without first being read for ownership), the partial lines at its ends with plain stores (a
/// neighbouring run, maybe another thread's, writes the rest of those).
template <typename T>
APPEL_RAY_INLINE void StreamOut(T* dst, const T* src, size_t n) {
  const uintptr_t a = reinterpret_cast<uintptr_t>(dst);
  size_t head = (a % sizeof(T)) ? n : ((64 - (a & 63)) & 63) / sizeof(T);
  if (head > n) head = n;
  std::memcpy(dst, src, head * sizeof(T));
  const size_t lines = (n - head) * sizeof(T) / 64;
  char* d = reinterpret_cast<char*>(dst + head);
  const char* s = reinterpret_cast<const char*>(src + head);
  for (size_t l = 0; l < lines; ++l)
    for (int k = 0; k < 4; ++k)
      _mm_stream_si128(reinterpret_cast<__m128i*>(d + 64 * l + 16 * k),
                       _mm_loadu_si128(reinterpret_cast<const __m128i*>(s + 64 * l + 16 * k)));
  const size_t done = head + lines * 64 / sizeof(T);
  std::memcpy(dst + done, src + done, (n - done) * sizeof(T));
}

/// Rays order[begin..end) (order null: begin..end), answers stored at each ray's own index. Returns the
/// number of packets traced together (the rest went ray by ray).
APPEL_RAY_TARGET int64_t IntersectRange(const RayTrees& trees, const double* o, const double* d, const double* tMax,
                                        const int32_t* order, int64_t begin, int64_t end, int32_t* face, int32_t* tri,
                                        double* t, double* point, double* pError) {
  int64_t index[kPacket];
  int64_t packets = 0;
  FirstHitVisit visit[kPacket];
  PacketRays P;
  for (bool& set : P.dirSet) set = false;
  FirstHitStage stage;
  bool streamed = false;
  for (int64_t b0 = begin; b0 < end; b0 += kStageRays) {
    const int64_t b1 = std::min<int64_t>(end, b0 + kStageRays);
    // A 1M-ray batch writes 64 MB of answers into lines no cache holds: staged, they go out as whole
    // lines; else each line fetched for writing a packet ahead.
    const bool staged = stage.Plan(order, b0, b1);
    for (int64_t i0 = b0; i0 < b1; i0 += kPacket) {
      const int n = PacketIndices(order, i0, b1, index);
      for (int g = 0; g < n; g += 4) {
        v4d ox, oy, oz, dx, dy, dz;
        Gather3(o, index + g, ox, oy, oz);
        Gather3(d, index + g, dx, dy, dz);
        SetRays4(P, g, ox, oy, oz, dx, dy, dz);
        for (int k = 0; k < 4; ++k) P.tMax[g + k] = tMax ? tMax[index[g + k]] : kInf;
      }
      for (int r = 0; r < n; ++r) visit[r].Reset(trees.tris);
      if (!staged && i0 + kPacket < b1) PrefetchFirstHits(order, i0 + kPacket, b1, face, tri, t, point, pError);
      packets += TraceRays<true>(trees, P, n, visit);
      if (staged)
        for (int r = 0; r < n; ++r)
          StoreFirstHit(trees, visit[r], stage.slot[i0 - b0 + r], stage.face, stage.tri, stage.t, stage.point,
                        stage.pError);
      else
        for (int r = 0; r < n; ++r) StoreFirstHit(trees, visit[r], index[r], face, tri, t, point, pError);
    }
    if (!staged) continue;
    streamed = true;
    for (int r = 0; r < stage.runs; ++r) {
      const int64_t lo = stage.lo[r];
      const size_t m = static_cast<size_t>(stage.hi[r] - lo + 1), s = static_cast<size_t>(stage.start[r]);
      StreamOut(face + lo, stage.face + s, m);
      StreamOut(tri + lo, stage.tri + s, m);
      StreamOut(t + lo, stage.t + s, m);
      StreamOut(point + 3 * lo, stage.point + 3 * s, 3 * m);
      StreamOut(pError + 3 * lo, stage.pError + 3 * s, 3 * m);
    }
  }
  if (streamed) _mm_sfence();  // the streaming stores visible before the caller reports the batch done
  return packets;
}

/// The start faces of shadow rays idx[0..3]: exA / exB the excluded face ids (-1: none), normalOf the
/// face whose normal offsets the origin (the first excluded one when it is a face of the scene, else 0
/// and the lane keeps its origin). Returns the lanes that move (bit k: lane k). kCols: ids per ray.
template <int kCols>
APPEL_RAY_INLINE int StartFaces4(const int32_t* exclude, const int64_t* idx, uint32_t faceCount, int32_t* exA,
                                 int32_t* exB, int32_t* normalOf) {
  int lanes = 0;
  for (int k = 0; k < 4; ++k) {
    exA[k] = kCols > 0 ? exclude[kCols * idx[k]] : -1;
    exB[k] = kCols > 1 ? exclude[kCols * idx[k] + 1] : -1;
    const bool own = static_cast<uint32_t>(exA[k]) < faceCount;  // 0 <= exA < faceCount
    normalOf[k] = own ? exA[k] : 0;
    lanes |= own << k;
  }
  return lanes;
}

/// Shadow-ray origins p of rays idx[0..3] moved off their start faces toward w (OffsetOrigin lane by
/// lane, for the lanes that move); error bounds from pError (n x 3) or gamma(7)|p|.
APPEL_RAY_INLINE void ShadowStarts4(const RayTrees& trees, const double* pError, const int64_t* idx, int lanes,
                                    const int32_t* normalOf, v4d& px, v4d& py, v4d& pz, v4d wx, v4d wy, v4d wz) {
  if (!lanes) return;
  v4d ex, ey, ez;
  if (pError) {
    Gather3(pError, idx, ex, ey, ez);
  } else {
    const v4d g7 = Splat(Gamma(7));
    ex = Abs4(px) * g7;
    ey = Abs4(py) * g7;
    ez = Abs4(pz) * g7;
  }
  const Vector3 *n0 = trees.faceNormal + normalOf[0], *n1 = trees.faceNormal + normalOf[1];
  const Vector3 *n2 = trees.faceNormal + normalOf[2], *n3 = trees.faceNormal + normalOf[3];
  const v4d nx = {n0->x, n1->x, n2->x, n3->x};
  const v4d ny = {n0->y, n1->y, n2->y, n3->y};
  const v4d nz = {n0->z, n1->z, n2->z, n3->z};
  v4d sx = px, sy = py, sz = pz;
  OffsetOrigin4(sx, sy, sz, ex, ey, ez, nx, ny, nz, wx, wy, wz);
  if (lanes == 15) {
    px = sx;
    py = sy;
    pz = sz;
    return;
  }
  const v4l own = {-(lanes & 1), -((lanes >> 1) & 1), -((lanes >> 2) & 1), -((lanes >> 3) & 1)};
  px = own ? sx : px;
  py = own ? sy : py;
  pz = own ? sz : pz;
}

/// Shadow rays idx[0..3] read and moved off their start faces: p the moved origins, v as given (the
/// direction, or the target when toTarget: the offset then goes toward target - p before the move),
/// exA / exB the excluded face ids (StartFaces4, ShadowStarts4). kCols: excluded face ids per ray.
template <int kCols>
APPEL_RAY_INLINE void ShadowLanes4(const RayTrees& trees, const double* o, const double* d, bool toTarget,
                                   const int32_t* exclude, const double* pError, const int64_t* idx, v4d& px,
                                   v4d& py, v4d& pz, v4d& vx, v4d& vy, v4d& vz, int32_t* exA, int32_t* exB) {
  Gather3(o, idx, px, py, pz);
  Gather3(d, idx, vx, vy, vz);
  int32_t normalOf[4];
  const int lanes = StartFaces4<kCols>(exclude, idx, static_cast<uint32_t>(trees.faceCount), exA, exB, normalOf);
  if (toTarget) ShadowStarts4(trees, pError, idx, lanes, normalOf, px, py, pz, vx - px, vy - py, vz - pz);
  else ShadowStarts4(trees, pError, idx, lanes, normalOf, px, py, pz, vx, vy, vz);
}

/// Shadow rays: each origin moved off its start face, then the rays set up four at a time and traced
/// as OccludedBatch describes. kCols: excluded face ids per ray (0, 1 or 2).
template <int kCols>
APPEL_RAY_INLINE int64_t OccludedRays(const RayTrees& trees, const double* o, const double* d, bool toTarget,
                                      const int32_t* exclude, const double* pError, const int32_t* order,
                                      int64_t begin, int64_t end, uint8_t* out) {
  int64_t index[kPacket];
  int64_t packets = 0;
  AnyHitVisit visit[kPacket];
  PacketRays P;
  for (bool& set : P.dirSet) set = false;
  const v4d unit = Splat(1.0), noLimit = Splat(kInf);
  for (int64_t i0 = begin; i0 < end; i0 += kPacket) {
    const int n = PacketIndices(order, i0, end, index);
    for (int g = 0; g < n; g += 4) {
      v4d px, py, pz, vx, vy, vz;
      int32_t exA[4], exB[4];
      ShadowLanes4<kCols>(trees, o, d, toTarget, exclude, pError, index + g, px, py, pz, vx, vy, vz, exA, exB);
      for (int k = 0; k < 4; ++k) visit[g + k].Reset(exA[k], exB[k]);
      if (toTarget) SetRays4(P, g, px, py, pz, vx - px, vy - py, vz - pz);
      else SetRays4(P, g, px, py, pz, vx, vy, vz);
      Store4(P.tMax + g, toTarget ? unit : noLimit);
    }
    packets += TraceRays<false>(trees, P, n, visit);
    for (int r = 0; r < n; ++r) out[index[r]] = visit[r].blocked ? 1 : 0;
  }
  return packets;
}

/// The origins OccludedRays traces from, for rays [begin, end) (tests compare them with OffsetOrigin).
template <int kCols>
APPEL_RAY_INLINE void ShadowOrigins(const RayTrees& trees, const double* o, const double* d, bool toTarget,
                                    const int32_t* exclude, const double* pError, int64_t begin, int64_t end,
                                    double* starts) {
  int64_t index[kPacket];
  for (int64_t i0 = begin; i0 < end; i0 += kPacket) {
    const int n = PacketIndices(nullptr, i0, end, index);
    for (int g = 0; g < n; g += 4) {
      v4d px, py, pz, vx, vy, vz;
      int32_t exA[4], exB[4];
      ShadowLanes4<kCols>(trees, o, d, toTarget, exclude, pError, index + g, px, py, pz, vx, vy, vz, exA, exB);
      for (int k = 0; k < 4 && g + k < n; ++k) {
        starts[3 * (i0 + g + k)] = px[k];
        starts[3 * (i0 + g + k) + 1] = py[k];
        starts[3 * (i0 + g + k) + 2] = pz[k];
      }
    }
  }
}

APPEL_RAY_TARGET void ShadowOriginsRange(const RayTrees& trees, const double* o, const double* d, bool toTarget,
                                         const int32_t* exclude, int excludeCols, const double* pError, int64_t begin,
                                         int64_t end, double* starts) {
  if (excludeCols >= 2) ShadowOrigins<2>(trees, o, d, toTarget, exclude, pError, begin, end, starts);
  else if (excludeCols == 1) ShadowOrigins<1>(trees, o, d, toTarget, exclude, pError, begin, end, starts);
  else ShadowOrigins<0>(trees, o, d, toTarget, exclude, pError, begin, end, starts);
}

/// The per-ray setup of the batches for rays [0, n), as ShearedRays (tests compare them with Set).
APPEL_RAY_TARGET void ShearRaysRange(const double* o, const double* d, size_t n, ShearedRay* out) {
  int64_t index[kPacket];
  PacketRays P;
  for (bool& set : P.dirSet) set = false;
  for (size_t i0 = 0; i0 < n; i0 += kPacket) {
    const int m = PacketIndices(nullptr, static_cast<int64_t>(i0), static_cast<int64_t>(n), index);
    for (int g = 0; g < m; g += 4) {
      v4d ox, oy, oz, dx, dy, dz;
      Gather3(o, index + g, ox, oy, oz);
      Gather3(d, index + g, dx, dy, dz);
      SetRays4(P, g, ox, oy, oz, dx, dy, dz);
    }
    for (int r = 0; r < m; ++r) out[i0 + r] = Lane(P, r);
  }
}

APPEL_RAY_TARGET int64_t OccludedRange(const RayTrees& trees, const double* o, const double* d, bool toTarget,
                                       const int32_t* exclude, int excludeCols, const double* pError,
                                       const int32_t* order, int64_t begin, int64_t end, uint8_t* out) {
  if (excludeCols >= 2) return OccludedRays<2>(trees, o, d, toTarget, exclude, pError, order, begin, end, out);
  if (excludeCols == 1) return OccludedRays<1>(trees, o, d, toTarget, exclude, pError, order, begin, end, out);
  return OccludedRays<0>(trees, o, d, toTarget, exclude, pError, order, begin, end, out);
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
