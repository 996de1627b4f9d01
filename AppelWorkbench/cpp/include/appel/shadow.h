// Shadow outlines (Appel 1968, Fig. 7): the lines where cast shadows begin, by the paper's
// segment-by-segment method and by an exact method built on quantitative invisibility.
#pragma once
#include <cstdint>
#include <vector>

#include "appel/qi.h"

namespace appel {

struct ShadowResult {
  std::vector<double> xy;        // (M, 4) picture-plane segments seen from the eye
  std::vector<double> model;     // (M, 6) the same segments in model coordinates
  std::vector<int32_t> receiver; // (M,) face the shadow falls on
  uint64_t casters = 0, pieces = 0, dropped = 0;
  Status status = Status::Ok;
};

/// Exact: project each shadow-casting line (contour seen from the light) that the light sees (QI 0
/// from the light) onto the nearest surface behind it, split where that surface changes, keep it on
/// faces lit from the receiving side, then keep the runs the eye sees (QI 0 from the eye).
ShadowResult ShadowOutlinesExact(const MeshInput& mesh, const ViewFrame& eye, const ViewFrame& light,
                                 double depthTolerance = -1);

/// The paper's segment-by-segment method (Fig. 7, steps 1-6) with segments of `segmentLength` model units.
ShadowResult ShadowOutlinesSegments(const MeshInput& mesh, const ViewFrame& eye, const ViewFrame& light,
                                    double segmentLength, double depthTolerance = -1);

}  // namespace appel
