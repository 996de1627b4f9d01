// libFuzzer target: cutting planes (CutSections) over arbitrary polygon scenes in the view frame, both
// projections, up to two lights. Bad indices or non-finite vertices must give a status; the intervals
// of a row must be finite, ordered and never overlap (no doubled interval), and name a real face.
#include <cmath>
#include <cstdint>
#include <vector>

#include "appel/section.h"
#include "fuzz_input.h"

namespace {
void Check(bool ok) {
  if (!ok) __builtin_trap();
}

// Newell's normal of each face's loop, as engine.Scene computes it (zero for a degenerate face).
std::vector<double> Normals(const appel_fuzz::PolygonArrays& m) {
  std::vector<double> n(3 * m.nf, 0.0);
  for (size_t f = 0; f < m.nf; ++f) {
    const int64_t s0 = m.loopStart[m.faceLoopStart[f]], s1 = m.loopStart[m.faceLoopStart[f] + 1];
    double nx = 0, ny = 0, nz = 0;
    for (int64_t k = s0; k < s1; ++k) {
      const int32_t a = m.loopVerts[k], b = m.loopVerts[k + 1 < s1 ? k + 1 : s0];
      if (a < 0 || b < 0) continue;
      const double* p = &m.vertices[3 * a];
      const double* q = &m.vertices[3 * b];
      nx += (p[1] - q[1]) * (p[2] + q[2]);
      ny += (p[2] - q[2]) * (p[0] + q[0]);
      nz += (p[0] - q[0]) * (p[1] + q[1]);
    }
    const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
    if (len > 0 && std::isfinite(len)) { n[3 * f] = nx / len; n[3 * f + 1] = ny / len; n[3 * f + 2] = nz / len; }
  }
  return n;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  appel_fuzz::ByteReader r(data, size);
  appel_fuzz::PolygonArrays m = appel_fuzz::ReadPolygons(r);
  m.faceNormal = Normals(m);
  appel::SectionScene sc;
  sc.vertices = m.vertices.data();
  sc.nVertices = m.nv;
  sc.loopVerts = m.loopVerts.data();
  sc.loopStart = m.loopStart.data();
  sc.faceLoopStart = m.faceLoopStart.data();
  sc.nFaces = m.nf;
  sc.faceNormal = m.faceNormal.data();
  std::vector<appel::SectionLight> lights(r.U8() % 3);
  for (auto& L : lights) {
    L.isPoint = r.U8() & 1;
    L.position = {r.F64(), r.F64(), r.F64()};
    L.direction = {r.F64(), r.F64(), r.F64()};
    if (!L.isPoint && L.direction.x == 0 && L.direction.y == 0 && L.direction.z == 0) L.direction = {0, 0, 1};
    L.castShadows = (r.U8() % 4) != 0;
  }
  std::vector<uint8_t> facing(m.nf * lights.size());
  for (auto& b : facing) b = r.U8() & 1;
  appel::SectionSettings st;
  st.perspective = r.U8() & 1;
  st.distance = st.perspective ? 1.0 + r.U8() : 0.0;
  st.spacing = 0.05 + (r.U8() % 20) * 0.05;
  st.rowFirst = -16;
  st.rowLast = 16;
  st.sceneRadius = 4;
  std::vector<appel::RowInterval> out;
  const appel::Status s = appel::CutSections(sc, lights, facing.data(), st, &out);
  if (s != appel::Status::Ok) return 0;
  for (size_t i = 0; i < out.size(); ++i) {
    const appel::RowInterval& iv = out[i];
    Check(std::isfinite(iv.u0) && std::isfinite(iv.u1) && iv.u0 <= iv.u1);
    Check(iv.face >= 0 && static_cast<size_t>(iv.face) < m.nf);
    Check(iv.row >= st.rowFirst && iv.row <= st.rowLast);
    Check(lights.size() == 32 || (iv.litMask >> lights.size()) == 0);
    if (i > 0 && out[i - 1].row == iv.row) Check(out[i - 1].u1 <= iv.u0);  // sorted, no overlap
    if (i > 0) Check(out[i - 1].row <= iv.row);
  }
  return 0;
}
