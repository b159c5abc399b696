#pragma once
// Real and Vec3<Real>: the arithmetic both backends share. Every function is PEC_HD so the
// CUDA backend calls the very same code as the CPU reference.

#include <cmath>

#if defined(__CUDACC__)
#define PEC_HD __host__ __device__
#else
#define PEC_HD
#endif

namespace pec {

template <typename T>
struct Vec3 {
  T x, y, z;

  PEC_HD constexpr Vec3() : x(0), y(0), z(0) {}
  PEC_HD constexpr Vec3(T x_, T y_, T z_) : x(x_), y(y_), z(z_) {}
  template <typename U>
  PEC_HD explicit constexpr Vec3(const Vec3<U>& o) : x(T(o.x)), y(T(o.y)), z(T(o.z)) {}

  PEC_HD T& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  PEC_HD const T& operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }

  PEC_HD Vec3& operator+=(const Vec3& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    return *this;
  }
  PEC_HD Vec3& operator-=(const Vec3& o) {
    x -= o.x;
    y -= o.y;
    z -= o.z;
    return *this;
  }
  PEC_HD Vec3& operator*=(T s) {
    x *= s;
    y *= s;
    z *= s;
    return *this;
  }
  PEC_HD Vec3& operator/=(T s) {
    x /= s;
    y /= s;
    z /= s;
    return *this;
  }
};

template <typename T>
PEC_HD inline Vec3<T> operator+(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <typename T>
PEC_HD inline Vec3<T> operator-(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <typename T>
PEC_HD inline Vec3<T> operator-(const Vec3<T>& a) {
  return {-a.x, -a.y, -a.z};
}
template <typename T>
PEC_HD inline Vec3<T> operator*(T s, const Vec3<T>& a) {
  return {s * a.x, s * a.y, s * a.z};
}
template <typename T>
PEC_HD inline Vec3<T> operator*(const Vec3<T>& a, T s) {
  return {s * a.x, s * a.y, s * a.z};
}
template <typename T>
PEC_HD inline Vec3<T> operator/(const Vec3<T>& a, T s) {
  return {a.x / s, a.y / s, a.z / s};
}
template <typename T>
PEC_HD inline T dot(const Vec3<T>& a, const Vec3<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <typename T>
PEC_HD inline Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <typename T>
PEC_HD inline T norm2(const Vec3<T>& a) {
  return dot(a, a);
}
template <typename T>
PEC_HD inline T norm(const Vec3<T>& a) {
  return std::sqrt(dot(a, a));
}
template <typename T>
PEC_HD inline bool is_finite(const Vec3<T>& a) {
  return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}

using Vec3d = Vec3<double>;
using Vec3f = Vec3<float>;

// Rodrigues' rotation of v about the unit axis n by the angle a.
template <typename T>
PEC_HD inline Vec3<T> rotate(const Vec3<T>& v, const Vec3<T>& n, T a) {
  const T c = std::cos(a), s = std::sin(a);
  return c * v + s * cross(n, v) + (T(1) - c) * dot(n, v) * n;
}

constexpr double kPi = 3.14159265358979323846;

}  // namespace pec
