// Watertight ray casting in double precision: first-hit, any-hit (shadow) and hit-count queries over the BVH.
#include "appel/raycast.h"

#include <emmintrin.h>
#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <cmath>
#include <cstring>
#include <limits>

#include "appel/predicates.h"

namespace appel {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxStack = 256;
constexpr double kSplitFraction = 32;  // references no longer than 1/32 of the scene diagonal

// Tie-break for a zero edge function: the ray is perturbed symbolically by (eps, eps^2) in the sheared
// plane; the triangle owns the edge F->T when the perturbed ray passes on its interior side. The two
// triangles sharing an edge traverse it in opposite directions, so exactly one owns it; around a
// vertex exactly one triangle of a fan that covers it owns it. s is the sign of the edge functions
// inside the triangle (s > 0: interior to the right of each directed edge).
inline bool OwnsEdge(double fx, double fy, double tx, double ty, int s) {
  const double o = s > 0 ? -1.0 : 1.0;
  const double ex = (tx - fx) * o, ey = (ty - fy) * o;
  return ey < 0 || (ey == 0 && ex > 0);
}

__attribute__((always_inline)) inline bool BoxHit(const BvhNode& n, const ShearedRay& r, double tMax, double* tNear) {
  constexpr double kGrow = 1 + 2 * Gamma(3);  // Ize 2013: robust slab test in floating point
  const double* b = n.bounds;
  const double txn = (b[3 * r.negX] - r.o.x) * r.invD.x;
  const double txf = (b[3 - 3 * r.negX] - r.o.x) * r.invD.x * kGrow;
  const double tyn = (b[1 + 3 * r.negY] - r.o.y) * r.invD.y;
  const double tyf = (b[4 - 3 * r.negY] - r.o.y) * r.invD.y * kGrow;
  const double tzn = (b[2 + 3 * r.negZ] - r.o.z) * r.invD.z;
  const double tzf = (b[5 - 3 * r.negZ] - r.o.z) * r.invD.z * kGrow;
  // NaN (origin on a slab plane of a zero direction component) leaves the interval unchanged.
  double tn = 0, tf = tMax;
  tn = txn > tn ? txn : tn;
  tn = tyn > tn ? tyn : tn;
  tn = tzn > tn ? tzn : tn;
  tf = txf < tf ? txf : tf;
  tf = tyf < tf ? tyf : tf;
  tf = tzf < tf ? tzf : tf;
  *tNear = tn;
  return tn <= tf;
}

}  // namespace

ShearedRay::ShearedRay(const Point3& origin, const Vector3& dir) : o(origin), d(dir) {
  invD = {1.0 / d.x, 1.0 / d.y, 1.0 / d.z};
  negX = std::signbit(invD.x);
  negY = std::signbit(invD.y);
  negZ = std::signbit(invD.z);
  kz = MaxDimension(Abs(d));
  kx = kz == 2 ? 0 : kz + 1;
  ky = kx == 2 ? 0 : kx + 1;
  // Indexed loads instead of Vector3::operator[] (a chain of selects); the same values.
  const double* D = reinterpret_cast<const double*>(&d);
  const double* O = reinterpret_cast<const double*>(&o);
  if (D[kz] < 0) std::swap(kx, ky);  // keep the winding
  sx = D[kx] / D[kz];
  sy = D[ky] / D[kz];
  sz = 1.0 / D[kz];
  okx = O[kx];
  oky = O[ky];
  okz = O[kz];
}

namespace {

inline double Max3(double a, double b, double c) {
  const double m = a > b ? a : b;
  return m > c ? m : c;
}

__attribute__((always_inline)) inline bool HitTriangle(const ShearedRay& r, const Point3& p0, const Point3& p1,
                                                       const Point3& p2, double tMax, RayHit* hit) {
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

}  // namespace

bool IntersectTriangle(const ShearedRay& r, const Point3& p0, const Point3& p1, const Point3& p2, double tMax,
                       RayHit* hit) {
  return HitTriangle(r, p0, p1, p2, tMax, hit);
}

Vector3 HitPointError(const TriangleRecord& tri, double b0, double b1, double b2) {
  const Vector3 s = Abs(tri.p0 * b0) + Abs(tri.p1 * b1) + Abs(tri.p2 * b2);
  return s * Gamma(7);
}

namespace {

// std::nextafter(v, +-inf) without the libm call (bit for bit the same, NaN and infinities included).
inline double NextUp(double v) {
  if (std::isinf(v) && v > 0) return v;
  if (v != v) return v;
  if (v == 0) return std::numeric_limits<double>::denorm_min();
  uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  b = v > 0 ? b + 1 : b - 1;
  std::memcpy(&v, &b, sizeof b);
  return v;
}
inline double NextDown(double v) { return -NextUp(-v); }

}  // namespace

Point3 OffsetRayOrigin(const Point3& p, const Vector3& pError, const Vector3& n, const Vector3& w) {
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

Status RayScene::Build(const double* vertices, size_t nv, const int32_t* triangles, const int32_t* triFace,
                       size_t nt) {
  for (size_t i = 0; i < 3 * nv; ++i)
    if (!std::isfinite(vertices[i])) return Status::NonFiniteVertex;
  int32_t maxFace = -1;
  for (size_t i = 0; i < nt; ++i) {
    for (int k = 0; k < 3; ++k)
      if (triangles[3 * i + k] < 0 || static_cast<size_t>(triangles[3 * i + k]) >= nv) return Status::BadIndex;
    if (triFace[i] < 0) return Status::BadIndex;
    maxFace = std::max(maxFace, triFace[i]);
  }
  auto V = [&](int32_t k) { return Point3(vertices[3 * k], vertices[3 * k + 1], vertices[3 * k + 2]); };
  std::vector<Point3> corners(3 * nt);
  faceNormal_.assign(static_cast<size_t>(maxFace + 1), Vector3());
  Bounds3 all;
  for (size_t i = 0; i < nt; ++i) {
    const Point3 a = V(triangles[3 * i]), b = V(triangles[3 * i + 1]), c = V(triangles[3 * i + 2]);
    corners[3 * i] = a;
    corners[3 * i + 1] = b;
    corners[3 * i + 2] = c;
    all.Grow(a);
    all.Grow(b);
    all.Grow(c);
    faceNormal_[triFace[i]] = faceNormal_[triFace[i]] + Cross(b - a, c - a);
  }
  for (auto& n : faceNormal_) {
    const double len = Length(n);
    if (len > 0) n = n / len;
  }
  // Long triangles become several clipped references (a triangle may sit in more than one leaf).
  const double diag = nt ? Length(all.hi - all.lo) : 0;
  const std::vector<PrimRef> refs = SplitTriangles(corners, diag / kSplitFraction);
  std::vector<Bounds3> boxes(refs.size());
  for (size_t k = 0; k < refs.size(); ++k) boxes[k] = refs[k].box;
  bvh_ = BuildBvh(boxes);
  tris_.resize(refs.size());
  for (size_t k = 0; k < refs.size(); ++k) {
    const int32_t i = refs[bvh_.order[k]].prim;
    tris_[k] = TriangleRecord{corners[3 * i], corners[3 * i + 1], corners[3 * i + 2], triFace[i], i};
  }
  triangleCount_ = nt;
  BuildPairNodes();
  return Status::Ok;
}

void RayScene::BuildPairNodes() {
  pairs_.clear();
  if (bvh_.nodes.empty() || tris_.empty()) return;
  // Map each interior binary node to one PairNode holding its two children (root: a node whose
  // child 0 is the whole tree, so a one-leaf tree works the same way).
  const std::vector<BvhNode>& bin = bvh_.nodes;
  auto setChild = [&](PairNode& p, int k, int32_t b, int32_t pairIndex) {
    for (int a = 0; a < 3; ++a) {
      p.lo[a][k] = bin[b].bounds[a];
      p.hi[a][k] = bin[b].bounds[3 + a];
    }
    p.ref[k].count = bin[b].count;
    p.ref[k].child = bin[b].count > 0 ? bin[b].first : pairIndex;
  };
  auto emptyChild = [](PairNode& p, int k) {
    for (int a = 0; a < 3; ++a) { p.lo[a][k] = kInf; p.hi[a][k] = -kInf; }
    p.ref[k] = {-1, -1};
  };
  pairs_.reserve(bin.size() / 2 + 2);
  pairs_.push_back(PairNode{});
  emptyChild(pairs_[0], 1);
  struct Item { int32_t bin, pair; };  // binary interior node -> its PairNode
  std::vector<Item> todo;
  if (bin[0].count > 0) {
    setChild(pairs_[0], 0, 0, -1);
    return;
  }
  pairs_.push_back(PairNode{});
  setChild(pairs_[0], 0, 0, 1);
  todo.push_back({0, 1});
  while (!todo.empty()) {
    const Item it = todo.back();
    todo.pop_back();
    for (int k = 0; k < 2; ++k) {
      const int32_t c = bin[it.bin].first + k;
      int32_t pairIndex = -1;
      if (bin[c].count == 0) {
        pairIndex = static_cast<int32_t>(pairs_.size());
        pairs_.push_back(PairNode{});
        todo.push_back({c, pairIndex});
      }
      setChild(pairs_[it.pair], k, c, pairIndex);
    }
  }
}

template <typename Visitor>
void RayScene::Traverse(const ShearedRay& ray, double& tMax, Visitor&& visit) const {
  if (pairs_.empty()) return;
  typedef double v2d __attribute__((vector_size(16)));
  constexpr double kGrow = 1 + 2 * Gamma(3);  // Ize 2013: robust slab test in floating point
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
  const PairNode* nodes = pairs_.data();
  for (;;) {
    const PairNode& n = nodes[idx];
    // Both children's slabs at once. NaN (origin on the slab plane of a zero direction component)
    // leaves the interval unchanged: max/min below return their second operand on NaN.
    const char* base = reinterpret_cast<const char*>(&n);
    auto plane = [base](size_t off) { return *reinterpret_cast<const v2d*>(base + off); };
    const v2d txn = (plane(nx) - ox) * ix, txf = (plane(fx) - ox) * ixf;
    const v2d tyn = (plane(ny) - oy) * iy, tyf = (plane(fy) - oy) * iyf;
    const v2d tzn = (plane(nz) - oz) * iz, tzf = (plane(fz) - oz) * izf;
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
        if (visit(tris_[q], tMax)) return;
    pop:
      for (;;) {
        if (sp == 0) return;
        const Entry e = stack[--sp];
        if (e.tNear <= tMax) { child = e.ref.child; count = e.ref.count; break; }
      }
    }
  }
}

bool RayScene::Intersect(const Point3& o, const Vector3& d, double tMax, RayHit* hit) const {
  const ShearedRay ray(o, d);
  bool found = false;
  RayHit best;
  Traverse(ray, tMax, [&](const TriangleRecord& tri, double& tm) {
    RayHit h;
    if (!HitTriangle(ray, tri.p0, tri.p1, tri.p2, tm, &h)) return false;
    h.front = Dot(Cross(tri.p1 - tri.p0, tri.p2 - tri.p0), d) < 0;
    bool take = !found;
    if (found) {
      const double tol = h.tErr + best.tErr;
      if (h.t < best.t - tol) take = true;
      else if (h.t <= best.t + tol) take = (h.front && !best.front) || (h.front == best.front && h.t < best.t);
    }
    if (take) {
      h.slot = static_cast<int32_t>(&tri - tris_.data());
      h.tri = tri.tri;
      h.face = tri.face;
      best = h;
      found = true;
      // Keep looking just past the hit for a coincident front face (the tie above).
      const double reach = best.t + 2 * best.tErr;
      tm = reach < tMax ? reach : tMax;
    }
    return false;
  });
  if (found) *hit = best;
  return found;
}

bool RayScene::Occluded(const Point3& o, const Vector3& d, double tMax, int32_t excludeA, int32_t excludeB) const {
  const ShearedRay ray(o, d);
  bool blocked = false;
  Traverse(ray, tMax, [&](const TriangleRecord& tri, double& tm) {
    if (tri.face == excludeA || tri.face == excludeB) return false;
    RayHit h;
    if (HitTriangle(ray, tri.p0, tri.p1, tri.p2, tm, &h)) { blocked = true; return true; }
    return false;
  });
  return blocked;
}

int32_t RayScene::CountHits(const Point3& o, const Vector3& d, double tMax) const {
  const ShearedRay ray(o, d);
  // A split triangle sits in several leaves: count each triangle once.
  std::vector<int32_t> seen;
  Traverse(ray, tMax, [&](const TriangleRecord& tri, double& tm) {
    RayHit h;
    if (HitTriangle(ray, tri.p0, tri.p1, tri.p2, tm, &h) &&
        std::find(seen.begin(), seen.end(), tri.tri) == seen.end())
      seen.push_back(tri.tri);
    return false;
  });
  return static_cast<int32_t>(seen.size());
}

void RayScene::IntersectBatch(const double* o, const double* d, const double* tMax, size_t n, int threads,
                              int32_t* face, int32_t* tri, double* t, double* point, double* pError) const {
  const int64_t count = static_cast<int64_t>(n);
#pragma omp parallel for schedule(dynamic, 256) num_threads(std::max(1, threads))
  for (int64_t i = 0; i < count; ++i) {
    const Point3 org(o[3 * i], o[3 * i + 1], o[3 * i + 2]);
    const Vector3 dir(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
    RayHit h;
    if (Intersect(org, dir, tMax ? tMax[i] : kInf, &h)) {
      const TriangleRecord& rec = tris_[h.slot];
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

void RayScene::OccludedBatch(const double* o, const double* d, bool toTarget, const int32_t* exclude,
                             int excludeCols, const double* pError, size_t n, int threads, uint8_t* out) const {
  const int64_t count = static_cast<int64_t>(n);
  const int32_t nFaces = FaceCount();
#pragma omp parallel for schedule(dynamic, 256) num_threads(std::max(1, threads))
  for (int64_t i = 0; i < count; ++i) {
    const Point3 p(o[3 * i], o[3 * i + 1], o[3 * i + 2]);
    const Vector3 v(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
    const int32_t exA = excludeCols > 0 ? exclude[excludeCols * i] : -1;
    const int32_t exB = excludeCols > 1 ? exclude[excludeCols * i + 1] : -1;
    const Vector3 w = toTarget ? v - p : v;
    Point3 start = p;
    if (exA >= 0 && exA < nFaces) {
      const Vector3 err = pError ? Vector3(pError[3 * i], pError[3 * i + 1], pError[3 * i + 2]) : Abs(p) * Gamma(7);
      start = OffsetRayOrigin(p, err, faceNormal_[exA], w);
    }
    const Vector3 dir = toTarget ? v - start : v;
    out[i] = Occluded(start, dir, toTarget ? 1.0 : kInf, exA, exB) ? 1 : 0;
  }
}

void RayScene::CountHitsBatch(const double* o, const double* d, const double* tMax, size_t n, int threads,
                              int32_t* out) const {
  const int64_t count = static_cast<int64_t>(n);
#pragma omp parallel for schedule(dynamic, 256) num_threads(std::max(1, threads))
  for (int64_t i = 0; i < count; ++i) {
    const Point3 org(o[3 * i], o[3 * i + 1], o[3 * i + 2]);
    const Vector3 dir(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
    out[i] = CountHits(org, dir, tMax ? tMax[i] : kInf);
  }
}

}  // namespace appel
