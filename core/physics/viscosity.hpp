#pragma once
// Laplacian viscosity of Monaghan (2005, Eq. 6.x) / Morris et al. (1997) as written by
// Ihmsen et al. (2014, "SPH Fluids in Computer Graphics", Eq. 12), in pairwise form:
//   F_ij = 2 (d + 2) mu_ij V_i V_j (v_ij . x_ij) / (|x_ij|^2 + 0.01 h^2) gradW_ij,
// antisymmetric in i and j, so fluid-fluid viscosity conserves linear momentum exactly where
// viscous_limit leaves both particles their whole change (everywhere but at a splash whose
// step is near the viscous bound). V are current volumes V^0 / gamma, mu_ij the mean of the two
// dynamic viscosities.

#include "core/math.hpp"

namespace pec {

template <typename T>
PEC_HD inline Vec3<T> viscous_pair_force(T mu_ij, T vol_i, T vol_j, const Vec3<T>& x_ij,
                                         const Vec3<T>& v_ij, const Vec3<T>& gradW_ij, T h) {
  constexpr T kDim = 3;
  const T s = dot(v_ij, x_ij) / (norm2(x_ij) + T(0.01) * h * h);
  return (T(2) * (kDim + T(2)) * mu_ij * vol_i * vol_j * s) * gradW_ij;
}

// The pair's rate c_ij [kg/s]: F_ij = -c_ij (v_ij . e_ij) e_ij with e_ij = x_ij / |x_ij|, so
// explicit viscosity moves i by dt / m_i sum_j c_ij along its pairs at most; that sum is the
// operator's diagonal, the Gershgorin bound on its largest rate.
template <typename T>
PEC_HD inline T viscous_pair_rate(T mu_ij, T vol_i, T vol_j, const Vec3<T>& x_ij,
                                  const Vec3<T>& gradW_ij, T h) {
  constexpr T kDim = 3;
  const T xg = -dot(x_ij, gradW_ij);  // -r W'(r) >= 0
  return T(2) * (kDim + T(2)) * mu_ij * vol_i * vol_j * xg / (norm2(x_ij) + T(0.01) * h * h);
}

// The share of its explicit viscous change a particle takes, from its pairs' rate sum
// `rate` = sum_j c_ij with the volumes V^0 / gamma and the same sum `rest_rate` with the rest
// volumes V^0 (the operator of a lattice at rest, which choose_time_step's dt <= 0.0625
// (h / 2)^2 rho / mu keeps stable: its largest dt lambda is ~0.9 of the 2 allowed): 1 unless
// `rate` exceeds both `rest_rate` and m_i / (2 dt); then what brings it to the larger of the
// two. Why: a splash's particle reads gamma << 1 from its truncated kernel and V^0 / gamma
// makes its pairs' rates grow as 1 / gamma^2, beyond anything the step bound saw: at the
// bound an isolated pair (gamma 0.4) would reverse its relative velocity (to -0.81 u) each step
// (the stability suite's viscosity_100 threw 97 particles out of its tank). At m_i / (2 dt) a
// lone pair at most reaches its mean velocity, the limit of an implicit step. A particle in
// the bulk (rate ~ rest_rate) and every particle whose step is far from the viscous bound
// (water: rate << m / (2 dt)) keep their whole change; where it acts the pair's forces no
// longer balance exactly.
template <typename T>
PEC_HD inline T viscous_limit(T rate, T rest_rate, T mass, T dt) {
  const T half = T(0.5) * mass / dt;
  const T cap = rest_rate > half ? rest_rate : half;
  return rate > cap ? cap / rate : T(1);
}

// A fluid particle's viscous sum over its fluid and wall pairs: the force and the two rate
// sums viscous_limit reads, so that every backend site adds a pair the same way. vol_* are the
// current volumes V^0 / gamma (a wall's its own volume), rest_* the rest volumes V^0.
template <typename T>
struct ViscousSum {
  Vec3<T> force;
  T rate = 0, rest_rate = 0;
  PEC_HD void add(T mu_ij, T vol_i, T vol_j, T rest_i, T rest_j, const Vec3<T>& x_ij,
                  const Vec3<T>& v_ij, const Vec3<T>& gradW_ij, T h) {
    if (!(mu_ij > T(0))) return;
    force += viscous_pair_force(mu_ij, vol_i, vol_j, x_ij, v_ij, gradW_ij, h);
    rate += viscous_pair_rate(mu_ij, vol_i, vol_j, x_ij, gradW_ij, h);
    rest_rate += viscous_pair_rate(mu_ij, rest_i, rest_j, x_ij, gradW_ij, h);
  }
  // The acceleration of a particle of mass m stepping dt, viscous_limit applied.
  PEC_HD Vec3<T> acceleration(T mass, T dt) const {
    return viscous_limit(rate, rest_rate, mass, dt) * force / mass;
  }
};

// XSPH (Schechter & Bridson 2012, Eq. 8): v_i += eps sum_j V_ij (v_j - v_i) W_ij, a filter that
// removes particle-scale velocity noise inviscid SPH cannot dissipate. Written with the pair
// volume V_ij = (V_i + V_j)/2 and the mass weight 2 m_j / (m_i + m_j), so that
// m_i dv_i = -m_j dv_j for every pair: it conserves momentum exactly.
template <typename T>
PEC_HD inline Vec3<T> xsph_pair_term(T m_i, T m_j, T vol_ij, const Vec3<T>& v_ji, T W_ij) {
  return (T(2) * m_j / (m_i + m_j) * vol_ij * W_ij) * v_ji;
}

// The share of fluid particle f that XSPH smooths toward a wall or solid particle: f's
// residual (free) part r_f (Eq. 18; 1 without porous bodies). Absorbed fluid moves against
// the matrix by Eq. (8)'s pore drag (implicit, a rate per second); a velocity filter toward
// the matrix, or toward a wall beside the pores, at every step adds a drag of rate
// ~eps sum V W / dt on top, growing as the step shrinks: the `darcy` column drained 1.5, 2.6
// and 5.3 % slow at dt = 2.9, 1.4 and 0.7 ms with it, 2e-5 without (docs/physics.md, XSPH).
// `residual` is null without porous bodies (all fluid is free).
template <typename T>
PEC_HD inline T xsph_free_share(const T* residual, std::int64_t f) {
  return residual ? residual[f] : T(1);
}

// XSPH toward a wall particle b (static or kinematic): weight V_b W_ib, no reaction.
template <typename T>
PEC_HD inline Vec3<T> xsph_wall_term(T vol_b, const Vec3<T>& v_bi, T W_ib) {
  return (vol_b * W_ib) * v_bi;
}

}  // namespace pec
