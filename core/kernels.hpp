#pragma once
// Cubic spline kernel of Monaghan (1992) in the normalisation of Ihmsen et al. (2014),
// written with the support radius h (W = 0 for r >= h), as the seed paper's Eq. (9) uses it.
// Every SPH sum in pecsph uses these two functions.

#include "core/math.hpp"

namespace pec {

template <typename T>
struct CubicSpline {
  T h;      // support radius
  T sigma;  // 8 / (pi h^3)

  PEC_HD explicit CubicSpline(T support)
      : h(support), sigma(T(8.0 / kPi) / (support * support * support)) {}

  PEC_HD T W(T r) const {
    const T q = r / h;
    if (q <= T(0.5)) return sigma * (T(6) * q * q * (q - T(1)) + T(1));
    if (q < T(1)) {
      const T a = T(1) - q;
      return sigma * T(2) * a * a * a;
    }
    return T(0);
  }

  // gradient with respect to x_i of W(|x_i - x_j|), given r = x_i - x_j.
  PEC_HD Vec3<T> gradW(const Vec3<T>& r) const {
    const T rl = norm(r);
    const T q = rl / h;
    if (q >= T(1) || rl <= T(1e-9) * h) return Vec3<T>();
    T dWdq;
    if (q <= T(0.5)) {
      dWdq = sigma * (T(18) * q * q - T(12) * q);
    } else {
      const T a = T(1) - q;
      dWdq = -sigma * T(6) * a * a;
    }
    return (dWdq / (h * rl)) * r;
  }
};

}  // namespace pec
