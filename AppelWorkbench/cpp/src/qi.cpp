// Quantitative invisibility: screen-space view mesh, contour lines, QI walks and direct ray counts.
#include "appel/qi.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "appel/expansion.h"
#include "appel/predicates.h"

namespace appel {
namespace {

/// Orient2d with its float filter inlined (the walk's inner loops call it millions of times): the
/// determinant in doubles decides when it exceeds Shewchuk's error bound, else the exact sign by
/// error-free expansions (GMP's rationals only outside their safe exponent range).
inline int Orient2dFast(double ax, double ay, double bx, double by, double cx, double cy) {
  using namespace expansion;
  const double l = (bx - ax) * (cy - ay), r = (by - ay) * (cx - ax);
  const double det = l - r;
  const double bound = 3.3306690738754716e-16 * (std::fabs(l) + std::fabs(r));
  // The filter's sign without a branch on it (which sign comes follows no pattern); only its
  // rare undecided case branches.
  const int s = static_cast<int>(det > bound) - static_cast<int>(-det > bound);
  if (s != 0) return s;
  // Both products exactly zero with no factor small enough to underflow: a factor of each is an
  // exactly zero difference (equal coordinates), so the determinant is exactly zero.
  if (l == 0 && r == 0 && Safe(bx - ax) && Safe(cy - ay) && Safe(by - ay) && Safe(cx - ax)) return 0;
  {
    // The same filter pivoted at c (differences of other pairs are often exact where these were not).
    const double l2 = (ax - cx) * (by - cy), r2 = (ay - cy) * (bx - cx), det2 = l2 - r2;
    const double bound2 = 3.3306690738754716e-16 * (std::fabs(l2) + std::fabs(r2));
    if (det2 > bound2) return 1;
    if (-det2 > bound2) return -1;
    if (l2 == 0 && r2 == 0 && Safe(ax - cx) && Safe(by - cy) && Safe(ay - cy) && Safe(bx - cx)) return 0;
  }
  if (Safe(ax) && Safe(ay) && Safe(bx) && Safe(by) && Safe(cx) && Safe(cy)) return Orient2dSign(ax, ay, bx, by, cx, cy);
  return Orient2d(ax, ay, bx, by, cx, cy);
}

/// Shortest run kept, as a fraction of its line.
constexpr double kTinyRun = 1e-9;

inline int Sign(double v) { return (v > 0) - (v < 0); }

/// Orientation of the point p displaced by eps*(1,0)+eps^2*(0,1) against the fixed line c0 -> c1.
inline int OrientDisplacedPoint(const Point3& c0, const Point3& c1, double px, double py) {
  int o = Orient2dFast(c0.x, c0.y, c1.x, c1.y, px, py);
  if (o != 0) return o;
  o = Sign(c0.y - c1.y);  // d/d eps of cross(c1 - c0, p + eps*(1,0) - c0)
  if (o != 0) return o;
  return Sign(c1.x - c0.x);
}

/// Side of a point lying exactly on the line c0 -> c1 once displaced by eps*(1,0)+eps^2*(0,1).
inline int DisplacedSide(const Point3& c0, const Point3& c1) {
  const int o = Sign(c0.y - c1.y);
  return o != 0 ? o : Sign(c1.x - c0.x);
}

/// Orientation of the fixed point w against the displaced line a' -> b' (same displacement).
inline int OrientDisplacedLine(const Point3& a, const Point3& b, const Point3& w) {
  int o = Orient2dFast(a.x, a.y, b.x, b.y, w.x, w.y);
  if (o != 0) return o;
  o = Sign(b.y - a.y);
  if (o != 0) return o;
  return Sign(a.x - b.x);
}

/// Parameter t of the point where the line a-b meets the line through c0, c1 (float). Always computed
/// from the endpoint with the smaller vertex id first (callers pass them so), so the walk, the sweep
/// and the count get the very same number for one triangle edge.
/// When the two lines are nearly parallel the double cross products cancel; then they are redone in
/// double-double (differences exact, products to ~2^-104), so t is accurate to ~1e-16 however flat
/// the crossing.
inline double CrossT(const Point3& c0, const Point3& c1, const Point3& a, const Point3& b) {
  const double ex = c1.x - c0.x, ey = c1.y - c0.y;
  const double pa = ex * (a.y - c0.y), qa = ey * (a.x - c0.x), pb = ex * (b.y - c0.y), qb = ey * (b.x - c0.x);
  const double fa = pa - qa, fb = pb - qb;
  const double err = 8.9e-16 * (std::fabs(pa) + std::fabs(qa) + std::fabs(pb) + std::fabs(qb));
  double t;
  if (err <= 1e-13 * (std::fabs(fa) + std::fabs(fb))) {
    const double den = fa - fb;
    t = den != 0 ? fa / den : 0.5;
  } else if (expansion::Safe(c0.x) && expansion::Safe(c0.y) && expansion::Safe(c1.x) && expansion::Safe(c1.y) &&
             expansion::Safe(a.x) && expansion::Safe(a.y) && expansion::Safe(b.x) && expansion::Safe(b.y)) {
    // Double-double: the differences exactly, products and sums to ~2^-104.
    using namespace expansion;
    const DD qex = DDFromDiff(c1.x, c0.x), qey = DDFromDiff(c1.y, c0.y);
    const DD ga = DDAdd(DDMul(qex, DDFromDiff(a.y, c0.y)), DDNeg(DDMul(qey, DDFromDiff(a.x, c0.x))));
    const DD gb = DDAdd(DDMul(qex, DDFromDiff(b.y, c0.y)), DDNeg(DDMul(qey, DDFromDiff(b.x, c0.x))));
    const DD den = DDAdd(ga, DDNeg(gb));
    t = den.hi != 0 ? DDDivToDouble(ga, den) : 0.5;
  } else {  // coordinates beyond the double-double range (a perspective eye almost on the model)
    using Q = __float128;
    const Q qex = Q(c1.x) - Q(c0.x), qey = Q(c1.y) - Q(c0.y);
    const Q ga = qex * (Q(a.y) - Q(c0.y)) - qey * (Q(a.x) - Q(c0.x));
    const Q gb = qex * (Q(b.y) - Q(c0.y)) - qey * (Q(b.x) - Q(c0.x));
    const Q den = ga - gb;
    t = den != 0 ? static_cast<double>(ga / den) : 0.5;
  }
  return t < 0 ? 0.0 : (t > 1 ? 1.0 : t);
}

/// The four products a crossing of the segment a-b with the line c0 -> c1 is decided from: Orient2dFast's
/// of a and of b against c0 -> c1 (l, r each) are CrossT(c0, c1, a, b)'s (pa, qa, pb, qb) operation for
/// operation, so computing them once gives both the very same bits.
struct EdgeProducts {
  double pa, qa, pb, qb;
  EdgeProducts(const Point3& c0, const Point3& c1, const Point3& a, const Point3& b) {
    const double ex = c1.x - c0.x, ey = c1.y - c0.y;
    pa = ex * (a.y - c0.y); qa = ey * (a.x - c0.x); pb = ex * (b.y - c0.y); qb = ey * (b.x - c0.x);
  }
  /// Orient2dFast's float filter on the products (l, r): its sign where the filter decides, else 0.
  static int Filtered(double l, double r) {
    const double det = l - r, bound = 3.3306690738754716e-16 * (std::fabs(l) + std::fabs(r));
    return static_cast<int>(det > bound) - static_cast<int>(-det > bound);  // no branch, as in Orient2dFast
  }
  /// OrientDisplacedPoint(c0, c1, a.x, a.y) and (b.x, b.y), from the products where the filter decides.
  void PointSides(const Point3& c0, const Point3& c1, const Point3& a, const Point3& b, int* oa, int* ob) const {
    *oa = Filtered(pa, qa);
    if (*oa == 0) *oa = OrientDisplacedPoint(c0, c1, a.x, a.y);
    *ob = Filtered(pb, qb);
    if (*ob == 0) *ob = OrientDisplacedPoint(c0, c1, b.x, b.y);
  }
  /// CrossT(c0, c1, a, b): its well-conditioned branch from the products, else CrossT itself.
  double Cross(const Point3& c0, const Point3& c1, const Point3& a, const Point3& b) const {
    const double fa = pa - qa, fb = pb - qb;
    const double err = 8.9e-16 * (std::fabs(pa) + std::fabs(qa) + std::fabs(pb) + std::fabs(qb));
    if (!(err <= 1e-13 * (std::fabs(fa) + std::fabs(fb)))) return CrossT(c0, c1, a, b);
    const double den = fa - fb;
    const double t = den != 0 ? fa / den : 0.5;
    return t < 0 ? 0.0 : (t > 1 ? 1.0 : t);
  }
};

/// The tie rule for points of a line (docs/hidden-lines.md): side of the point a + t (b - a) of the
/// displaced line a'-b' against the directed line c0 -> c1 (c0, c1 given in vertex-id order; `flip`
/// reverses the direction). Decided by the exact sides of the displaced ends; where they differ, by t
/// against the crossing parameter CrossT. A point of the line is never "on" an edge, and the walk, the
/// sweep and the ray count use this one function, so they cannot disagree at a tie.
inline int SideOnLine(const Point3& c0, const Point3& c1, bool flip, const Point3& a, const Point3& b, double t) {
  const int oa = OrientDisplacedPoint(c0, c1, a.x, a.y), ob = OrientDisplacedPoint(c0, c1, b.x, b.y);
  const int s = (oa == ob) ? oa : (t < CrossT(c0, c1, a, b) ? oa : ob);
  return flip ? -s : s;
}

inline uint64_t EdgeKey(int32_t u, int32_t v) {
  const uint32_t a = static_cast<uint32_t>(std::min(u, v)), b = static_cast<uint32_t>(std::max(u, v));
  return (static_cast<uint64_t>(a) << 32) | b;
}

using Event = QiEvent;

}  // namespace

bool ViewFrame::ToScreen(const Point3& p, Point3* s) const {
  const Vector3 q = p - origin;
  const double vx = Dot(q, x), vy = Dot(q, y), vz = Dot(q, z);
  if (distance <= 0) { *s = Point3(vx, vy, vz); return std::isfinite(vx) && std::isfinite(vy) && std::isfinite(vz); }
  const double w = (distance - vz) / distance;
  if (!(w > 0)) return false;
  *s = Point3(vx / w, vy / w, vz / w);
  return true;
}

Point3 ViewFrame::FromScreen(const Point3& s) const {
  double vx = s.x, vy = s.y, vz = s.z;
  if (distance > 0) {
    vz = s.z * distance / (distance + s.z);
    const double w = (distance - vz) / distance;
    vx = s.x * w;
    vy = s.y * w;
  }
  return origin + x * vx + y * vy + z * vz;
}

ViewFrame ViewFrame::FromLight(const Vector3& dirOrPos, bool isPoint, const Point3& center) {
  ViewFrame f;
  f.origin = center;
  Vector3 zz = isPoint ? dirOrPos - center : dirOrPos;
  const double len = Length(zz);
  f.z = zz / len;
  f.distance = isPoint ? len : 0.0;
  const Vector3 a = Abs(f.z);
  const Vector3 helper = (a.x <= a.y && a.x <= a.z) ? Vector3(1, 0, 0) : (a.y <= a.z ? Vector3(0, 1, 0) : Vector3(0, 0, 1));
  f.x = Normalize(Cross(helper, f.z));
  f.y = Cross(f.z, f.x);
  return f;
}

Status ViewMesh::Build(const MeshInput& mesh, const ViewFrame& frame, double depthTolerance, bool hidingEdgesOnly) {
  frame_ = frame;
  const size_t nv = mesh.nVertices, nt = mesh.nTriangles;
  sv_.assign(nv, Point3());
  std::vector<uint8_t> used(nv, 0);
  for (size_t t = 0; t < 3 * nt; ++t) {
    const int32_t v = mesh.triangles[t];
    if (v < 0 || static_cast<size_t>(v) >= nv) return Status::BadIndex;
    used[v] = 1;
  }
  for (size_t i = 0; i < nv; ++i) {
    const Point3 p(mesh.vertices[3 * i], mesh.vertices[3 * i + 1], mesh.vertices[3 * i + 2]);
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) {
      if (used[i]) return Status::NonFiniteVertex;
      continue;
    }
    if (!frame.ToScreen(p, &sv_[i]) && used[i]) return Status::DegenerateCamera;
  }
  // Classify each triangle: seen from its spatial side (projected counter-clockwise once oriented
  // by its face normal), or, for a sheet, seen at all (Appel: a face hides only from its spatial side).
  tri_.resize(nt);
  triFace_.resize(nt);
  hiding_.assign(nt, 0);
  facing_.assign(nt, 0);
  triBox_.resize(nt);
  plane_.resize(nt);
  // Indexed writes into tables sized for the most, trimmed after (no per-item capacity checks).
  hidingIds_.resize(nt);
  allIds_.resize(nt);
  size_t nHiding = 0, nAll = 0;
  for (size_t t = 0; t < nt; ++t) {
    std::array<int32_t, 3> v = {mesh.triangles[3 * t], mesh.triangles[3 * t + 1], mesh.triangles[3 * t + 2]};
    const int32_t f = mesh.triFace[t];
    if (f < 0 || static_cast<size_t>(f) >= mesh.nFaces) return Status::BadIndex;
    triFace_[t] = f;
    const Point3 p0(mesh.vertices[3 * v[0]], mesh.vertices[3 * v[0] + 1], mesh.vertices[3 * v[0] + 2]);
    const Point3 p1(mesh.vertices[3 * v[1]], mesh.vertices[3 * v[1] + 1], mesh.vertices[3 * v[1] + 2]);
    const Point3 p2(mesh.vertices[3 * v[2]], mesh.vertices[3 * v[2] + 1], mesh.vertices[3 * v[2] + 2]);
    const Vector3 n(mesh.faceNormal[3 * f], mesh.faceNormal[3 * f + 1], mesh.faceNormal[3 * f + 2]);
    if (Dot(Cross(p1 - p0, p2 - p0), n) < 0) std::swap(v[1], v[2]);
    const Point3 &s0 = sv_[v[0]], &s1 = sv_[v[1]], &s2 = sv_[v[2]];
    const int o = Orient2dFast(s0.x, s0.y, s1.x, s1.y, s2.x, s2.y);
    facing_[t] = static_cast<int8_t>(o);
    if (o < 0) std::swap(v[1], v[2]);  // keep every projected triangle counter-clockwise
    tri_[t] = v;
    const bool sheet = mesh.faceTwoSided && mesh.faceTwoSided[f];
    hiding_[t] = static_cast<int8_t>(sheet ? (o != 0) : (o > 0));
    Box2 b;
    b.Add(s0.x, s0.y); b.Add(s1.x, s1.y); b.Add(s2.x, s2.y);
    triBox_[t] = b;
    const Vector3 nrm = Cross(sv_[v[1]] - sv_[v[0]], sv_[v[2]] - sv_[v[0]]);
    plane_[t] = {nrm.x, nrm.y, nrm.z, Dot(nrm, sv_[v[0]] - Point3()), std::fabs(nrm.x) + std::fabs(nrm.y) + std::fabs(nrm.z)};
    allIds_[nAll] = static_cast<int32_t>(t);
    nAll += o != 0;
    hidingIds_[nHiding] = static_cast<int32_t>(t);
    nHiding += hiding_[t] != 0;
  }
  hidingIds_.resize(nHiding);
  allIds_.resize(nAll);
  allGridBuilt_ = false;  // built on first use (shadows only)
  // Triangle-edge table: every edge with the triangles on it, in (min vertex, max vertex, triangle)
  // order: bucketed by the smaller vertex (linear), each small bucket sorted by insertion. With
  // hidingEdgesOnly, the hiding triangles alone (all that contours and walks read of it).
  {
    std::vector<uint32_t> bstart(nv + 1, 0);
    for (size_t t = 0; t < nt; ++t)
      if (!hidingEdgesOnly || hiding_[t])
        for (int k = 0; k < 3; ++k) {
          const int32_t u = tri_[t][k], w = tri_[t][(k + 1) % 3];
          if (u != w) ++bstart[std::min(u, w) + 1];
        }
    for (size_t i = 0; i < nv; ++i) bstart[i + 1] += bstart[i];
    std::vector<std::pair<int32_t, int32_t>> items(bstart[nv]);  // (max vertex, 3 * triangle + its edge)
    std::vector<uint32_t> fill(bstart.begin(), bstart.end() - 1);
    for (size_t t = 0; t < nt; ++t)
      if (!hidingEdgesOnly || hiding_[t])
        for (int k = 0; k < 3; ++k) {
          const int32_t u = tri_[t][k], w = tri_[t][(k + 1) % 3];
          if (u != w) items[fill[std::min(u, w)]++] = {std::max(u, w), static_cast<int32_t>(3 * t + k)};
        }
    triEdge_.assign(nt, {-1, -1, -1});
    edgeKey_.resize(items.size()); edgeTriStart_.resize(items.size() + 1);
    edgeTri_.resize(items.size());
    vertEdgeStart_.assign(nv + 1, 0);
    uint32_t nEdges = 0;
    for (size_t v = 0; v < nv; ++v) {
      vertEdgeStart_[v] = nEdges;
      const uint32_t b0 = bstart[v], b1 = bstart[v + 1];
      for (uint32_t i = b0 + 1; i < b1; ++i)  // stable: triangles stay in increasing order per edge
        for (uint32_t j = i; j > b0 && items[j - 1].first > items[j].first; --j) std::swap(items[j - 1], items[j]);
      for (uint32_t i = b0; i < b1; ++i) {
        if (i == b0 || items[i].first != items[i - 1].first) {
          edgeKey_[nEdges] = EdgeKey(static_cast<int32_t>(v), items[i].first);
          edgeTriStart_[nEdges++] = i;  // edgeTri_ is items' order
        }
        edgeTri_[i] = items[i].second / 3;
        triEdge_[items[i].second / 3][items[i].second % 3] = static_cast<int32_t>(nEdges - 1);
      }
    }
    edgeKey_.resize(nEdges);
    edgeTriStart_[nEdges] = static_cast<uint32_t>(items.size());
    edgeTriStart_.resize(nEdges + 1);
    vertEdgeStart_[nv] = nEdges;
  }
  // Contour lines (Appel 1967): edges where the hiding triangles on the two sides differ in number.
  contours_.clear(); contourTri_.clear(); contourSide_.clear();
  contourTri_.reserve(edgeTri_.size()); contourSide_.reserve(edgeTri_.size());
  edgeContour_.assign(edgeKey_.size(), 0);
  std::vector<Box2> cbox;
  for (size_t e = 0; e < edgeKey_.size(); ++e) {
    const int32_t u = static_cast<int32_t>(edgeKey_[e] >> 32), v = static_cast<int32_t>(edgeKey_[e] & 0xffffffffu);
    const Point3 &a = sv_[u], &b = sv_[v];
    if (a.x == b.x && a.y == b.y) continue;  // seen end-on: no crossing possible
    const uint32_t begin = static_cast<uint32_t>(contourTri_.size());
    int weight = 0;
    for (uint32_t k = edgeTriStart_[e]; k < edgeTriStart_[e + 1]; ++k) {
      const int32_t t = edgeTri_[k];
      if (!hiding_[t]) continue;
      int32_t w = tri_[t][0];
      for (int j = 0; j < 3; ++j) if (tri_[t][j] != u && tri_[t][j] != v) w = tri_[t][j];
      const Point3& c = sv_[w];
      const int side = Orient2dFast(a.x, a.y, b.x, b.y, c.x, c.y);
      weight += side;
      contourTri_.push_back(t);
      contourSide_.push_back(static_cast<int8_t>(side));
    }
    if (weight == 0) { contourTri_.resize(begin); contourSide_.resize(begin); continue; }
    contours_.push_back({u, v, begin, static_cast<uint32_t>(contourTri_.size())});
    edgeContour_[e] = 1;
    Box2 b2; b2.Add(a.x, a.y); b2.Add(b.x, b.y);
    cbox.push_back(b2);
  }
  contourGrid_.Build(cbox, 0.25);
  contourCand_.resize(cbox.size());
  contourBox_.swap(cbox);
  Box2 all;
  double zlo = 1e300, zhi = -1e300;
  for (size_t i = 0; i < nv; ++i) if (used[i]) { all.Add(sv_[i].x, sv_[i].y); zlo = std::min(zlo, sv_[i].z); zhi = std::max(zhi, sv_[i].z); }
  const double diag = nt ? std::sqrt((all.x1 - all.x0) * (all.x1 - all.x0) + (all.y1 - all.y0) * (all.y1 - all.y0) + (zhi - zlo) * (zhi - zlo)) : 0.0;
  sceneSize_ = diag;
  coordMax_ = 0;
  for (size_t i = 0; i < nv; ++i)
    if (used[i]) coordMax_ = std::max(coordMax_, std::max(std::fabs(sv_[i].x), std::max(std::fabs(sv_[i].y), std::fabs(sv_[i].z))));
  depthTol_ = depthTolerance >= 0 ? depthTolerance : kDepthTolerance * diag;
  // Hiding triangles per vertex; vertices at one screen position (unwelded duplicates) grouped.
  vertTriStart_.assign(nv + 1, 0);
  for (int32_t t : hidingIds_) for (int k = 0; k < 3; ++k) ++vertTriStart_[tri_[t][k] + 1];
  for (size_t i = 0; i < nv; ++i) vertTriStart_[i + 1] += vertTriStart_[i];
  vertTri_.resize(vertTriStart_[nv]);
  {
    std::vector<uint32_t> fill(vertTriStart_.begin(), vertTriStart_.end() - 1);
    for (int32_t t : hidingIds_) for (int k = 0; k < 3; ++k) vertTri_[fill[tri_[t][k]]++] = t;
  }
  // Groups by exact screen position in one hashing pass (first-seen order), vertices ascending in each.
  {
    size_t cap = 16;
    while (cap < 2 * nv) cap <<= 1;
    std::vector<int32_t> slot(cap, -1);  // a vertex of the group at that position
    std::vector<int32_t> groupOfVertex(nv);
    std::vector<uint32_t> count;
    auto bits = [](double v) { v += 0.0; uint64_t u; std::memcpy(&u, &v, sizeof u); return u; };
    for (size_t i = 0; i < nv; ++i) {
      const Point3& p = sv_[i];
      uint64_t h = bits(p.x) * 0x9E3779B97F4A7C15ull ^ (bits(p.y) + 0x632BE59BD9B4E019ull) * 0xC2B2AE3D27D4EB4Full ^
                   bits(p.z) * 0x165667B19E3779F9ull;
      h ^= h >> 29;
      size_t k = h & (cap - 1);
      while (slot[k] >= 0) {
        const Point3& q = sv_[slot[k]];
        if (q.x == p.x && q.y == p.y && q.z == p.z) break;
        k = (k + 1) & (cap - 1);
      }
      if (slot[k] < 0) { slot[k] = static_cast<int32_t>(i); groupOfVertex[i] = static_cast<int32_t>(count.size()); count.push_back(0); }
      else groupOfVertex[i] = groupOfVertex[slot[k]];
      ++count[groupOfVertex[i]];
    }
    groupStart_.assign(count.size() + 1, 0);
    for (size_t g = 0; g < count.size(); ++g) groupStart_[g + 1] = groupStart_[g] + count[g];
    std::vector<uint32_t> fill(groupStart_.begin(), groupStart_.end() - 1);
    groupVerts_.resize(nv);
    for (size_t i = 0; i < nv; ++i) groupVerts_[fill[groupOfVertex[i]]++] = static_cast<int32_t>(i);
    posGroup_.swap(groupOfVertex);
  }
  // A face whose triangles do not all project with one orientation is seen (almost) edge-on: only
  // then can a line on it cross, in the picture, the border between it and another hiding face.
  faceFolded_.assign(mesh.nFaces, 0);
  {
    std::vector<int8_t> first(mesh.nFaces, 2);
    for (size_t t = 0; t < nt; ++t) {
      const int32_t f = triFace_[t];
      if (facing_[t] == 0) faceFolded_[f] = 1;
      else if (first[f] == 2) first[f] = facing_[t];
      else if (first[f] != facing_[t]) faceFolded_[f] = 1;
    }
  }
  faceTriStart_.assign(mesh.nFaces + 1, 0);
  for (int32_t t : hidingIds_) ++faceTriStart_[triFace_[t] + 1];
  for (size_t f = 0; f < mesh.nFaces; ++f) faceTriStart_[f + 1] += faceTriStart_[f];
  faceTri_.resize(faceTriStart_[mesh.nFaces]);
  {
    std::vector<uint32_t> fill(faceTriStart_.begin(), faceTriStart_.end() - 1);
    for (int32_t t : hidingIds_) faceTri_[fill[triFace_[t]]++] = t;
  }
  nearMark_.assign(nt, 0);
  nearEpoch_ = 0;
  // Hiding triangles by picture-plane cell with their depth range per cell: the ray counts, the sweep
  // and the search for surfaces within the depth tolerance of a line all query it.
  hidingGrid_.Build(sv_, tri_, hidingIds_, plane_, 1e-9 * (sceneSize_ + coordMax_), 1e-9 * sceneSize_, 1.0);
  hiding_rec_.resize(hidingIds_.size());
  tolCand_.resize(hidingIds_.size());
  countCand_.resize(hidingGrid_.MaxPerCell());
  for (size_t k = 0; k < hidingIds_.size(); ++k) {
    const int32_t t = hidingIds_[k];
    const std::array<double, 5>& pl = plane_[t];
    hiding_rec_[k] = {triBox_[t], {pl[0], pl[1], pl[2], pl[3], pl[4]}, t, triFace_[t]};
  }
  return Status::Ok;
}

int64_t ViewMesh::EdgeKeyIndex(int32_t u, int32_t v) const {
  // The edges of the smaller vertex are consecutive in edgeKey_ (a few): scan them.
  const int32_t lo = std::min(u, v);
  if (lo < 0 || static_cast<size_t>(lo) + 1 >= vertEdgeStart_.size()) return -1;
  const uint64_t k = EdgeKey(u, v);
  for (uint32_t e = vertEdgeStart_[lo], e1 = vertEdgeStart_[lo + 1]; e < e1; ++e)
    if (edgeKey_[e] == k) return e;
  return -1;
}

int ViewMesh::ContourWeight(int32_t u, int32_t v) const {
  const int64_t e = EdgeKeyIndex(u, v);
  if (e < 0) return 0;
  const int32_t a = std::min(u, v), b = std::max(u, v);
  const Point3 &pa = sv_[a], &pb = sv_[b];
  if (pa.x == pb.x && pa.y == pb.y) return 0;
  int weight = 0;
  for (uint32_t k = edgeTriStart_[e]; k < edgeTriStart_[e + 1]; ++k) {
    const int32_t t = edgeTri_[k];
    if (!hiding_[t]) continue;
    int32_t w = tri_[t][0];
    for (int j = 0; j < 3; ++j) if (tri_[t][j] != a && tri_[t][j] != b) w = tri_[t][j];
    weight += Orient2dFast(pa.x, pa.y, pb.x, pb.y, sv_[w].x, sv_[w].y);
  }
  return weight;
}

void ViewMesh::EdgeFaces(int32_t u, int32_t v, std::vector<int32_t>* faces) const {
  faces->clear();
  const int64_t e = EdgeKeyIndex(u, v);
  if (e < 0) return;
  for (uint32_t k = edgeTriStart_[e]; k < edgeTriStart_[e + 1]; ++k) faces->push_back(triFace_[edgeTri_[k]]);
}

bool ViewMesh::InsideDisplaced(int32_t t, double px, double py) const {
  const std::array<int32_t, 3>& v = tri_[t];
  for (int k = 0; k < 3; ++k)
    if (OrientDisplacedPoint(sv_[v[k]], sv_[v[(k + 1) % 3]], px, py) <= 0) return false;
  return true;
}

double ViewMesh::PlaneDepth(int32_t t, double x, double y) const {
  // plane_[t] holds Cross(b - a, c - a) for a, b, c = tri_[t]: the same normal, computed once.
  const Point3& a = sv_[tri_[t][0]];
  const std::array<double, 5>& n = plane_[t];
  return a.z - (n[0] * (x - a.x) + n[1] * (y - a.y)) / n[2];
}

size_t ViewMesh::CountCandidates(const Point3& p) {
  // The grid's candidates, then those whose box holds p, kept without a branch (in or out follows no
  // pattern), in the grid's order.
  uint32_t* const cand = countCand_.data();
  const size_t nc = hidingGrid_.CollectPoint(p.x, p.y, p.z, cand);
  size_t nk = 0;
  for (size_t i = 0; i < nc; ++i) {
    const uint32_t k = cand[i];
    const Box2& b = triBox_[hidingIds_[k]];
    cand[nk] = k;
    nk += static_cast<size_t>(!(p.x < b.x0) & !(p.x > b.x1) & !(p.y < b.y0) & !(p.y > b.y1));
  }
  return nk;
}

int ViewMesh::CountHiding(const Point3& p, const int32_t* exclude, int nExclude) {
  int count = 0;
  const size_t nk = CountCandidates(p);
  for (size_t i = 0; i < nk; ++i) {
    const int32_t t = hidingIds_[countCand_[i]];
    // Strictly in front (the cheaper test first): p lies below the plane of the counter-clockwise triangle.
    if (!(PlaneDepth(t, p.x, p.y) - p.z > depthTol_)) continue;
    if (Excluded(triFace_[t], exclude, nExclude)) continue;
    if (InsideDisplaced(t, p.x, p.y)) ++count;
  }
  return count;
}

void ViewMesh::EnsureAllGrid() {
  if (allGridBuilt_) return;
  std::vector<Box2> boxes;
  boxes.reserve(allIds_.size());
  for (int32_t t : allIds_) boxes.push_back(triBox_[t]);
  allGrid_.Build(boxes, 2.0);
  allGridBuilt_ = true;
}

void ViewMesh::TrianglesNear(const Box2& box, std::vector<int32_t>* out) {
  out->clear();
  EnsureAllGrid();
  allGrid_.Query(box, [&](uint32_t k) {
    const int32_t t = allIds_[k];
    if (triBox_[t].Overlaps(box)) out->push_back(t);
  });
}

int ViewMesh::CountHidingOnLine(const Point3& a, const Point3& b, double t, const int32_t* exclude, int nExclude) {
  const Point3 p = a + (b - a) * t;
  int count = 0;
  const size_t nk = CountCandidates(p);
  for (size_t i = 0; i < nk; ++i) {
    const int32_t tr = hidingIds_[countCand_[i]];
    if (Excluded(triFace_[tr], exclude, nExclude)) continue;
    if (!InsideOnLine(tr, a, b, t)) continue;
    if (PlaneDepth(tr, p.x, p.y) - p.z > TolFor(tr, a, b)) ++count;
  }
  return count;
}

bool ViewMesh::InsideOnLine(int32_t tr, const Point3& a, const Point3& b, double t) const {
  const std::array<int32_t, 3>& v = tri_[tr];
  {
    // Float pre-test: the rounded point clearly (by far more than rounding, of it and of the crossing
    // parameter) right of an edge of the counter-clockwise triangle is outside whatever the tie rule says.
    // Likewise clearly left of all three edges: inside whatever the tie rule says.
    const double px = a.x + t * (b.x - a.x), py = a.y + t * (b.y - a.y), delta = 1e-12 * coordMax_;
    bool clearlyInside = true;
    for (int j = 0; j < 3; ++j) {
      const Point3 &c0 = sv_[v[j]], &c1 = sv_[v[(j + 1) % 3]];
      const double ex = c1.x - c0.x, ey = c1.y - c0.y;
      const double side = ex * (py - c0.y) - ey * (px - c0.x), bound = (std::fabs(ex) + std::fabs(ey)) * delta;
      if (side < -bound) return false;
      clearlyInside = clearlyInside && side > bound;
    }
    if (clearlyInside) return true;
  }
  for (int j = 0; j < 3; ++j) {
    const int32_t u = v[j], w = v[(j + 1) % 3];
    const bool flip = u > w;
    if (SideOnLine(sv_[flip ? w : u], sv_[flip ? u : w], flip, a, b, t) <= 0) return false;
  }
  return true;
}

template <typename Inside>
int32_t ViewMesh::NearestBehind(const Point3& p, const int32_t* exclude, int nExclude, Inside&& inside) {
  Box2 q; q.Add(p.x, p.y);
  int32_t best = -1;
  double bestZ = 0;
  EnsureAllGrid();
  allGrid_.Query(q, [&](uint32_t k) {
    const int32_t t = allIds_[k];
    const Box2& b = triBox_[t];
    if (p.x < b.x0 || p.x > b.x1 || p.y < b.y0 || p.y > b.y1) return;
    if (Excluded(triFace_[t], exclude, nExclude)) return;
    if (!inside(t)) return;
    const double z = PlaneDepth(t, p.x, p.y);
    if (!(z < p.z - depthTol_)) return;  // not behind p
    if (best < 0 || z > bestZ) { best = t; bestZ = z; }
  });
  return best;
}

int32_t ViewMesh::NextBehind(const Point3& p, const int32_t* exclude, int nExclude) {
  return NearestBehind(p, exclude, nExclude, [&](int32_t t) { return InsideDisplaced(t, p.x, p.y); });
}

int32_t ViewMesh::NextBehindBeside(const Point3& a, const Point3& b, double t, const Point3& inner,
                                   const int32_t* exclude, int nExclude) {
  return NearestBehind(a + (b - a) * t, exclude, nExclude, [&](int32_t tr) {
    const std::array<int32_t, 3>& v = tri_[tr];
    for (int j = 0; j < 3; ++j) {
      const int32_t u = v[j], w = v[(j + 1) % 3];
      const Point3 &c0 = sv_[u], &c1 = sv_[w];
      int s;
      if (Orient2dFast(c0.x, c0.y, c1.x, c1.y, a.x, a.y) == 0 && Orient2dFast(c0.x, c0.y, c1.x, c1.y, b.x, b.y) == 0)
        s = -Orient2dFast(c0.x, c0.y, c1.x, c1.y, inner.x, inner.y);  // edge on the contour's line
      else
        s = u > w ? SideOnLine(c1, c0, true, a, b, t) : SideOnLine(c0, c1, false, a, b, t);
      if (s <= 0) return false;
    }
    return true;
  });
}

const Point3& ViewMesh::ContourInner(const ContourEdge& c) const {
  int weight = 0;
  for (uint32_t k = c.triBegin; k < c.triEnd; ++k) weight += contourSide_[k];
  for (uint32_t k = c.triBegin; k < c.triEnd; ++k) {
    if (contourSide_[k] * weight <= 0) continue;
    const std::array<int32_t, 3>& v = tri_[contourTri_[k]];
    for (int j = 0; j < 3; ++j) if (v[j] != c.v0 && v[j] != c.v1) return sv_[v[j]];
  }
  return sv_[c.v0];  // not reached: a contour has a nonzero weight
}

bool ViewMesh::ClipToTriangle(int32_t t, const Point3& a, const Point3& b, double* lo, double* hi) const {
  double zlo, zhi;
  return ClipWithDepth(t, a, b, lo, hi, &zlo, &zhi);
}

bool ViewMesh::ClipWithDepth(int32_t t, const Point3& a, const Point3& b, double* lo, double* hi, double* zlo,
                             double* zhi, bool keepSliver) const {
  // The same rule as InsideOnLine: exact sides of the displaced ends, the crossing parameter CrossT.
  // The triangle's depth at a clip end is interpolated along the edge that made it (well conditioned
  // even for a sliver seen almost edge-on, where the plane's depth is not).
  const std::array<int32_t, 3>& v = tri_[t];
  double l = *lo, h = *hi;
  int el = -1, eh = -1;
  for (int k = 0; k < 3; ++k) {
    const int32_t u = v[k], w = v[(k + 1) % 3];
    const bool flip = u > w;
    const Point3 &c0 = sv_[flip ? w : u], &c1 = sv_[flip ? u : w];
    const EdgeProducts pr(c0, c1, a, b);
    int oa, ob;
    pr.PointSides(c0, c1, a, b, &oa, &ob);
    if (flip) { oa = -oa; ob = -ob; }
    if (oa == ob) { if (oa <= 0) return false; continue; }
    const double r = pr.Cross(c0, c1, a, b);
    if (oa > 0) { if (r < h) { h = r; eh = k; } } else if (r > l) { l = r; el = k; }
  }
  // A sliver seen almost edge-on may be crossed over a parameter interval below the resolution of t;
  // keepSliver reports it (lo = hi) with its depths on both crossed edges.
  if (!(l < h) && !(keepSliver && l - h <= 1e-12)) return false;
  if (!(l < h)) h = l;
  auto depthAt = [&](int k, double s) {
    const Point3 p = a + (b - a) * s;
    if (k < 0) return PlaneDepth(t, p.x, p.y);
    const int32_t u = std::min(v[k], v[(k + 1) % 3]), w = std::max(v[k], v[(k + 1) % 3]);
    const Point3 &c0 = sv_[u], &c1 = sv_[w];
    const double sc = CrossT(a, b, c0, c1);  // where along the edge the line meets it
    return c0.z + sc * (c1.z - c0.z);
  };
  *lo = l; *hi = h;
  *zlo = depthAt(el, l);
  *zhi = depthAt(eh, h);
  return true;
}

ViewMesh::PlaneSideResult ViewMesh::PlaneSide(int32_t t, const Point3& a, const Point3& b, double lift) const {
  const double dx = b.x - a.x, dy = b.y - a.y;
  return PlaneSide(t, a, b, lift, dx != 0 ? 1 / dx : 0, dy != 0 ? 1 / dy : 0);
}

ViewMesh::PlaneSideResult ViewMesh::PlaneSide(int32_t t, const Point3& a, const Point3& b, double lift, double invDx,
                                              double invDy) const {
  // The part of the line inside the triangle's bounding box (widened by m; the reciprocals' rounding
  // moves its ends by ~1e-16 of the line, far less than m).
  const Box2& bx = triBox_[t];
  const double m = 1e-9 * sceneSize_;
  const double lo2[2] = {bx.x0 - m, bx.y0 - m}, hi2[2] = {bx.x1 + m, bx.y1 + m}, o2[2] = {a.x, a.y};
  const double d2[2] = {b.x - a.x, b.y - a.y}, inv[2] = {invDx, invDy};
  double s0 = 0, s1 = 1;
  for (int j = 0; j < 2; ++j) {
    if (d2[j] == 0) { if (o2[j] < lo2[j] || o2[j] > hi2[j]) return kPlaneMiss; continue; }
    double r0 = (lo2[j] - o2[j]) * inv[j], r1 = (hi2[j] - o2[j]) * inv[j];
    if (r0 > r1) std::swap(r0, r1);
    s0 = std::max(s0, r0); s1 = std::min(s1, r1);
    if (s0 > s1) return kPlaneMiss;
  }
  // g at the lifted ends. A clip end the exact code finds is a point of the triangle within rounding
  // (~1e-15 of the coordinates) of the line's point at the same t, and g is linear along the line, so
  // beyond the bound M the sign of n.z * (triangle depth - lifted line depth) is -sign(g) there too.
  const std::array<double, 5>& pl = plane_[t];
  auto g = [&](double s) {
    return pl[0] * (a.x + s * d2[0]) + pl[1] * (a.y + s * d2[1]) + pl[2] * (a.z + s * (b.z - a.z) + lift) - pl[3];
  };
  const double M = pl[4] * (m + 1e-14 * (coordMax_ + std::fabs(lift)));
  const double g0 = g(s0), g1 = g(s1);
  if (g0 > M && g1 > M) return kPlaneFar;
  if (g0 < -M && g1 < -M) return kPlaneNear;
  return kPlaneUnknown;
}

bool ViewMesh::HidingInterval(int32_t t, const Point3& a, const Point3& b, double* lo, double* hi, bool filter) const {
  if (filter) {
    // Farther than the lifted line over the whole box part (n.z > 0: depth decreases as g grows): no hiding.
    const double dx = b.x - a.x, dy = b.y - a.y;
    const PlaneSideResult ps = PlaneSide(t, a, b, TolFor(t, a, b), dx != 0 ? 1 / dx : 0, dy != 0 ? 1 / dy : 0);
    if (ps == kPlaneMiss || (ps == kPlaneFar && plane_[t][2] > 0)) return false;
  }
  double l = 0, h = 1, z0, z1;
  if (!ClipWithDepth(t, a, b, &l, &h, &z0, &z1)) return false;
  return HidingPart(t, a, b, l, h, z0, z1, lo, hi);
}

bool ViewMesh::HidingPart(int32_t t, const Point3& a, const Point3& b, double l, double h, double z0, double z1, double* lo,
                          double* hi) const {
  const double tol = TolFor(t, a, b);
  const double d0 = z0 - (a.z + l * (b.z - a.z)) - tol, d1 = z1 - (a.z + h * (b.z - a.z)) - tol;
  if (d0 <= 0 && d1 <= 0) return false;
  if (d0 > 0 && d1 <= 0) h = l + (h - l) * d0 / (d0 - d1);
  else if (d0 <= 0 && d1 > 0) l = l + (h - l) * (-d0) / (d1 - d0);
  if (!(l < h)) return false;
  *lo = l; *hi = h;
  return true;
}

bool ViewMesh::LeavesOutside(int32_t t, const Point3& p, const Point3& q) const {
  const std::array<int32_t, 3>& v = tri_[t];
  const Point3 &c0 = sv_[v[0]], &c1 = sv_[v[1]], &c2 = sv_[v[2]];
  // The first vertex at p's picture position, found without a branch per vertex (which one it is
  // follows no pattern).
  const int h0 = (c0.x == p.x) & (c0.y == p.y), h1 = (c1.x == p.x) & (c1.y == p.y), h2 = (c2.x == p.x) & (c2.y == p.y);
  if (!(h0 | h1 | h2)) return false;
  const int k = (1 - h0) * (2 - h1);  // 0 if h0, else 1 if h1, else 2
  const Point3 &c = sv_[v[k]], &next = sv_[v[(k + 1) % 3]], &prev = sv_[v[(k + 2) % 3]];
  // Counter-clockwise: inside is left of c -> next and left of prev -> c. q strictly right of
  // either edge line (which passes exactly through p): the clip finds the crossing at p itself.
  return Orient2dFast(c.x, c.y, next.x, next.y, q.x, q.y) < 0 || Orient2dFast(prev.x, prev.y, c.x, c.y, q.x, q.y) < 0;
}

void ViewMesh::MarkNear(int32_t va, int32_t vb, const int32_t* exclude, int nExclude) {
  if (++nearEpoch_ == 0) { std::fill(nearMark_.begin(), nearMark_.end(), 0); nearEpoch_ = 1; }
  near_.clear();
  // The line's own faces: never counted for it, so where they meet another hiding face the count
  // changes although the edge is no contour (a wall seen edge-on, split into slivers by rounding).
  for (int i = 0; i < nExclude; ++i) {
    const int32_t f = exclude[i];
    if (f < 0 || static_cast<size_t>(f) + 1 >= faceTriStart_.size() || !faceFolded_[f]) continue;
    for (uint32_t k = faceTriStart_[f]; k < faceTriStart_[f + 1]; ++k) {
      const int32_t t = faceTri_[k];
      if (nearMark_[t] != nearEpoch_) { nearMark_[t] = nearEpoch_; near_.push_back(t); }
    }
  }
  for (int32_t v : {va, vb}) {
    if (v < 0) continue;
    const int32_t g = posGroup_[v];
    for (uint32_t i = groupStart_[g]; i < groupStart_[g + 1]; ++i) {
      const int32_t w = groupVerts_[i];
      for (uint32_t k = vertTriStart_[w]; k < vertTriStart_[w + 1]; ++k) {
        const int32_t t = vertTri_[k];
        if (nearMark_[t] != nearEpoch_) { nearMark_[t] = nearEpoch_; near_.push_back(t); }
      }
    }
  }
}

int ViewMesh::ToleranceEvents(const Point3& a, const Point3& b, const int32_t* exclude, int nExclude) {
  // A hiding triangle (not near, not carrying the line) whose depth relative to the line crosses the
  // tolerance inside its projection lies within the tolerance of the line in screen space: the depth
  // grid over the hiding triangles finds the candidates, the depth interval decides. Each one found
  // joins the near set: clipped exactly, its edges with far triangles walked as crossings.
  const Vector3 d = b - a;
  const double m = 1e-9 * sceneSize_;
  const double invDx = d.x != 0 ? 1 / d.x : 0, invDy = d.y != 0 ? 1 / d.y : 0;
  Box2 lineBox;
  lineBox.Add(a.x, a.y); lineBox.Add(b.x, b.y);
  lineBox.x0 -= m; lineBox.y0 -= m; lineBox.x1 += m; lineBox.y1 += m;
  int events = 0;
  // Per candidate, the cheap float tests on its compact record first (box, then the plane at the
  // line's own ends, which decides most), the near and excluded tests after.
  const double endMargin = m + 1e-14 * (coordMax_ + depthTol_);
  const double az = a.z + depthTol_, bz = b.z + depthTol_;
  // In three passes, each candidate's order kept: the grid's candidates collected; the box and the plane
  // at the line's own ends (no clip), which decide most, evaluated and kept without a branch (which
  // fails first, and whether it passes, follow no pattern a predictor learns); the rest on what is left.
  uint32_t* const cand = tolCand_.data();  // sized for every hiding triangle (the grid reports each once)
  size_t nc = 0;
  hidingGrid_.Begin();
  hidingGrid_.VisitSegment(a, b, m, depthTol_ - m, depthTol_ + m, [&](uint32_t k) { cand[nc++] = k; });
  size_t nk = 0;
  for (size_t i = 0; i < nc; ++i) {
    const uint32_t k = cand[i];
    const HidingRecord& h = hiding_rec_[k];
    const bool overlaps = h.box.Overlaps(lineBox);
    const double M = h.pl[4] * endMargin;
    const double g0 = h.pl[0] * a.x + h.pl[1] * a.y + h.pl[2] * az - h.pl[3];
    const double g1 = h.pl[0] * b.x + h.pl[1] * b.y + h.pl[2] * bz - h.pl[3];
    const bool oneSide = ((g0 > M) & (g1 > M)) | ((g0 < -M) & (g1 < -M));
    cand[nk] = k;
    nk += static_cast<size_t>(overlaps & !oneSide);
  }
  for (size_t i = 0; i < nk; ++i) {
    const HidingRecord& h = hiding_rec_[cand[i]];
    const int32_t t = h.t;
    if (IsNear(t) || Excluded(h.face, exclude, nExclude)) continue;
    // Float pre-filter (conservative): the plane's side of the lifted line over the part of the
    // line inside the triangle's box: no event unless the line comes within it there.
    if (PlaneSide(t, a, b, depthTol_, invDx, invDy) != kPlaneUnknown) continue;
    double lo = 0, hi = 1, z0, z1;
    if (!ClipWithDepth(t, a, b, &lo, &hi, &z0, &z1, true)) continue;
    const double d0 = z0 - (a.z + lo * d.z) - depthTol_, d1 = z1 - (a.z + hi * d.z) - depthTol_;
    if ((d0 > 0) != (d1 > 0)) {
      ++events;
      nearMark_[t] = nearEpoch_;
      near_.push_back(t);
      tolClip_.push_back({lo, hi, z0, z1});
    }
  }
  return events;
}

bool ViewMesh::WalkLine(int32_t va, int32_t vb, const int32_t* exclude, int nExclude, std::vector<QiPiece>* pieces,
                        int* endRel, QiStats* stats) {
  pieces->clear();
  const Point3 &a = sv_[va], &b = sv_[vb];
  MarkNear(va, vb, exclude, nExclude);
  // Surfaces within the depth tolerance of the line inside their projection (touching or piercing
  // parts): contours cannot see where they start hiding it, so they are clipped like the near ones.
  const size_t nearAtEnds = near_.size();
  tolClip_.clear();
  if (ToleranceEvents(a, b, exclude, nExclude) > 0 && stats) ++stats->toleranceLines;
  std::vector<Event>& events = walkEvents_;
  events.clear();
  // Contour lines the line passes behind (Appel 1967), near triangles left to the clip below.
  Box2 q; q.Add(a.x, a.y); q.Add(b.x, b.y);
  const double lineZMin = std::min(a.z, b.z), lineZAbs = std::fabs(a.z) + std::fabs(b.z);
  auto crossing = [&](int32_t u, int32_t w, const int32_t* tris, uint32_t n, const int8_t* sides) {
    const Point3 &c0 = sv_[u], &c1 = sv_[w];
    // Nowhere nearer than the line by the tolerance (the interpolated depths below stay within their
    // ends' range up to rounding): the depth test further down would reject it.
    if (std::max(c0.z, c1.z) - lineZMin < depthTol_ - 4e-16 * (std::fabs(c0.z) + std::fabs(c1.z) + lineZAbs)) return;
    const EdgeProducts pc(c0, c1, a, b);
    int oa, ob;
    pc.PointSides(c0, c1, a, b, &oa, &ob);
    if (oa == ob) return;
    // The line's side of c0 and c1 (OrientDisplacedLine: the same products as CrossT(a, b, c0, c1)).
    const EdgeProducts pl(a, b, c0, c1);
    int o0 = EdgeProducts::Filtered(pl.pa, pl.qa), o1 = EdgeProducts::Filtered(pl.pb, pl.qb);
    if (o0 == 0) o0 = OrientDisplacedLine(a, b, c0);
    if (o1 == 0) o1 = OrientDisplacedLine(a, b, c1);
    if (o0 == o1) return;
    const double t = pc.Cross(c0, c1, a, b);
    // Depth at the crossing along the crossed edge (every triangle on it has that depth there).
    const double sc = pl.Cross(a, b, c0, c1);
    const double dz = c0.z + sc * (c1.z - c0.z) - (a.z + t * (b.z - a.z));
    if (!(dz > depthTol_)) return;
    int weight = 0;
    for (uint32_t k = 0; k < n; ++k) {
      const int32_t tr = tris[k];
      if (!hiding_[tr] || IsNear(tr) || Excluded(triFace_[tr], exclude, nExclude)) continue;
      int side;
      if (sides) side = sides[k];
      else {
        int32_t x = tri_[tr][0];
        for (int j = 0; j < 3; ++j) if (tri_[tr][j] != u && tri_[tr][j] != w) x = tri_[tr][j];
        side = Orient2dFast(c0.x, c0.y, c1.x, c1.y, sv_[x].x, sv_[x].y);
      }
      weight += side;
    }
    if (weight != 0) events.push_back({t, -oa * weight});
  };
  // Collected in the grid's order, the box and end-vertex tests (a contour at the line's end has all its
  // triangles near) kept without a branch, then the crossings of those left, in that order.
  {
    uint32_t* const cc = contourCand_.data();  // sized for every contour (the grid reports each once)
    size_t nc = 0;
    contourGrid_.Begin();
    contourGrid_.VisitSegment(a.x, a.y, b.x, b.y, 1e-9 * sceneSize_, [&](uint32_t ci) { cc[nc++] = ci; });
    size_t nk = 0;
    for (size_t i = 0; i < nc; ++i) {
      const uint32_t ci = cc[i];
      const Box2& cb = contourBox_[ci];
      const ContourEdge& c = contours_[ci];
      const bool off = (cb.x1 < q.x0) | (cb.x0 > q.x1) | (cb.y1 < q.y0) | (cb.y0 > q.y1) | (c.v0 == va) | (c.v1 == va) |
                       (c.v0 == vb) | (c.v1 == vb);
      cc[nk] = ci;
      nk += static_cast<size_t>(!off);
    }
    for (size_t i = 0; i < nk; ++i) {
      const ContourEdge& c = contours_[cc[i]];
      crossing(c.v0, c.v1, contourTri_.data() + c.triBegin, c.triEnd - c.triBegin, contourSide_.data() + c.triBegin);
    }
  }
  // Edges of near triangles that are not contours: where a near triangle meets a far one, the far
  // one's count changes there although the edge's hiding triangles cancel.
  nearEdges_.clear();
  for (int32_t t : near_) {
    const std::array<int32_t, 3>& tv = tri_[t];
    // The edges j (tv[j] -> tv[j+1]) at neither of the line's ends, as bits (an edge at an end meets the
    // line only there): a triangle at one end has one such edge, but which one follows no pattern.
    const unsigned end0 = (tv[0] == va) | (tv[0] == vb), end1 = (tv[1] == va) | (tv[1] == vb), end2 = (tv[2] == va) | (tv[2] == vb);
    for (unsigned todo = ((end0 | end1) ^ 1u) | (((end1 | end2) ^ 1u) << 1) | (((end2 | end0) ^ 1u) << 2); todo != 0; todo &= todo - 1) {
      const int j = __builtin_ctz(todo);
      const int32_t u = std::min(tv[j], tv[(j + 1) % 3]), w = std::max(tv[j], tv[(j + 1) % 3]);
      const int64_t e = triEdge_[t][j];
      if (e < 0 || edgeContour_[e]) continue;
      bool far = false;  // only an edge with a far hiding triangle on it can change the count
      for (uint32_t k = edgeTriStart_[e]; k < edgeTriStart_[e + 1] && !far; ++k) {
        const int32_t tr = edgeTri_[k];
        far = hiding_[tr] && !IsNear(tr) && !Excluded(triFace_[tr], exclude, nExclude);
      }
      if (!far) continue;
      if (std::find(nearEdges_.begin(), nearEdges_.end(), e) != nearEdges_.end()) continue;
      nearEdges_.push_back(e);
      crossing(u, w, edgeTri_.data() + edgeTriStart_[e], edgeTriStart_[e + 1] - edgeTriStart_[e], nullptr);
    }
  }
  if (stats) stats->crossings += events.size();
  // Near triangles: clipped exactly against the line (their depth meets the line's at an end).
  int rel0 = 0, rel1 = 0;
  for (size_t k = 0; k < near_.size(); ++k) {
    const int32_t t = near_[k];
    // CountHiding at a vertex counts every hiding triangle; the line's count leaves its own faces out.
    // (Depth first: the cheaper test, and a triangle at the line's end is rarely in front of it there.)
    if (PlaneDepth(t, a.x, a.y) - a.z > depthTol_ && InsideDisplaced(t, a.x, a.y)) --rel0;
    if (PlaneDepth(t, b.x, b.y) - b.z > depthTol_ && InsideDisplaced(t, b.x, b.y)) ++rel1;
    if (Excluded(triFace_[t], exclude, nExclude)) continue;
    if (LeavesOutside(t, a, b) || LeavesOutside(t, b, a)) continue;
    double lo, hi;
    if (k >= nearAtEnds) {
      // Found by the tolerance search, which clipped it already: the same clip (its interval is a
      // sliver's only if empty here), so only the depth part is left.
      const TolClip& c = tolClip_[k - nearAtEnds];
      if (!(c.lo < c.hi) || !HidingPart(t, a, b, c.lo, c.hi, c.z0, c.z1, &lo, &hi)) continue;
    } else if (!HidingInterval(t, a, b, &lo, &hi, /*filter=*/false)) {
      continue;  // it meets the line's end: no filter decides
    }
    events.push_back({lo, +1});
    events.push_back({hi, -1});
  }
  std::sort(events.begin(), events.end(), [](const Event& x, const Event& y) { return x.t < y.t; });
  double t0 = 0;
  int rel = rel0;
  for (const Event& e : events) {
    if (e.t > t0) {
      if (!pieces->empty() && pieces->back().qi == rel) pieces->back().t1 = e.t;
      else pieces->push_back({t0, e.t, rel});
      t0 = e.t;
    }
    rel += e.delta;
  }
  if (t0 < 1.0) {
    if (!pieces->empty() && pieces->back().qi == rel) pieces->back().t1 = 1.0;
    else pieces->push_back({t0, 1.0, rel});
  }
  *endRel = rel + rel1;
  return true;
}

std::vector<QiPiece> ViewMesh::Sweep(const Point3& a, const Point3& b, const int32_t* exclude, int nExclude) {
  std::vector<QiPiece> pieces;
  Sweep(a, b, exclude, nExclude, &pieces);
  return pieces;
}

void ViewMesh::Sweep(const Point3& a, const Point3& b, const int32_t* exclude, int nExclude, std::vector<QiPiece>* out) {
  std::vector<Event>& events = sweepEvents_;
  events.clear();
  Box2 q; q.Add(a.x, a.y); q.Add(b.x, b.y);
  hidingGrid_.Begin();
  hidingGrid_.VisitSegment(a, b, 1e-9 * sceneSize_, -1e-9 * sceneSize_, 1e300, [&](uint32_t k) {
    const int32_t t = hidingIds_[k];
    if (!triBox_[t].Overlaps(q) || Excluded(triFace_[t], exclude, nExclude)) return;
    double lo, hi;
    if (!HidingInterval(t, a, b, &lo, &hi)) return;
    events.push_back({lo, +1});
    events.push_back({hi, -1});
  });
  std::sort(events.begin(), events.end(), [](const Event& x, const Event& y) { return x.t < y.t || (x.t == y.t && x.delta < y.delta); });
  std::vector<QiPiece>& pieces = *out;
  pieces.clear();
  double t0 = 0;
  int qi = 0;
  for (const Event& e : events) {
    if (e.t > t0) {
      if (!pieces.empty() && pieces.back().qi == qi) pieces.back().t1 = e.t;
      else pieces.push_back({t0, e.t, qi});
      t0 = e.t;
    }
    qi += e.delta;
  }
  if (t0 < 1.0) {
    if (!pieces.empty() && pieces.back().qi == qi) pieces.back().t1 = 1.0;
    else pieces.push_back({t0, 1.0, qi});
  }
}

std::vector<QiPiece> ViewMesh::Walk(const Point3& a, const Point3& b, const int32_t* exclude, int nExclude,
                                    int32_t va, int32_t vb, QiStats* stats) {
  std::vector<QiPiece> pieces;
  if (a.x == b.x && a.y == b.y) {
    pieces.push_back({0.0, 1.0, CountHiding((a + b) * 0.5, exclude, nExclude)});
    return pieces;
  }
  // Find where the line passes behind a contour line (Appel 1967): a crossing of the projections
  // (exact, with the symbolic displacement) where the contour is strictly nearer the eye.
  std::vector<Event> events;
  Box2 q; q.Add(a.x, a.y); q.Add(b.x, b.y);
  contourGrid_.Query(q, [&](uint32_t ci) {
    const ContourEdge& c = contours_[ci];
    if (c.v0 == va || c.v1 == va || c.v0 == vb || c.v1 == vb) return;
    const Point3 &c0 = sv_[c.v0], &c1 = sv_[c.v1];
    if (std::max(c0.x, c1.x) < q.x0 || std::min(c0.x, c1.x) > q.x1 || std::max(c0.y, c1.y) < q.y0 || std::min(c0.y, c1.y) > q.y1) return;
    const int oa = OrientDisplacedPoint(c0, c1, a.x, a.y), ob = OrientDisplacedPoint(c0, c1, b.x, b.y);
    if (oa == ob) return;
    const int o0 = OrientDisplacedLine(a, b, c0), o1 = OrientDisplacedLine(a, b, c1);
    if (o0 == o1) return;
    // The crossing parameter is the one the count uses for this edge (CrossT, v0 < v1); each hiding
    // triangle on the contour counts if its plane is nearer the eye there by more than the depth
    // tolerance, the very test of the ray count.
    const double t = CrossT(c0, c1, a, b);
    const Point3 pc = a + (b - a) * t;
    int weight = 0;
    for (uint32_t k = c.triBegin; k < c.triEnd; ++k) {
      const int32_t tr = contourTri_[k];
      if (Excluded(triFace_[tr], exclude, nExclude)) continue;
      if (PlaneDepth(tr, pc.x, pc.y) - pc.z > depthTol_) weight += contourSide_[k];
    }
    if (weight == 0) return;
    // Sign from the side of the hiding surface: leaving side oa, entering the other (Appel Fig. 8).
    events.push_back({t, -oa * weight});
  });
  std::sort(events.begin(), events.end(), [](const Event& x, const Event& y) { return x.t < y.t; });
  if (stats) stats->crossings += events.size();
  // Pieces between crossings with QI relative to the first; seed on the longest by a direct count.
  std::vector<QiPiece> raw;
  raw.reserve(events.size() + 1);
  double t0 = 0;
  int rel = 0;
  for (const Event& e : events) {
    raw.push_back({t0, e.t, rel});
    rel += e.delta;
    t0 = e.t;
  }
  raw.push_back({t0, 1.0, rel});
  size_t longest = 0;
  for (size_t k = 1; k < raw.size(); ++k)
    if (raw[k].t1 - raw[k].t0 > raw[longest].t1 - raw[longest].t0) longest = k;
  const double tm = 0.5 * (raw[longest].t0 + raw[longest].t1);
  const int seed = CountHidingOnLine(a, b, tm, exclude, nExclude) - raw[longest].qi;
  for (QiPiece& p : raw) {
    p.qi += seed;
    if (p.t1 <= p.t0) continue;
    if (!pieces.empty() && pieces.back().qi == p.qi) pieces.back().t1 = p.t1;
    else pieces.push_back(p);
  }
  return pieces;
}

namespace {

/// Runs shorter than kTinyRun of the line are below what its parameter resolves (crossings a few ulps
/// apart at a vertex): the neighbour before takes them (the first run's successor, at t = 0).
/// Neighbouring runs of one QI become one piece (the sweep may leave several).
void CleanRuns(std::vector<QiPiece>* pieces) {
  // In place: the cleaned runs [0, w) never overtake the one being read.
  std::vector<QiPiece>& v = *pieces;
  size_t w = 0;
  for (size_t r = 0; r < v.size(); ++r) {
    const QiPiece p = v[r];
    if (!(p.t1 > p.t0)) continue;
    if (w > 0 && (p.t1 - p.t0 < kTinyRun || v[w - 1].qi == p.qi)) { v[w - 1].t1 = p.t1; continue; }
    if (w > 0 && v[w - 1].t1 - v[w - 1].t0 < kTinyRun) { v[w - 1].t1 = p.t1; v[w - 1].qi = p.qi; continue; }
    v[w++] = p;
  }
  v.resize(w);
}

/// A thread's view mesh, kept between its ComputeHiddenLines calls for the memory of its tables (Build
/// refills every one of them): a fresh one each call faulted ~1-2.5 MB of new pages in (the freed
/// ones went back to the system), ~7-9 % of a call on the as1 models, in system time.
struct ViewMeshCache {
  ViewMesh vm;
  bool busy = false;
};
/// Larger scenes get a view mesh of their own, freed after the call (~400 bytes a triangle).
constexpr size_t kKeptViewMeshTriangles = 200000;
/// The re-check of a piece: the direct count at its midpoint equals its QI. The piece may hold a run
/// shorter than kTinyRun that CleanRuns merged into it (a triangle with a vertex on the line, whose two
/// edges there give crossing parameters a few ulps apart: walk, sweep and count all see it inside for
/// those ulps), and the midpoint may fall in it. A propagated QI that is wrong is wrong along the whole
/// piece, so a midpoint that disagrees is counted again 4 kTinyRun to either side, beyond such a run;
/// the piece disagrees if either does. Only a wrong run shorter than 8 kTinyRun around the midpoint
/// (below what the pieces resolve) goes unseen.
bool PieceAgrees(ViewMesh& vm, const Point3& a, const Point3& b, const QiPiece& p, const int32_t* ex, int nex) {
  const double tm = 0.5 * (p.t0 + p.t1);
  if (vm.CountHidingOnLine(a, b, tm, ex, nex) == p.qi) return true;
  const double h = 4 * kTinyRun;
  if (!(tm - h > p.t0 && tm + h < p.t1)) return false;
  return vm.CountHidingOnLine(a, b, tm - h, ex, nex) == p.qi && vm.CountHidingOnLine(a, b, tm + h, ex, nex) == p.qi;
}

}  // namespace

HiddenLineResult ComputeHiddenLines(const MeshInput& mesh, const LineInput& lines, const ViewFrame& frame,
                                    int checkEvery, double depthTolerance) {
  HiddenLineResult r;
  thread_local ViewMeshCache cache;
  const bool reuse = !cache.busy && mesh.nTriangles <= kKeptViewMeshTriangles;
  ViewMesh own;
  ViewMesh& vm = reuse ? cache.vm : own;
  struct Release {
    ViewMeshCache* c;
    ~Release() { if (c) c->busy = false; }
  } release{reuse ? &cache : nullptr};
  if (reuse) cache.busy = true;
  r.status = vm.Build(mesh, frame, depthTolerance, /*hidingEdgesOnly=*/true);
  if (r.status != Status::Ok) return r;
  r.stats.contours = vm.contours().size();
  for (int32_t t = 0; t < static_cast<int32_t>(mesh.nTriangles); ++t) r.stats.hidingTriangles += vm.TriHiding(t);
  r.edgeIsContour.assign(lines.nEdges, 0);
  const std::vector<Point3>& sv = vm.screen();
  const size_t nv = mesh.nVertices;
  // The drawn material lines (not seen end-on) and, per vertex, the lines that meet there.
  std::vector<int32_t> drawn;
  std::vector<uint32_t> adjStart(nv + 1, 0);
  for (size_t e = 0; e < lines.nEdges; ++e) {
    const int32_t u = lines.edges[2 * e], v = lines.edges[2 * e + 1];
    if (u < 0 || v < 0 || static_cast<size_t>(u) >= nv || static_cast<size_t>(v) >= nv) {
      r.status = Status::BadIndex;
      return r;
    }
    const bool contour = vm.IsContour(u, v);
    r.edgeIsContour[e] = contour;
    const uint8_t mode = lines.mode[e];
    if (mode == 0 || (mode == 2 && !contour)) continue;
    if (sv[u].x == sv[v].x && sv[u].y == sv[v].y) continue;  // seen end-on: nothing to draw
    drawn.push_back(static_cast<int32_t>(e));
    ++adjStart[u + 1];
    ++adjStart[v + 1];
  }
  for (size_t i = 0; i < nv; ++i) adjStart[i + 1] += adjStart[i];
  std::vector<int32_t> adj(adjStart[nv]);
  {
    std::vector<uint32_t> fill(adjStart.begin(), adjStart.end() - 1);
    for (int32_t e : drawn) { adj[fill[lines.edges[2 * e]]++] = e; adj[fill[lines.edges[2 * e + 1]]++] = e; }
  }
  // Appel 1967: the QI of one vertex per connected network of lines by a direct ray count, carried
  // along the lines and across vertices. A line a surface comes within the depth tolerance of is
  // swept instead, and its far vertex re-seeded by a count. A sample of pieces (every checkEvery-th;
  // 1 = all) is re-checked by a direct count; a disagreement sweeps the line, re-seeds its far
  // vertex and makes the rest of that network checked piece by piece.
  constexpr int kUnknown = -(1 << 30);
  std::vector<int> base(nv, kUnknown);
  std::vector<uint8_t> done(lines.nEdges, 0);
  std::vector<QiPiece> pool;  // pieces of every walked line, [resStart[e], resStart[e] + resCount[e])
  std::vector<uint32_t> resStart(lines.nEdges, 0), resCount(lines.nEdges, 0);
  std::vector<int32_t> queue;
  uint64_t pieceCounter = 0;
  std::vector<QiPiece> pieces;
  for (int32_t e0 : drawn) {
    if (done[e0]) continue;
    const int32_t root = lines.edges[2 * e0];
    ++r.stats.networks;
    if (base[root] == kUnknown) { base[root] = vm.CountHiding(sv[root], nullptr, 0); ++r.stats.seeds; }
    bool dense = false;
    queue.assign(1, root);
    for (size_t qi = 0; qi < queue.size(); ++qi) {
      const int32_t x = queue[qi];
      for (uint32_t k = adjStart[x]; k < adjStart[x + 1]; ++k) {
        const int32_t e = adj[k];
        if (done[e]) continue;
        done[e] = 1;
        ++r.stats.lines;
        const int32_t u = lines.edges[2 * e], v = lines.edges[2 * e + 1];
        const int32_t y = (u == x) ? v : u;
        const Point3 &a = sv[x], &b = sv[y];
        const int32_t* ex = lines.edgeFaces + lines.edgeFaceStart[e];
        const int nex = static_cast<int>(lines.edgeFaceStart[e + 1] - lines.edgeFaceStart[e]);
        int endRel = 0;
        bool reseed = false;
        if (vm.WalkLine(x, y, ex, nex, &pieces, &endRel, &r.stats)) {
          for (QiPiece& p : pieces) p.qi += base[x];
          CleanRuns(&pieces);
          bool bad = false;
          for (const QiPiece& p : pieces) {
            if (!dense && (checkEvery <= 0 || (pieceCounter++ % checkEvery) != 0)) continue;
            ++r.stats.checked;
            if (!PieceAgrees(vm, a, b, p, ex, nex)) { bad = true; break; }
          }
          if (bad) {
            ++r.stats.disagreements;
            ++r.stats.reseeded;
            dense = true;
            reseed = true;
            vm.Sweep(a, b, ex, nex, &pieces);
            CleanRuns(&pieces);
          }
        } else {
          ++r.stats.swept;
          reseed = true;
          vm.Sweep(a, b, ex, nex, &pieces);
          CleanRuns(&pieces);
        }
        if (base[y] == kUnknown) {
          if (reseed) { base[y] = vm.CountHiding(b, nullptr, 0); ++r.stats.seeds; }
          else base[y] = base[x] + endRel;
          queue.push_back(y);
        } else if (!reseed && base[y] != base[x] + endRel) {
          // A cycle of the network closes with another QI: an error travelled; count it.
          ++r.stats.disagreements;
          dense = true;
        }
        if (x != u) {  // pieces run from x to y; store them along the edge u -> v
          std::reverse(pieces.begin(), pieces.end());
          for (QiPiece& p : pieces) { const double t0 = 1.0 - p.t1, t1 = 1.0 - p.t0; p.t0 = t0; p.t1 = t1; }
        }
        resStart[e] = static_cast<uint32_t>(pool.size());
        resCount[e] = static_cast<uint32_t>(pieces.size());
        pool.insert(pool.end(), pieces.begin(), pieces.end());
      }
    }
  }
  r.pieceEdge.reserve(pool.size()); r.pieceQi.reserve(pool.size());
  r.pieceT.reserve(2 * pool.size()); r.pieceXY.reserve(4 * pool.size());
  for (int32_t e : drawn) {
    const Point3 &a = sv[lines.edges[2 * e]], &b = sv[lines.edges[2 * e + 1]];
    for (uint32_t k = resStart[e]; k < resStart[e] + resCount[e]; ++k) {
      const QiPiece& p = pool[k];
      r.pieceEdge.push_back(e);
      r.pieceT.push_back(p.t0);
      r.pieceT.push_back(p.t1);
      r.pieceQi.push_back(p.qi);
      r.pieceXY.push_back(a.x + (b.x - a.x) * p.t0);
      r.pieceXY.push_back(a.y + (b.y - a.y) * p.t0);
      r.pieceXY.push_back(a.x + (b.x - a.x) * p.t1);
      r.pieceXY.push_back(a.y + (b.y - a.y) * p.t1);
    }
  }
  r.stats.pieces = r.pieceQi.size();
  return r;
}

}  // namespace appel
