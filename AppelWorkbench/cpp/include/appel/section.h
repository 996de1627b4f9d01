// The method of cutting planes (Appel 1968, Fig. 9): exact visible and lit intervals along each row.
//
// One cutting plane per row of symbols passes through the eye (orthographic view: contains the view
// direction) and meets the picture plane in the row line ICP. Cutting every face gives the material
// lines ICJ; along the row, their visible parts are a one-dimensional hidden-surface problem solved
// exactly by a sweep. Along each visible ICJ on a face turned toward a light, the plane through the
// light and the ICJ is cut again with the scene: the parts of the ICJ that no surface hides from the
// light are lit. All geometry is in the camera's view frame (x, y in the picture plane, z toward the
// eye; a perspective eye at (0, 0, distance)).
//
// Tie rule (one rule, used for every side-of-plane decision, decided exactly): a vertex exactly on a
// cutting plane counts as lying on its positive side (for a row plane: above the row). So a plane
// through a vertex, along an edge or containing a face edge-on splits the faces as a plane moved an
// infinitesimal step below would: the intervals of neighbouring faces meet at the same computed point,
// with no gap and no overlap, and an edge-on face gives no interval. Crossing points are computed from
// each edge in one canonical direction (lower vertex index first), so faces sharing an edge get
// bit-identical interval ends. Sites take the half-open rule [u0, u1).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "appel/status.h"
#include "appel/vecmath.h"

namespace appel {

/// Faces as polygons with holes over one vertex array, all in the view frame (borrowed pointers).
struct SectionScene {
  const double* vertices = nullptr;        // (nVertices, 3) view frame
  size_t nVertices = 0;
  const int32_t* loopVerts = nullptr;      // ragged loops, as engine.Scene
  const int64_t* loopStart = nullptr;      // (nLoops + 1)
  const int64_t* faceLoopStart = nullptr;  // (nFaces + 1)
  size_t nFaces = 0;
  const double* faceNormal = nullptr;      // (nFaces, 3) unit normals in the view frame (0 = degenerate face)
};

/// A light in the view frame: a point light at `position`, or a distant light toward `direction`.
struct SectionLight {
  bool isPoint = false;
  Vector3 position;
  Vector3 direction;
  bool castShadows = true;  // false: lit wherever the face is turned toward it (no occlusion test)
};

struct SectionSettings {
  bool perspective = false;
  double distance = 0;            // eye distance from the picture plane (perspective)
  double spacing = 1;             // row spacing in the picture plane; row k lies at v = k * spacing
  int64_t rowFirst = 0, rowLast = -1;
  double sceneRadius = 1;         // a length of the scene's size (scales distant-light planes)
  int threads = 1;
};

/// One exact interval of a row: picture x from u0 to u1 shows `face`; bit i of litMask: lit by light i.
struct RowInterval {
  int64_t row;
  double u0, u1;
  int32_t face;
  uint32_t litMask;
};

struct SectionStats {
  uint64_t edgeTests = 0;       // edge-versus-plane tests (the rows' buckets)
  uint64_t icj = 0;             // material-line segments ICJ cut from faces
  uint64_t visiblePieces = 0;   // visible parts of ICJ after the sweep
  uint64_t shadowQueries = 0;   // light planes cut through the scene
  uint64_t shadowCandidates = 0;// faces cut by those planes (after the light-space grid and box tests)
  uint64_t gridFaces = 0;       // faces the light-space grid offered (before the box tests)
  uint64_t gridCells = 0;       // grid cells visited
  double setupSeconds = 0;      // edges, row buckets, face boxes, light grids
  double rowsSeconds = 0;       // the rows (wall clock)
};

/// facing: (nFaces * nLights) bytes, 1 where the side of face f the eye sees is turned toward light i
/// (decided by the caller from the shared shading semantics). Returns the intervals of every row from
/// rowFirst to rowLast, sorted by row and u; adjacent intervals with the same face and lit mask merged.
Status CutSections(const SectionScene& scene, const std::vector<SectionLight>& lights, const uint8_t* facing,
                   const SectionSettings& settings, std::vector<RowInterval>* out, SectionStats* stats = nullptr);

/// For the symbol sites of each row (x positions xsEven / xsOdd for even and odd row indices, as the
/// staggered roster places them), the index of the interval holding each site ([u0, u1)), or -1.
/// intervals must be sorted as CutSections returns them; rows lists the row indices in order.
std::vector<int32_t> SiteIntervals(const std::vector<RowInterval>& intervals, const std::vector<int64_t>& rows,
                                   const std::vector<double>& xsEven, const std::vector<double>& xsOdd);

/// The roster's sites along the rows, filled from the intervals: xy (S,2), face (-1 none), lit (S,L)
/// bytes, h (S) from the interval's hValue (0 where no face), clip (S,2) the interval's ends.
struct SiteArrays {
  std::vector<double> xy, h, clip;
  std::vector<int32_t> face;
  std::vector<uint8_t> lit;
};
void FillSites(const std::vector<RowInterval>& intervals, const std::vector<double>& hValue, int nLights,
               const std::vector<int64_t>& rows, const std::vector<double>& xsEven, const std::vector<double>& xsOdd,
               double spacing, SiteArrays* out);

}  // namespace appel
