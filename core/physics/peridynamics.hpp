#pragma once
// Ordinary state-based peridynamics, the linear peridynamic solid (LPS) of Silling et al.
// (2007) with per-bond plasticity and fracture: the elastic force of the seed paper's Eq. (9)
// (Chen et al. 2018; Madenci & Oterkus 2014) in the form whose constants follow directly
// from the bulk and shear moduli. For a bond p -> q with rest vector xi = x0_q - x0_p,
// x = |xi|, n = xi / x, deformed length y, extension e = y - x, influence omega = h / x:
//   m_p     = sum_q omega x^2 V_q                                  weighted volume
//   a_q     = n^T A_p n,  c_q = n^T C_p n                          bond weights (below)
//   theta_p = sum_q a_q omega x e V_q                               dilation, Eq. (14)
//   e^d     = e - theta_p x / 3                                     deviatoric extension
//   D_p     = sum_q c_q omega x e^d V_q
//   t_pq    = K theta_p a_q omega x
//             + (15 mu / m_p) omega (c_q (e^d - e^p) - a_q x D_p / 3)           Eq. (9)
//   f_p     = sum_q (t_pq + t_qp) M_pq V_q,  M_pq = (x_q - x_p) / y              [N/m^3]
// t is the derivative of the energy K theta^2 / 2 + (15 mu / 2 m) sum_q c_q omega (e^d -
// e^p)^2 V_q (the plastic part of D left out). In a full sphere A = 3 / m I and C = I: the
// textbook LPS, with D = 0. A_p and C_p are fitted to each particle's own bonds
// (core/physics/peridynamics_fit.hpp) so that a surface, edge or corner reads every
// homogeneous strain right. Each pair's force is equal, opposite and along the bond: linear
// and angular momentum are conserved exactly. docs/physics.md ("Solid") derives K, mu from
// E, nu and maps Eq. (9).

#include <cmath>

#include "core/math.hpp"

namespace pec {

// A solid material in a backend's precision (core/physics/material_tables.hpp builds it).
template <typename T>
struct SolidTable {
  T density, bulk, shear, critical_stretch, yield_stretch, horizon, wave_speed, damping_time;
  int first_handle;  // this body's first entry in the backend's handle motions
};

// Bulk and shear moduli from Young's modulus and Poisson's ratio.
inline double bulk_modulus(double young, double poisson) {
  return young / (3.0 * (1.0 - 2.0 * poisson));
}
inline double shear_modulus(double young, double poisson) {
  return young / (2.0 * (1.0 + poisson));
}
// P-wave speed sqrt((K + 4 mu / 3) / rho): the fastest signal the explicit solid carries.
inline double p_wave_speed(double bulk, double shear, double density) {
  return std::sqrt((bulk + 4.0 * shear / 3.0) / density);
}

template <typename T>
PEC_HD inline T pd_influence(T h, T x) {
  return h / x;
}

// A bond's deformed vector r = xi + du, length y and extension e = y - x, from its rest
// vector xi and the difference du = u_q - u_p of its ends' displacements. e is evaluated as
// du . (2 xi + du) / (y + x), not as y - x: a solid near rest has extensions many orders
// below its coordinates, and y - x of two rounded lengths would keep only the rounding
// (docs/validation.md, "float dilation").
template <typename T>
struct PdBondGeometry {
  Vec3<T> r;
  T y, e;
};
template <typename T>
PEC_HD inline PdBondGeometry<T> pd_bond_geometry(const Vec3<T>& xi, const Vec3<T>& du, T x) {
  const Vec3<T> r = xi + du;
  const T y = norm(r);
  return {r, y, dot(du, xi + xi + du) / (y + x)};
}

// One bond's contribution to theta_p and D_p before its weight (a_q or c_q): omega x e V_q.
template <typename T>
PEC_HD inline T pd_dilation_term(T h, T x, T e, T volume_q) {
  return pd_influence(h, x) * x * e * volume_q;
}

// theta_p (Eq. 14) and D_p = sum_q c_q omega x e^d V_q = sum c omega x e V - theta sum c
// omega x^2 V / 3, summed over a particle's intact bonds in one pass (solid_dilation on the
// CPU, dilation_kernel on CUDA): add() each bond with its rest length x, extension e,
// partner volume, deviatoric weight c and dilation weight a.
template <typename T>
struct PdDilationSums {
  T theta = 0, moment = 0, rest_moment = 0;
  PEC_HD void add(T h, T x, T e, T volume_q, T c, T a) {
    const T term = pd_dilation_term(h, x, e, volume_q);
    theta += a * term;
    moment += c * term;
    rest_moment += c * pd_dilation_term(h, x, x, volume_q);
  }
  PEC_HD T dev_moment() const { return moment - theta * rest_moment / T(3); }
};

// A bond's weight n^T T n from a particle's fitted tensor T (xx, yy, zz, xy, xz, yz) and
// the bond's rest vector xi (either direction).
template <typename T>
PEC_HD inline T pd_bond_weight(const T* t, const Vec3<T>& xi) {
  return (t[0] * xi.x * xi.x + t[1] * xi.y * xi.y + t[2] * xi.z * xi.z +
          T(2) * (t[3] * xi.x * xi.y + t[4] * xi.x * xi.z + t[5] * xi.y * xi.z)) /
         dot(xi, xi);
}

// Scalar force state t_pq of Eq. (9) at end p: a, c the bond's weights there, d = D_p. A
// porous particle's swelling strain theta_pec (Eq. 14) shifts the stress-free dilation of
// the isotropic term: a uniform stretch with theta_p = theta_pec carries no force (its
// deviatoric extension and D_p are zero too).
template <typename T>
PEC_HD inline T pd_force_state(T bulk, T shear, T m_p, T a, T c, T d, T theta_p, T h, T x, T e,
                               T plastic, T theta_pec = T(0)) {
  const T w = pd_influence(h, x);
  const T ed = e - theta_p * x / T(3);
  return bulk * (theta_p - theta_pec) * a * w * x +
         (T(15) * shear / m_p) * w * (c * (ed - plastic) - a * x * d / T(3));
}

// Bond damping (Kelvin-Voigt): the deviatoric stiffness acting on the extension rate
// de/dt = (v_q - v_p) . M times the damping time tau; along the bond, so it conserves
// momentum and only removes energy. c is the bond's shear weight at this end.
template <typename T>
PEC_HD inline T pd_damping_state(T shear, T m_p, T c, T delta, T x, T rate, T tau) {
  return (T(15) * shear * c / m_p) * pd_influence(delta, x) * tau * rate;
}

// Per-bond plasticity: the elastic part of the deviatoric extension is held within
// +-yield_stretch * x; beyond it the bond flows (return mapping on e^p).
template <typename T>
PEC_HD inline T pd_plastic_update(T theta_p, T x, T e, T plastic, T yield_stretch) {
  const T ed = e - theta_p * x / T(3);
  const T limit = yield_stretch * x;
  const T elastic = ed - plastic;
  if (elastic > limit) return ed - limit;
  if (elastic < -limit) return ed + limit;
  return plastic;
}

// One end of a bond as the pair force needs it: the particle's weighted volume m, the
// bond's weights a, c at this end, the particle's dilation theta and moment D, this end's
// plastic extension, and for a porous particle its softening s (Eq. 13) and swelling strain
// theta^PEC (Eq. 14); 1 and 0 when dry.
template <typename T>
struct PdBondEnd {
  T m, a, c, theta, d, plastic, soft, swell;
};

// The scalar t_pq + t_qp of a bond of rest length x, extension e and extension rate
// de/dt = rate (Eq. 9 at each end's softened moduli, plus each end's bond damping).
template <typename T>
PEC_HD inline T pd_bond_state(const SolidTable<T>& mp, const PdBondEnd<T>& p,
                              const SolidTable<T>& mq, const PdBondEnd<T>& q, T x, T e, T rate) {
  T t = pd_force_state(mp.bulk * p.soft, mp.shear * p.soft, p.m, p.a, p.c, p.d, p.theta, mp.horizon,
                       x, e, p.plastic, p.swell) +
        pd_force_state(mq.bulk * q.soft, mq.shear * q.soft, q.m, q.a, q.c, q.d, q.theta, mq.horizon,
                       x, e, q.plastic, q.swell);
  if (mp.damping_time > T(0) || mq.damping_time > T(0))
    t += pd_damping_state(mp.shear * p.soft, p.m, p.c, mp.horizon, x, rate, mp.damping_time) +
         pd_damping_state(mq.shear * q.soft, q.m, q.c, mq.horizon, x, rate, mq.damping_time);
  return t;
}

}  // namespace pec
