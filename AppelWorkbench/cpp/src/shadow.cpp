// Shadow outlines: exact (QI from the light, then from the eye) and segment by segment (Appel Fig. 7).
#include "appel/shadow.h"
#include "appel/predicates.h"

#include <algorithm>
#include <cmath>

namespace appel {
namespace {

struct Emitter {
  const MeshInput& mesh;
  ViewMesh& eyeMesh;
  ShadowResult& out;
  /// Keeps the runs of a model segment on face `face` that the eye sees (QI 0), in picture coordinates.
  void EmitVisible(const Point3& p, const Point3& q, int32_t face) {
    Point3 sp, sq;
    if (!eyeMesh.frame().ToScreen(p, &sp) || !eyeMesh.frame().ToScreen(q, &sq)) return;
    const int32_t ex[1] = {face};
    for (const QiPiece& piece : eyeMesh.Walk(sp, sq, ex, 1, -1, -1, nullptr)) {
      if (piece.qi != 0) { ++out.dropped; continue; }
      Push(p, q, sp, sq, piece.t0, piece.t1, face);
    }
  }
  void Push(const Point3& p, const Point3& q, const Point3& sp, const Point3& sq, double t0, double t1, int32_t face) {
    out.xy.insert(out.xy.end(), {sp.x + (sq.x - sp.x) * t0, sp.y + (sq.y - sp.y) * t0,
                                 sp.x + (sq.x - sp.x) * t1, sp.y + (sq.y - sp.y) * t1});
    const Point3 m0 = eyeMesh.frame().FromScreen(sp + (sq - sp) * t0), m1 = eyeMesh.frame().FromScreen(sp + (sq - sp) * t1);
    (void)p; (void)q;
    out.model.insert(out.model.end(), {m0.x, m0.y, m0.z, m1.x, m1.y, m1.z});
    out.receiver.push_back(face);
    ++out.pieces;
  }
};

}  // namespace

ShadowResult ShadowOutlinesExact(const MeshInput& mesh, const ViewFrame& eye, const ViewFrame& light,
                                 double depthTolerance) {
  ShadowResult out;
  ViewMesh lm, em;
  if ((out.status = lm.Build(mesh, light, depthTolerance)) != Status::Ok) return out;
  if ((out.status = em.Build(mesh, eye, depthTolerance)) != Status::Ok) return out;
  Emitter emit{mesh, em, out};
  const std::vector<Point3>& sv = lm.screen();
  std::vector<int32_t> faces, near;
  std::vector<double> breaks;
  for (const ContourEdge& c : lm.contours()) {
    // Shadow-casting line: a contour seen from the light; only its runs the light sees cast (QI 0),
    // by the sweep (a caster that pierces or lies in touching surfaces, a shaft in a bore, is counted
    // right there; the walk's propagation went negative on as1's shafts and lost their shadows).
    lm.EdgeFaces(c.v0, c.v1, &faces);
    const Point3 &a = sv[c.v0], &b = sv[c.v1];
    const Point3& inner = lm.ContourInner(c);
    const double ab2 = (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y);
    ++out.casters;
    for (const QiPiece& piece : lm.Sweep(a, b, faces.data(), static_cast<int>(faces.size()))) {
      if (piece.qi != 0) continue;
      // Split the run where the nearest surface behind it changes (ends of the receivers' projections).
      const Point3 p0 = a + (b - a) * piece.t0, p1 = a + (b - a) * piece.t1;
      Box2 box; box.Add(p0.x, p0.y); box.Add(p1.x, p1.y);
      lm.TrianglesNear(box, &near);
      breaks.assign({piece.t0, piece.t1});
      for (int32_t t : near) {
        double lo = piece.t0, hi = piece.t1;
        if (lm.ClipToTriangle(t, a, b, &lo, &hi)) { breaks.push_back(lo); breaks.push_back(hi); }
        // A triangle with a vertex on the contour's line (an edge along it: a face edge-on to the light)
        // may receive on the outer side only, which the clip (the displaced line) does not see: its
        // vertices there bound that interval.
        for (int32_t v : lm.Tri(t)) {
          const Point3& w = sv[v];
          if (Orient2d(a.x, a.y, b.x, b.y, w.x, w.y) != 0) continue;
          const double s = ((w.x - a.x) * (b.x - a.x) + (w.y - a.y) * (b.y - a.y)) / ab2;
          if (s > piece.t0 && s < piece.t1) breaks.push_back(s);
        }
      }
      std::sort(breaks.begin(), breaks.end());
      breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
      for (size_t k = 0; k + 1 < breaks.size(); ++k) {
        const double s0 = breaks[k], s1 = breaks[k + 1];
        if (s1 - s0 <= 1e-12) continue;
        // The receiver: the nearest surface behind the run's midpoint just outside the caster (the
        // light passes the contour there), so a surface grazed along the contour's line counts only
        // on that side.
        const int32_t r = lm.NextBehindBeside(a, b, 0.5 * (s0 + s1), inner, faces.data(), static_cast<int>(faces.size()));
        if (r < 0 || !lm.TriHiding(r)) continue;  // into the void, or onto a side the light does not see
        const Point3 q0 = a + (b - a) * s0, q1 = a + (b - a) * s1;
        const Point3 w0 = light.FromScreen(Point3(q0.x, q0.y, lm.PlaneDepth(r, q0.x, q0.y)));
        const Point3 w1 = light.FromScreen(Point3(q1.x, q1.y, lm.PlaneDepth(r, q1.x, q1.y)));
        emit.EmitVisible(w0, w1, lm.TriFace(r));
      }
    }
  }
  return out;
}

ShadowResult ShadowOutlinesSegments(const MeshInput& mesh, const ViewFrame& eye, const ViewFrame& light,
                                    double segmentLength, double depthTolerance) {
  ShadowResult out;
  ViewMesh lm, em;
  if ((out.status = lm.Build(mesh, light, depthTolerance)) != Status::Ok) return out;
  if ((out.status = em.Build(mesh, eye, depthTolerance)) != Status::Ok) return out;
  Emitter emit{mesh, em, out};
  std::vector<int32_t> faces;
  auto V = [&](int32_t i) { return Point3(mesh.vertices[3 * i], mesh.vertices[3 * i + 1], mesh.vertices[3 * i + 2]); };
  for (const ContourEdge& c : lm.contours()) {
    lm.EdgeFaces(c.v0, c.v1, &faces);
    const int nf = static_cast<int>(faces.size());
    ++out.casters;
    // Step 1: subdivide the shadow-casting line into segments KM of at most the segment length.
    const Point3 A = V(c.v0), B = V(c.v1);
    const Point3 &a = lm.screen()[c.v0], &b = lm.screen()[c.v1];
    const Point3& inner = lm.ContourInner(c);
    const double ab2 = (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y);
    const int n = std::max(1, static_cast<int>(std::ceil(Length(B - A) / segmentLength)));
    for (int k = 0; k < n; ++k) {
      const Point3 K = A + (B - A) * (double(k) / n), M = A + (B - A) * (double(k + 1) / n);
      Point3 sk, sm, smid;
      light.ToScreen(K, &sk); light.ToScreen(M, &sm); light.ToScreen((K + M) * 0.5, &smid);
      // Step 2: the segment casts a shadow only if the light reaches its midpoint.
      // (decided on the contour's screen line at the midpoint's parameter, with the walk's tie rule)
      const double tm = ((smid.x - a.x) * (b.x - a.x) + (smid.y - a.y) * (b.y - a.y)) / ab2;
      if (lm.CountHidingOnLine(a, b, tm, faces.data(), nf) > 0) { ++out.dropped; continue; }
      // Step 3: the next surface behind the midpoint along the light ray, just outside the caster.
      const int32_t r = lm.NextBehindBeside(a, b, tm, inner, faces.data(), nf);
      if (r < 0) continue;
      // Step 4: drop it if the receiving side is seen from its shadow side.
      if (!lm.TriHiding(r)) { ++out.dropped; continue; }
      // Step 5: project K and M onto the receiving plane along the light rays.
      const Point3 k3 = light.FromScreen(Point3(sk.x, sk.y, lm.PlaneDepth(r, sk.x, sk.y)));
      const Point3 m3 = light.FromScreen(Point3(sm.x, sm.y, lm.PlaneDepth(r, sm.x, sm.y)));
      // Step 6: drop it if the shadow point is hidden from the eye; else draw its projection.
      Point3 ek, em3, emid;
      if (!eye.ToScreen(k3, &ek) || !eye.ToScreen(m3, &em3) || !eye.ToScreen((k3 + m3) * 0.5, &emid)) continue;
      const int32_t ex[1] = {lm.TriFace(r)};
      if (em.CountHiding(emid, ex, 1) > 0) { ++out.dropped; continue; }
      emit.Push(k3, m3, ek, em3, 0.0, 1.0, lm.TriFace(r));
    }
  }
  return out;
}

}  // namespace appel
