// Ray casting against the scene's triangles: watertight first-hit and any-hit queries, batched and threaded.
#pragma once
#include <cstddef>
#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "appel/bvh.h"
#include "appel/status.h"
#include "appel/vecmath.h"

namespace appel {

/// One triangle in leaf order with its provenance (scene face and input triangle index).
struct TriangleRecord {
  Point3 p0, p1, p2;
  int32_t face, tri;
};

/// Traversal node: the boxes of both children side by side (structure of arrays), so one pass of
/// 2-wide double arithmetic (SSE2, baseline x86-64) tests both. ref[k].count > 0: child k is a leaf
/// of count triangles from slot ref[k].child; count == 0: child k is node ref[k].child; -1: no child.
struct ChildRef {
  int32_t child, count;  // side by side: one 8-byte move takes both
};
struct alignas(64) PairNode {
  double lo[3][2];
  double hi[3][2];
  ChildRef ref[2];
};

/// 4-wide traversal node, collapsed from the binary SAH tree: four children's boxes side by side so
/// one 4-wide test (AVX2, or two SSE2 halves) takes them all. ref as in PairNode; absent children
/// have inverted boxes (lo = +inf, hi = -inf).
struct alignas(32) WideNode {
  double lo[3][4];
  double hi[3][4];
  ChildRef ref[4];
};

/// The arrays one query reads (a view of a RayScene): wide != null selects the 4-wide tree, else the
/// binary one.
struct RayTrees {
  const PairNode* pairs = nullptr;
  const WideNode* wide = nullptr;
  const TriangleRecord* tris = nullptr;
  const Vector3* faceNormal = nullptr;
  int32_t faceCount = 0;
  bool packets = false;  // coherent groups of rays traced together through the wide tree
  double sceneDiag = 0;
};

/// How a RayScene traverses: packets of coherent rays through the 4-wide tree, ray by ray otherwise
/// (default); the 4-wide tree ray by ray; or the binary tree ray by ray (the reference path).
enum class RayTraversal { Packet, Wide, Binary };
/// Shadow rays toward a distant light (direction mode, every direction the same bits) may go through a
/// light-space grid built for the call (LightGrid) instead of the BVH; the same answers. Auto: on the
/// packet path for batches of at least four rays a triangle; Off: never (the BVH, the reference);
/// Always: whenever the batch allows it (tests: small batches, every traversal).
enum class LightGridUse { Auto, Off, Always };
/// Which instruction set the kernels use: AVX2 where the CPU has it (default), else the SSE2 baseline.
/// The environment variable APPEL_RAY_ISA=sse2 forces the baseline for new scenes.
enum class RayIsa { Sse2, Avx2 };

/// A first hit: triangle and face ids (-1 = miss), parameter t along the ray (d not normalised),
/// barycentrics of the hit point.
struct RayHit {
  int32_t tri = -1, face = -1, slot = -1;  // slot: position in the leaf-ordered triangle list
  double t = 0, b0 = 0, b1 = 0, b2 = 0;
  double tErr = 0;     // rounding-error bound of t
  bool front = false;  // the ray meets the triangle's front (counter-clockwise) side
};

/// Ray precomputation of the watertight test (Woop, Benthin & Wald 2013): the axis permutation that
/// makes z the dominant direction, and the shear that maps the ray onto +z.
struct ShearedRay {
  Point3 o;
  Vector3 d, invD;
  int kx = 0, ky = 1, kz = 2;
  double sx, sy, sz;
  double okx, oky, okz;  // the origin's components in the permuted order
  int negX, negY, negZ;
  ShearedRay() = default;
  explicit ShearedRay(const Point3& origin, const Vector3& dir) { Set(origin, dir); }
  /// In place (batches fill arrays of rays: building a temporary and copying it made scalar stores
  /// that 16-byte loads re-read, a store-forwarding stall per field).
  void Set(const Point3& origin, const Vector3& dir);
};

inline void ShearedRay::Set(const Point3& origin, const Vector3& dir) {
  o = origin;
  d = dir;
  invD = {1.0 / d.x, 1.0 / d.y, 1.0 / d.z};
  negX = std::signbit(invD.x);
  negY = std::signbit(invD.y);
  negZ = std::signbit(invD.z);
  kz = MaxDimension(Abs(d));
  kx = kz == 2 ? 0 : kz + 1;
  ky = kx == 2 ? 0 : kx + 1;
  // Indexed loads instead of Vector3::operator[] (a chain of selects); the same values.
  const double* D = reinterpret_cast<const double*>(&d);
  const double* O = reinterpret_cast<const double*>(&o);
  if (D[kz] < 0) std::swap(kx, ky);  // keep the winding
  sx = D[kx] / D[kz];
  sy = D[ky] / D[kz];
  sz = reinterpret_cast<const double*>(&invD)[kz];  // = 1.0 / D[kz], already divided
  okx = O[kx];
  oky = O[ky];
  okz = O[kz];
}


/// Watertight ray/triangle test with a fixed tie-break: the 2D edge functions' signs are exact
/// (a filter, then exact arithmetic), and a zero edge function is resolved by a symbolic
/// perturbation of the ray (half-open "owner" rule), so a ray through a shared edge or vertex of a
/// consistently oriented mesh hits exactly one of the faces there. Hits with t <= the rounding error
/// bound of t (pbrt-v4 §6.8) or t >= tMax are rejected.
bool IntersectTriangle(const ShearedRay& ray, const Point3& p0, const Point3& p1, const Point3& p2, double tMax,
                       RayHit* hit);

/// Conservative rounding error of a point interpolated from barycentrics (pbrt-v4: gamma(7) |b_i p_i|).
Vector3 HitPointError(const TriangleRecord& tri, double b0, double b1, double b2);

/// Moves a ray origin off its surface by the actual rounding error bound along the face normal, to the
/// side of w, rounded away (pbrt-v4 OffsetRayOrigin). Never a fixed epsilon.
Point3 OffsetRayOrigin(const Point3& p, const Vector3& pError, const Vector3& n, const Vector3& w);

/// The per-ray setup the batches compute, four rays per vector operation (the same values as
/// ShearedRay::Set, which tests check): rays [0, n) from n x 3 origins and directions, with the
/// kernels of `isa` (SSE2 when the CPU lacks AVX2).
void ShearRays(const double* origins, const double* directions, size_t n, RayIsa isa, ShearedRay* out);

/// A visiting order for a batch given in picture order (rows of a roster, one after the other): 4 x 4
/// tiles of neighbouring rows and columns, so a packet of 16 is a compact beam. Empty when the batch
/// does not come in rows of (nearly) equal length; then it is traced in the order given.
std::vector<int32_t> TileOrder(const double* origins, const double* directions, size_t n);

/// TileOrder in two steps, so that several threads can write the order: the rows and the tile shape
/// (PlanTiles: serial, a few compares a row), then the order of any run of bands of tileRows rows
/// (WriteTileBands: band b fills positions start[b * tileRows] .. the next band's first).
struct TilePlan {
  std::vector<size_t> start;  // row starts, then the end of the last row; empty: not in rows
  size_t tileRows = 0, tileCols = 0, n = 0;
  bool Tiled() const { return !start.empty(); }
  size_t Rows() const { return start.empty() ? 0 : start.size() - 1; }
  size_t Bands() const { return tileRows ? (Rows() + tileRows - 1) / tileRows : 0; }
};
TilePlan PlanTiles(const double* origins, const double* directions, size_t n);
/// Bands [band0, band1) of the order into order[0..n) (the last band also writes the rays after the
/// last row, in their order).
void WriteTileBands(const TilePlan& plan, size_t band0, size_t band1, int32_t* order);

/// Memory for a batch's output arrays (malloc, or transparent huge pages for large ones; null when out
/// of memory); release with FreeRayOutput. Large buffers (4 MB and more) that are freed are kept, their
/// pages marked free (MADV_FREE: the kernel takes them back when it needs memory), up to
/// kRayOutputKeepBytes in all, the oldest released first; a later request of at most that size (and at
/// least half of it) gets one back instead of fresh pages, which the kernel zeroes at first touch. The
/// contents of a buffer are undefined (the batches write every element).
void* AllocateRayOutput(size_t bytes);
void FreeRayOutput(void* p);
constexpr size_t kRayOutputKeepBytes = size_t{128} << 20;  // one 1M-ray eye batch's outputs are 68 MB
/// The bytes of freed large buffers kept now (tests).
size_t KeptRayOutputBytes();

struct LightGridKeep;

/// The scene for ray queries: triangles with face ids, the BVH, and one unit normal per face.
class RayScene {
 public:
  RayScene();
  ~RayScene();
  RayScene(RayScene&&) noexcept;
  RayScene& operator=(RayScene&&) noexcept;
  /// vertices (nv*3), triangles (nt*3) indices, triFace (nt) face id per triangle (>= 0).
  Status Build(const double* vertices, size_t nv, const int32_t* triangles, const int32_t* triFace, size_t nt);

  /// The nearest hit before tMax. Hits whose t agree within their error bounds (a ray through an edge
  /// where a front and a back face meet, i.e. a contour) resolve to the front-facing one.
  bool Intersect(const Point3& o, const Vector3& d, double tMax, RayHit* hit) const;
  /// Any hit before tMax on a face other than excludeA / excludeB (-1 = none).
  bool Occluded(const Point3& o, const Vector3& d, double tMax, int32_t excludeA, int32_t excludeB) const;
  /// Number of triangle crossings before tMax (every hit, each shared edge/vertex crossing once).
  int32_t CountHits(const Point3& o, const Vector3& d, double tMax) const;

  // Batched queries (rays in, arrays out), parallel over rays with up to `threads` threads.
  void IntersectBatch(const double* o, const double* d, const double* tMax, size_t n, int threads, int32_t* face,
                      int32_t* tri, double* t, double* point, double* pError) const;
  /// Shadow rays from surface points. Direction mode: d is the direction, tMax = inf. Target mode:
  /// d holds the target point, the segment origin->target is tested with tMax = 1 after the offset.
  /// exclude: n*excludeCols face ids (excludeCols 0, 1 or 2); pError n*3 or null (then gamma(7)|p|);
  /// the origin is offset along the normal of the first excluded face.
  void OccludedBatch(const double* o, const double* d, bool toTarget, const int32_t* exclude, int excludeCols,
                     const double* pError, size_t n, int threads, uint8_t* out) const;
  void CountHitsBatch(const double* o, const double* d, const double* tMax, size_t n, int threads,
                      int32_t* out) const;
  /// The origins OccludedBatch traces from (arguments as there): each moved off its start face by
  /// OffsetRayOrigin's rule, four at a time as the batch computes them (n x 3 into starts).
  void ShadowRayOrigins(const double* o, const double* d, bool toTarget, const int32_t* exclude, int excludeCols,
                        const double* pError, size_t n, double* starts) const;

  /// Query path (answers are bit-identical on every path; tests compare them).
  void SetTraversal(RayTraversal t) { traversal_ = t; }
  RayTraversal Traversal() const { return traversal_; }
  /// Returns false (and keeps the current one) when the CPU lacks AVX2.
  bool SetIsa(RayIsa isa);
  RayIsa Isa() const { return isa_; }
  static bool CpuHasAvx2();
  /// Packets of rays the last IntersectBatch/OccludedBatch traced together (tests, benchmarks).
  int64_t LastBatchPackets() const { return lastPackets_; }
  void SetLightGrid(LightGridUse use) { lightGrid_ = use; }
  LightGridUse LightGridSetting() const { return lightGrid_; }
  /// Whether the last OccludedBatch went through a light-space grid (tests, benchmarks).
  bool LastBatchUsedLightGrid() const { return lastGrid_; }

  size_t TriangleCount() const { return triangleCount_; }
  size_t ReferenceCount() const { return tris_.size(); }
  const Bvh& bvh() const { return bvh_; }
  const Vector3& FaceNormal(int32_t f) const { return faceNormal_[f]; }
  int32_t FaceCount() const { return static_cast<int32_t>(faceNormal_.size()); }

 private:
  void BuildPairNodes();
  void BuildWideNodes();
  RayTrees Trees() const;

  Bvh bvh_;
  std::vector<PairNode> pairs_;
  std::vector<WideNode> wide_;
  RayTraversal traversal_ = RayTraversal::Packet;
  double sceneDiag_ = 0;
  mutable int64_t lastPackets_ = 0;  // not thread-safe: for tests and benchmarks only
  mutable bool lastGrid_ = false;
  LightGridUse lightGrid_ = LightGridUse::Auto;
  RayIsa isa_ = RayIsa::Sse2;
  std::vector<TriangleRecord> tris_;   // leaf order
  std::vector<TriangleRecord> prims_;  // input order, each triangle once (the light-space grid's list)
  double maxAbs_ = 0;                  // the largest |coordinate| of a corner
  std::vector<Vector3> faceNormal_;
  size_t triangleCount_ = 0;
  // The light-space grid's memory, kept between batches (a batch that finds it in use builds its own):
  // the grid is built afresh every batch, into pages the last one faulted in.
  std::unique_ptr<LightGridKeep> gridKeep_;
};
/// A scene keeps its light-space grid's memory for the next batch up to this size (a scene of ~16 k
/// triangles keeps ~5 MB; one of 1M triangles gives its grid back after each batch).
constexpr size_t kLightGridKeepBytes = size_t{64} << 20;

}  // namespace appel
