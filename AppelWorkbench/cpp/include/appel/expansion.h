// Error-free float transformations (Knuth, Dekker, Shewchuk 1997): an exact 2D orientation sign and a double-double crossing parameter, without GMP.
//
// Valid while no product overflows or underflows: callers check that every input is 0 or of
// magnitude in [2^-400, 2^400] (ExpansionSafe), else use the GMP predicate.
#pragma once
#include <cmath>

namespace appel {
namespace expansion {

inline bool Safe(double x) {
  const double a = std::fabs(x);
  return a == 0 || (a >= 0x1p-400 && a <= 0x1p400);
}

/// a + b = s + e exactly.
inline void TwoSum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bv = s - a, av = s - bv;
  e = (a - av) + (b - bv);
}
/// a - b = s + e exactly.
inline void TwoDiff(double a, double b, double& s, double& e) {
  s = a - b;
  const double bv = a - s, av = s + bv;
  e = (a - av) + (bv - b);
}
inline void Split(double a, double& hi, double& lo) {
  const double c = 134217729.0 * a;  // 2^27 + 1
  hi = c - (c - a);
  lo = a - hi;
}
/// a * b = p + e exactly (Dekker).
inline void TwoProd(double a, double b, double& p, double& e) {
  p = a * b;
  double ah, al, bh, bl;
  Split(a, ah, al);
  Split(b, bh, bl);
  e = ((ah * bh - p) + ah * bl + al * bh) + al * bl;
}

/// Exact sign of the sum of n doubles: grown into a nonoverlapping expansion (Shewchuk's
/// Grow-Expansion with zero elimination); its largest component carries the sign.
inline int SignOfSum(const double* x, int n) {
  double e[64];
  int m = 0;
  for (int i = 0; i < n; ++i) {
    double q = x[i];
    int k = 0;
    for (int j = 0; j < m; ++j) {
      double s, h;
      TwoSum(q, e[j], s, h);
      q = s;
      if (h != 0) e[k++] = h;
    }
    if (q != 0) e[k++] = q;
    m = k;
  }
  if (m == 0) return 0;
  return e[m - 1] > 0 ? 1 : -1;
}

/// Exact sign of (bx - ax)(cy - ay) - (by - ay)(cx - ax) for Safe inputs.
inline int Orient2dSign(double ax, double ay, double bx, double by, double cx, double cy) {
  double d[4][2];
  TwoDiff(bx, ax, d[0][0], d[0][1]);
  TwoDiff(cy, ay, d[1][0], d[1][1]);
  TwoDiff(by, ay, d[2][0], d[2][1]);
  TwoDiff(cx, ax, d[3][0], d[3][1]);
  double terms[16];
  int n = 0;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      double p, e;
      TwoProd(d[0][i], d[1][j], p, e);
      terms[n++] = p; terms[n++] = e;
      TwoProd(d[2][i], d[3][j], p, e);
      terms[n++] = -p; terms[n++] = -e;
    }
  return SignOfSum(terms, n);
}

/// Double-double: hi + lo.
struct DD {
  double hi, lo;
};
inline DD DDFromDiff(double a, double b) {
  DD r;
  TwoDiff(a, b, r.hi, r.lo);
  return r;
}
inline DD DDAdd(DD a, DD b) {
  double s, e;
  TwoSum(a.hi, b.hi, s, e);
  e += a.lo + b.lo;
  DD r;
  TwoSum(s, e, r.hi, r.lo);  // renormalize (Fast-Two-Sum would do; TwoSum needs no ordering)
  return r;
}
inline DD DDNeg(DD a) { return {-a.hi, -a.lo}; }
inline DD DDMul(DD a, DD b) {
  double p, e;
  TwoProd(a.hi, b.hi, p, e);
  e += a.hi * b.lo + a.lo * b.hi;
  DD r;
  TwoSum(p, e, r.hi, r.lo);
  return r;
}
/// a / b to about 2^-104 relative, rounded to a double.
inline double DDDivToDouble(DD a, DD b) {
  const double q1 = a.hi / b.hi;
  const DD r = DDAdd(a, DDNeg(DDMul(b, {q1, 0.0})));
  return q1 + r.hi / b.hi;
}

}  // namespace expansion
}  // namespace appel
