// Small double-precision vector types for the core: distinct points and vectors (pbrt-v4 naming).
#pragma once
#include <cmath>
#include <cstdint>

namespace appel {

struct Vector3 {
  double x = 0, y = 0, z = 0;
  Vector3() = default;
  Vector3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}
  double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  Vector3 operator+(const Vector3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  Vector3 operator-(const Vector3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vector3 operator-() const { return {-x, -y, -z}; }
  Vector3 operator*(double s) const { return {x * s, y * s, z * s}; }
  Vector3 operator/(double s) const { return {x / s, y / s, z / s}; }
};
using Point3 = Vector3;  // kept as an alias: the core's arithmetic is the same, names carry the meaning

struct Point2 {
  double x = 0, y = 0;
};

inline double Dot(const Vector3& a, const Vector3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vector3 Cross(const Vector3& a, const Vector3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double Length(const Vector3& a) { return std::sqrt(Dot(a, a)); }
inline Vector3 Normalize(const Vector3& a) { return a / Length(a); }
inline Vector3 Abs(const Vector3& a) { return {std::fabs(a.x), std::fabs(a.y), std::fabs(a.z)}; }
inline double MaxComponent(const Vector3& a) { return std::fmax(a.x, std::fmax(a.y, a.z)); }
inline int MaxDimension(const Vector3& a) { return (a.x > a.y) ? (a.x > a.z ? 0 : 2) : (a.y > a.z ? 1 : 2); }

/// Conservative floating-point error growth factor gamma_n = n*eps/(1-n*eps) (pbrt-v4 §6.8).
inline constexpr double Gamma(int n) {
  constexpr double kEps = 1.1102230246251565e-16;  // 2^-53, unit roundoff for double
  return (n * kEps) / (1 - n * kEps);
}

}  // namespace appel
