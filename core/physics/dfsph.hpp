#pragma once
// Pointwise formulas of the volume-based DFSPH of pecsph (docs/physics.md, "Pressure solve").
// The pressure force on i from a fluid neighbour j is
//   F_ij = -V_i^0 V_j^0 (kappa_i + kappa_j) gradW_ij,           kappa = p / gamma^2,
// (seed Eq. 17 for dry fluid, V_R = V^0, with Y = gamma^2), and from a wall particle b
//   F_ib = -V_i^0 V_b kappa_i gradW_ib                            (Akinci et al. 2012).
// The DFSPH factor follows from asking one Jacobi update of kappa_i to remove the error of i:
//   alpha_i = 1 / ( |sum_j V_j gradW_ij|^2 / rho0_i + sum_{j fluid} V_i V_j / rho0_j |gradW_ij|^2
//   ).

#include "core/math.hpp"

namespace pec {

template <typename T>
PEC_HD inline T dfsph_factor(const Vec3<T>& sum_grad, T sum_grad2_over_rho, T rho0_i) {
  const T denom = norm2(sum_grad) / rho0_i + sum_grad2_over_rho;
  return denom > T(1e-12) * sum_grad2_over_rho && denom > T(0) ? T(1) / denom : T(0);
}

// A wall particle's stiffness under solver.wall_pressure "extrapolated": the Shepard mean
// sum_f V_f W_bf kappa_f / sum_f V_f W_bf over its fluid neighbours (Adami et al. 2012,
// without the body-force term), 0 with none. A fluid particle i then feels the wall
// particle b with kappa_i + kappa_b, as a fluid neighbour with kappa_i + kappa_j
// (docs/physics.md, "Boundaries"); Akinci et al.'s kappa_i alone leaves a fluid particle
// beside a wall pushed into it by its neighbours' kappa_j.
template <typename T>
PEC_HD inline T extrapolated_wall_stiffness(T weighted, T weight) {
  return weight > T(0) ? weighted / weight : T(0);
}

// Stiffness that removes a compression error `err` (gamma* - 1) over one step dt.
template <typename T>
PEC_HD inline T density_kappa(T err, T alpha, T dt) {
  return err * alpha / (dt * dt);
}

// Stiffness that removes a compression rate `dgamma` (dgamma/dt) over one step dt.
template <typename T>
PEC_HD inline T divergence_kappa(T dgamma, T alpha, T dt) {
  return dgamma * alpha / dt;
}

// The density solve's stiffness increment for one particle. `jacobi` = alpha e / dt^2 for
// the signed predicted compression e = gamma* - 1; `total` the current total, `previous`
// the total one iteration earlier. The new total is
//   clamped:   total + omega max(jacobi, 0)           (monotone: Bender & Koschier 2017)
//   projected: max(total + omega jacobi, 0)            (projected Jacobi on the complementarity
//              kappa >= 0, e <= 0, kappa e = 0: a free surface may expand, an overshooting
//              warm start is taken back)
// and, when cheb != 1, the Chebyshev semi-iterative step of Wang (2015) between the Jacobi
// target and the previous iterate, projected again.
template <typename T>
PEC_HD inline T density_stiffness_increment(T jacobi, T total, T previous, T omega, T cheb,
                                            bool projected) {
  if (!projected) return omega * (jacobi < T(0) ? T(0) : jacobi);
  T t = total + omega * jacobi;
  t = t < T(0) ? T(0) : t;
  if (cheb != T(1)) {
    t = cheb * (t - previous) + previous;
    t = t < T(0) ? T(0) : t;
  }
  return t - total;
}

// The part of e that the density solve counts as error: compression always, expansion only
// where the particle is under pressure (projected scheme).
template <typename T>
PEC_HD inline T density_residual(T e, T total, bool projected) {
  if (projected && total > T(0)) return e < T(0) ? -e : e;
  return e < T(0) ? T(0) : e;
}

// The bounded warm start of the density solve (docs/physics.md, "Warm start"): particle i
// starts from beta min(m_i, <m>_i), m_i = min(T_i^(n-1), T_i^(n-2)) the smaller of its last
// two totals and <m>_i the kernel-weighted mean of m over i and its fluid neighbours. The
// time minimum forgets a push that acted in one step only (an impact), the neighbourhood
// mean lowers a peak of the layer-alternating mode the solve cannot see, and the bound by
// m_i keeps a particle whose own total was low (a thinning front) from being pushed again.
template <typename T>
PEC_HD inline T warm_start_minimum(T last_total, T prior_total) {
  return last_total < prior_total ? last_total : prior_total;
}

template <typename T>
PEC_HD inline T bounded_warm_start(T beta, T own_minimum, T weighted_sum, T weight_sum) {
  const T mean = weight_sum > T(0) ? weighted_sum / weight_sum : own_minimum;
  return beta * (mean < own_minimum ? mean : own_minimum);
}

// Chebyshev weights (Wang 2015): w_0 = 1, w_1 = 2 / (2 - rho^2), w_k = 4 / (4 - rho^2 w_{k-1}).
inline double chebyshev_weight(int k, double rho, double previous) {
  if (rho <= 0 || k == 0) return 1.0;
  if (k == 1) return 2.0 / (2.0 - rho * rho);
  return 4.0 / (4.0 - rho * rho * previous);
}

// Fewer neighbours than this: a free-surface particle, whose divergence is not corrected
// (Bender & Koschier 2017 use 20 for h = 2 spacing; scaled here with the support volume).
inline int free_surface_neighbor_threshold(double support_factor) {
  return static_cast<int>(0.6 * 4.0 / 3.0 * kPi * support_factor * support_factor * support_factor);
}

}  // namespace pec
