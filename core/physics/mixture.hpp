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

}  // namespace pec
