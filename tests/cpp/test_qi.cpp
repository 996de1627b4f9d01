// Quantitative invisibility: known answers, tie rules, and propagation against the direct ray count.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>

#include "appel/qi.h"
#include "appel/shadow.h"

using namespace appel;

namespace {

/// A small triangle soup with one face per box side (two triangles each) and the box edges as lines.
struct Soup {
  std::vector<double> v;
  std::vector<int32_t> t, tf;
  std::vector<double> fn;
  std::vector<uint8_t> two;
  std::vector<int32_t> edges;
  std::vector<int64_t> efs{0};
  std::vector<int32_t> ef;
  std::vector<uint8_t> mode;

  MeshInput Mesh() const {
    MeshInput m;
    m.vertices = v.data(); m.nVertices = v.size() / 3;
    m.triangles = t.data(); m.triFace = tf.data(); m.nTriangles = tf.size();
    m.faceNormal = fn.data(); m.faceTwoSided = two.data(); m.nFaces = two.size();
    return m;
  }
  LineInput Lines() const {
    LineInput l;
    l.edges = edges.data(); l.nEdges = mode.size(); l.edgeFaceStart = efs.data(); l.edgeFaces = ef.data();
    l.mode = mode.data();
    return l;
  }
  /// Axis-aligned box, optionally rotated about z by `angle` around its own centre.
  void AddBox(Point3 lo, Point3 hi, double angle = 0) {
    const int32_t base = static_cast<int32_t>(v.size() / 3);
    const Point3 c = (lo + hi) * 0.5;
    for (int i = 0; i < 8; ++i) {
      Point3 p((i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z);
      const double dx = p.x - c.x, dy = p.y - c.y;
      p.x = c.x + dx * std::cos(angle) - dy * std::sin(angle);
      p.y = c.y + dx * std::sin(angle) + dy * std::cos(angle);
      v.insert(v.end(), {p.x, p.y, p.z});
    }
    const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
    const int32_t f0 = static_cast<int32_t>(two.size());
    for (int f = 0; f < 6; ++f) {
      const int32_t* q = nullptr;
      (void)q;
      const int a = quads[f][0], b = quads[f][1], cc = quads[f][2], d = quads[f][3];
      t.insert(t.end(), {base + a, base + b, base + cc, base + a, base + cc, base + d});
      tf.insert(tf.end(), {f0 + f, f0 + f});
      const Point3 pa(v[3 * (base + a)], v[3 * (base + a) + 1], v[3 * (base + a) + 2]);
      const Point3 pb(v[3 * (base + b)], v[3 * (base + b) + 1], v[3 * (base + b) + 2]);
      const Point3 pc(v[3 * (base + cc)], v[3 * (base + cc) + 1], v[3 * (base + cc) + 2]);
      const Vector3 n = Normalize(Cross(pb - pa, pc - pa));
      fn.insert(fn.end(), {n.x, n.y, n.z});
      two.push_back(0);
    }
    // The 12 box edges with their two faces.
    for (int i = 0; i < 8; ++i)
      for (int bit = 1; bit < 8; bit <<= 1) {
        if (i & bit) continue;
        const int j = i | bit;
        edges.insert(edges.end(), {base + i, base + j});
        for (int f = 0; f < 6; ++f) {
          bool hasI = false, hasJ = false;
          for (int k = 0; k < 4; ++k) { hasI |= quads[f][k] == i; hasJ |= quads[f][k] == j; }
          if (hasI && hasJ) ef.push_back(f0 + f);
        }
        efs.push_back(static_cast<int64_t>(ef.size()));
        mode.push_back(1);
      }
  }
};

ViewFrame Ortho(Vector3 view, Vector3 up = {0, 0, 1}) {
  ViewFrame f;
  f.z = Normalize(view);
  f.x = Normalize(Cross(up, f.z));
  f.y = Cross(f.z, f.x);
  return f;
}

/// Every piece's QI equals the direct ray count at its midpoint.
void ExpectPiecesMatchDirectCount(const Soup& s, const ViewFrame& fr, const HiddenLineResult& r) {
  ViewMesh vm;
  ASSERT_EQ(vm.Build(s.Mesh(), fr), Status::Ok);
  for (size_t k = 0; k < r.pieceQi.size(); ++k) {
    const int32_t e = r.pieceEdge[k];
    const Point3& a = vm.screen()[s.edges[2 * e]];
    const Point3& b = vm.screen()[s.edges[2 * e + 1]];
    const double tm = 0.5 * (r.pieceT[2 * k] + r.pieceT[2 * k + 1]);
    const int count = vm.CountHidingOnLine(a, b, tm, s.ef.data() + s.efs[e], static_cast<int>(s.efs[e + 1] - s.efs[e]));
    EXPECT_EQ(count, r.pieceQi[k]) << "edge " << e << " piece " << k;
    EXPECT_GE(r.pieceQi[k], 0);
  }
}

}  // namespace

TEST(QuantitativeInvisibility, UnitCubeFromOneOneOneShowsNineVisibleAndThreeHidden) {
  Soup s;
  s.AddBox({0, 0, 0}, {1, 1, 1});
  for (double dist : {0.0, 6.0}) {
    ViewFrame fr = Ortho({1, 1, 1});
    fr.distance = dist;
    const HiddenLineResult r = ComputeHiddenLines(s.Mesh(), s.Lines(), fr, 1);
    ASSERT_EQ(r.status, Status::Ok);
    int visible = 0, hidden = 0;
    for (size_t k = 0; k < r.pieceQi.size(); ++k) {
      EXPECT_EQ(r.pieceT[2 * k], 0.0);
      EXPECT_EQ(r.pieceT[2 * k + 1], 1.0);
      (r.pieceQi[k] == 0 ? visible : hidden) += 1;
      EXPECT_LE(r.pieceQi[k], 1);
    }
    EXPECT_EQ(visible, 9);
    EXPECT_EQ(hidden, 3);
    EXPECT_EQ(r.stats.contours, 6u);
    EXPECT_EQ(r.stats.disagreements, 0u);
  }
}

TEST(QuantitativeInvisibility, RearEdgeBehindTwoFrontBoxesReadsZeroOneTwoOneZero) {
  Soup s;
  s.AddBox({0, 0, 0}, {4, 1, 1});
  s.AddBox({1, -1, 2}, {3, 2, 3});
  s.AddBox({1.5, -1, 4}, {2.5, 2, 5});
  const ViewFrame fr = Ortho({0, 0, 1}, {0, 1, 0});
  const HiddenLineResult r = ComputeHiddenLines(s.Mesh(), s.Lines(), fr, 1);
  ASSERT_EQ(r.status, Status::Ok);
  // Edge (0,0,1)-(4,0,1) of the rear box: vertex 4 -> 5.
  std::vector<std::pair<double, int>> runs;
  for (size_t k = 0; k < r.pieceQi.size(); ++k) {
    const int e = r.pieceEdge[k];
    if (s.edges[2 * e] == 4 && s.edges[2 * e + 1] == 5) runs.push_back({r.pieceT[2 * k + 1], r.pieceQi[k]});
  }
  const std::vector<std::pair<double, int>> expect = {{0.25, 0}, {0.375, 1}, {0.625, 2}, {0.75, 1}, {1.0, 0}};
  ASSERT_EQ(runs.size(), expect.size());
  for (size_t k = 0; k < runs.size(); ++k) {
    EXPECT_DOUBLE_EQ(runs[k].first, expect[k].first);
    EXPECT_EQ(runs[k].second, expect[k].second);
  }
  EXPECT_EQ(r.stats.disagreements, 0u);
  ExpectPiecesMatchDirectCount(s, fr, r);
}

TEST(QuantitativeInvisibility, LineThroughContourVertexCountsOnce) {
  // A long thin rear box whose top edge passes exactly under the corners of a front box's top face
  // (view straight down): the line meets contour vertices, never an off-by-one.
  Soup s;
  s.AddBox({0, 0, 0}, {1, 1, 1});              // front box, top face z = 1
  s.AddBox({-1, -1, -3}, {2, 2, -2.5}, 0.0);   // rear slab
  // A rear bar along the diagonal y = x passes exactly through the front box corners (0,0) and (1,1).
  s.AddBox({0.5 - std::sqrt(2.0), 0.5 - 0.05, -1.5}, {0.5 + std::sqrt(2.0), 0.5 + 0.05, -1.0}, std::atan(1.0));
  const ViewFrame fr = Ortho({0, 0, 1}, {0, 1, 0});
  const HiddenLineResult r = ComputeHiddenLines(s.Mesh(), s.Lines(), fr, 1);
  ASSERT_EQ(r.status, Status::Ok);
  EXPECT_EQ(r.stats.disagreements, 0u);
  ExpectPiecesMatchDirectCount(s, fr, r);
}

TEST(QuantitativeInvisibility, LineCollinearWithContourIsDecidedByTheDisplacementRule) {
  // Seen from above, the bottom edges of a box lie exactly under its top edges (collinear contours).
  Soup s;
  s.AddBox({0, 0, 0}, {1, 1, 1});
  const ViewFrame fr = Ortho({0, 0, 1}, {0, 1, 0});
  const HiddenLineResult r = ComputeHiddenLines(s.Mesh(), s.Lines(), fr, 1);
  ASSERT_EQ(r.status, Status::Ok);
  ExpectPiecesMatchDirectCount(s, fr, r);
  // The displacement eps*(1,0)+eps^2*(0,1) moves a line right, then up: bottom edges x = 0 and y = 0
  // fall inside the top face (QI 1), x = 1 and y = 1 outside it (QI 0, drawn under the top edges).
  for (size_t k = 0; k < r.pieceQi.size(); ++k) {
    const int e = r.pieceEdge[k];
    const int i = s.edges[2 * e], j = s.edges[2 * e + 1];
    if ((i & 4) || (j & 4)) continue;  // top edges, or vertical ones (seen end-on, not walked)
    const bool onLowSide = ((i & 1) == 0 && (j & 1) == 0) || ((i & 2) == 0 && (j & 2) == 0);
    EXPECT_EQ(r.pieceQi[k], onLowSide ? 1 : 0) << i << "-" << j;
  }
}

TEST(QuantitativeInvisibility, RandomBoxesAgreeWithDirectCountInEveryView) {
  std::mt19937 rng(1968);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    Soup s;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        const Point3 lo(3.0 * i + u(rng), 3.0 * j + u(rng), 2.0 * u(rng));
        s.AddBox(lo, lo + Point3(0.5 + 1.2 * u(rng), 0.5 + 1.2 * u(rng), 0.5 + 3 * u(rng)), u(rng));
      }
    ViewFrame fr = Ortho({u(rng) - 0.5, u(rng) - 0.5, 0.2 + u(rng)}, {0, 0, 1});
    fr.origin = {6, 6, 1};
    if (trial % 2) fr.distance = 40 + 20 * u(rng);
    const HiddenLineResult r = ComputeHiddenLines(s.Mesh(), s.Lines(), fr, 1);
    ASSERT_EQ(r.status, Status::Ok);
    EXPECT_EQ(r.stats.disagreements, 0u) << "trial " << trial;
    ExpectPiecesMatchDirectCount(s, fr, r);
    // The sweep over every triangle (no propagation) gives the same runs.
    ViewMesh vm;
    ASSERT_EQ(vm.Build(s.Mesh(), fr), Status::Ok);
    for (size_t e = 0; e < s.mode.size(); ++e) {
      const Point3 &a = vm.screen()[s.edges[2 * e]], &b = vm.screen()[s.edges[2 * e + 1]];
      if (a.x == b.x && a.y == b.y) continue;
      const auto sweep = vm.Sweep(a, b, s.ef.data() + s.efs[e], static_cast<int>(s.efs[e + 1] - s.efs[e]));
      for (const QiPiece& p : sweep) {
        if (p.t1 - p.t0 < 1e-5) continue;
        const double tm = 0.5 * (p.t0 + p.t1);
        for (size_t k = 0; k < r.pieceQi.size(); ++k)
          if (r.pieceEdge[k] == static_cast<int>(e) && r.pieceT[2 * k] <= tm && tm <= r.pieceT[2 * k + 1]) {
            EXPECT_EQ(r.pieceQi[k], p.qi) << "trial " << trial << " edge " << e << " t " << tm;
          }
      }
    }
  }
}

TEST(QuantitativeInvisibility, PerspectiveMovesTheBreakpointsAsTheProjectionSays) {
  Soup s;
  s.AddBox({0, 0, 0}, {4, 1, 1});
  s.AddBox({1, -1, 2}, {3, 2, 3});
  ViewFrame fr = Ortho({0, 0, 1}, {0, 1, 0});
  fr.origin = {2, 0.5, 0};
  fr.distance = 50;
  const HiddenLineResult r = ComputeHiddenLines(s.Mesh(), s.Lines(), fr, 1);
  ASSERT_EQ(r.status, Status::Ok);
  // Rear top edge z = 1 passes behind the front box's top edge x = 1 (z = 3) where
  // (x - 2) * 50 / 49 = (1 - 2) * 50 / 47, i.e. x = 2 - 49/47.
  bool found = false;
  for (size_t k = 0; k < r.pieceQi.size(); ++k) {
    const int e = r.pieceEdge[k];
    if (s.edges[2 * e] == 4 && s.edges[2 * e + 1] == 5 && r.pieceQi[k] == 0 && r.pieceT[2 * k] == 0.0) {
      // screen x runs linearly from (0-2)*50/49 to (4-2)*50/49 along t
      const double x = 2 + (-2 + 4 * r.pieceT[2 * k + 1]) * 1.0;
      EXPECT_NEAR(x, 2 - 49.0 / 47.0, 1e-12);
      found = true;
    }
  }
  EXPECT_TRUE(found);
  ExpectPiecesMatchDirectCount(s, fr, r);
}

TEST(ShadowOutlines, SegmentsAgreeWithExactWithinTheSegmentLength) {
  Soup s;
  s.AddBox({0, 0, 0}, {1, 1, 1});
  // Plate: a two-sided sheet at z = 0.
  const int32_t base = static_cast<int32_t>(s.v.size() / 3);
  s.v.insert(s.v.end(), {-3, -3, 0, 3, -3, 0, 3, 3, 0, -3, 3, 0});
  const int32_t f = static_cast<int32_t>(s.two.size());
  s.t.insert(s.t.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  s.tf.insert(s.tf.end(), {f, f});
  s.fn.insert(s.fn.end(), {0, 0, 1});
  s.two.push_back(1);
  const ViewFrame eye = Ortho({-0.1, -0.15, 1}, {0, 1, 0});
  const ViewFrame light = ViewFrame::FromLight({1, 0.5, 2}, false, {0, 0, 0.5});
  const ShadowResult ex = ShadowOutlinesExact(s.Mesh(), eye, light);
  const ShadowResult sg = ShadowOutlinesSegments(s.Mesh(), eye, light, 0.005);
  ASSERT_EQ(ex.status, Status::Ok);
  double len = 0;
  for (size_t k = 0; k < ex.receiver.size(); ++k) {
    const double* m = &ex.model[6 * k];
    EXPECT_NEAR(m[2], 0.0, 1e-12);
    EXPECT_NEAR(m[5], 0.0, 1e-12);
    len += std::hypot(m[3] - m[0], m[4] - m[1]);
  }
  EXPECT_NEAR(len, 2 + 2 * std::hypot(0.5, 0.25), 1e-9);
  // Every segment-method end lies within the segment length of an exact segment.
  auto dist = [&](double x, double y) {
    double best = 1e300;
    for (size_t k = 0; k < ex.receiver.size(); ++k) {
      const double* m = &ex.model[6 * k];
      const double dx = m[3] - m[0], dy = m[4] - m[1];
      double t = ((x - m[0]) * dx + (y - m[1]) * dy) / (dx * dx + dy * dy);
      t = std::min(1.0, std::max(0.0, t));
      best = std::min(best, std::hypot(x - m[0] - t * dx, y - m[1] - t * dy));
    }
    return best;
  };
  ASSERT_GT(sg.receiver.size(), 100u);
  for (size_t k = 0; k < sg.receiver.size(); ++k) {
    EXPECT_LE(dist(sg.model[6 * k], sg.model[6 * k + 1]), 0.005);
    EXPECT_LE(dist(sg.model[6 * k + 3], sg.model[6 * k + 4]), 0.005);
  }
}

TEST(QuantitativeInvisibility, PiercingBoxesAgreeWithDirectCountWithoutRecheck) {
  // Boxes that pass through one another: lines enter and leave other boxes' faces away from any
  // contour, so the walk finds those triangles by the tolerance search and clips them (the clip
  // reused from the search). No re-check (checkEvery 0), so no sweep can repair a wrong walk.
  std::mt19937 rng(1967);
  std::uniform_real_distribution<double> u(0, 1);
  uint64_t toleranceLines = 0;
  for (int trial = 0; trial < 12; ++trial) {
    Soup s;
    for (int i = 0; i < 6; ++i) {
      const Point3 lo(2.0 * u(rng), 2.0 * u(rng), 2.0 * u(rng));
      s.AddBox(lo, lo + Point3(0.6 + 1.5 * u(rng), 0.6 + 1.5 * u(rng), 0.6 + 1.5 * u(rng)), 3 * u(rng));
    }
    ViewFrame fr = Ortho({u(rng) - 0.5, u(rng) - 0.5, 0.3 + u(rng)}, {0, 0, 1});
    fr.origin = {1.5, 1.5, 1.5};
    if (trial % 3 == 2) fr.distance = 20 + 10 * u(rng);
    const HiddenLineResult r = ComputeHiddenLines(s.Mesh(), s.Lines(), fr, 0);
    ASSERT_EQ(r.status, Status::Ok);
    EXPECT_EQ(r.stats.disagreements, 0u) << "trial " << trial;
    toleranceLines += r.stats.toleranceLines;
    ExpectPiecesMatchDirectCount(s, fr, r);
  }
  EXPECT_GT(toleranceLines, 20u);  // the tolerance search's clips were exercised
}

TEST(QuantitativeInvisibility, EdgeTableOfHidingTrianglesGivesTheSameContours) {
  // ComputeHiddenLines builds the triangle-edge table from the hiding triangles only: the contours
  // (edges, their hiding triangles and sides) and every edge's contour answer must be the full table's.
  std::mt19937 rng(1969);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 8; ++trial) {
    Soup s;
    for (int i = 0; i < 5; ++i) {
      const Point3 lo(2.0 * u(rng), 2.0 * u(rng), 2.0 * u(rng));
      s.AddBox(lo, lo + Point3(0.5 + u(rng), 0.5 + u(rng), 0.5 + u(rng)), 3 * u(rng));
    }
    ViewFrame fr = Ortho({u(rng) - 0.5, u(rng) - 0.5, 0.3 + u(rng)}, {0, 0, 1});
    if (trial % 2) fr.distance = 20 + 10 * u(rng);
    ViewMesh all, hiding;
    ASSERT_EQ(all.Build(s.Mesh(), fr), Status::Ok);
    ASSERT_EQ(hiding.Build(s.Mesh(), fr, -1, /*hidingEdgesOnly=*/true), Status::Ok);
    ASSERT_EQ(all.contours().size(), hiding.contours().size()) << "trial " << trial;
    ASSERT_GT(all.contours().size(), 0u);
    for (size_t c = 0; c < all.contours().size(); ++c) {
      const ContourEdge &x = all.contours()[c], &y = hiding.contours()[c];
      EXPECT_EQ(x.v0, y.v0);
      EXPECT_EQ(x.v1, y.v1);
      EXPECT_EQ(x.triEnd - x.triBegin, y.triEnd - y.triBegin);
      EXPECT_EQ(all.ContourWeight(x.v0, x.v1), hiding.ContourWeight(y.v0, y.v1));
    }
    const int32_t nv = static_cast<int32_t>(s.v.size() / 3);
    for (size_t k = 0; k < s.t.size(); ++k) {
      const int32_t p = s.t[k], q = s.t[k % 3 == 2 ? k - 2 : k + 1];
      ASSERT_LT(std::max(p, q), nv);
      EXPECT_EQ(all.IsContour(p, q), hiding.IsContour(p, q));
      EXPECT_EQ(all.ContourWeight(p, q), hiding.ContourWeight(p, q));
    }
    // The walks read the same: every line's pieces from either table, with no re-check.
    const HiddenLineResult r = ComputeHiddenLines(s.Mesh(), s.Lines(), fr, 0);
    ExpectPiecesMatchDirectCount(s, fr, r);
  }
}

TEST(QuantitativeInvisibility, ACallAfterOtherScenesAnswersAsAFreshThread) {
  // ComputeHiddenLines keeps one view mesh per thread between calls (its memory only): a scene walked
  // after larger and smaller ones, in other views and modes, must give what a fresh thread (its own,
  // new view mesh) gives, array for array and bit for bit.
  std::mt19937 rng(68);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Soup> scenes(4);
  for (size_t k = 0; k < scenes.size(); ++k)
    for (size_t i = 0; i < 2 + 3 * k; ++i) {
      const Point3 lo(2.0 * u(rng), 2.0 * u(rng), 2.0 * u(rng));
      scenes[k].AddBox(lo, lo + Point3(0.5 + u(rng), 0.5 + u(rng), 0.5 + u(rng)), 3 * u(rng));
    }
  std::vector<ViewFrame> views;
  for (int k = 0; k < 3; ++k) {
    ViewFrame fr = Ortho({u(rng) - 0.5, u(rng) - 0.5, 0.3 + u(rng)}, {0, 0, 1});
    fr.origin = {1.5, 1.5, 1.5};
    if (k == 2) fr.distance = 25;
    views.push_back(fr);
  }
  auto same = [](const HiddenLineResult& x, const HiddenLineResult& y) {
    return x.status == y.status && x.pieceEdge == y.pieceEdge && x.pieceT == y.pieceT && x.pieceQi == y.pieceQi &&
           x.pieceXY == y.pieceXY && x.edgeIsContour == y.edgeIsContour && x.stats.crossings == y.stats.crossings &&
           x.stats.contours == y.stats.contours && x.stats.checked == y.stats.checked &&
           x.stats.toleranceLines == y.stats.toleranceLines && x.stats.seeds == y.stats.seeds;
  };
  int compared = 0;
  for (int round = 0; round < 2; ++round)
    for (size_t k = 0; k < scenes.size(); ++k)
      for (size_t v = 0; v < views.size(); ++v) {
        const int check = static_cast<int>((k + v) % 3);  // 0 (none), 1 (all), 2
        HiddenLineResult fresh;
        std::thread([&] { fresh = ComputeHiddenLines(scenes[k].Mesh(), scenes[k].Lines(), views[v], check); }).join();
        const HiddenLineResult here = ComputeHiddenLines(scenes[k].Mesh(), scenes[k].Lines(), views[v], check);
        ASSERT_EQ(here.status, Status::Ok);
        EXPECT_FALSE(here.pieceQi.empty());
        EXPECT_TRUE(same(here, fresh)) << "round " << round << " scene " << k << " view " << v;
        ++compared;
      }
  EXPECT_EQ(compared, 24);
}
