#pragma once
// The fluid's position update (Alg. 1, the last step) and fluid that leaves the domain.

#include "core/math.hpp"

namespace pec {

template <typename T>
PEC_HD inline bool outside_box(const Vec3<T>& x, const Vec3<T>& lo, const Vec3<T>& hi) {
  return x.x < lo.x || x.y < lo.y || x.z < lo.z || x.x > hi.x || x.y > hi.y || x.z > hi.z;
}

// x += dt v; returns true (and zeroes v) when the particle ends outside the domain [lo, hi]:
// the backend then marks it Kind::Removed. Fluid falling forever outside every wall would
// otherwise set the CFL step by its growing speed (one splash over a wall once cut a
// scene's step tenfold) while interacting with nothing.
template <typename T>
PEC_HD inline bool advect_fluid(Vec3<T>& x, Vec3<T>& v, T dt, const Vec3<T>& lo,
                                const Vec3<T>& hi) {
  x += dt * v;
  if (!outside_box(x, lo, hi)) return false;
  v = Vec3<T>();
  return true;
}

}  // namespace pec
