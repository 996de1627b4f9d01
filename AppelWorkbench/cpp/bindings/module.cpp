// The only binding file: adapts numpy arrays to the core's types and back (AppelWorkbench._appel).
// Users import AppelWorkbench.engine, never this module; the engine facade checks shapes and dtypes.
// Each engine area owns one section below; keep sections apart so parallel work merges cleanly.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>
#include <nanobind/stl/tuple.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "appel/predicates.h"
#include "appel/status.h"
// [section: includes] (each area adds its header on its own line below)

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
  // [section: defs qi]
  // [section: defs sections]
  // [section: defs shadows]
}
