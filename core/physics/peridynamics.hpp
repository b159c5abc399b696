#pragma once
// Ordinary state-based peridynamics, the linear peridynamic solid (LPS) of Silling et al.
// (2007) with per-bond plasticity and fracture: the elastic force of the seed paper's Eq. (9)
// (Chen et al. 2018; Madenci & Oterkus 2014) in the form whose constants follow directly
// from the bulk and shear moduli. For a bond p -> q with rest vector xi = x0_q - x0_p,
// x = |xi|, deformed length y, extension e = y - x, influence omega = h / x (the paper's w):
//   m_p     = sum_q omega x^2 V_q                                  weighted volume
//   theta_p = (3 / m_p) sum_q omega x e V_q                        dilation, Eq. (14)
//   e^d     = e - theta_p x / 3                                     deviatoric extension
//   t_pq    = (3 K theta_p / m_p) omega x + (15 mu / m_p) omega (e^d - e^p)     Eq. (9)
//   f_p     = sum_q (t_pq + t_qp) M_pq V_q,  M_pq = (x_q - x_p) / y              [N/m^3]
// Each pair's force is equal, opposite and along the bond: linear and angular momentum are
// conserved exactly. docs/physics.md ("Solid") derives K, mu from E, nu and maps Eq. (9).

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

// One bond's contribution to theta_p (before the factor 3 / m_p); e its extension.
template <typename T>
PEC_HD inline T pd_dilation_term(T h, T x, T e, T volume_q) {
  return pd_influence(h, x) * x * e * volume_q;
}

// Scalar force state t_pq of Eq. (9); c_p is the particle's shear factor (below). A porous
// particle's swelling strain theta_pec (Eq. 14) shifts the stress-free dilation of the
// isotropic term: a uniform stretch with theta_p = theta_pec carries no force (its
// deviatoric extension is zero too).
template <typename T>
PEC_HD inline T pd_force_state(T bulk, T shear, T m_p, T c_p, T theta_p, T h, T x, T e, T plastic,
                               T theta_pec = T(0)) {
  const T w = pd_influence(h, x);
  const T ed = e - theta_p * x / T(3);
  return (T(3) * bulk * (theta_p - theta_pec) / m_p) * w * x +
         (T(15) * shear * c_p / m_p) * w * (ed - plastic);
}

// The constant 15 mu / m of the deviatoric term is the continuum sphere's; a truncated bond
// set (a surface) has other angular moments. c_p makes the deviatoric strain energy of p
// right on average over every direction: summed over an orthonormal basis E_k of the
// traceless strains (E:E = 1), the energy (15 mu c_p / 2 m_p) sum_q omega (e^d)^2 V_q must be
// mu sum_k E_k:E_k = 5 mu, so c_p = 2 m_p / (3 S), S = sum_k sum_q omega (e^d_q(E_k))^2 V_q.
// In the continuum and in a full lattice neighbourhood c_p = 1. `bonds` holds the rest
// bond vectors x0_q - x0_p with V_q.
template <typename T, typename Bonds>
inline T pd_shear_factor(T h, T m_p, const Bonds& bonds) {
  const T r2 = T(1) / std::sqrt(T(2)), r6 = T(1) / std::sqrt(T(6));
  const T basis[5][3][3] = {{{0, r2, 0}, {r2, 0, 0}, {0, 0, 0}},
                            {{0, 0, 0}, {0, 0, r2}, {0, r2, 0}},
                            {{0, 0, r2}, {0, 0, 0}, {r2, 0, 0}},
                            {{r2, 0, 0}, {0, -r2, 0}, {0, 0, 0}},
                            {{r6, 0, 0}, {0, r6, 0}, {0, 0, -2 * r6}}};
  T sum = 0;
  for (const auto& E : basis) {
    auto extension = [&](const Vec3<T>& xi) {
      T e = 0;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) e += xi[a] * E[a][b] * xi[b];
      return e / norm(xi);
    };
    T theta = 0;
    for (const auto& [xi, vol] : bonds) theta += pd_dilation_term(h, norm(xi), extension(xi), vol);
    theta *= T(3) / m_p;
    for (const auto& [xi, vol] : bonds) {
      const T x = norm(xi);
      const T ed = extension(xi) - theta * x / T(3);
      sum += pd_influence(h, x) * ed * ed * vol;
    }
  }
  return sum > 0 ? T(2) * m_p / (T(3) * sum) : T(1);
}

// Bond damping (Kelvin-Voigt): the deviatoric stiffness acting on the extension rate
// de/dt = (v_q - v_p) . M times the damping time tau; along the bond, so it conserves
// momentum and only removes energy.
template <typename T>
PEC_HD inline T pd_damping_state(T shear, T m_p, T c_p, T delta, T x, T rate, T tau) {
  return (T(15) * shear * c_p / m_p) * pd_influence(delta, x) * tau * rate;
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

// One end of a bond as the pair force needs it: the particle's weighted volume m, shear
// factor c, dilation theta, this end's plastic extension, and for a porous particle its
// softening s (Eq. 13) and swelling strain theta^PEC (Eq. 14); 1 and 0 when dry.
template <typename T>
struct PdBondEnd {
  T m, c, theta, plastic, soft, swell;
};

// The scalar t_pq + t_qp of a bond of rest length x, extension e and extension rate
// de/dt = rate (Eq. 9 at each end's softened moduli, plus each end's bond damping).
template <typename T>
PEC_HD inline T pd_bond_state(const SolidTable<T>& mp, const PdBondEnd<T>& p,
                              const SolidTable<T>& mq, const PdBondEnd<T>& q, T x, T e, T rate) {
  T t = pd_force_state(mp.bulk * p.soft, mp.shear * p.soft, p.m, p.c, p.theta, mp.horizon, x, e,
                       p.plastic, p.swell) +
        pd_force_state(mq.bulk * q.soft, mq.shear * q.soft, q.m, q.c, q.theta, mq.horizon, x, e,
                       q.plastic, q.swell);
  if (mp.damping_time > T(0) || mq.damping_time > T(0))
    t += pd_damping_state(mp.shear * p.soft, p.m, p.c, mp.horizon, x, rate, mp.damping_time) +
         pd_damping_state(mq.shear * q.soft, q.m, q.c, mq.horizon, x, rate, mq.damping_time);
  return t;
}

}  // namespace pec
