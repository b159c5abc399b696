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
  T ramp;  // seconds to reach full speed after start and to come to rest before end; 0: none
};

// The distance parameter sigma(tau) = integral of the speed factor f over [0, tau], with
// f = min(1, tau / ramp, (T - tau) / ramp) (a trapezoid: no jump in velocity at either end)
// for a motion of length T = end - start; sigma = tau without a ramp.
template <typename T>
PEC_HD inline T ramped_progress(T tau, T length, T ramp, T& speed) {
  if (ramp <= T(0)) {
    speed = T(1);
    return tau;
  }
  if (tau < ramp) {
    speed = tau / ramp;
    return tau * tau / (T(2) * ramp);
  }
  const T u = length - tau;  // time left
  if (u < ramp) {
    speed = u / ramp;
    return length - ramp - u * u / (T(2) * ramp);
  }
  speed = T(1);
  return tau - ramp / T(2);
}

// sigma at time t, tau = clamp(t - start, 0, end - start); `speed` the factor f, `moving`
// whether start <= t < end.
template <typename T>
PEC_HD inline T rigid_motion_progress(const RigidMotion<T>& m, T t, T& speed, bool& moving) {
  T tau = t - m.start;
  moving = tau >= T(0) && t < m.end;
  if (tau < T(0)) tau = T(0);
  if (tau > m.end - m.start) tau = m.end - m.start;
  return ramped_progress(tau, m.end - m.start, m.ramp, speed);
}

// Pose and velocity at time t of the point whose rest position is x0:
// x = c + v sigma + R(axis, omega sigma)(x0 - c), sigma = ramped_progress(tau),
// tau = clamp(t - start, 0, end - start); the velocity is f (v + omega axis x (x - c - v sigma))
// while start <= t < end, else zero (so a wall that starts at t = 0 without a ramp moves with
// its velocity from the first step).
template <typename T>
PEC_HD inline void rigid_motion_pose(const RigidMotion<T>& m, const Vec3<T>& x0, T t, Vec3<T>& x,
                                     Vec3<T>& v) {
  T speed;
  bool moving;
  const T sigma = rigid_motion_progress(m, t, speed, moving);
  const Vec3<T> arm = rotate(x0 - m.center, m.axis, m.angular_velocity * sigma);
  x = m.center + sigma * m.velocity + arm;
  v = moving ? speed * (m.velocity + m.angular_velocity * cross(m.axis, arm)) : Vec3<T>();
}

// A direction d0 at rest (a wall's face normal) as the motion has turned it at time t: the
// pose's rotation R(axis, omega sigma) alone.
template <typename T>
PEC_HD inline Vec3<T> rigid_motion_turn(const RigidMotion<T>& m, const Vec3<T>& d0, T t) {
  T speed;
  bool moving;
  return rotate(d0, m.axis, m.angular_velocity * rigid_motion_progress(m, t, speed, moving));
}

}  // namespace pec
