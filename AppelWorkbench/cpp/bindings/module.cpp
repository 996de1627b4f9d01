// The only binding file: adapts numpy arrays to the core's types and back (AppelWorkbench._appel).
// Users import AppelWorkbench.engine, never this module; the engine facade checks shapes and dtypes.
// Each engine area owns one section below; keep sections apart so parallel work merges cleanly.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/unique_ptr.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "appel/predicates.h"
#include "appel/status.h"
// [section: includes] (each area adds its header on its own line below)
#include "appel/raycast.h"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

template <typename T>
using InArray = nb::ndarray<const T, nb::c_contig, nb::device::cpu>;

/// Moves a std::vector into a new numpy array of the given shape without copying.
template <typename T>
nb::ndarray<nb::numpy, T> ToNumpy(std::vector<T>&& data, std::vector<size_t> shape) {
  auto* heap = new std::vector<T>(std::move(data));
  nb::capsule owner(heap, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  return nb::ndarray<nb::numpy, T>(heap->data(), shape.size(), shape.data(), owner);
}

template <typename T>
void RequireShape(const InArray<T>& a, size_t ndim, int64_t dim1, const char* name) {
  if (a.ndim() != ndim || (ndim == 2 && dim1 >= 0 && a.shape(1) != static_cast<size_t>(dim1)))
    throw nb::value_error((std::string(name) + ": wrong array shape").c_str());
}

// ---- predicates -------------------------------------------------------------------------------
nb::ndarray<nb::numpy, int8_t> Orient2dBatch(InArray<double> a, InArray<double> b, InArray<double> c) {
  RequireShape(a, 2, 2, "a"); RequireShape(b, 2, 2, "b"); RequireShape(c, 2, 2, "c");
  const size_t n = a.shape(0);
  if (b.shape(0) != n || c.shape(0) != n) throw nb::value_error("a, b, c: different lengths");
  std::vector<int8_t> out(n);
  const double *pa = a.data(), *pb = b.data(), *pc = c.data();
  for (size_t i = 0; i < n; ++i)
    out[i] = static_cast<int8_t>(appel::Orient2d(pa[2 * i], pa[2 * i + 1], pb[2 * i], pb[2 * i + 1], pc[2 * i], pc[2 * i + 1]));
  return ToNumpy(std::move(out), {n});
}

nb::ndarray<nb::numpy, int8_t> Orient3dBatch(InArray<double> a, InArray<double> b, InArray<double> c, InArray<double> d) {
  RequireShape(a, 2, 3, "a"); RequireShape(b, 2, 3, "b"); RequireShape(c, 2, 3, "c"); RequireShape(d, 2, 3, "d");
  const size_t n = a.shape(0);
  if (b.shape(0) != n || c.shape(0) != n || d.shape(0) != n) throw nb::value_error("a, b, c, d: different lengths");
  std::vector<int8_t> out(n);
  auto P = [](const double* p, size_t i) { return appel::Point3(p[3 * i], p[3 * i + 1], p[3 * i + 2]); };
  for (size_t i = 0; i < n; ++i)
    out[i] = static_cast<int8_t>(appel::Orient3d(P(a.data(), i), P(b.data(), i), P(c.data(), i), P(d.data(), i)));
  return ToNumpy(std::move(out), {n});
}

// [section: raycast] (point-by-point issue)
// Ray scene: built once from (N,3) float64 vertices, (M,3) int32 triangles, (M,) int32 face ids.
std::unique_ptr<appel::RayScene> MakeRayScene(InArray<double> vertices, InArray<int32_t> triangles,
                                              InArray<int32_t> triFace) {
  RequireShape(vertices, 2, 3, "vertices"); RequireShape(triangles, 2, 3, "triangles"); RequireShape(triFace, 1, -1, "tri_face");
  if (triFace.shape(0) != triangles.shape(0)) throw nb::value_error("tri_face: one face id per triangle");
  auto scene = std::make_unique<appel::RayScene>();
  appel::Status st;
  {
    nb::gil_scoped_release release;
    st = scene->Build(vertices.data(), vertices.shape(0), triangles.data(), triFace.data(), triangles.shape(0));
  }
  if (st != appel::Status::Ok) throw nb::value_error((std::string("ray scene: ") + appel::StatusName(st)).c_str());
  return scene;
}

void RequireRays(const InArray<double>& o, const InArray<double>& d) {
  RequireShape(o, 2, 3, "origins"); RequireShape(d, 2, 3, "directions");
  if (o.shape(0) != d.shape(0)) throw nb::value_error("origins, directions: different lengths");
}

const double* OptionalPerRay(const InArray<double>& a, size_t n, size_t cols, const char* name) {
  if (a.size() == 0) return nullptr;
  if (a.size() != n * cols) throw nb::value_error((std::string(name) + ": one value (row) per ray").c_str());
  return a.data();
}

nb::tuple RayIntersect(const appel::RayScene& s, InArray<double> o, InArray<double> d, InArray<double> tMax, int threads) {
  RequireRays(o, d);
  const size_t n = o.shape(0);
  const double* tm = OptionalPerRay(tMax, n, 1, "tmax");
  std::vector<int32_t> face(n), tri(n);
  std::vector<double> t(n), point(3 * n), err(3 * n);
  {
    nb::gil_scoped_release release;
    s.IntersectBatch(o.data(), d.data(), tm, n, threads, face.data(), tri.data(), t.data(), point.data(), err.data());
  }
  return nb::make_tuple(ToNumpy(std::move(face), {n}), ToNumpy(std::move(tri), {n}), ToNumpy(std::move(t), {n}),
                        ToNumpy(std::move(point), {n, 3}), ToNumpy(std::move(err), {n, 3}));
}

nb::ndarray<nb::numpy, uint8_t> RayOccluded(const appel::RayScene& s, InArray<double> o, InArray<double> d, bool toTarget,
                                            InArray<int32_t> exclude, InArray<double> pError, int threads) {
  RequireRays(o, d);
  const size_t n = o.shape(0);
  int cols = 0;
  if (exclude.size() != 0) {
    if (exclude.ndim() == 1 && exclude.shape(0) == n) cols = 1;
    else if (exclude.ndim() == 2 && exclude.shape(0) == n && exclude.shape(1) <= 2) cols = static_cast<int>(exclude.shape(1));
    else throw nb::value_error("exclude: (N,) or (N,2) face ids");
  }
  const double* pe = OptionalPerRay(pError, n, 3, "p_error");
  std::vector<uint8_t> out(n);
  {
    nb::gil_scoped_release release;
    s.OccludedBatch(o.data(), d.data(), toTarget, cols ? exclude.data() : nullptr, cols, pe, n, threads, out.data());
  }
  return ToNumpy(std::move(out), {n});
}

nb::ndarray<nb::numpy, int32_t> RayCountHits(const appel::RayScene& s, InArray<double> o, InArray<double> d,
                                             InArray<double> tMax, int threads) {
  RequireRays(o, d);
  const size_t n = o.shape(0);
  const double* tm = OptionalPerRay(tMax, n, 1, "tmax");
  std::vector<int32_t> out(n);
  {
    nb::gil_scoped_release release;
    s.CountHitsBatch(o.data(), d.data(), tm, n, threads, out.data());
  }
  return ToNumpy(std::move(out), {n});
}

// [section: qi] (quantitative-invisibility issue)

// [section: sections] (cutting-planes issue)

// [section: shadows] (shadow outlines)

}  // namespace

NB_MODULE(_appel, m) {
  m.doc() = "Appel 1968 shading core (C++17). Import AppelWorkbench.engine instead of this module.";
  m.attr("__core_version__") = 1;
  m.def("orient2d", &Orient2dBatch, "a"_a, "b"_a, "c"_a, "Exact sign of orient2d per row of (N,2) arrays.");
  m.def("orient3d", &Orient3dBatch, "a"_a, "b"_a, "c"_a, "d"_a, "Exact sign of orient3d per row of (N,3) arrays.");
  m.def("predicate_stats", []() {
    auto s = appel::GetPredicateStats();
    return nb::make_tuple(s.orient2dCalls, s.orient2dExact, s.orient3dCalls, s.orient3dExact);
  });
  m.def("reset_predicate_stats", &appel::ResetPredicateStats);
  // [section: defs raycast]
  nb::class_<appel::RayScene>(m, "RayScene", "Triangles with face ids and their double-precision SAH BVH.")
      .def_prop_ro("triangle_count", &appel::RayScene::TriangleCount)
      .def_prop_ro("bvh_depth", [](const appel::RayScene& s) { return s.bvh().depth; })
      .def_prop_ro("bvh_nodes", [](const appel::RayScene& s) { return s.bvh().nodes.size(); })
      .def("intersect", &RayIntersect, "origins"_a, "directions"_a, "tmax"_a, "threads"_a = 1,
           "First hits: (face, tri, t, point (N,3), p_error (N,3)); face -1 = miss.")
      .def("occluded", &RayOccluded, "origins"_a, "directions"_a, "to_target"_a, "exclude"_a, "p_error"_a,
           "threads"_a = 1, "Any-hit shadow rays (uint8 per ray), start faces excluded, origins offset by their error.")
      .def("count_hits", &RayCountHits, "origins"_a, "directions"_a, "tmax"_a, "threads"_a = 1,
           "Number of triangle crossings before tmax per ray.");
  m.def("ray_scene", &MakeRayScene, "vertices"_a, "triangles"_a, "tri_face"_a, "Build a RayScene (SAH BVH).");
  // [section: defs qi]
  // [section: defs sections]
  // [section: defs shadows]
}
