// libFuzzer target: the ray engine's scene loader (RayScene::Build over the arrays the binding gets)
// and its first-hit, any-hit and counting queries. Bad arrays must give a status, never a crash; a
// first hit must be a real face in front of the origin, and what it finds an any-hit query finds too.
#include <cmath>
#include <cstdint>

#include "appel/raycast.h"
#include "fuzz_input.h"

namespace {
void Check(bool ok) {
  if (!ok) __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  appel_fuzz::ByteReader r(data, size);
  appel_fuzz::TriangleArrays m = appel_fuzz::ReadTriangles(r);
  appel::RayScene scene;
  const appel::Status s = scene.Build(m.vertices.data(), m.nv, m.triangles.data(), m.triFace.data(), m.nt);
  if (s != appel::Status::Ok) return 0;
  for (int k = 0; k < 6 && !r.Done(); ++k) {
    const appel::Point3 o(r.F64(), r.F64(), r.F64());
    const appel::Vector3 d(r.F64(), r.F64(), r.F64());
    if (!(std::isfinite(o.x) && std::isfinite(o.y) && std::isfinite(o.z) && std::isfinite(d.x) &&
          std::isfinite(d.y) && std::isfinite(d.z)) ||
        (d.x == 0 && d.y == 0 && d.z == 0))
      continue;  // the engine's facade only ever builds finite, non-zero rays
    appel::RayHit hit;
    const double tMax = (r.U8() & 1) ? INFINITY : 1.0 + r.U8();
    if (scene.Intersect(o, d, tMax, &hit)) {
      Check(hit.face >= 0 && hit.face < scene.FaceCount());
      Check(hit.t > 0 && hit.t < tMax && std::isfinite(hit.t));
      Check(scene.Occluded(o, d, tMax, -1, -1));
      Check(scene.CountHits(o, d, tMax) >= 1);
    }
    const int32_t exclude[2] = {static_cast<int32_t>(r.U8() % 7) - 1, -1};
    const double od[3] = {o.x, o.y, o.z}, dd[3] = {d.x, d.y, d.z};
    uint8_t out = 2;
    scene.OccludedBatch(od, dd, (r.U8() & 1) != 0, exclude, 1, nullptr, 1, 1, &out);
    Check(out == 0 || out == 1);
    int32_t face = -2, tri = -2;
    double t = 0, point[3], pError[3];
    scene.IntersectBatch(od, dd, nullptr, 1, 1, &face, &tri, &t, point, pError);
    Check(face >= -1 && face < scene.FaceCount());
    if (face >= 0) Check(std::isfinite(point[0]) && std::isfinite(point[1]) && std::isfinite(point[2]));
  }
  return 0;
}
