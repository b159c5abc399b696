#pragma once
// Scripted rigid motion of kinematic boundaries (and, later, solid handles).

#include "core/math.hpp"

namespace pec {

template <typename T>
struct RigidMotion {
  Vec3<T> velocity;
  Vec3<T> axis;  // unit
  Vec3<T> center;
  T angular_velocity;
  T start, end;
};

// Pose and velocity at time t of the point whose rest position is x0:
// x = c + v tau + R(axis, omega tau)(x0 - c), tau = clamp(t - start, 0, end - start);
// the velocity is v + omega axis x (x - c - v tau) while start <= t < end, else zero (so a
// wall that starts at t = 0 moves with its velocity from the first step).
template <typename T>
PEC_HD inline void rigid_motion_pose(const RigidMotion<T>& m, const Vec3<T>& x0, T t, Vec3<T>& x,
                                     Vec3<T>& v) {
  T tau = t - m.start;
  const bool moving = tau >= T(0) && t < m.end;
  if (tau < T(0)) tau = T(0);
  if (tau > m.end - m.start) tau = m.end - m.start;
  const Vec3<T> arm = rotate(x0 - m.center, m.axis, m.angular_velocity * tau);
  x = m.center + tau * m.velocity + arm;
  v = moving ? m.velocity + m.angular_velocity * cross(m.axis, arm) : Vec3<T>();
}

}  // namespace pec
