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
#include "appel/section.h"
#include "appel/pathorder.h"
#include "appel/qi.h"
#include "appel/shadow.h"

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

/// An output array the kernels fill completely: no zeroing pass (std::vector's memset of 64 bytes a
/// ray for first hits) and huge pages for large batches (appel::AllocateRayOutput).
template <typename T>
struct RayOut {
  T* data;
  nb::capsule owner;
  explicit RayOut(size_t n) : data(Allocate(n)), owner(data, [](void* p) noexcept { appel::FreeRayOutput(p); }) {}
  static T* Allocate(size_t n) {
    void* p = appel::AllocateRayOutput(n * sizeof(T));
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  nb::ndarray<nb::numpy, T> Array(std::initializer_list<size_t> shape) {
    return nb::ndarray<nb::numpy, T>(data, shape.size(), shape.begin(), owner);
  }
};

nb::tuple RayIntersect(const appel::RayScene& s, InArray<double> o, InArray<double> d, InArray<double> tMax, int threads) {
  RequireRays(o, d);
  const size_t n = o.shape(0);
  const double* tm = OptionalPerRay(tMax, n, 1, "tmax");
  RayOut<int32_t> face(n), tri(n);
  RayOut<double> t(n), point(3 * n), err(3 * n);
  {
    nb::gil_scoped_release release;
    s.IntersectBatch(o.data(), d.data(), tm, n, threads, face.data, tri.data, t.data, point.data, err.data);
  }
  return nb::make_tuple(face.Array({n}), tri.Array({n}), t.Array({n}), point.Array({n, 3}), err.Array({n, 3}));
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
  RayOut<uint8_t> out(n);
  {
    nb::gil_scoped_release release;
    s.OccludedBatch(o.data(), d.data(), toTarget, cols ? exclude.data() : nullptr, cols, pe, n, threads, out.data);
  }
  return out.Array({n});
}

std::string RayTraversalName(const appel::RayScene& s) {
  switch (s.Traversal()) {
    case appel::RayTraversal::Packet: return "packet";
    case appel::RayTraversal::Wide: return "wide";
    default: return "binary";
  }
}
void SetRayTraversal(appel::RayScene& s, const std::string& name) {
  if (name == "packet") s.SetTraversal(appel::RayTraversal::Packet);
  else if (name == "wide") s.SetTraversal(appel::RayTraversal::Wide);
  else if (name == "binary") s.SetTraversal(appel::RayTraversal::Binary);
  else throw nb::value_error("traversal: 'packet', 'wide' or 'binary'");
}
std::string LightGridName(const appel::RayScene& s) {
  switch (s.LightGridSetting()) {
    case appel::LightGridUse::Auto: return "auto";
    case appel::LightGridUse::Off: return "off";
    default: return "always";
  }
}
void SetLightGrid(appel::RayScene& s, const std::string& name) {
  if (name == "auto") s.SetLightGrid(appel::LightGridUse::Auto);
  else if (name == "off") s.SetLightGrid(appel::LightGridUse::Off);
  else if (name == "always") s.SetLightGrid(appel::LightGridUse::Always);
  else throw nb::value_error("light_grid: 'auto', 'off' or 'always'");
}
std::string RayIsaName(const appel::RayScene& s) { return s.Isa() == appel::RayIsa::Avx2 ? "avx2" : "sse2"; }
void SetRayIsa(appel::RayScene& s, const std::string& name) {
  if (name != "avx2" && name != "sse2") throw nb::value_error("isa: 'avx2' or 'sse2'");
  if (!s.SetIsa(name == "avx2" ? appel::RayIsa::Avx2 : appel::RayIsa::Sse2))
    throw nb::value_error("isa: this CPU has no AVX2; use 'sse2'");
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
appel::MeshInput QiMesh(const InArray<double>& v, const InArray<int32_t>& t, const InArray<int32_t>& tf,
                        const InArray<double>& fn, const InArray<uint8_t>& two) {
  RequireShape(v, 2, 3, "vertices"); RequireShape(t, 2, 3, "triangles"); RequireShape(fn, 2, 3, "face_normal");
  if (tf.ndim() != 1 || tf.shape(0) != t.shape(0)) throw nb::value_error("tri_face: one entry per triangle");
  if (two.ndim() != 1 || two.shape(0) != fn.shape(0)) throw nb::value_error("face_two_sided: one entry per face");
  appel::MeshInput m;
  m.vertices = v.data(); m.nVertices = v.shape(0);
  m.triangles = t.data(); m.triFace = tf.data(); m.nTriangles = t.shape(0);
  m.faceNormal = fn.data(); m.faceTwoSided = two.data(); m.nFaces = fn.shape(0);
  return m;
}

appel::ViewFrame QiFrame(const InArray<double>& f, double distance) {
  RequireShape(f, 2, 3, "frame");
  if (f.shape(0) != 4) throw nb::value_error("frame: rows origin, x, y, z");
  const double* p = f.data();
  appel::ViewFrame fr;
  fr.origin = {p[0], p[1], p[2]}; fr.x = {p[3], p[4], p[5]}; fr.y = {p[6], p[7], p[8]}; fr.z = {p[9], p[10], p[11]};
  fr.distance = distance;
  return fr;
}

nb::dict QiStatsDict(const appel::QiStats& s) {
  nb::dict d;
  d["contours"] = s.contours; d["hiding_triangles"] = s.hidingTriangles; d["lines"] = s.lines;
  d["crossings"] = s.crossings; d["pieces"] = s.pieces; d["checked"] = s.checked;
  d["disagreements"] = s.disagreements; d["reseeded"] = s.reseeded;
  d["swept"] = s.swept; d["networks"] = s.networks; d["seeds"] = s.seeds;
  d["tolerance_lines"] = s.toleranceLines;
  return d;
}

nb::tuple HiddenLines(InArray<double> v, InArray<int32_t> t, InArray<int32_t> tf, InArray<double> fn,
                      InArray<uint8_t> two, InArray<int32_t> edges, InArray<int64_t> efs, InArray<int32_t> ef,
                      InArray<uint8_t> mode, InArray<double> frame, double distance, int check_every,
                      double depth_tolerance) {
  appel::MeshInput m = QiMesh(v, t, tf, fn, two);
  RequireShape(edges, 2, 2, "edges");
  const size_t ne = edges.shape(0);
  if (efs.ndim() != 1 || efs.shape(0) != ne + 1) throw nb::value_error("edge_face_start: edges + 1 entries");
  if (mode.ndim() != 1 || mode.shape(0) != ne) throw nb::value_error("mode: one entry per edge");
  if (ne && (efs.data()[ne] > static_cast<int64_t>(ef.shape(0)))) throw nb::value_error("edge_faces too short");
  appel::LineInput li;
  li.edges = edges.data(); li.nEdges = ne; li.edgeFaceStart = efs.data(); li.edgeFaces = ef.data(); li.mode = mode.data();
  const appel::ViewFrame fr = QiFrame(frame, distance);
  appel::HiddenLineResult r;
  {
    nb::gil_scoped_release release;
    r = appel::ComputeHiddenLines(m, li, fr, check_every, depth_tolerance);
  }
  const size_t np = r.pieceQi.size();
  return nb::make_tuple(ToNumpy(std::move(r.pieceEdge), {np}), ToNumpy(std::move(r.pieceT), {np, 2}),
                        ToNumpy(std::move(r.pieceQi), {np}), ToNumpy(std::move(r.pieceXY), {np, 4}),
                        ToNumpy(std::move(r.edgeIsContour), {ne}), QiStatsDict(r.stats), static_cast<int>(r.status));
}

nb::tuple QiScreen(InArray<double> v, InArray<double> frame, double distance) {
  RequireShape(v, 2, 3, "vertices");
  const appel::ViewFrame fr = QiFrame(frame, distance);
  const size_t n = v.shape(0);
  std::vector<double> out(3 * n);
  std::vector<uint8_t> ok(n);
  for (size_t i = 0; i < n; ++i) {
    appel::Point3 s;
    ok[i] = fr.ToScreen(appel::Point3(v.data()[3 * i], v.data()[3 * i + 1], v.data()[3 * i + 2]), &s);
    out[3 * i] = s.x; out[3 * i + 1] = s.y; out[3 * i + 2] = s.z;
  }
  return nb::make_tuple(ToNumpy(std::move(out), {n, 3}), ToNumpy(std::move(ok), {n}));
}

nb::tuple QiCount(InArray<double> v, InArray<int32_t> t, InArray<int32_t> tf, InArray<double> fn,
                  InArray<uint8_t> two, InArray<double> frame, double distance, InArray<double> points,
                  InArray<int32_t> exclude, double depth_tolerance) {
  appel::MeshInput m = QiMesh(v, t, tf, fn, two);
  RequireShape(points, 2, 3, "points");
  RequireShape(exclude, 2, -1, "exclude");
  const size_t n = points.shape(0), k = exclude.shape(1);
  if (exclude.shape(0) != n) throw nb::value_error("exclude: one row per point");
  const appel::ViewFrame fr = QiFrame(frame, distance);
  std::vector<int32_t> out(n, -1);
  appel::Status st;
  {
    nb::gil_scoped_release release;
    appel::ViewMesh vm;
    st = vm.Build(m, fr, depth_tolerance);
    if (st == appel::Status::Ok)
      for (size_t i = 0; i < n; ++i) {
        const double* p = points.data() + 3 * i;
        appel::Point3 s;
        if (fr.ToScreen(appel::Point3(p[0], p[1], p[2]), &s)) out[i] = vm.CountHiding(s, exclude.data() + k * i, static_cast<int>(k));
      }
  }
  return nb::make_tuple(ToNumpy(std::move(out), {n}), static_cast<int>(st));
}


// [section: sections] (cutting-planes issue)
std::vector<appel::RowInterval> IntervalsFromArrays(InArray<int64_t> row, InArray<double> u, InArray<int32_t> face,
                                                    InArray<uint32_t> lit) {
  RequireShape(u, 2, 2, "u");
  const size_t n = row.shape(0);
  if (u.shape(0) != n || face.shape(0) != n || lit.shape(0) != n) throw nb::value_error("intervals: different lengths");
  std::vector<appel::RowInterval> iv(n);
  for (size_t i = 0; i < n; ++i) iv[i] = {row.data()[i], u.data()[2 * i], u.data()[2 * i + 1], face.data()[i], lit.data()[i]};
  return iv;
}

nb::tuple CutSectionsPy(InArray<double> vertices, InArray<int32_t> loopVerts, InArray<int64_t> loopStart,
                        InArray<int64_t> faceLoopStart, InArray<double> faceNormal, InArray<uint8_t> facing,
                        InArray<double> lights, bool perspective, double distance, double spacing, int64_t rowFirst,
                        int64_t rowLast, double sceneRadius, int threads) {
  RequireShape(vertices, 2, 3, "vertices");
  RequireShape(faceNormal, 2, 3, "face_normal");
  RequireShape(lights, 2, 8, "lights");
  appel::SectionScene sc;
  sc.vertices = vertices.data();
  sc.nVertices = vertices.shape(0);
  sc.loopVerts = loopVerts.data();
  sc.loopStart = loopStart.data();
  sc.faceLoopStart = faceLoopStart.data();
  sc.nFaces = faceLoopStart.shape(0) - 1;
  sc.faceNormal = faceNormal.data();
  const size_t nL = lights.shape(0);
  if (faceNormal.shape(0) != sc.nFaces || facing.size() != sc.nFaces * nL)
    throw nb::value_error("face_normal / facing: wrong length");
  const int64_t nLoops = static_cast<int64_t>(loopStart.shape(0)) - 1;
  for (size_t f = 0; f <= sc.nFaces; ++f)
    if (sc.faceLoopStart[f] < 0 || sc.faceLoopStart[f] > nLoops) throw nb::value_error("face_loop_start out of range");
  for (int64_t l = 0; l <= nLoops; ++l)
    if (sc.loopStart[l] < 0 || sc.loopStart[l] > static_cast<int64_t>(loopVerts.shape(0)))
      throw nb::value_error("loop_start out of range");
  std::vector<appel::SectionLight> ls(nL);
  for (size_t i = 0; i < nL; ++i) {
    const double* p = lights.data() + 8 * i;
    ls[i].isPoint = p[0] != 0;
    ls[i].position = {p[1], p[2], p[3]};
    ls[i].direction = {p[4], p[5], p[6]};
    ls[i].castShadows = p[7] != 0;
  }
  appel::SectionSettings st;
  st.perspective = perspective;
  st.distance = distance;
  st.spacing = spacing;
  st.rowFirst = rowFirst;
  st.rowLast = rowLast;
  st.sceneRadius = sceneRadius;
  st.threads = threads;
  std::vector<appel::RowInterval> out;
  appel::SectionStats stats;
  appel::Status status;
  {
    nb::gil_scoped_release release;
    status = appel::CutSections(sc, ls, facing.data(), st, &out, &stats);
  }
  if (status != appel::Status::Ok) throw nb::value_error(appel::StatusName(status));
  const size_t n = out.size();
  std::vector<int64_t> row(n);
  std::vector<double> u(2 * n);
  std::vector<int32_t> face(n);
  std::vector<uint32_t> lit(n);
  for (size_t i = 0; i < n; ++i) {
    row[i] = out[i].row;
    u[2 * i] = out[i].u0;
    u[2 * i + 1] = out[i].u1;
    face[i] = out[i].face;
    lit[i] = out[i].litMask;
  }
  nb::dict s;
  s["edge_tests"] = stats.edgeTests;
  s["icj"] = stats.icj;
  s["visible_pieces"] = stats.visiblePieces;
  s["shadow_queries"] = stats.shadowQueries;
  s["shadow_candidates"] = stats.shadowCandidates;
  s["grid_faces"] = stats.gridFaces;
  s["grid_cells"] = stats.gridCells;
  s["setup_s"] = stats.setupSeconds;
  s["rows_s"] = stats.rowsSeconds;
  return nb::make_tuple(ToNumpy(std::move(row), {n}), ToNumpy(std::move(u), {n, 2}), ToNumpy(std::move(face), {n}),
                        ToNumpy(std::move(lit), {n}), s);
}

nb::tuple SectionSitesPy(InArray<int64_t> ivRow, InArray<double> ivU, InArray<int32_t> ivFace, InArray<uint32_t> ivLit,
                         InArray<double> ivH, int nLights, InArray<int64_t> rows, InArray<double> xsEven,
                         InArray<double> xsOdd, double spacing) {
  std::vector<appel::RowInterval> iv = IntervalsFromArrays(ivRow, ivU, ivFace, ivLit);
  if (ivH.shape(0) != iv.size()) throw nb::value_error("iv_h: wrong length");
  if (nLights < 0 || nLights > 32) throw nb::value_error("n_lights: 0..32");
  std::vector<double> h(ivH.data(), ivH.data() + iv.size());
  std::vector<int64_t> r(rows.data(), rows.data() + rows.shape(0));
  std::vector<double> xe(xsEven.data(), xsEven.data() + xsEven.shape(0));
  std::vector<double> xo(xsOdd.data(), xsOdd.data() + xsOdd.shape(0));
  appel::SiteArrays out;
  {
    nb::gil_scoped_release release;
    appel::FillSites(iv, h, nLights, r, xe, xo, spacing, &out);
  }
  const size_t n = out.face.size();
  return nb::make_tuple(ToNumpy(std::move(out.xy), {n, 2}), ToNumpy(std::move(out.h), {n}),
                        ToNumpy(std::move(out.face), {n}), ToNumpy(std::move(out.lit), {n, static_cast<size_t>(nLights)}),
                        ToNumpy(std::move(out.clip), {n, 2}));
}

// [section: shadows] (shadow outlines)
nb::tuple ShadowOutlines(InArray<double> v, InArray<int32_t> t, InArray<int32_t> tf, InArray<double> fn,
                         InArray<uint8_t> two, InArray<double> frame, double distance, InArray<double> light,
                         bool is_point, InArray<double> center, bool exact, double segment_length,
                         double depth_tolerance) {
  appel::MeshInput m = QiMesh(v, t, tf, fn, two);
  if (light.ndim() != 1 || light.shape(0) != 3 || center.ndim() != 1 || center.shape(0) != 3)
    throw nb::value_error("light and center: three numbers each");
  const appel::ViewFrame eye = QiFrame(frame, distance);
  const appel::ViewFrame lf = appel::ViewFrame::FromLight({light.data()[0], light.data()[1], light.data()[2]}, is_point,
                                                         {center.data()[0], center.data()[1], center.data()[2]});
  appel::ShadowResult r;
  {
    nb::gil_scoped_release release;
    r = exact ? appel::ShadowOutlinesExact(m, eye, lf, depth_tolerance)
              : appel::ShadowOutlinesSegments(m, eye, lf, segment_length, depth_tolerance);
  }
  const size_t n = r.receiver.size();
  nb::dict d;
  d["casters"] = r.casters; d["pieces"] = r.pieces; d["dropped"] = r.dropped;
  return nb::make_tuple(ToNumpy(std::move(r.xy), {n, 4}), ToNumpy(std::move(r.model), {n, 6}),
                        ToNumpy(std::move(r.receiver), {n}), d, static_cast<int>(r.status));
}


// [section: optimize] (plotter pen-path ordering)
nb::tuple OrderStrokesBinding(InArray<double> ends, double startX, double startY, int twoOptPasses, int64_t maxBlock) {
  RequireShape(ends, 2, 4, "ends");
  const int64_t n = static_cast<int64_t>(ends.shape(0));
  appel::PathOrder p;
  {
    nb::gil_scoped_release release;
    p = appel::OrderStrokes(ends.data(), n, startX, startY, twoOptPasses, maxBlock);
  }
  const int64_t moves = p.twoOptMoves;
  return nb::make_tuple(ToNumpy(std::move(p.order), {static_cast<size_t>(n)}),
                        ToNumpy(std::move(p.reversed), {static_cast<size_t>(n)}), moves);
}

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
      .def_prop_rw("traversal", &RayTraversalName, &SetRayTraversal,
                   "Query path: 'packet' (coherent rays together through the 4-wide BVH, default), 'wide' (4-wide, ray by ray) or 'binary' (the reference); answers are identical.")
      .def_prop_rw("light_grid", &LightGridName, &SetLightGrid,
                   "Shadow rays toward a distant light through a light-space grid: 'auto' (packet path, batches of four rays a triangle or more), 'off' (the BVH) or 'always'; answers are identical.")
      .def_prop_ro("last_batch_used_light_grid", &appel::RayScene::LastBatchUsedLightGrid)
      .def_prop_rw("isa", &RayIsaName, &SetRayIsa,
                   "Kernel instruction set: 'avx2' (default where the CPU has it) or 'sse2' (baseline).")
      .def("intersect", &RayIntersect, "origins"_a, "directions"_a, "tmax"_a, "threads"_a = 1,
           "First hits: (face, tri, t, point (N,3), p_error (N,3)); face -1 = miss.")
      .def("occluded", &RayOccluded, "origins"_a, "directions"_a, "to_target"_a, "exclude"_a, "p_error"_a,
           "threads"_a = 1, "Any-hit shadow rays (uint8 per ray), start faces excluded, origins offset by their error.")
      .def("count_hits", &RayCountHits, "origins"_a, "directions"_a, "tmax"_a, "threads"_a = 1,
           "Number of triangle crossings before tmax per ray.");
  m.def("ray_scene", &MakeRayScene, "vertices"_a, "triangles"_a, "tri_face"_a, "Build a RayScene (SAH BVH).");
  // [section: defs qi]
  m.def("hidden_lines", &HiddenLines, "vertices"_a, "triangles"_a, "tri_face"_a, "face_normal"_a, "face_two_sided"_a,
        "edges"_a, "edge_face_start"_a, "edge_faces"_a, "mode"_a, "frame"_a, "distance"_a, "check_every"_a, "depth_tolerance"_a,
        "QI pieces of material lines: (edge, t (M,2), qi, xy (M,4), edge_is_contour, stats, status).");
  m.def("qi_screen", &QiScreen, "vertices"_a, "frame"_a, "distance"_a,
        "Screen-space coordinates the QI core decides on: (xyz (N,3), in_front (N,)).");
  m.def("qi_count", &QiCount, "vertices"_a, "triangles"_a, "tri_face"_a, "face_normal"_a, "face_two_sided"_a,
        "frame"_a, "distance"_a, "points"_a, "exclude"_a, "depth_tolerance"_a, "Direct ray count of hiding faces at model points: (counts, status).");
  // [section: defs sections]
  m.def("cut_sections", &CutSectionsPy, "vertices"_a, "loop_verts"_a, "loop_start"_a, "face_loop_start"_a,
        "face_normal"_a, "facing"_a, "lights"_a, "perspective"_a, "distance"_a, "spacing"_a, "row_first"_a,
        "row_last"_a, "scene_radius"_a, "threads"_a = 2,
        "Cutting planes (Appel Fig. 9): exact intervals (row, u0/u1, face, lit mask) of every row, and stats.");
  m.def("section_sites", &SectionSitesPy, "iv_row"_a, "iv_u"_a, "iv_face"_a, "iv_lit"_a, "iv_h"_a, "n_lights"_a,
        "rows"_a, "xs_even"_a, "xs_odd"_a, "spacing"_a,
        "Roster sites along the rows from the intervals: (xy, h, face, lit bytes, clip).");
  // [section: defs shadows]
  m.def("shadow_outlines", &ShadowOutlines, "vertices"_a, "triangles"_a, "tri_face"_a, "face_normal"_a,
        "face_two_sided"_a, "frame"_a, "distance"_a, "light"_a, "is_point"_a, "center"_a, "exact"_a, "segment_length"_a, "depth_tolerance"_a,
        "Shadow outlines seen from the eye: (xy (M,4), model (M,6), receiver face, stats, status).");
  // [section: defs optimize]
  m.def("order_strokes", &OrderStrokesBinding, "ends"_a, "start_x"_a, "start_y"_a, "two_opt_passes"_a, "max_block"_a,
        "Greedy nearest-neighbour order with reversal (+ 2-opt) of strokes (N,4) start/end; -> order, reversed, moves.");
}
