// The batches' per-ray setup, four rays per vector operation: the same shear as ShearedRay::Set and the same shadow-ray origins as OffsetRayOrigin, bit for bit, on both instruction sets.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "appel/raycast.h"
#include "grid_cube.h"

namespace appel {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<RayIsa> Isas() {
  std::vector<RayIsa> isas{RayIsa::Sse2};
  if (RayScene::CpuHasAvx2()) isas.push_back(RayIsa::Avx2);
  return isas;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
/// Equal bits, or both NaN: which operand's NaN a product passes on (its sign) is not fixed by IEEE 754,
/// and the compiler may commute a product (a NaN origin stays a NaN origin either way).
bool SameValue(double a, double b) { return SameBits(a, b) || (std::isnan(a) && std::isnan(b)); }

/// Values where the setup's compare masks and blends could part from the scalar branches: ties of
/// the largest component, signed zeros, infinities, NaN, subnormals, the largest finite values.
const double kSpecial[] = {0.0, -0.0, 1.0, -1.0, 0.5, -0.5, kInf, -kInf, std::nan(""), 5e-324, -5e-324,
                           1.7976931348623157e308, -1.7976931348623157e308, 3.0e-200, -7.5e150};

/// ShearRays (the batches' setup, every instruction set) gives what ShearedRay::Set gives, bit for bit.
void ExpectSetupEqualsSet(const std::vector<double>& o, const std::vector<double>& d) {
  const size_t n = o.size() / 3;
  for (RayIsa isa : Isas()) {
    std::vector<ShearedRay> got(n);
    ShearRays(o.data(), d.data(), n, isa, got.data());
    for (size_t i = 0; i < n; ++i) {
      const ShearedRay want(Point3(o[3 * i], o[3 * i + 1], o[3 * i + 2]), Vector3(d[3 * i], d[3 * i + 1], d[3 * i + 2]));
      const ShearedRay& g = got[i];
      ASSERT_EQ(g.kx, want.kx) << i;
      ASSERT_EQ(g.ky, want.ky) << i;
      ASSERT_EQ(g.kz, want.kz) << i;
      ASSERT_EQ(g.negX, want.negX) << i;
      ASSERT_EQ(g.negY, want.negY) << i;
      ASSERT_EQ(g.negZ, want.negZ) << i;
      const double gv[] = {g.o.x, g.o.y, g.o.z, g.d.x, g.d.y, g.d.z, g.invD.x, g.invD.y, g.invD.z,
                           g.sx, g.sy, g.sz, g.okx, g.oky, g.okz};
      const double wv[] = {want.o.x, want.o.y, want.o.z, want.d.x, want.d.y, want.d.z, want.invD.x, want.invD.y,
                           want.invD.z, want.sx, want.sy, want.sz, want.okx, want.oky, want.okz};
      for (int k = 0; k < 15; ++k) ASSERT_TRUE(SameBits(gv[k], wv[k])) << i << " field " << k;
    }
  }
}

TEST(RayCastLanes, FourAtATimeSetupEqualsShearedRaySetBitForBit) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const size_t n = 4099;  // not a multiple of 4 or 16: the last packet is partial
  std::vector<double> o(3 * n), d(3 * n);
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      o[3 * i + k] = u(rng) * 10;
      d[3 * i + k] = u(rng);
      const size_t pick = rng() % 8;
      if (pick == 0) d[3 * i + k] = kSpecial[rng() % (sizeof kSpecial / sizeof kSpecial[0])];
      if (pick == 1 && k > 0) d[3 * i + k] = (rng() % 2 ? 1 : -1) * d[3 * i + k - 1];  // |tie|
      if (pick == 2) o[3 * i + k] = kSpecial[rng() % (sizeof kSpecial / sizeof kSpecial[0])];
    }
  ExpectSetupEqualsSet(o, d);
}

TEST(RayCastLanes, RepeatedDirectionsKeepTheirSetupOnlyWhenTheBitsAreEqual) {
  // Shadow rays toward a distant light: a lane group whose directions equal, bit for bit, those it
  // was set up with keeps their inverses, shear and axis order. Runs of three packets share one
  // direction (specials included); now and then one ray differs by a signed zero, one ulp or a NaN.
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-1, 1);
  const size_t n = 48 * 40 + 7;
  std::vector<double> o(3 * n), d(3 * n);
  double dir[3] = {0, 0, 0};
  for (size_t i = 0; i < n; ++i) {
    if (i % 48 == 0)
      for (int k = 0; k < 3; ++k) {
        dir[k] = rng() % 4 == 0 ? kSpecial[rng() % (sizeof kSpecial / sizeof kSpecial[0])] : u(rng);
        if (rng() % 6 == 0) dir[k] = (rng() % 2) ? 0.0 : -0.0;
      }
    for (int k = 0; k < 3; ++k) {
      o[3 * i + k] = rng() % 16 == 0 ? kSpecial[rng() % (sizeof kSpecial / sizeof kSpecial[0])] : u(rng) * 10;
      d[3 * i + k] = dir[k];
    }
    const size_t change = rng() % 24;
    const int k = static_cast<int>(rng() % 3);
    if (change == 0) d[3 * i + k] = -d[3 * i + k];  // a zero changes only its sign bit
    if (change == 1) d[3 * i + k] = std::nextafter(d[3 * i + k], kInf);
    if (change == 2) d[3 * i + k] = std::nan("");
  }
  ExpectSetupEqualsSet(o, d);
}

TEST(RayCastLanes, ShadowRayOriginsEqualOffsetRayOriginBitForBit) {
  // Points on the faces of a cube, at zeros, infinities and NaN, and points the offset takes exactly
  // to zero; start faces valid, absent (-1) and out of range; error bounds given and gamma(7)|p|.
  const GridCube cube(3);
  RayScene s = cube.Scene();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const size_t n = 6007;
  std::vector<double> p(3 * n), d(3 * n), err(3 * n);
  std::vector<int32_t> ex(2 * n);
  for (size_t i = 0; i < n; ++i) {
    const double scale = std::ldexp(1.0, static_cast<int>(rng() % 120) - 60);
    for (int k = 0; k < 3; ++k) {
      p[3 * i + k] = u(rng) * scale;
      d[3 * i + k] = u(rng);
      err[3 * i + k] = i % 3 == 0 ? 0.0 : std::fabs(p[3 * i + k]) * 1e-15;
    }
    if (i % 5 == 0) p[3 * i + rng() % 3] = kSpecial[rng() % (sizeof kSpecial / sizeof kSpecial[0])];
    const int32_t face = static_cast<int32_t>(rng() % 9) - 1;  // -1 .. 7 (6 faces: 6, 7 out of range)
    ex[2 * i] = face;
    ex[2 * i + 1] = static_cast<int32_t>(rng() % 6);
    if (i % 7 == 0 && face >= 0 && face < 6) {
      // A point the offset moves exactly onto zero in one component: p = -offset there.
      const Vector3 nrm = s.FaceNormal(face);
      const Vector3 e(err[3 * i], err[3 * i + 1], err[3 * i + 2]);
      const double dist = Dot(Abs(nrm), e);
      Vector3 off = nrm * dist;
      const Vector3 w(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
      if (Dot(w, nrm) < 0) off = -off;
      const int k = static_cast<int>(rng() % 3);
      p[3 * i + k] = -off[k];
    }
  }
  int moved = 0, checked = 0, fromZero = 0;
  for (RayIsa isa : Isas()) {
    ASSERT_TRUE(s.SetIsa(isa));
    for (int cols : {0, 1, 2})
      for (bool toTarget : {false, true})
        for (bool withErr : {false, true}) {
          std::vector<double> got(3 * n);
          s.ShadowRayOrigins(p.data(), d.data(), toTarget, ex.data(), cols, withErr ? err.data() : nullptr, n,
                             got.data());
          for (size_t i = 0; i < n; ++i) {
            const Point3 pi(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
            const Vector3 v(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
            // exclude as OccludedBatch reads it: excludeCols ids per ray, the first one the start face
            const int32_t start = cols > 0 ? ex[cols == 2 ? 2 * i : i] : -1;
            Point3 want = pi;
            if (start >= 0 && start < s.FaceCount()) {
              const Vector3 e = withErr ? Vector3(err[3 * i], err[3 * i + 1], err[3 * i + 2]) : Abs(pi) * Gamma(7);
              want = OffsetRayOrigin(pi, e, s.FaceNormal(start), toTarget ? v - pi : v);
              ++moved;
            }
            for (int k = 0; k < 3; ++k) {
              ASSERT_TRUE(SameValue(got[3 * i + k], want[k])) << i << " " << k << ": " << got[3 * i + k] << " " << want[k];
              fromZero += std::fabs(want[k]) == 5e-324;  // stepped off an exact zero
            }
            ++checked;
          }
        }
  }
  EXPECT_GT(moved, static_cast<int>(n));
  EXPECT_GT(fromZero, 0);
  EXPECT_EQ(checked, static_cast<int>(n * 12 * Isas().size()));
}

}  // namespace
}  // namespace appel
