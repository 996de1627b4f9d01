// Quantitative invisibility (Appel 1967/68): contour lines of a view, QI along material lines split
// exactly where it changes, and the direct ray count that seeds and re-checks it.
//
// Everything is decided in "screen space": orthographic view coordinates, or for a perspective view
// the projective image of them (x d/w, y d/w, z d/w with w = d - z), which maps lines to lines and
// planes to planes and sends the eye to +infinity along z. Every yes/no decision (a triangle seen
// from its spatial side, a crossing, which of two lines is nearer, a point inside a triangle) is an
// exact Orient2d/Orient3d on those screen coordinates, so all decisions are consistent with one another.
//
// Tie rule (documented in docs/hidden-lines.md): a walked line is displaced symbolically by
// eps*(1,0) + eps^2*(0,1) in the picture plane (simulation of simplicity), so it never passes exactly
// through a contour vertex and is never collinear with a contour: such a line is decided as if moved
// a vanishing amount right (then up). Depth is the one toleranced decision: a surface hides a point
// only if it is nearer the eye by more than kDepthTolerance x the scene diagonal, so parts that touch
// (coplanar faces of an assembly, equal only to rounding) never hide each other's lines. Faces that
// carry the walked line never hide it.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "appel/depthgrid.h"
#include "appel/grid2d.h"
#include "appel/status.h"
#include "appel/vecmath.h"

namespace appel {

/// Depth tolerance relative to the scene diagonal (OpenCASCADE's Precision::Confusion on a 1 m part).
constexpr double kDepthTolerance = 1e-7;

/// Depth tolerance, relative to the largest screen depth involved, for a triangle that has a vertex at
/// an end of the walked line: it meets the line there in space (the same surface network, not a touching part), so
/// it hides the line wherever it is nearer the eye at all (beyond rounding), with no tolerance zone.
constexpr double kVertexDepthTolerance = 1e-12;

/// A viewpoint: picture frame (origin, x, y, z toward the eye) and eye distance (0 = orthographic).
struct ViewFrame {
  Point3 origin;
  Vector3 x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};
  double distance = 0;

  /// Screen-space image of a model point; false if it is not in front of a perspective eye.
  bool ToScreen(const Point3& p, Point3* s) const;
  /// Model point of a screen-space point (inverse of ToScreen).
  Point3 FromScreen(const Point3& s) const;
  /// A frame looking from a light: distant (direction toward it) or point light (position), aimed at `center`.
  static ViewFrame FromLight(const Vector3& dirOrPos, bool isPoint, const Point3& center);
};

/// Triangulated faces over shared vertices (borrowed arrays, row-major).
struct MeshInput {
  const double* vertices = nullptr;   // (nVertices, 3)
  size_t nVertices = 0;
  const int32_t* triangles = nullptr; // (nTriangles, 3)
  const int32_t* triFace = nullptr;   // (nTriangles,)
  size_t nTriangles = 0;
  const double* faceNormal = nullptr; // (nFaces, 3): orients each triangle (outer side)
  const uint8_t* faceTwoSided = nullptr;  // (nFaces,): sheets hide from both sides
  size_t nFaces = 0;
};

/// One contour line of the view: an edge of the triangulation across which the number of hiding
/// triangles changes (between a face seen from its spatial side and one not; a sheet's border).
struct ContourEdge {
  int32_t v0, v1;          // screen vertex ids
  uint32_t triBegin, triEnd;  // range in ViewMesh::contourTri_/contourSide_
};

/// A change of the count along a walked line: at parameter t, by delta.
struct QiEvent {
  double t;
  int delta;
};

/// A run of constant QI along a walked line, in the line's parameter t in [0, 1].
struct QiPiece {
  double t0, t1;
  int32_t qi;
};

struct QiStats {
  uint64_t contours = 0, hidingTriangles = 0, lines = 0, crossings = 0, pieces = 0;
  uint64_t checked = 0, disagreements = 0, reseeded = 0;
  uint64_t swept = 0;     // lines decided by the sweep (after a re-check disagreed)
  uint64_t toleranceLines = 0;  // lines a surface comes within the depth tolerance of (clipped exactly)
  uint64_t networks = 0;  // connected networks of walked lines (one seed count each)
  uint64_t seeds = 0;     // direct ray counts that seeded a walk (a network, or a vertex re-seeded)
};

/// The scene as seen from one viewpoint: screen vertices, hiding triangles, contour lines and the
/// grids over them.
class ViewMesh {
 public:
  /// depthTolerance < 0: kDepthTolerance x the scene diagonal; else that many screen units.
  /// hidingEdgesOnly: the triangle-edge table holds the hiding triangles only, all that contours, the
  /// walks and the counts read of it (an edge no hiding triangle has is then no edge: IsContour and
  /// ContourWeight answer as before, EdgeFaces lists the hiding triangles' faces only).
  Status Build(const MeshInput& mesh, const ViewFrame& frame, double depthTolerance = -1, bool hidingEdgesOnly = false);

  /// QI along the segment a-b (screen points). `exclude` lists faces that carry the segment (they never
  /// hide it); contours sharing vertex va or vb (ids, -1 = none) meet the line only at its ends and are
  /// left to the seed count. The seed is a direct ray count on the longest piece.
  std::vector<QiPiece> Walk(const Point3& a, const Point3& b, const int32_t* exclude, int nExclude,
                            int32_t va, int32_t vb, QiStats* stats);

  /// Appel's walk along the scene edge va -> vb. The hiding triangles at either end vertex (the
  /// "near" ones: their depth equals the line's there) are clipped exactly against the line, as the
  /// sweep does; every other hiding triangle changes the count only where the line crosses an edge of
  /// it whose hiding triangles do not cancel (a contour, or an edge shared with a near triangle).
  /// Pieces carry QI relative to the count at the displaced start vertex a' (CountHiding(a)):
  /// QI = CountHiding(a) + qi; *endRel is CountHiding(b) - CountHiding(a) by propagation.
  /// A hiding triangle that comes within the depth tolerance of the line inside its projection
  /// (touching or piercing parts), which contours cannot see, joins the near triangles (clipped
  /// exactly). Returns true (the pieces are complete).
  bool WalkLine(int32_t va, int32_t vb, const int32_t* exclude, int nExclude, std::vector<QiPiece>* pieces,
                int* endRel, QiStats* stats);

  /// QI along a-b by a sweep over every hiding triangle its projection meets (no propagation): each
  /// triangle hides the parameter interval where the line is inside its projection and behind it, so
  /// lines that pierce or touch surfaces (assemblies) come out right. The fallback when a check fails.
  std::vector<QiPiece> Sweep(const Point3& a, const Point3& b, const int32_t* exclude, int nExclude);
  /// Sweep into *out (buffers reused across calls).
  void Sweep(const Point3& a, const Point3& b, const int32_t* exclude, int nExclude, std::vector<QiPiece>* out);

  /// Parameter interval [lo, hi] of p(t) = a + t (b - a) inside the projection of triangle t (the tie rule).
  bool ClipToTriangle(int32_t t, const Point3& a, const Point3& b, double* lo, double* hi) const;
  /// ClipToTriangle, with the triangle's screen depth at both ends of the interval.
  /// keepSliver: also report an interval shorter than t resolves (lo = hi), for a sliver's depths.
  bool ClipWithDepth(int32_t t, const Point3& a, const Point3& b, double* lo, double* hi, double* zlo,
                     double* zhi, bool keepSliver = false) const;

  /// Direct ray count at a screen point: hiding triangles strictly in front whose projection contains
  /// the (symbolically displaced) point, faces in `exclude` left out (Appel's seeding count).
  int CountHiding(const Point3& p, const int32_t* exclude, int nExclude);

  /// Direct ray count at the point a + t (b - a) of the line a-b, deciding a triangle edge collinear
  /// with the line by the line's symbolic displacement (not by the rounded point), so a line lying
  /// exactly under a contour is counted the same way as the walk propagates it.
  int CountHidingOnLine(const Point3& a, const Point3& b, double t, const int32_t* exclude, int nExclude);

  /// Nearest triangle strictly behind p along the view ray (any orientation), faces in `exclude` left
  /// out; -1 if none. Used for "the next surface behind" from a light (Appel Fig. 7).
  int32_t NextBehind(const Point3& p, const int32_t* exclude, int nExclude);

  /// NextBehind at the point a + t (b - a) of the contour a-b, displaced off the contour to the side
  /// away from the screen point `inner` (its casting surface's side): a triangle with an edge on the
  /// contour's line (a face seen edge-on, a ray grazing an edge) receives the shadow only if it lies on
  /// that outer side, where the light passes the caster. Other edges as InsideOnLine (the tie rule).
  int32_t NextBehindBeside(const Point3& a, const Point3& b, double t, const Point3& inner, const int32_t* exclude,
                           int nExclude);
  /// A screen vertex of a hiding triangle at contour c on the side its weight counts (the hiding side).
  const Point3& ContourInner(const ContourEdge& c) const;

  /// Triangles seen at all (either side) whose projected bounding box meets `box`.
  void TrianglesNear(const Box2& box, std::vector<int32_t>* out);

  /// Screen depth at (x, y) of the plane of triangle t.
  double PlaneDepth(int32_t t, double x, double y) const;

  const ViewFrame& frame() const { return frame_; }
  double depthTolerance() const { return depthTol_; }
  double sceneSize() const { return sceneSize_; }
  const std::vector<Point3>& screen() const { return sv_; }
  const std::vector<ContourEdge>& contours() const { return contours_; }
  int32_t TriFace(int32_t t) const { return triFace_[t]; }
  /// +1 hiding (seen from its spatial side, or any side of a sheet), 0 not.
  int8_t TriHiding(int32_t t) const { return hiding_[t]; }
  /// Orientation of the projected triangle (+1 counter-clockwise after orienting by the face normal).
  int8_t TriFacing(int32_t t) const { return facing_[t]; }
  const std::array<int32_t, 3>& Tri(int32_t t) const { return tri_[t]; }
  /// Sum over the hiding triangles at screen edge (u, v) of the side they lie on (0: not a contour).
  int ContourWeight(int32_t u, int32_t v) const;
  /// Faces of the triangles at edge (u, v).
  void EdgeFaces(int32_t u, int32_t v, std::vector<int32_t>* faces) const;
  bool IsContour(int32_t u, int32_t v) const {  // ContourWeight != 0, as Build found it
    const int64_t e = EdgeKeyIndex(u, v);
    return e >= 0 && edgeContour_[e];
  }

 private:
  bool Excluded(int32_t face, const int32_t* ex, int n) const {
    for (int i = 0; i < n; ++i) if (ex[i] == face) return true;
    return false;
  }
  bool InsideDisplaced(int32_t t, double px, double py) const;
  /// The nearest triangle strictly behind p in p's grid cells, faces in `exclude` left out, among those
  /// inside(t) accepts (NextBehind, NextBehindBeside); -1 if none.
  template <typename Inside>
  int32_t NearestBehind(const Point3& p, const int32_t* exclude, int nExclude, Inside&& inside);
  /// The point a + t (b - a) of the displaced line a-b inside the projection of triangle tr (the tie rule).
  bool InsideOnLine(int32_t tr, const Point3& a, const Point3& b, double t) const;
  int64_t EdgeKeyIndex(int32_t u, int32_t v) const;
  void MarkNear(int32_t va, int32_t vb, const int32_t* exclude, int nExclude);
  /// A ray count's candidates at p into countCand_ (the depth grid's, those whose box holds p); how many.
  size_t CountCandidates(const Point3& p);
  /// Triangle t has a vertex at p's picture position and the line from p toward q leaves there
  /// strictly outside its angle: the line's clip against it is empty (convexity).
  bool LeavesOutside(int32_t t, const Point3& p, const Point3& q) const;
  bool IsNear(int32_t t) const { return nearMark_[t] == nearEpoch_; }
  /// The depth tolerance for triangle t against the line a-b; if a vertex of t is at a or b, rounding only
  /// (kVertexDepthTolerance x the largest |screen depth| of the triangle and the line: rounding there).
  double TolFor(int32_t t, const Point3& a, const Point3& b) const {
    bool atEnd = false;
    double zmax = std::max(std::fabs(a.z), std::fabs(b.z));
    for (int k = 0; k < 3; ++k) {
      const Point3& v = sv_[tri_[t][k]];
      atEnd = atEnd || (v.x == a.x && v.y == a.y && v.z == a.z) || (v.x == b.x && v.y == b.y && v.z == b.z);
      zmax = std::max(zmax, std::fabs(v.z));
    }
    return atEnd ? std::min(depthTol_, kVertexDepthTolerance * zmax) : depthTol_;
  }
  /// Adds to the near set every hiding triangle (not near, not carrying the line) whose depth crosses
  /// the line's + the tolerance inside its projection; returns how many.
  int ToleranceEvents(const Point3& a, const Point3& b, const int32_t* exclude, int nExclude);
  /// Conservative float filter before the exact clips (no decision rests on it alone): over the part
  /// [s0, s1] of the line a-b inside triangle t's bounding box, the sign of g = n.p - w (the plane of
  /// the counter-clockwise screen triangle, n.z >= 0) at the line lifted `lift` toward the eye, where
  /// it exceeds its error bound at both ends. kPlaneFar: the plane is farther than the lifted line
  /// there; kPlaneNear: nearer; kPlaneMiss: the line misses the box; kPlaneUnknown: undecided.
  enum PlaneSideResult { kPlaneUnknown = 0, kPlaneFar, kPlaneNear, kPlaneMiss };
  PlaneSideResult PlaneSide(int32_t t, const Point3& a, const Point3& b, double lift) const;
  /// PlaneSide with the reciprocals of the line's x and y extents given (0 where the extent is 0).
  PlaneSideResult PlaneSide(int32_t t, const Point3& a, const Point3& b, double lift, double invDx, double invDy) const;
  /// Depth interval of triangle t hiding the line a-b: [lo, hi] within the clip, where it is nearer
  /// the eye than the line by more than the depth tolerance; false if empty.
  /// filter: try PlaneSide first (useless for a triangle meeting the line's end).
  bool HidingInterval(int32_t t, const Point3& a, const Point3& b, double* lo, double* hi, bool filter = true) const;
  /// The rest of HidingInterval once the clip [l, h] (l < h) with the triangle's depths z0, z1 at its ends is known.
  bool HidingPart(int32_t t, const Point3& a, const Point3& b, double l, double h, double z0, double z1, double* lo,
                  double* hi) const;

  ViewFrame frame_;
  std::vector<Point3> sv_;
  std::vector<std::array<int32_t, 3>> tri_;  // counter-clockwise in screen xy for facing != 0
  std::vector<int32_t> triFace_;
  std::vector<int8_t> hiding_, facing_;
  std::vector<Box2> triBox_;
  std::vector<std::array<double, 5>> plane_;  // n.x, n.y, n.z, w, |n|_1 per triangle (PlaneSide)
  double coordMax_ = 0;                       // largest |screen coordinate| of a used vertex
  std::vector<int32_t> hidingIds_, allIds_;
  /// What the tolerance search reads of a hiding triangle, by its index in hidingIds_ (one record, not
  /// four scattered arrays): box, plane (as plane_), triangle and face.
  struct HidingRecord {
    Box2 box;
    double pl[5];
    int32_t t, face;
  };
  std::vector<HidingRecord> hiding_rec_;
  std::vector<Box2> contourBox_;  // picture-plane box of each contour line
  Grid2D allGrid_, contourGrid_;
  bool allGridBuilt_ = false;
  void EnsureAllGrid();
  DepthGrid hidingGrid_;
  std::vector<ContourEdge> contours_;
  std::vector<int32_t> contourTri_;
  std::vector<int8_t> contourSide_;
  // Triangle-edge table: sorted keys (min,max vertex) with the triangles on them.
  std::vector<uint64_t> edgeKey_;
  std::vector<uint32_t> vertEdgeStart_;  // edges whose smaller vertex is v: [vertEdgeStart_[v], vertEdgeStart_[v + 1])
  std::vector<uint32_t> edgeTriStart_;
  std::vector<int32_t> edgeTri_;
  std::vector<uint8_t> edgeContour_, faceFolded_;
  std::vector<std::array<int32_t, 3>> triEdge_;  // edge index of tri_[t][j] -> tri_[t][j+1]
  // Hiding triangles at each vertex, and vertices grouped by equal screen position (duplicates).
  std::vector<uint32_t> vertTriStart_, groupStart_, faceTriStart_;
  std::vector<int32_t> faceTri_;
  std::vector<int32_t> vertTri_, posGroup_, groupVerts_;
  std::vector<uint32_t> nearMark_;
  uint32_t nearEpoch_ = 0;
  std::vector<int32_t> near_;
  std::vector<int64_t> nearEdges_;
  /// The clip of each triangle the tolerance search added to near_ (in that order, after the ones at
  /// the line's ends): ClipWithDepth's interval and depths, reused by the walk's near-triangle pass.
  struct TolClip {
    double lo, hi, z0, z1;
  };
  std::vector<TolClip> tolClip_;
  std::vector<QiEvent> walkEvents_, sweepEvents_;  // reused by WalkLine and Sweep
  /// A walk's candidates from the depth grid (indices into hidingIds_) and from the contour grid, one
  /// slot per item (each grid reports an item once a query).
  std::vector<uint32_t> tolCand_, contourCand_;
  std::vector<uint32_t> countCand_;  // a ray count's candidates (the depth grid's most crowded cell)
  double depthTol_ = 0, sceneSize_ = 0;
};

/// Material lines to walk: scene edges (vertex pairs), the faces each lies on, and a mode per edge
/// (1 = always drawn, 2 = drawn only where it is a contour: smooth edges, seams, tangent edges).
struct LineInput {
  const int32_t* edges = nullptr;         // (nEdges, 2)
  size_t nEdges = 0;
  const int64_t* edgeFaceStart = nullptr; // (nEdges + 1,)
  const int32_t* edgeFaces = nullptr;
  const uint8_t* mode = nullptr;          // (nEdges,)
};

struct HiddenLineResult {
  std::vector<int32_t> pieceEdge;
  std::vector<double> pieceT;   // (pieces, 2)
  std::vector<int32_t> pieceQi;
  std::vector<double> pieceXY;  // (pieces, 4) picture-plane endpoints
  std::vector<uint8_t> edgeIsContour;
  QiStats stats;
  Status status = Status::Ok;
};

/// Hidden lines of one view (Appel 1967): every drawn material line split into runs of constant QI.
/// `checkEvery`: re-check every k-th piece (1 = all, 0 = none) by a direct ray count; a disagreement
/// is counted and the line re-seeded piece by piece.
HiddenLineResult ComputeHiddenLines(const MeshInput& mesh, const LineInput& lines, const ViewFrame& frame,
                                    int checkEvery, double depthTolerance = -1);

}  // namespace appel
