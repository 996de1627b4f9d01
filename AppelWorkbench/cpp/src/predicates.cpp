// Exact orientation predicates: Shewchuk's static error bounds as a filter, GMP rationals behind it.
#include "appel/predicates.h"

#include <gmp.h>

#include <atomic>
#include <cmath>
#include <initializer_list>

namespace appel {
namespace {

std::atomic<uint64_t> gO2Calls{0}, gO2Exact{0}, gO3Calls{0}, gO3Exact{0};

// Error bounds from Shewchuk (1997), "Adaptive Precision Floating-Point Arithmetic", eps = 2^-53.
constexpr double kEps = 1.1102230246251565e-16;
constexpr double kCcwErrBoundA = (3.0 + 16.0 * kEps) * kEps;
constexpr double kO3dErrBoundA = (7.0 + 56.0 * kEps) * kEps;

// Shewchuk's bounds assume no underflow or overflow. Inside this range every product the filters form
// is a normal double, so the bounds hold; outside it (1e-300, subnormals, 1e300) the exact path decides.
constexpr double kFilterMin = 0x1p-300, kFilterMax = 0x1p300;
inline bool InFilterRange(double x) {
  const double a = std::fabs(x);
  return a == 0 || (a >= kFilterMin && a <= kFilterMax);  // false for NaN and infinities too
}
inline bool AllFinite(std::initializer_list<double> v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

// RAII wrapper over an mpq_t so the exact path cannot leak.
struct Rational {
  mpq_t v;
  Rational() { mpq_init(v); }
  explicit Rational(double d) { mpq_init(v); mpq_set_d(v, d); }
  ~Rational() { mpq_clear(v); }
  Rational(const Rational&) = delete;
  Rational& operator=(const Rational&) = delete;
};

void Sub(Rational& r, const Rational& a, const Rational& b) { mpq_sub(r.v, a.v, b.v); }
void Mul(Rational& r, const Rational& a, const Rational& b) { mpq_mul(r.v, a.v, b.v); }

int ExactOrient2d(double ax, double ay, double bx, double by, double cx, double cy) {
  if (!AllFinite({ax, ay, bx, by, cx, cy})) return 0;  // no sign exists; GMP would trap on inf/NaN
  Rational Ax(ax), Ay(ay), Bx(bx), By(by), Cx(cx), Cy(cy);
  Rational acx, bcx, acy, bcy, l, r, d;
  Sub(acx, Ax, Cx); Sub(bcx, Bx, Cx); Sub(acy, Ay, Cy); Sub(bcy, By, Cy);
  Mul(l, acx, bcy); Mul(r, acy, bcx); Sub(d, l, r);
  return mpq_sgn(d.v);
}

int ExactOrient3d(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  if (!AllFinite({a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z, d.x, d.y, d.z})) return 0;
  Rational adx, ady, adz, bdx, bdy, bdz, cdx, cdy, cdz;
  {
    Rational D[3] = {Rational(d.x), Rational(d.y), Rational(d.z)};
    Rational A[3] = {Rational(a.x), Rational(a.y), Rational(a.z)};
    Rational B[3] = {Rational(b.x), Rational(b.y), Rational(b.z)};
    Rational C[3] = {Rational(c.x), Rational(c.y), Rational(c.z)};
    Sub(adx, A[0], D[0]); Sub(ady, A[1], D[1]); Sub(adz, A[2], D[2]);
    Sub(bdx, B[0], D[0]); Sub(bdy, B[1], D[1]); Sub(bdz, B[2], D[2]);
    Sub(cdx, C[0], D[0]); Sub(cdy, C[1], D[1]); Sub(cdz, C[2], D[2]);
  }
  Rational t1, t2, m, acc, term;
  // adz * (bdx*cdy - bdy*cdx)
  Mul(t1, bdx, cdy); Mul(t2, bdy, cdx); Sub(m, t1, t2); Mul(acc, adz, m);
  // + bdz * (cdx*ady - cdy*adx)
  Mul(t1, cdx, ady); Mul(t2, cdy, adx); Sub(m, t1, t2); Mul(term, bdz, m); mpq_add(acc.v, acc.v, term.v);
  // + cdz * (adx*bdy - ady*bdx)
  Mul(t1, adx, bdy); Mul(t2, ady, bdx); Sub(m, t1, t2); Mul(term, cdz, m); mpq_add(acc.v, acc.v, term.v);
  return mpq_sgn(acc.v);
}

}  // namespace

int Orient2d(double ax, double ay, double bx, double by, double cx, double cy) {
  gO2Calls.fetch_add(1, std::memory_order_relaxed);
  const double acx = ax - cx, bcy = by - cy, acy = ay - cy, bcx = bx - cx;
  if (InFilterRange(acx) && InFilterRange(bcy) && InFilterRange(acy) && InFilterRange(bcx)) {
    const double detLeft = acx * bcy;
    const double detRight = acy * bcx;
    const double det = detLeft - detRight;
    const double detSum = std::fabs(detLeft) + std::fabs(detRight);
    if (std::fabs(det) > kCcwErrBoundA * detSum) return det > 0 ? 1 : -1;
    if (detSum == 0) return 0;  // both products exactly zero (no rounding in a product of zero)
  }
  gO2Exact.fetch_add(1, std::memory_order_relaxed);
  return ExactOrient2d(ax, ay, bx, by, cx, cy);
}

int Orient3d(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  gO3Calls.fetch_add(1, std::memory_order_relaxed);
  const double adx = a.x - d.x, bdx = b.x - d.x, cdx = c.x - d.x;
  const double ady = a.y - d.y, bdy = b.y - d.y, cdy = c.y - d.y;
  const double adz = a.z - d.z, bdz = b.z - d.z, cdz = c.z - d.z;
  const bool inRange = InFilterRange(adx) && InFilterRange(bdx) && InFilterRange(cdx) && InFilterRange(ady) &&
                       InFilterRange(bdy) && InFilterRange(cdy) && InFilterRange(adz) && InFilterRange(bdz) &&
                       InFilterRange(cdz);
  if (!inRange) {
    gO3Exact.fetch_add(1, std::memory_order_relaxed);
    return ExactOrient3d(a, b, c, d);
  }
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
  const double permanent = (std::fabs(bdxcdy) + std::fabs(cdxbdy)) * std::fabs(adz) +
                           (std::fabs(cdxady) + std::fabs(adxcdy)) * std::fabs(bdz) +
                           (std::fabs(adxbdy) + std::fabs(bdxady)) * std::fabs(cdz);
  if (std::fabs(det) > kO3dErrBoundA * permanent) return det > 0 ? 1 : -1;
  gO3Exact.fetch_add(1, std::memory_order_relaxed);
  return ExactOrient3d(a, b, c, d);
}

int SignOfDifferenceOfProducts(double a, double b, double c, double d) {
  if (InFilterRange(a) && InFilterRange(b) && InFilterRange(c) && InFilterRange(d)) {
    const double l = a * b, r = c * d, diff = l - r;
    if (std::fabs(diff) > kCcwErrBoundA * (std::fabs(l) + std::fabs(r))) return diff > 0 ? 1 : -1;
  }
  if (!AllFinite({a, b, c, d})) return 0;
  Rational A(a), B(b), C(c), D(d), lq, rq, dq;
  Mul(lq, A, B); Mul(rq, C, D); Sub(dq, lq, rq);
  return mpq_sgn(dq.v);
}

PredicateStats GetPredicateStats() {
  return {gO2Calls.load(), gO2Exact.load(), gO3Calls.load(), gO3Exact.load()};
}
void ResetPredicateStats() { gO2Calls = 0; gO2Exact = 0; gO3Calls = 0; gO3Exact = 0; }

}  // namespace appel
