#pragma once
// Pointwise formulas of the multiphase mixture (Xu et al. 2023, the fluid of the seed paper's
// Eq. 5 and 7). docs/physics.md, "Mixture", derives them and maps each to its equation.
// Fractions alpha_k of a particle sum to 1; its mixture velocity is the volume average
// v = sum_k alpha_k v_k (the velocity whose divergence the pressure solve removes), its mass
// m = rho_m V^0 with rho_m = sum_k alpha_k rho_k.

#include <cmath>

#include "core/math.hpp"

namespace pec {

// rho_m = sum_k alpha_k rho_k (seed Sec. 5.1).
template <typename T>
PEC_HD inline T mixture_density(const T* alpha, const T* rho, int phases) {
  T r = 0;
  for (int k = 0; k < phases; ++k) r += alpha[k] * rho[k];
  return r;
}

// Xu et al.'s share of the mixture pressure acceleration a_p = -grad p / rho_m that phase k
// takes: f_k = (1 - d) + d rho_m / rho_k (d = drift = 1 - C_d). sum_k alpha_k rho_k f_k =
// rho_m, so the phase momenta gain exactly the pressure force.
template <typename T>
PEC_HD inline T phase_pressure_factor(T rho_m, T rho_k, T drift) {
  return (T(1) - drift) + drift * rho_m / rho_k;
}

// The pressure mobility beta = sum_k alpha_k f_k / rho_m = (1 - d) / rho_m + d sum_k
// alpha_k / rho_k: the volume-averaged velocity changes by beta times the pressure force per
// volume. The DFSPH factor and velocity update use it where one phase has 1 / rho_0, so the
// solve removes the divergence of the velocity the phases end up with (1 / rho_0 for one
// phase or no drift).
template <typename T>
PEC_HD inline T pressure_mobility(const T* alpha, const T* rho, int phases, T drift) {
  T inv = 0;
  for (int k = 0; k < phases; ++k) inv += alpha[k] / rho[k];
  return (T(1) - drift) / mixture_density(alpha, rho, phases) + drift * inv;
}

// The part of a solve's mixture velocity change dv that phase k takes: v_k += s_k dv with
// s_k = f_k / (rho_m beta); sum_k alpha_k s_k = 1.
template <typename T>
PEC_HD inline T phase_pressure_share(T rho_m, T beta, T rho_k, T drift) {
  return phase_pressure_factor(rho_m, rho_k, drift) / (rho_m * beta);
}

// Drift flux of one phase into particle i from neighbour j, as a change of alpha_ik:
//   d alpha_ik = -dt V_j (alpha_ik u_ik + alpha_jk u_jk) . gradW_ij,      u = v_k - v,
// the SPH form of d alpha_k/dt = -div(alpha_k u_k) (Xu et al. 2023). V_i times it is the
// negative of V_j times j's change: the phase volume moves, it is never made.
template <typename T>
PEC_HD inline T drift_fraction_change(T dt, T vol_j, const Vec3<T>& flux_i, const Vec3<T>& flux_j,
                                      const Vec3<T>& grad_w) {
  return -dt * vol_j * dot(flux_i + flux_j, grad_w);
}

// Diffusion of one phase into i from j: d alpha_ik = 2 D dt V_j (alpha_ik - alpha_jk)
// (x_ij . gradW_ij) / (|x_ij|^2 + 0.01 h^2), Brookshaw's Laplacian of D lap alpha; also
// antisymmetric in V alpha.
template <typename T>
PEC_HD inline T diffusion_fraction_change(T dt, T diffusion, T vol_j, T alpha_i, T alpha_j,
                                          const Vec3<T>& x_ij, const Vec3<T>& grad_w, T h) {
  return T(2) * diffusion * dt * vol_j * (alpha_i - alpha_j) * dot(x_ij, grad_w) /
         (norm2(x_ij) + T(0.01) * h * h);
}

// One pair's fraction changes d_k of every phase of particle i from neighbour j (drift and
// diffusion, Eq. 5's transport), one phase closing the sum: d_c = -sum_(k != c) d_k, c the
// phase with the most volume in the pair (the largest alpha_ik + alpha_jk, the same for the
// pair seen from j, so each pair keeps its antisymmetry in V alpha). In exact arithmetic d_c
// is its own value (sum_k alpha_k (v_k - v) = 0 with v the volume average, sum_k (alpha_ik -
// alpha_jk) = 0). In float the drift terms' sum is otherwise the cancellation of sum_k alpha_k
// (v_k - v) at the scale of |v|, which took sum_k alpha_k 4.9e-5 (820 roundoffs) off 1 in
// `phase_bounds` at its full size; closing with the dominant phase puts the rounding where it
// is smallest relative to the fraction (closing with a trace phase gave an air particle's few
// ppm of water a noisy velocity). `u_*` are the phases' velocities v_k, `v_*` the mixtures'.
template <typename T>
PEC_HD inline void pair_fraction_changes(T dt, T diffusion, bool drift, T vol_j, const T* alpha_i,
                                         const Vec3<T>* u_i, const Vec3<T>& v_i, const T* alpha_j,
                                         const Vec3<T>* u_j, const Vec3<T>& v_j,
                                         const Vec3<T>& x_ij, const Vec3<T>& grad_w, T h,
                                         int phases, T* d) {
  int closing = 0;
  for (int k = 1; k < phases; ++k)
    if (alpha_i[k] + alpha_j[k] > alpha_i[closing] + alpha_j[closing]) closing = k;
  T sum = 0;
  for (int k = 0; k < phases; ++k) {
    if (k == closing) continue;
    T c = 0;
    if (drift)
      c = drift_fraction_change(dt, vol_j, alpha_i[k] * (u_i[k] - v_i), alpha_j[k] * (u_j[k] - v_j),
                                grad_w);
    if (diffusion > T(0))
      c += diffusion_fraction_change(dt, diffusion, vol_j, alpha_i[k], alpha_j[k], x_ij, grad_w, h);
    d[k] = c;
    sum += c;
  }
  d[closing] = -sum;
}

// Interphase drag (M^I of Eq. 7): M_k = -c alpha_k (v_k - v), c = rho_m / tau, v the
// mixture (volume-averaged) velocity. sum_k M_k = 0 because sum_k alpha_k (v_k - v) = 0, so
// it moves no momentum; a phase of density rho_k relaxes at the rate c / rho_k, so light
// phases follow the mixture closely and dense ones lag (as Stokes drag, tau ~ rho_k d^2/mu).
// Backward Euler over dt, solved exactly: v' = sum_k w_k v_k / sum_k w_k with
// w_k = alpha_k rho_k / (rho_k + c dt), then v_k' = (rho_k v_k + c dt v') / (rho_k + c dt).
// Updates vk in place and returns v'. Unconditionally stable; conserves sum alpha_k rho_k v_k.
template <typename T>
PEC_HD inline Vec3<T> interphase_drag(const T* alpha, const T* rho, Vec3<T>* vk, int phases,
                                      T rho_m, T dt, T relaxation_time) {
  const T cdt = rho_m / relaxation_time * dt;
  Vec3<T> num;
  T den = 0;
  for (int k = 0; k < phases; ++k) {
    const T w = alpha[k] * rho[k] / (rho[k] + cdt);
    num += w * vk[k];
    den += w;
  }
  const Vec3<T> v = num / den;
  for (int k = 0; k < phases; ++k) vk[k] = (rho[k] * vk[k] + cdt * v) / (rho[k] + cdt);
  return v;
}

// One particle's mixture properties from its fractions: rest density rho_m, the density the
// pressure solve sees (1 / beta) and the viscosity sum_k alpha_k mu_k.
template <typename T>
PEC_HD inline void mixture_properties(const T* alpha, const T* rho, const T* mu, int phases,
                                      T drift, T& rho_m, T& rho_solve, T& mu_m) {
  rho_m = mixture_density(alpha, rho, phases);
  rho_solve = T(1) / pressure_mobility(alpha, rho, phases, drift);
  mu_m = mixture_density(alpha, mu, phases);
}

// sum_k alpha_k rho_k v_k / rho_m: the velocity that carries the particle's momentum.
template <typename T>
PEC_HD inline Vec3<T> mass_averaged_velocity(const T* alpha, const T* rho, const Vec3<T>* vk,
                                             int phases, T rho_m) {
  Vec3<T> v;
  for (int k = 0; k < phases; ++k) v += (alpha[k] * rho[k]) * vk[k];
  return v / rho_m;
}

// Adds the change of the mixture velocity v since the phases were last in step to every
// phase (a change that acts on all phases alike), so sum_k alpha_k v_k = v again.
template <typename T>
PEC_HD inline void follow_mixture_velocity(const T* alpha, Vec3<T>* vk, int phases,
                                           const Vec3<T>& v) {
  Vec3<T> v_phases;
  for (int k = 0; k < phases; ++k) v_phases += alpha[k] * vk[k];
  const Vec3<T> dv = v - v_phases;
  for (int k = 0; k < phases; ++k) vk[k] += dv;
}

// The split of a pressure solve's change of the mixture velocity (v - sum_k alpha_k v_k) to
// the phases, v_k += s_k dv; returns the new mixture velocity.
template <typename T>
PEC_HD inline Vec3<T> split_pressure_change(const T* alpha, const T* rho, Vec3<T>* vk, int phases,
                                            const Vec3<T>& v, T rho_m, T rho_solve, T drift) {
  Vec3<T> v_phases;
  for (int k = 0; k < phases; ++k) v_phases += alpha[k] * vk[k];
  const Vec3<T> dv = v - v_phases;
  const T beta = T(1) / rho_solve;
  Vec3<T> out;
  for (int k = 0; k < phases; ++k) {
    vk[k] += phase_pressure_share(rho_m, beta, rho[k], drift) * dv;
    out += alpha[k] * vk[k];
  }
  return out;
}

// The Sec. 5.2 test of one particle's predicted transport (outflow `out` <= 0, inflow `in`
// >= 0 per phase): it is flagged when the outflow alone would take a fraction below what it
// must keep (`held`: absorbed fluid, which does not drift; null for none), or when a
// fraction would change by more than max_change. Testing the outflow alone keeps the new
// phase velocity a convex combination (apply_phase_transport).
template <typename T>
PEC_HD inline bool transport_flagged(const T* alpha, const T* out, const T* in, const T* held,
                                     int phases, T max_change) {
  for (int k = 0; k < phases; ++k) {
    const T change = out[k] + in[k];
    if (alpha[k] + out[k] < (held ? held[k] : T(0)) ||
        (change < T(0) ? -change : change) > max_change)
      return true;
  }
  return false;
}

// Applies an unflagged particle's transport: alpha_k = (alpha_k + out) + in, and the phase
// momentum that stays plus the inflow's (`inflow` = sum of d alpha v_source) over the new
// fraction; a phase that emptied takes the mixture velocity v. Returns the new mixture
// velocity.
template <typename T>
PEC_HD inline Vec3<T> apply_phase_transport(T* alpha, Vec3<T>* vk, const T* out, const T* in,
                                            const Vec3<T>* inflow, int phases, const Vec3<T>& v) {
  Vec3<T> v_new;
  for (int k = 0; k < phases; ++k) {
    const T remain = alpha[k] + out[k];  // >= 0 (transport_flagged)
    alpha[k] = remain + in[k];
    const Vec3<T> momentum = remain * vk[k] + inflow[k];
    vk[k] = alpha[k] > T(0) ? momentum / alpha[k] : v;
    v_new += alpha[k] * vk[k];
  }
  return v_new;
}

}  // namespace pec
