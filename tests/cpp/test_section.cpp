// Cutting planes (Appel Fig. 9): planes through vertices, along edges and containing faces edge-on give
// intervals with no gap and no overlap; shadows along a row match hand-computed answers.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "appel/section.h"

namespace {

using appel::RowInterval;

/// A little scene of polygons (one loop each) in the view frame.
struct Polys {
  std::vector<double> v;
  std::vector<int32_t> loopVerts;
  std::vector<int64_t> loopStart{0}, faceLoopStart{0};
  std::vector<double> normal;

  int32_t Vertex(double x, double y, double z) {
    v.insert(v.end(), {x, y, z});
    return static_cast<int32_t>(v.size() / 3 - 1);
  }
  void Face(std::vector<int32_t> loop, double nx, double ny, double nz) {
    loopVerts.insert(loopVerts.end(), loop.begin(), loop.end());
    loopStart.push_back(static_cast<int64_t>(loopVerts.size()));
    faceLoopStart.push_back(static_cast<int64_t>(loopStart.size() - 1));
    normal.insert(normal.end(), {nx, ny, nz});
  }
  appel::SectionScene Scene() const {
    appel::SectionScene s;
    s.vertices = v.data();
    s.nVertices = v.size() / 3;
    s.loopVerts = loopVerts.data();
    s.loopStart = loopStart.data();
    s.faceLoopStart = faceLoopStart.data();
    s.nFaces = faceLoopStart.size() - 1;
    s.faceNormal = normal.data();
    return s;
  }
};

std::vector<RowInterval> Cut(const Polys& p, int64_t row, double spacing, bool persp = false, double d = 0,
                             std::vector<appel::SectionLight> lights = {}, std::vector<uint8_t> facing = {}) {
  appel::SectionSettings st;
  st.perspective = persp;
  st.distance = d;
  st.spacing = spacing;
  st.rowFirst = st.rowLast = row;
  if (facing.empty()) facing.assign((p.faceLoopStart.size() - 1) * lights.size(), 1);
  std::vector<RowInterval> out;
  EXPECT_EQ(appel::CutSections(p.Scene(), lights, facing.data(), st, &out), appel::Status::Ok);
  return out;
}

/// Consecutive intervals touch exactly (bit-identical ends): no gap, no overlap; returns the covered length.
double ExpectContiguous(const std::vector<RowInterval>& iv) {
  double len = 0;
  for (size_t i = 0; i < iv.size(); ++i) {
    EXPECT_LT(iv[i].u0, iv[i].u1);
    if (i) {
      EXPECT_EQ(iv[i - 1].u1, iv[i].u0) << "gap or overlap at interval " << i;
    }
    len += iv[i].u1 - iv[i].u0;
  }
  return len;
}

/// A 2x2 grid of unit squares in the plane z = 0 facing the eye, x and y in [0, 2].
Polys Grid2x2() {
  Polys p;
  int32_t id[3][3];
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) id[j][i] = p.Vertex(i, j, 0);
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) p.Face({id[j][i], id[j][i + 1], id[j + 1][i + 1], id[j + 1][i]}, 0, 0, 1);
  return p;
}

TEST(CuttingPlanes, RowAlongSharedEdgeGivesNoGapNoOverlap) {
  Polys p = Grid2x2();
  for (bool persp : {false, true}) {
    // Row y = 1 runs exactly along the edges shared by the lower and the upper squares.
    auto iv = Cut(p, 1, 1.0, persp, 10.0);
    ASSERT_EQ(iv.size(), 2u);
    EXPECT_DOUBLE_EQ(ExpectContiguous(iv), 2.0);  // z = 0 is the picture plane: u = x in both views
    // The tie rule (on the plane counts as above) gives the row to the squares below it.
    EXPECT_EQ(iv[0].face, 0);
    EXPECT_EQ(iv[1].face, 1);
    EXPECT_EQ(iv[0].u1, 1.0);
  }
}

TEST(CuttingPlanes, RowAlongOuterEdgeSeesNothingAndTopEdgeSeesAll) {
  Polys p = Grid2x2();
  EXPECT_TRUE(Cut(p, 0, 1.0).empty());   // y = 0: every vertex on or above: the plane misses the faces
  EXPECT_EQ(Cut(p, 2, 1.0).size(), 2u);  // y = 2: the top edge belongs to the upper squares
}

TEST(CuttingPlanes, RowThroughVertexGivesNoGapNoOverlap) {
  // A fan of six triangles around the origin; the row y = 0 passes through the centre and two rim vertices.
  for (bool persp : {false, true}) {
    Polys p;
    int32_t c = p.Vertex(0, 0, -1);
    std::vector<int32_t> rim;
    for (int k = 0; k < 6; ++k) rim.push_back(p.Vertex(std::cos(k * M_PI / 3), k % 3 == 0 ? 0.0 : std::sin(k * M_PI / 3), -1));
    for (int k = 0; k < 6; ++k) p.Face({c, rim[k], rim[(k + 1) % 6]}, 0, 0, 1);
    auto iv = Cut(p, 0, 0.5, persp, 4.0);
    ASSERT_FALSE(iv.empty());
    double len = ExpectContiguous(iv);
    double expect = persp ? 2.0 * 4.0 / 5.0 : 2.0;  // z = -1: w = d + 1, u = d x / w
    EXPECT_NEAR(len, expect, 1e-15);
    EXPECT_NEAR(iv.front().u0, -expect / 2, 1e-15);
    for (const auto& i : iv) EXPECT_TRUE(i.face == 3 || i.face == 4 || i.face == 5) << i.face;  // below the row
  }
}

TEST(CuttingPlanes, FaceEdgeOnInThePlaneGivesNoInterval) {
  // A floor (z = -2) and a wall in the plane y = 0 that contains the eye (0, 0, 10): edge-on, in row 0's plane.
  Polys p;
  int32_t f0 = p.Vertex(-1, -1, -2), f1 = p.Vertex(1, -1, -2), f2 = p.Vertex(1, 1, -2), f3 = p.Vertex(-1, 1, -2);
  p.Face({f0, f1, f2, f3}, 0, 0, 1);
  int32_t w0 = p.Vertex(-0.5, 0, -2), w1 = p.Vertex(0.5, 0, -2), w2 = p.Vertex(0.5, 0, 0), w3 = p.Vertex(-0.5, 0, 0);
  p.Face({w0, w1, w2, w3}, 0, 1, 0);
  for (bool persp : {false, true}) {
    auto iv = Cut(p, 0, 0.25, persp, 10.0);
    ASSERT_EQ(iv.size(), 1u);
    EXPECT_EQ(iv[0].face, 0);
    EXPECT_NEAR(iv[0].u1 - iv[0].u0, persp ? 2.0 * 10.0 / 12.0 : 2.0, 1e-14);
  }
}

/// Floor z = 0 over [-2, 2]^2 and a square occluder at z = 1 over [-0.5, 0.5]^2, both facing the eye (+z).
Polys FloorAndSquare() {
  Polys p;
  p.Face({p.Vertex(-2, -2, 0), p.Vertex(2, -2, 0), p.Vertex(2, 2, 0), p.Vertex(-2, 2, 0)}, 0, 0, 1);
  p.Face({p.Vertex(-0.5, -0.5, 1), p.Vertex(0.5, -0.5, 1), p.Vertex(0.5, 0.5, 1), p.Vertex(-0.5, 0.5, 1)}, 0, 0, 1);
  return p;
}

TEST(CuttingPlanes, DistantLightShadowOnRowIsExact) {
  Polys p = FloorAndSquare();
  appel::SectionLight L;
  L.direction = appel::Normalize({0.3, 0, 1});
  auto iv = Cut(p, 1, 0.25, false, 0, {L});
  // Shadow of the square on the floor: x in [-0.8, 0.2]; the square hides the floor over [-0.5, 0.5].
  ASSERT_EQ(iv.size(), 4u);
  EXPECT_DOUBLE_EQ(ExpectContiguous(iv), 4.0);
  EXPECT_EQ(iv[0].face, 0); EXPECT_EQ(iv[0].litMask, 1u); EXPECT_NEAR(iv[0].u1, -0.8, 1e-14);
  EXPECT_EQ(iv[1].face, 0); EXPECT_EQ(iv[1].litMask, 0u); EXPECT_NEAR(iv[1].u1, -0.5, 1e-14);
  EXPECT_EQ(iv[2].face, 1); EXPECT_EQ(iv[2].litMask, 1u); EXPECT_NEAR(iv[2].u1, 0.5, 1e-14);
  EXPECT_EQ(iv[3].face, 0); EXPECT_EQ(iv[3].litMask, 1u);
}

TEST(CuttingPlanes, PointLightShadowOnRowIsExact) {
  Polys p = FloorAndSquare();
  appel::SectionLight L;
  L.isPoint = true;
  L.position = {0, 0, 3};
  auto iv = Cut(p, 0, 0.25, false, 0, {L});
  // Shadow half-width 0.5 * 3 / 2 = 0.75: floor dark over [-0.75, -0.5) and [0.5, 0.75).
  ASSERT_EQ(iv.size(), 5u);
  EXPECT_NEAR(iv[0].u1, -0.75, 1e-14); EXPECT_EQ(iv[0].litMask, 1u);
  EXPECT_EQ(iv[1].litMask, 0u); EXPECT_EQ(iv[1].face, 0);
  EXPECT_EQ(iv[2].face, 1); EXPECT_EQ(iv[2].litMask, 1u);
  EXPECT_EQ(iv[3].litMask, 0u); EXPECT_NEAR(iv[3].u1, 0.75, 1e-14);
  EXPECT_EQ(iv[4].litMask, 1u);
}

TEST(CuttingPlanes, FacesTurnedFromTheLightAreDarkWithoutAnyLightPlane) {
  Polys p = FloorAndSquare();
  appel::SectionLight L;
  L.direction = {0, 0, 1};
  appel::SectionSettings st;
  st.spacing = 0.25;
  st.rowFirst = st.rowLast = 0;
  std::vector<uint8_t> facing = {0, 0};
  std::vector<RowInterval> out;
  appel::SectionStats stats;
  ASSERT_EQ(appel::CutSections(p.Scene(), {L}, facing.data(), st, &out, &stats), appel::Status::Ok);
  EXPECT_EQ(stats.shadowQueries, 0u);
  for (const auto& i : out) EXPECT_EQ(i.litMask, 0u);
}

TEST(CuttingPlanes, InterpenetratingFacesSplitAtTheirCrossing) {
  // Two squares crossing each other at x = 0 (one tilted): the nearer one changes there.
  Polys p;
  p.Face({p.Vertex(-1, -1, 0), p.Vertex(1, -1, 0), p.Vertex(1, 1, 0), p.Vertex(-1, 1, 0)}, 0, 0, 1);
  double s = 1 / std::sqrt(2.0);
  p.Face({p.Vertex(-1, -1, -1), p.Vertex(1, -1, 1), p.Vertex(1, 1, 1), p.Vertex(-1, 1, -1)}, -s, 0, s);
  auto iv = Cut(p, 0, 0.5);
  ASSERT_EQ(iv.size(), 2u);
  EXPECT_EQ(iv[0].face, 0);
  EXPECT_EQ(iv[1].face, 1);
  EXPECT_NEAR(iv[0].u1, 0.0, 1e-15);
}

TEST(CuttingPlanes, SitesTakeTheHalfOpenRule) {
  std::vector<RowInterval> iv = {{0, 0.0, 1.0, 7, 1}, {0, 1.0, 2.0, 8, 0}, {1, 0.5, 1.5, 9, 1}};
  auto idx = appel::SiteIntervals(iv, {0, 1}, {0.0, 1.0, 2.0}, {0.5, 1.5});
  ASSERT_EQ(idx.size(), 5u);
  EXPECT_EQ(idx[0], 0);
  EXPECT_EQ(idx[1], 1);   // x = 1 starts the second interval
  EXPECT_EQ(idx[2], -1);  // x = 2 is past the last one
  EXPECT_EQ(idx[3], 2);
  EXPECT_EQ(idx[4], -1);
}

}  // namespace
