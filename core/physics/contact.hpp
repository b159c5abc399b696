#pragma once
// Solid-wall contact against the walls' faces (docs/physics.md, "Solid-wall contact").
//
// Each wall particle j carries the normal n_j of its wall's face (wall_face_normals_by_id,
// core/scene/particles.hpp; zero inside a thick wall, in a one-layer sheet, where no side
// is a face, and where another wall covers the face; of length 2 at an edge or corner, whose
// spring acts on the distance to it instead: add_rounded). A solid particle i is pushed by the
// faces it touches: every j with 0 < s_j = (x_i - x_j) . n_j < reach (one spacing) and a lateral
// offset l_j below 1.5 spacings contributes a spring of the solid's own frequency omega = c_p /
// spacing on its depth reach - s_j, critically damped along n_j and never pulling. The push is the
// mean of those springs with weights w_j = (1 - l_j^2 / (1.5 reach)^2)^3 (reach - s_j): smooth in
// the particle's position, and zero for a face not touched, so a wall beside a particle
// resting on a floor does not dilute the floor's push, nor a body not touched the friction
// coefficient or wall velocity. On a flat wall of lattice particles every face reads the
// same s_j, so the push does not depend on where along the wall the particle is: a
// frictionless block slides without the bumps that springs to the single wall particles
// gave (each had a hollow between wall particles, ~30x the weight against a stiff solid).
// Walls are static or scripted; they take no reaction.

#include "core/math.hpp"

namespace pec {

// The sums over one solid particle's wall neighbours; contact(), mean_mu() and
// mean_wall_velocity() read them.
template <typename T>
struct WallContactSums {
  Vec3<T> push;    // sum_j w_j a_j n_j over the faces touched
  Vec3<T> wall_v;  // sum_j w_j v_j
  T weight = 0;    // sum_j w_j
  T mu = 0;        // sum_j w_j mu_j

  // r = x_i - x_j, v_rel = v_i - v_j, n = n_j, mu_j the wall body's Coulomb coefficient.
  PEC_HD void add(const Vec3<T>& r, const Vec3<T>& v_rel, const Vec3<T>& n, const Vec3<T>& v_j,
                  T mu_j, T reach, T omega) {
    if (dot(n, n) > T(2)) {
      add_rounded(r, v_rel, v_j, mu_j, reach, omega);
      return;
    }
    const T s = dot(r, n);
    if (!(s > T(0))) return;  // behind the face, or no face (n = 0)
    const T lateral2 = T(2.25) * reach * reach;
    const T l2 = dot(r, r) - s * s;
    if (!(l2 < lateral2)) return;
    if (!(s < reach)) return;  // not touching: no push, and no say in the means
    const T q = T(1) - l2 / lateral2;
    spring(q * q * q * (reach - s), reach - s, n, v_rel, v_j, mu_j, omega);
  }
  // An edge or corner particle (|n| = 2, wall_face_normals_by_id): the spring on the distance
  // to it, along r. Its face's plane would cut across the faces beside it: a particle resting
  // on a box's top one row in from the edge lies on the edge's 45-degree plane, a spacing deep,
  // and was thrown off at ~0.37 omega reach (18 m/s for the cookie's crumbs at 3 mm) once the
  // never-pulling clamp cut the damper's braking.
  PEC_HD void add_rounded(const Vec3<T>& r, const Vec3<T>& v_rel, const Vec3<T>& v_j, T mu_j,
                          T reach, T omega) {
    const T d2 = dot(r, r);
    if (!(d2 < reach * reach) || !(d2 > T(0))) return;
    const T d = norm(r);
    spring(reach - d, reach - d, r / d, v_rel, v_j, mu_j, omega);
  }
  // One touched face's spring of depth `depth` along the unit `e`, critically damped, never
  // pulling, and its say w in the means.
  PEC_HD void spring(T w, T depth, const Vec3<T>& e, const Vec3<T>& v_rel, const Vec3<T>& v_j,
                     T mu_j, T omega) {
    const T a = omega * omega * depth - T(2) * omega * dot(v_rel, e);
    if (a > T(0)) push += (w * a) * e;
    wall_v += w * v_j;
    weight += w;
    mu += w * mu_j;
  }
  PEC_HD Vec3<T> contact() const { return weight > T(0) ? push / weight : Vec3<T>(); }
  PEC_HD T mean_mu() const { return weight > T(0) ? mu / weight : T(0); }
  PEC_HD Vec3<T> mean_wall_velocity() const { return weight > T(0) ? wall_v / weight : Vec3<T>(); }
};

// Coulomb friction of the walls, from the contact acceleration `normal` (WallContactSums::
// contact), the faces' mean coefficient mu, the particle's velocity relative to the walls
// after the substep's other accelerations v_rel, and the substep h. It opposes v_rel's part
// tangent to `normal`, at most mu |normal| and at most what stops that part within the
// substep (so it never reverses the sliding, and a particle pulled sideways by less than
// the bound sticks).
template <typename T>
PEC_HD inline Vec3<T> wall_friction_acceleration(const Vec3<T>& normal, T mu, const Vec3<T>& v_rel,
                                                 T h) {
  const T cn = norm(normal);
  const T budget = mu * cn;
  if (!(budget > T(0)) || !(h > T(0))) return Vec3<T>();
  const Vec3<T> n = normal / cn;
  const Vec3<T> vt = v_rel - dot(v_rel, n) * n;
  const T s = norm(vt);
  if (!(s > T(0))) return Vec3<T>();
  const T a = budget < s / h ? budget : s / h;
  return (-a / s) * vt;
}

}  // namespace pec
