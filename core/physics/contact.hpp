#pragma once
// Solid-wall contact: a wall particle closer than `reach` (one spacing) pushes a solid
// particle back with a spring of the solid's own frequency, omega = c_p / spacing (stable in
// the solid substep, where omega h = solid_cfl), critically damped along the normal while in
// reach; the push never turns into a pull. Walls are static or scripted, so they take no
// reaction. r = x_solid - x_wall.

#include "core/math.hpp"

namespace pec {

template <typename T>
PEC_HD inline Vec3<T> wall_contact_acceleration(const Vec3<T>& r, const Vec3<T>& v_rel, T reach,
                                                T omega) {
  const T d = norm(r);
  if (!(d < reach) || !(d > T(0))) return Vec3<T>();
  const Vec3<T> n = r / d;
  const T vn = dot(v_rel, n);
  const T a = omega * omega * (reach - d) - T(2) * omega * vn;
  return (a > T(0) ? a : T(0)) * n;
}

}  // namespace pec
