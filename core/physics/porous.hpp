#pragma once
// Pointwise laws of the porous solid (seed Sec. 4.1): each porous particle is a
// representative elementary volume with porosity phi and saturation S_p,k (the fraction of its
// pore volume that phase k fills). docs/physics.md, "Porous solid", maps each to its equation.

#include <cmath>

#include "core/math.hpp"

namespace pec {

// Eq. (12): p^D = p_0 sum_k S_p,k - (theta_p - theta_PEC) M. The mechanical part counts the
// dilation away from the swollen rest state: a body that swelled freely has no extra pore
// pressure, one squeezed below it (theta < theta_PEC) presses its pores (Fig. 16).
template <typename T>
PEC_HD inline T pore_pressure(T p0, T saturation_sum, T theta, T theta_pec, T compressibility) {
  return p0 * saturation_sum - (theta - theta_pec) * compressibility;
}

// Eq. (16): phi = min(1, phi_0 exp(r' (p^D - p_0))), and at least 1e-6 of phi_0 (the
// exponential cannot reach 0, but can underflow; a REV keeps some pore space).
template <typename T>
PEC_HD inline T porosity(T phi0, T change, T pore_p, T p0) {
  const T phi = phi0 * std::exp(change * (pore_p - p0));
  const T floor = T(1e-6) * phi0;
  return phi < floor ? floor : (phi < T(1) ? phi : T(1));
}

// Eq. (15), Kozeny-Carman: kappa(phi) = phi^3 (1 - phi_0)^2 / (phi_0^3 (1 - phi)^2). Both
// porosities are capped at 0.999: the formula's pole at phi = 1 carries no meaning, and a
// medium of rest porosity 1 (the microscale model's cavities) then has kappa = 1 at rest.
template <typename T>
PEC_HD inline T kozeny_carman(T phi, T phi0) {
  const T p = phi < T(0.999) ? phi : T(0.999);
  const T q = phi0 < T(0.999) ? phi0 : T(0.999);
  const T a = T(1) - q, b = T(1) - p;
  return (p * p * p * a * a) / (q * q * q * b * b);
}

// Eq. (13), read as softening: a_p = a_0 s, b_p = b_0 s with s = 1 - sum_k eps^s_k S_p,k
// (the paper's a_0 sum_k eps^s_k S_p,k would leave a dry body without stiffness), never
// below min_stiffness.
template <typename T>
PEC_HD inline T softening_factor(const T* eps_s, const T* saturation, int phases, T min_stiffness) {
  T s = T(1);
  for (int k = 0; k < phases; ++k) s -= eps_s[k] * saturation[k];
  return s > min_stiffness ? s : min_stiffness;
}

// Eq. (14), second term: theta^PEC = sum_k eps^e_k S_p,k, the swelling strain: the stress-free
// dilation of the wet solid.
template <typename T>
PEC_HD inline T swelling_dilation(const T* eps_e, const T* saturation, int phases) {
  T t = 0;
  for (int k = 0; k < phases; ++k) t += eps_e[k] * saturation[k];
  return t;
}

// Eq. (17)-(18), saturation-aware: the share of a porous particle's volume that excludes
// fluid particle f. Its skeleton, (1 - phi) V_p, excludes every fluid; its pores, phi V_p,
// only f's residual (free) part, V_R / V_f = r_f. So free fluid meets a porous particle as a
// solid one (weight 1), and absorbed fluid (r_f = 0) fills the pores until the fluid's own
// volume plus the skeleton's reaches rest density: pore fluid is incompressible at the
// pores' volume and carries pressure through a saturated matrix.
template <typename T>
PEC_HD inline T matrix_weight(T residual_f, T phi_p) {
  return (T(1) - phi_p) + phi_p * residual_f;
}

// Eq. (8), M^pore, as the pores' resistance: the drag rate [1/s] of absorbed phase k toward
// the matrix, psi_st plus Darcy's eta phi / (rho_k k kappa) (the momentum form of Eq. 3);
// psi_st alone for a phase the medium does not let through (k = 0).
template <typename T>
PEC_HD inline T pore_drag_rate(T psi_st, T eta, T phi, T rho_k, T permeability, T kappa) {
  return permeability > T(0) ? psi_st + eta * phi / (rho_k * permeability * kappa) : psi_st;
}

// The Laplacian weight of a pair, F_ij = -2 x_ij . gradW_ij / (|x_ij|^2 + 0.01 h^2) >= 0
// (Brookshaw): sum_j V_j (p_i - p_j) F_ij approximates -lap p at i.
template <typename T>
PEC_HD inline T laplacian_weight(const Vec3<T>& x_ij, const Vec3<T>& grad_w, T h) {
  return T(-2) * dot(x_ij, grad_w) / (norm2(x_ij) + T(0.01) * h * h);
}

// Eq. (10)-(11) as a pairwise Darcy law between fluid particle f and porous neighbour p:
// the rate at which phase k of f is absorbed (> 0) or released (< 0),
//   dS_f,k/dt = (k_p,k / eta_k) kappa(phi_p) V_p F_fp (p_0 - p^D_p) w,
// with Eq. (10)'s weight w = R_f,k + S_p,k while the pores draw fluid in (p^D_p < p_0) and
// w = S_f,k while they press it out (only absorbed fluid can leave). docs/physics.md says why
// the fluid side is p_0 rather than p_0 R_f,k.
template <typename T>
PEC_HD inline T absorption_rate(T mobility, T kappa, T vol_p, T weight, T p0, T pore_p,
                                T residual_fk, T sat_pk, T sat_fk) {
  const T dp = p0 - pore_p;
  const T w = dp > T(0) ? residual_fk + sat_pk : sat_fk;
  return mobility * kappa * vol_p * weight * dp * w;
}

}  // namespace pec
