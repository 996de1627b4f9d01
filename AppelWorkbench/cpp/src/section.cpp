// The method of cutting planes (Appel 1968, Fig. 9): row planes through the eye, exact 1D visibility
// along each row, and exact lit parts of each visible ICJ from planes through the lights.
#include "appel/section.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "appel/predicates.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace appel {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxSplitDepth = 24;     // crossings of ICJ inside one elementary interval (interpenetration)
constexpr double kLightSideTol = 1e-10;  // a blocker must lie this far (relative) on the light's side

/// One edge of a face loop, kept in the canonical direction a < b (bit-identical crossing points).
struct LoopEdge {
  int32_t face, a, b;
};

/// A crossing of a face loop with a cutting plane: the point and its place along the face's cut line.
struct Crossing {
  int32_t face;
  double param;
  Point3 p;
};

/// A material line ICJ projected on the row: picture x from u0 to u1, nearness q (larger = nearer to
/// the eye; affine in u: 1/w in perspective, z in orthographic) and its 3D ends in the view frame.
struct Icj {
  double u0, u1, q0, q1;
  int32_t face;
  Point3 p0, p1;
};

/// A visible part of one ICJ along the row.
struct Piece {
  double u0, u1;
  int32_t icj;
};

struct Interval1 {
  double a, b;
};

/// A grid over the faces as seen from one light (its picture plane), to find the faces a light plane
/// can meet near one ICJ without cutting every face.
struct LightGrid {
  bool usable = false;
  bool isPoint = false;
  Point3 origin;        // the point light
  Vector3 axis, e1, e2; // light-space frame
  double x0 = 0, y0 = 0, cell = 1;
  int nx = 0, ny = 0;
  std::vector<int64_t> cellStart;
  std::vector<int32_t> cellFaces;
  std::vector<double> faceBox;     // (nFaces, 4) light-space boxes x0 y0 x1 y1
  std::vector<double> faceReach;   // distant: max height along the light of each face

  bool Project(const Point3& p, double* x, double* y) const {
    if (!isPoint) {
      *x = Dot(p, e1);
      *y = Dot(p, e2);
      return true;
    }
    Vector3 d = p - origin;
    double h = Dot(d, axis);
    if (!(h > 0)) return false;
    *x = Dot(d, e1) / h;
    *y = Dot(d, e2) / h;
    return true;
  }
  int CellX(double x) const { return Clamp(std::floor((x - x0) / cell), nx); }
  int CellY(double y) const { return Clamp(std::floor((y - y0) / cell), ny); }
  // Clamp in double before converting: a NaN or huge cell coordinate (extreme light positions) made
  // the int conversion undefined (found by fuzz_sections); NaN goes to cell 0.
  static int Clamp(double f, int n) { return f >= 0 ? (f < n - 1 ? static_cast<int>(f) : n - 1) : 0; }
};

struct Context {
  const SectionScene& scene;
  const std::vector<SectionLight>& lights;
  const uint8_t* facing;
  const SectionSettings& st;
  std::vector<double> w;        // perspective: distance of each vertex from the eye plane (d - z)
  std::vector<LightGrid> grids; // one per light
  std::vector<double> faceCentre, faceHalf;  // (nFaces, 3) view-frame boxes: centre and half extent

  Point3 V(int32_t i) const {
    const double* p = scene.vertices + 3 * static_cast<size_t>(i);
    return {p[0], p[1], p[2]};
  }
  Vector3 N(int32_t f) const {
    const double* n = scene.faceNormal + 3 * static_cast<size_t>(f);
    return {n[0], n[1], n[2]};
  }
  bool Degenerate(int32_t f) const {
    const double* n = scene.faceNormal + 3 * static_cast<size_t>(f);
    return n[0] == 0 && n[1] == 0 && n[2] == 0;
  }
};

/// Per-thread scratch of one row.
struct Scratch {
  std::vector<Crossing> crossings;
  std::vector<Icj> icj;
  std::vector<double> events;
  std::vector<int32_t> order, active;
  std::vector<Piece> pieces;
  std::vector<uint32_t> stamp;
  uint32_t stampNow = 0;
  std::vector<int32_t> candidates;
  std::vector<Crossing> lightCrossings;
  std::vector<Interval1> blocked, lit;
  std::vector<std::vector<Interval1>> litU;  // per light: lit u-intervals of the current piece
  std::vector<double> breaks;
  std::vector<int8_t> vertexSign;            // per candidate loop vertex (reused)
  SectionStats stats;
};

// ---- the row plane (Appel's steps 1-2) ------------------------------------------------------------

/// Exact side of vertex i for the plane of the row at v: +1 above (or on: the tie rule), -1 below.
/// Perspective: the plane d*y = v*w through the eye; orthographic: y = v.
inline int RowSide(const Context& c, int32_t i, double v) {
  const double* p = c.scene.vertices + 3 * static_cast<size_t>(i);
  int s = c.st.perspective ? SignOfDifferenceOfProducts(c.st.distance, p[1], v, c.w[i]) : ((p[1] > v) - (p[1] < v));
  return s >= 0 ? 1 : -1;
}

inline double RowValue(const Context& c, int32_t i, double v) {
  const double* p = c.scene.vertices + 3 * static_cast<size_t>(i);
  return c.st.perspective ? c.st.distance * p[1] - v * c.w[i] : p[1] - v;
}

/// Picture x and nearness of a view-frame point (in front of a perspective eye).
inline void ProjectU(const Context& c, const Point3& p, double* u, double* q) {
  if (c.st.perspective) {
    double w = c.st.distance - p.z;
    *u = c.st.distance * p.x / w;
    *q = 1.0 / w;
  } else {
    *u = p.x;
    *q = p.z;
  }
}

/// The point of segment p0-p1 whose picture x is u (u within the segment's projection).
Point3 PointAtU(const Context& c, const Icj& s, double u) {
  if (u == s.u0) return s.p0;
  if (u == s.u1) return s.p1;
  double t;
  if (c.st.perspective) {
    double d = c.st.distance, w0 = d - s.p0.z, w1 = d - s.p1.z;
    double den = d * (s.p1.x - s.p0.x) - u * (w1 - w0);
    t = den != 0 ? (u * w0 - d * s.p0.x) / den : 0.5;
  } else {
    double den = s.p1.x - s.p0.x;
    t = den != 0 ? (u - s.p0.x) / den : 0.5;
  }
  t = std::clamp(t, 0.0, 1.0);
  return s.p0 + (s.p1 - s.p0) * t;
}

inline double NearnessAt(const Icj& s, double x) {
  if (x == s.u0) return s.q0;
  if (x == s.u1) return s.q1;
  return s.q0 + (s.q1 - s.q0) * ((x - s.u0) / (s.u1 - s.u0));
}

// ---- cutting faces by the row plane: the material lines ICJ (Appel's step 3) ------------------------

void CutRow(const Context& c, const std::vector<LoopEdge>& edges, const int64_t* bucket, size_t nBucket, double v,
            Scratch& sc) {
  sc.crossings.clear();
  sc.icj.clear();
  const bool persp = c.st.perspective;
  const double d = c.st.distance;
  const Vector3 planeNormal = persp ? Vector3(0, d, v) : Vector3(0, 1, 0);
  for (size_t k = 0; k < nBucket; ++k) {
    const LoopEdge& e = edges[bucket[k]];
    ++sc.stats.edgeTests;
    int sa = RowSide(c, e.a, v), sb = RowSide(c, e.b, v);
    if (sa == sb) continue;
    double fa = RowValue(c, e.a, v), fb = RowValue(c, e.b, v);
    double t = (fa - fb) != 0 ? fa / (fa - fb) : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    Point3 pa = c.V(e.a), pb = c.V(e.b);
    Point3 p = pa + (pb - pa) * t;
    Vector3 dir = Cross(c.N(e.face), planeNormal);
    sc.crossings.push_back({e.face, Dot(dir, p), p});
  }
  std::sort(sc.crossings.begin(), sc.crossings.end(), [](const Crossing& x, const Crossing& y) {
    return x.face != y.face ? x.face < y.face : x.param < y.param;
  });
  // Pair crossings along each face's cut line (even-odd over the outer loop and the holes).
  const double wNear = persp ? 1e-9 * d : 0.0;
  for (size_t i = 0; i < sc.crossings.size();) {
    size_t j = i;
    while (j < sc.crossings.size() && sc.crossings[j].face == sc.crossings[i].face) ++j;
    for (size_t k = i; k + 1 < j; k += 2) {
      Point3 p0 = sc.crossings[k].p, p1 = sc.crossings[k + 1].p;
      if (persp) {
        // Keep the part in front of the eye.
        double w0 = d - p0.z, w1 = d - p1.z;
        if (w0 < wNear && w1 < wNear) continue;
        if (w0 < wNear) p0 = p0 + (p1 - p0) * ((wNear - w0) / (w1 - w0));
        if (w1 < wNear) p1 = p1 + (p0 - p1) * ((wNear - w1) / (w0 - w1));
      }
      Icj s;
      s.face = sc.crossings[i].face;
      ProjectU(c, p0, &s.u0, &s.q0);
      ProjectU(c, p1, &s.u1, &s.q1);
      s.p0 = p0;
      s.p1 = p1;
      if (s.u1 < s.u0) {
        std::swap(s.u0, s.u1);
        std::swap(s.q0, s.q1);
        std::swap(s.p0, s.p1);
      }
      if (!(s.u1 > s.u0) || !std::isfinite(s.u0) || !std::isfinite(s.u1)) continue;  // edge-on: no interval
      sc.icj.push_back(s);
    }
    i = j;
  }
  sc.stats.icj += sc.icj.size();
}

// ---- visible parts along the row: the exact 1D sweep (Appel's step 5) --------------------------------

/// The nearest ICJ at x (ties: nearer at y, then the lower face id).
int32_t Nearest(const Scratch& sc, double x, double y) {
  int32_t best = -1;
  double bq = -kInf, by = -kInf;
  for (int32_t i : sc.active) {
    const Icj& s = sc.icj[i];
    double q = NearnessAt(s, x), qy = NearnessAt(s, y);
    if (best < 0 || q > bq || (q == bq && (qy > by || (qy == by && s.face < sc.icj[best].face)))) {
      best = i;
      bq = q;
      by = qy;
    }
  }
  return best;
}

void EmitPiece(Scratch& sc, double a, double b, int32_t i) {
  if (!(b > a)) return;
  if (!sc.pieces.empty() && sc.pieces.back().icj == i && sc.pieces.back().u1 == a) {
    sc.pieces.back().u1 = b;
    return;
  }
  sc.pieces.push_back({a, b, i});
}

/// Within one elementary interval [a, b] every active ICJ spans it; two ICJ change order only where they
/// cross (interpenetrating faces), so if the same ICJ is nearest at both ends it is nearest throughout.
void Resolve(Scratch& sc, double a, double b, int depth) {
  int32_t left = Nearest(sc, a, b), right = Nearest(sc, b, a);
  if (left == right) {
    EmitPiece(sc, a, b, left);
    return;
  }
  const Icj &l = sc.icj[left], &r = sc.icj[right];
  double la = NearnessAt(l, a), lb = NearnessAt(l, b), ra = NearnessAt(r, a), rb = NearnessAt(r, b);
  double den = (lb - la) - (rb - ra);
  double t = den != 0 ? (ra - la) / den : 0.5;
  double x = a + (b - a) * t;
  if (!(x > a && x < b) || depth >= kMaxSplitDepth) {
    if (depth >= kMaxSplitDepth) {
      EmitPiece(sc, a, b, Nearest(sc, 0.5 * (a + b), b));
      return;
    }
    x = 0.5 * (a + b);
  }
  Resolve(sc, a, x, depth + 1);
  Resolve(sc, x, b, depth + 1);
}

void VisibleParts(Scratch& sc) {
  sc.pieces.clear();
  sc.events.clear();
  sc.order.resize(sc.icj.size());
  for (size_t i = 0; i < sc.icj.size(); ++i) {
    sc.order[i] = static_cast<int32_t>(i);
    sc.events.push_back(sc.icj[i].u0);
    sc.events.push_back(sc.icj[i].u1);
  }
  std::sort(sc.events.begin(), sc.events.end());
  sc.events.erase(std::unique(sc.events.begin(), sc.events.end()), sc.events.end());
  std::sort(sc.order.begin(), sc.order.end(), [&](int32_t x, int32_t y) { return sc.icj[x].u0 < sc.icj[y].u0; });
  sc.active.clear();
  size_t next = 0;
  for (size_t e = 0; e + 1 < sc.events.size(); ++e) {
    double a = sc.events[e], b = sc.events[e + 1];
    while (next < sc.order.size() && sc.icj[sc.order[next]].u0 <= a) sc.active.push_back(sc.order[next++]);
    sc.active.erase(std::remove_if(sc.active.begin(), sc.active.end(), [&](int32_t i) { return sc.icj[i].u1 <= a; }),
                    sc.active.end());
    if (!sc.active.empty()) Resolve(sc, a, b, 0);
  }
}

// ---- light planes: the lit parts of a visible ICJ (Appel's steps 6-7) -------------------------------

/// Faces whose light-space box meets the light-space image of segment a-b (each once).
void GridCandidates(const LightGrid& g, double ax, double ay, double bx, double by, Scratch& sc, int32_t self) {
  sc.candidates.clear();
  if (++sc.stampNow == 0) {
    std::fill(sc.stamp.begin(), sc.stamp.end(), 0u);
    sc.stampNow = 1;
  }
  if (ax > bx) {
    std::swap(ax, bx);
    std::swap(ay, by);
  }
  const double pad = 1e-9 * g.cell * std::max(g.nx, g.ny);
  int i0 = g.CellX(ax - pad), i1 = g.CellX(bx + pad);
  for (int i = i0; i <= i1; ++i) {
    double xl = std::max(ax, g.x0 + i * g.cell), xr = std::min(bx, g.x0 + (i + 1) * g.cell);
    double yl, yr;
    if (bx == ax || i0 == i1) {
      yl = std::min(ay, by);
      yr = std::max(ay, by);
    } else {
      double sl = (by - ay) / (bx - ax);
      double y1 = ay + sl * (std::clamp(xl, ax, bx) - ax), y2 = ay + sl * (std::clamp(xr, ax, bx) - ax);
      yl = std::min(y1, y2);
      yr = std::max(y1, y2);
    }
    int j0 = g.CellY(yl - pad), j1 = g.CellY(yr + pad);
    sc.stats.gridCells += static_cast<uint64_t>(j1 - j0 + 1);
    for (int j = j0; j <= j1; ++j) {
      size_t cidx = static_cast<size_t>(j) * g.nx + i;
      for (int64_t k = g.cellStart[cidx]; k < g.cellStart[cidx + 1]; ++k) {
        int32_t f = g.cellFaces[k];
        if (f == self || sc.stamp[f] == sc.stampNow) continue;
        sc.stamp[f] = sc.stampNow;
        sc.candidates.push_back(f);
      }
    }
  }
}

/// Lit parts (parameters in [0, 1] along a-b) of the visible segment a-b on face `self` for one light.
/// The plane through the light and a-b is cut with every candidate face; each cut segment lying between
/// the light and the line a-b hides the part of a-b it projects onto from the light.
void LitParts(const Context& c, int li, const Point3& a, const Point3& b, int32_t self, Scratch& sc) {
  const SectionLight& L = c.lights[li];
  const LightGrid& g = c.grids[li];
  ++sc.stats.shadowQueries;
  const Vector3 e1 = b - a;
  const Vector3 e2 = L.isPoint ? L.position - a : L.direction * c.st.sceneRadius;
  const Point3 cpt = a + e2;
  const Vector3 nSigma = Cross(e1, e2);
  const double g11 = Dot(e1, e1), g12 = Dot(e1, e2), g22 = Dot(e2, e2);
  const double det = g11 * g22 - g12 * g12;
  sc.lit.clear();
  if (!(det > 0)) {  // the light on the line of a-b: nothing can hide it along the line
    sc.lit.push_back({0.0, 1.0});
    return;
  }
  // Candidate faces: the light-space grid, or every face when the grid cannot be used.
  if (g.usable) {
    double ax = 0, ay = 0, bx = 0, by = 0;
    g.Project(a, &ax, &ay);
    g.Project(b, &bx, &by);
    GridCandidates(g, ax, ay, bx, by, sc, self);
  } else {
    sc.candidates.clear();
    for (size_t f = 0; f < c.scene.nFaces; ++f)
      if (static_cast<int32_t>(f) != self) sc.candidates.push_back(static_cast<int32_t>(f));
  }
  sc.blocked.clear();
  // Cheap rejections: a blocker must reach above the lower end toward a distant light (or come nearer
  // to a point light than the farther end), and its box must straddle the light plane.
  const double reachA = L.isPoint ? std::max(Length(a - L.position), Length(b - L.position))
                                  : std::min(Dot(a, L.direction), Dot(b, L.direction));
  const Vector3 nAbs = Abs(nSigma);
  double sbx0 = 0, sby0 = 0, sbx1 = 0, sby1 = 0;
  if (g.usable) {
    double ax = 0, ay = 0, bx = 0, by = 0;
    g.Project(a, &ax, &ay);
    g.Project(b, &bx, &by);
    const double pad = 1e-9 * g.cell * std::max(g.nx, g.ny);
    sbx0 = std::min(ax, bx) - pad; sbx1 = std::max(ax, bx) + pad;
    sby0 = std::min(ay, by) - pad; sby1 = std::max(ay, by) + pad;
  }
  const double sideTol = 1e-12 * Length(e1) * Length(e2);
  sc.stats.gridFaces += sc.candidates.size();
  for (int32_t f : sc.candidates) {
    if (c.Degenerate(f)) continue;
    const double* fc = &c.faceCentre[3 * static_cast<size_t>(f)];
    const double* fh = &c.faceHalf[3 * static_cast<size_t>(f)];
    if (fh[0] < 0) continue;
    const Point3 centre(fc[0], fc[1], fc[2]);
    const double ext = nAbs.x * fh[0] + nAbs.y * fh[1] + nAbs.z * fh[2];
    if (std::fabs(Dot(nSigma, centre - a)) > ext * (1 + 1e-9) + sideTol * Length(centre - a) + 1e-300) continue;
    const double radius = Length(Vector3(fh[0], fh[1], fh[2]));
    if (L.isPoint) {
      if (Length(centre - L.position) - radius * (1 + 1e-12) >= reachA) continue;
    } else if (!g.faceReach.empty() && g.faceReach[f] <= reachA) {
      continue;
    }
    if (g.usable) {
      const double* fb = &g.faceBox[4 * static_cast<size_t>(f)];
      if (fb[2] < sbx0 || fb[0] > sbx1 || fb[3] < sby0 || fb[1] > sby1) continue;
    }
    ++sc.stats.shadowCandidates;
    // Cut face f by the light plane; exact side per vertex, the tie rule as for row planes.
    sc.lightCrossings.clear();
    const Vector3 dir = Cross(c.N(f), nSigma);
    for (int64_t l = c.scene.faceLoopStart[f]; l < c.scene.faceLoopStart[f + 1]; ++l) {
      const int64_t s0 = c.scene.loopStart[l], s1 = c.scene.loopStart[l + 1];
      const int64_t n = s1 - s0;
      if (n < 2) continue;
      sc.vertexSign.resize(n);
      for (int64_t k = 0; k < n; ++k) {
        // Filtered exact side: the float value decides when it is far from zero, else Orient3d (which
        // has the opposite sign convention: +1 below the plane a, b, cpt).
        const Point3 p = c.V(c.scene.loopVerts[s0 + k]);
        const Vector3 r = p - a;
        const double sigma = Dot(nSigma, r);
        const double bound = sideTol * Length(r);
        int s = sigma < -bound ? 1 : sigma > bound ? -1 : Orient3d(a, b, cpt, p);
        sc.vertexSign[k] = static_cast<int8_t>(s >= 0 ? 1 : -1);
      }
      for (int64_t k = 0; k < n; ++k) {
        int64_t k2 = (k + 1 == n) ? 0 : k + 1;
        if (sc.vertexSign[k] == sc.vertexSign[k2]) continue;
        int32_t va = c.scene.loopVerts[s0 + k], vb = c.scene.loopVerts[s0 + k2];
        if (va > vb) std::swap(va, vb);
        Point3 pa = c.V(va), pb = c.V(vb);
        double fa = Dot(nSigma, pa - a), fb = Dot(nSigma, pb - a);
        double t = (fa - fb) != 0 ? std::clamp(fa / (fa - fb), 0.0, 1.0) : 0.0;
        Point3 p = pa + (pb - pa) * t;
        sc.lightCrossings.push_back({f, Dot(dir, p), p});
      }
    }
    if (sc.lightCrossings.size() < 2) continue;
    std::sort(sc.lightCrossings.begin(), sc.lightCrossings.end(),
              [](const Crossing& x, const Crossing& y) { return x.param < y.param; });
    for (size_t k = 0; k + 1 < sc.lightCrossings.size(); k += 2) {
      // Coordinates in the light plane: q - a = alpha e1 + beta e2 (beta toward the light).
      double al[2], be[2];
      for (int m = 0; m < 2; ++m) {
        Vector3 r = sc.lightCrossings[k + m].p - a;
        double r1 = Dot(e1, r), r2 = Dot(e2, r);
        al[m] = (g22 * r1 - g12 * r2) / det;
        be[m] = (g11 * r2 - g12 * r1) / det;
      }
      // Keep the part between the line a-b and the light: beta in (0, 1) (point light) or beta > 0.
      const double lo = kLightSideTol, hi = L.isPoint ? 1.0 - kLightSideTol : kInf;
      double t0 = 0, t1 = 1;
      const double db = be[1] - be[0];
      if (db == 0) {
        if (!(be[0] >= lo && be[0] <= hi)) continue;
      } else {
        double ta = (lo - be[0]) / db, tb = (hi - be[0]) / db;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        if (!(t1 > t0)) continue;
      }
      double sOut[2];
      for (int m = 0; m < 2; ++m) {
        double t = m == 0 ? t0 : t1;
        double alpha = al[0] + (al[1] - al[0]) * t, beta = be[0] + (be[1] - be[0]) * t;
        if (t == 0) { alpha = al[0]; beta = be[0]; }
        if (t == 1) { alpha = al[1]; beta = be[1]; }
        sOut[m] = L.isPoint ? alpha / (1.0 - beta) : alpha;
      }
      double s0 = std::max(0.0, std::min(sOut[0], sOut[1])), s1 = std::min(1.0, std::max(sOut[0], sOut[1]));
      if (s1 > s0) sc.blocked.push_back({s0, s1});
    }
  }
  // Lit = [0, 1] less the union of the hidden parts.
  std::sort(sc.blocked.begin(), sc.blocked.end(), [](const Interval1& x, const Interval1& y) { return x.a < y.a; });
  double at = 0.0;
  for (const Interval1& iv : sc.blocked) {
    if (iv.a > at) sc.lit.push_back({at, iv.a});
    at = std::max(at, iv.b);
  }
  if (at < 1.0) sc.lit.push_back({at, 1.0});
}

void BuildGrid(const Context& c, const SectionLight& L, LightGrid* g) {
  const SectionScene& s = c.scene;
  g->isPoint = L.isPoint;
  // Scene centre and a light-space frame.
  Point3 lo(kInf, kInf, kInf), hi(-kInf, -kInf, -kInf);
  for (size_t i = 0; i < s.nVertices; ++i) {
    Point3 p = c.V(static_cast<int32_t>(i));
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  }
  if (s.nVertices == 0 || s.nFaces == 0) return;
  Point3 centre = (lo + hi) * 0.5;
  if (L.isPoint) {
    g->origin = L.position;
    Vector3 ax = centre - L.position;
    if (Length(ax) == 0) return;
    g->axis = Normalize(ax);
  } else {
    g->axis = Normalize(L.direction);
  }
  Vector3 helper = std::fabs(g->axis.x) < 0.9 ? Vector3(1, 0, 0) : Vector3(0, 1, 0);
  g->e1 = Normalize(Cross(g->axis, helper));
  g->e2 = Cross(g->axis, g->e1);
  // Light-space boxes of the faces (a point light must see every vertex in front of it).
  std::vector<double> box(4 * s.nFaces, 0.0);
  std::vector<uint8_t> has(s.nFaces, 0);
  if (!L.isPoint) g->faceReach.assign(s.nFaces, kInf);
  double bx0 = kInf, by0 = kInf, bx1 = -kInf, by1 = -kInf;
  const double minH = 1e-9 * Length(hi - lo);
  for (size_t f = 0; f < s.nFaces; ++f) {
    if (c.Degenerate(static_cast<int32_t>(f))) continue;
    double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
    for (int64_t l = s.faceLoopStart[f]; l < s.faceLoopStart[f + 1]; ++l)
      for (int64_t k = s.loopStart[l]; k < s.loopStart[l + 1]; ++k) {
        Point3 p = c.V(s.loopVerts[k]);
        if (L.isPoint && !(Dot(p - L.position, g->axis) > minH)) return;  // light among the faces: no grid
        double x = 0, y = 0;
        g->Project(p, &x, &y);
        x0 = std::min(x0, x); x1 = std::max(x1, x);
        y0 = std::min(y0, y); y1 = std::max(y1, y);
      }
    if (!(x1 >= x0)) continue;
    if (!L.isPoint) {
      double reach = -kInf;
      for (int64_t l = s.faceLoopStart[f]; l < s.faceLoopStart[f + 1]; ++l)
        for (int64_t k = s.loopStart[l]; k < s.loopStart[l + 1]; ++k) reach = std::max(reach, Dot(c.V(s.loopVerts[k]), L.direction));
      g->faceReach[f] = reach;
    }
    box[4 * f] = x0; box[4 * f + 1] = y0; box[4 * f + 2] = x1; box[4 * f + 3] = y1;
    has[f] = 1;
    bx0 = std::min(bx0, x0); by0 = std::min(by0, y0); bx1 = std::max(bx1, x1); by1 = std::max(by1, y1);
  }
  if (!(bx1 >= bx0)) return;
  g->faceBox = box;
  double W = std::max(bx1 - bx0, 1e-300), H = std::max(by1 - by0, 1e-300);
  double target = std::clamp(2.0 * static_cast<double>(s.nFaces), 16.0, static_cast<double>(1 << 22));
  double cell = std::sqrt(W * H / target);
  if (!(cell > 0)) cell = std::max(W, H);
  const double budget = 24.0 * static_cast<double>(s.nFaces) + 1e6;
  for (int attempt = 0; attempt < 40; ++attempt, cell *= 1.5) {
    cell = std::max(cell, std::max(W, H) / 4000.0);
    int nx = static_cast<int>(std::ceil(W / cell)) + 1;
    int ny = static_cast<int>(std::ceil(H / cell)) + 1;
    g->x0 = bx0; g->y0 = by0; g->cell = cell; g->nx = nx; g->ny = ny;
    double inserts = 0;
    for (size_t f = 0; f < s.nFaces; ++f)
      if (has[f])
        inserts += double(g->CellX(box[4 * f + 2]) - g->CellX(box[4 * f]) + 1) *
                   double(g->CellY(box[4 * f + 3]) - g->CellY(box[4 * f + 1]) + 1);
    if (inserts <= budget) break;
  }
  const size_t nCells = static_cast<size_t>(g->nx) * g->ny;
  // Insert faces in the order of their first cell, so the writes stay local in memory.
  std::vector<size_t> order(s.nFaces);
  std::vector<int64_t> firstCell(s.nFaces, 0);
  for (size_t f = 0; f < s.nFaces; ++f) {
    order[f] = f;
    if (has[f]) firstCell[f] = static_cast<int64_t>(g->CellY(box[4 * f + 1])) * g->nx + g->CellX(box[4 * f]);
  }
  std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) { return firstCell[x] < firstCell[y]; });
  g->cellStart.assign(nCells + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int64_t> fill;
    if (pass == 1) {
      for (size_t i = 0; i < nCells; ++i) g->cellStart[i + 1] += g->cellStart[i];
      g->cellFaces.resize(g->cellStart[nCells]);
      fill.assign(g->cellStart.begin(), g->cellStart.end() - 1);
    }
    for (size_t f : order) {
      if (!has[f]) continue;
      int i0 = g->CellX(box[4 * f]), i1 = g->CellX(box[4 * f + 2]);
      int j0 = g->CellY(box[4 * f + 1]), j1 = g->CellY(box[4 * f + 3]);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          size_t cidx = static_cast<size_t>(j) * g->nx + i;
          if (pass == 0) ++g->cellStart[cidx + 1];
          else g->cellFaces[fill[cidx]++] = static_cast<int32_t>(f);
        }
    }
  }
  g->usable = true;
}

// ---- one row: cut, sweep, light, emit -----------------------------------------------------------------

void ProcessRow(const Context& c, const std::vector<LoopEdge>& edges, const int64_t* bucket, size_t nBucket,
                int64_t row, Scratch& sc, std::vector<RowInterval>* out) {
  const double v = static_cast<double>(row) * c.st.spacing;
  CutRow(c, edges, bucket, nBucket, v, sc);
  VisibleParts(sc);
  sc.stats.visiblePieces += sc.pieces.size();
  const size_t nL = c.lights.size();
  sc.litU.resize(nL);
  for (const Piece& pc : sc.pieces) {
    const Icj& s = sc.icj[pc.icj];
    const int32_t f = s.face;
    Point3 a = PointAtU(c, s, pc.u0), b = PointAtU(c, s, pc.u1);
    sc.breaks.clear();
    sc.breaks.push_back(pc.u0);
    sc.breaks.push_back(pc.u1);
    for (size_t li = 0; li < nL; ++li) {
      std::vector<Interval1>& lu = sc.litU[li];
      lu.clear();
      if (!c.facing[static_cast<size_t>(f) * nL + li]) continue;  // turned from the light: in shadow (step 6)
      if (!c.lights[li].castShadows) {
        lu.push_back({pc.u0, pc.u1});
        continue;
      }
      LitParts(c, static_cast<int>(li), a, b, f, sc);
      for (const Interval1& iv : sc.lit) {
        auto at = [&](double t) {
          if (t <= 0) return pc.u0;
          if (t >= 1) return pc.u1;
          double u, q;
          ProjectU(c, a + (b - a) * t, &u, &q);
          return std::clamp(u, pc.u0, pc.u1);
        };
        double u0 = at(iv.a), u1 = at(iv.b);
        if (u1 > u0) {
          lu.push_back({u0, u1});
          sc.breaks.push_back(u0);
          sc.breaks.push_back(u1);
        }
      }
    }
    std::sort(sc.breaks.begin(), sc.breaks.end());
    sc.breaks.erase(std::unique(sc.breaks.begin(), sc.breaks.end()), sc.breaks.end());
    for (size_t k = 0; k + 1 < sc.breaks.size(); ++k) {
      double x0 = sc.breaks[k], x1 = sc.breaks[k + 1];
      double mid = 0.5 * (x0 + x1);
      uint32_t mask = 0;
      for (size_t li = 0; li < nL; ++li)
        for (const Interval1& iv : sc.litU[li])
          if (iv.a <= mid && mid < iv.b) {
            mask |= 1u << li;
            break;
          }
      if (!out->empty() && out->back().face == f && out->back().litMask == mask && out->back().u1 == x0)
        out->back().u1 = x1;
      else
        out->push_back({row, x0, x1, f, mask});
    }
  }
}

}  // namespace

Status CutSections(const SectionScene& scene, const std::vector<SectionLight>& lights, const uint8_t* facing,
                   const SectionSettings& st, std::vector<RowInterval>* out, SectionStats* stats) {
  out->clear();
  if (lights.size() > 32) return Status::BadIndex;
  if (st.perspective && !(st.distance > 0)) return Status::DegenerateCamera;
  if (!(st.spacing > 0)) return Status::BadIndex;
  for (size_t i = 0; i < 3 * scene.nVertices; ++i)
    if (!std::isfinite(scene.vertices[i])) return Status::NonFiniteVertex;
  // Every loop vertex index, degenerate faces included (their loops are read for the face boxes too;
  // fuzz_sections found an out-of-range index in a zero-area face read out of bounds).
  if (scene.nFaces > 0) {
    const int64_t nIdx = scene.loopStart[scene.faceLoopStart[scene.nFaces]];
    for (int64_t k = 0; k < nIdx; ++k)
      if (scene.loopVerts[k] < 0 || static_cast<size_t>(scene.loopVerts[k]) >= scene.nVertices) return Status::BadIndex;
  }
  const int64_t nRows = st.rowLast - st.rowFirst + 1;
  if (nRows <= 0 || scene.nFaces == 0) return Status::Ok;

  const auto t0 = std::chrono::steady_clock::now();
  Context c{scene, lights, facing, st, {}, {}, {}, {}};
  if (st.perspective) {
    c.w.resize(scene.nVertices);
    for (size_t i = 0; i < scene.nVertices; ++i) c.w[i] = st.distance - scene.vertices[3 * i + 2];
  }
  // Loop edges and the rows each can cross: an interval structure over the rows (CSR buckets), so a
  // row plane only meets the edges near it (Appel's "intervals over the faces' extents").
  std::vector<LoopEdge> edges;
  std::vector<int64_t> eFirst, eLast;
  const double wMin = st.perspective ? 1e-9 * st.distance : 0.0;
  for (size_t f = 0; f < scene.nFaces; ++f) {
    if (c.Degenerate(static_cast<int32_t>(f))) continue;
    for (int64_t l = scene.faceLoopStart[f]; l < scene.faceLoopStart[f + 1]; ++l) {
      const int64_t s0 = scene.loopStart[l], s1 = scene.loopStart[l + 1];
      for (int64_t k = s0; k < s1; ++k) {
        int32_t a = scene.loopVerts[k], b = scene.loopVerts[k + 1 < s1 ? k + 1 : s0];
        if (a == b) continue;
        if (a < 0 || b < 0 || static_cast<size_t>(a) >= scene.nVertices || static_cast<size_t>(b) >= scene.nVertices)
          return Status::BadIndex;
        if (a > b) std::swap(a, b);
        int64_t k0 = st.rowFirst, k1 = st.rowLast;
        bool front = !st.perspective || (c.w[a] > wMin && c.w[b] > wMin);
        if (front) {
          auto vOf = [&](int32_t i) {
            const double* p = scene.vertices + 3 * static_cast<size_t>(i);
            return st.perspective ? st.distance * p[1] / c.w[i] : p[1];
          };
          double va = vOf(a), vb = vOf(b);
          double lo = std::floor(std::min(va, vb) / st.spacing) - 1, hi = std::ceil(std::max(va, vb) / st.spacing) + 1;
          if (hi < static_cast<double>(st.rowFirst) || lo > static_cast<double>(st.rowLast)) continue;
          k0 = std::max(k0, static_cast<int64_t>(std::max(lo, static_cast<double>(st.rowFirst))));
          k1 = std::min(k1, static_cast<int64_t>(std::min(hi, static_cast<double>(st.rowLast))));
        }
        edges.push_back({static_cast<int32_t>(f), a, b});
        eFirst.push_back(k0 - st.rowFirst);
        eLast.push_back(k1 - st.rowFirst);
      }
    }
  }
  // Fill the buckets in the order of each edge's first row, so the writes stay local in memory.
  std::vector<int64_t> byFirst(edges.size());
  for (size_t e = 0; e < edges.size(); ++e) byFirst[e] = static_cast<int64_t>(e);
  std::stable_sort(byFirst.begin(), byFirst.end(), [&](int64_t x, int64_t y) { return eFirst[x] < eFirst[y]; });
  std::vector<int64_t> rowStart(nRows + 1, 0);
  for (size_t e = 0; e < edges.size(); ++e)
    for (int64_t r = eFirst[e]; r <= eLast[e]; ++r) ++rowStart[r + 1];
  for (int64_t r = 0; r < nRows; ++r) rowStart[r + 1] += rowStart[r];
  std::vector<int64_t> bucket(rowStart[nRows]);
  {
    std::vector<int64_t> fill(rowStart.begin(), rowStart.end() - 1);
    for (int64_t e : byFirst)
      for (int64_t r = eFirst[e]; r <= eLast[e]; ++r) bucket[fill[r]++] = e;
  }
  // Face boxes, to reject faces a light plane cannot meet before any exact test.
  c.faceCentre.assign(3 * scene.nFaces, 0.0);
  c.faceHalf.assign(3 * scene.nFaces, -1.0);
  for (size_t f = 0; f < scene.nFaces; ++f) {
    Point3 lo(kInf, kInf, kInf), hi(-kInf, -kInf, -kInf);
    for (int64_t l = scene.faceLoopStart[f]; l < scene.faceLoopStart[f + 1]; ++l)
      for (int64_t k = scene.loopStart[l]; k < scene.loopStart[l + 1]; ++k) {
        Point3 p = c.V(scene.loopVerts[k]);
        for (int m = 0; m < 3; ++m) {
          lo[m] = std::min(lo[m], p[m]);
          hi[m] = std::max(hi[m], p[m]);
        }
      }
    if (!(hi.x >= lo.x)) continue;
    for (int m = 0; m < 3; ++m) {
      c.faceCentre[3 * f + m] = 0.5 * (lo[m] + hi[m]);
      c.faceHalf[3 * f + m] = 0.5 * (hi[m] - lo[m]);
    }
  }
  // One light-space grid per light that casts shadows.
  c.grids.resize(lights.size());
  for (size_t li = 0; li < lights.size(); ++li)
    if (lights[li].castShadows) BuildGrid(c, lights[li], &c.grids[li]);

  std::vector<std::vector<RowInterval>> perRow(nRows);
  SectionStats total;
  const auto t1 = std::chrono::steady_clock::now();
  const int threads = std::max(1, st.threads);
#pragma omp parallel num_threads(threads)
  {
    Scratch sc;
    sc.stamp.assign(scene.nFaces, 0u);
#pragma omp for schedule(dynamic, 4)
    for (int64_t r = 0; r < nRows; ++r)
      ProcessRow(c, edges, bucket.data() + rowStart[r], static_cast<size_t>(rowStart[r + 1] - rowStart[r]),
                 st.rowFirst + r, sc, &perRow[r]);
#pragma omp critical
    {
      total.edgeTests += sc.stats.edgeTests;
      total.icj += sc.stats.icj;
      total.visiblePieces += sc.stats.visiblePieces;
      total.shadowQueries += sc.stats.shadowQueries;
      total.shadowCandidates += sc.stats.shadowCandidates;
      total.gridFaces += sc.stats.gridFaces;
      total.gridCells += sc.stats.gridCells;
    }
  }
  const auto t2 = std::chrono::steady_clock::now();
  total.setupSeconds = std::chrono::duration<double>(t1 - t0).count();
  total.rowsSeconds = std::chrono::duration<double>(t2 - t1).count();
  size_t n = 0;
  for (const auto& r : perRow) n += r.size();
  out->reserve(n);
  for (auto& r : perRow) out->insert(out->end(), r.begin(), r.end());
  if (stats) *stats = total;
  return Status::Ok;
}

std::vector<int32_t> SiteIntervals(const std::vector<RowInterval>& intervals, const std::vector<int64_t>& rows,
                                   const std::vector<double>& xsEven, const std::vector<double>& xsOdd) {
  std::vector<int32_t> out;
  size_t total = 0;
  for (int64_t r : rows) total += (r % 2 != 0) ? xsOdd.size() : xsEven.size();
  out.reserve(total);
  size_t j = 0;
  for (int64_t r : rows) {
    while (j < intervals.size() && intervals[j].row < r) ++j;
    size_t end = j;
    while (end < intervals.size() && intervals[end].row == r) ++end;
    const std::vector<double>& xs = (r % 2 != 0) ? xsOdd : xsEven;
    size_t k = j;
    for (double x : xs) {
      while (k < end && intervals[k].u1 <= x) ++k;
      out.push_back(k < end && intervals[k].u0 <= x ? static_cast<int32_t>(k) : -1);
    }
    j = end;
  }
  return out;
}

void FillSites(const std::vector<RowInterval>& intervals, const std::vector<double>& hValue, int nLights,
               const std::vector<int64_t>& rows, const std::vector<double>& xsEven, const std::vector<double>& xsOdd,
               double spacing, SiteArrays* out) {
  std::vector<int32_t> idx = SiteIntervals(intervals, rows, xsEven, xsOdd);
  const size_t n = idx.size(), nL = static_cast<size_t>(nLights);
  out->xy.resize(2 * n);
  out->clip.resize(2 * n);
  out->h.assign(n, 0.0);
  out->face.assign(n, -1);
  out->lit.assign(n * nL, 0);
  size_t k = 0;
  for (int64_t row : rows) {
    const std::vector<double>& xs = (row % 2 != 0) ? xsOdd : xsEven;
    const double y = static_cast<double>(row) * spacing;
    for (double x : xs) {
      out->xy[2 * k] = x;
      out->xy[2 * k + 1] = y;
      const int32_t i = idx[k];
      if (i >= 0) {
        const RowInterval& iv = intervals[i];
        out->face[k] = iv.face;
        out->h[k] = hValue[i];
        out->clip[2 * k] = iv.u0;
        out->clip[2 * k + 1] = iv.u1;
        for (size_t li = 0; li < nL; ++li) out->lit[k * nL + li] = (iv.litMask >> li) & 1u;
      } else {
        out->clip[2 * k] = out->clip[2 * k + 1] = x;
      }
      ++k;
    }
  }
}

}  // namespace appel
