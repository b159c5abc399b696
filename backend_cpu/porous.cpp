// The porous solid's per-particle state (seed Sec. 4.1, 5.1): saturation gathered from the
// absorbed fluid (Eq. 23), pore pressure (Eq. 12), softening and swelling (Eq. 13, 14) and
// porosity (Eq. 16). Formulas: core/physics/porous.hpp; choices: docs/physics.md.

#include "core/physics/porous.hpp"

#include <algorithm>
#include <cmath>

#include "backend_cpu/cpu_backend.hpp"
#include "core/kernels.hpp"

namespace pec::cpu {

// S_p,k = S^0_p,k + (1 / phi_p) sum_f S_f,k V_f W_pf: the pores' initial content plus the
// absorbed volume of phase k per unit volume around p, over the pore volume fraction (our
// reading of Eq. 23: a fraction of the pore volume, so that a full REV has S_p = 1 and
// more fluid raises p^D above p_0: saturation_from_fill). Returns the fill's total.
template <typename Real>
Real CpuBackend<Real>::gather_saturation(std::size_t p, const CubicSpline<Real>& kern,
                                         Real pore_fraction) {
  const int np = phases_;
  const PorousTable<Real>& m = porous_table_[material_[p]];
  Real* sp = &sat_[p * np];
  for (int k = 0; k < np; ++k) sp[k] = m.initial_saturation[k];
  if (nb_offset_.size() == x_.size() + 1)
    for_each_neighbor(p, [&](std::uint32_t f) {
      if (!is_fluid(f)) return;
      const Real w = volume_[f] * kern.W(norm(x_[p] - x_[f])) / pore_fraction;
      for (int k = 0; k < np; ++k) sp[k] += sat_[std::size_t(f) * np + k] * w;
    });
  return saturation_from_fill(sp, np);
}

// Eq. (23) as gather_saturation reads it, then p^D of Eq. (12).
template <typename Real>
void CpuBackend<Real>::pore_pressure() {
  if (model_ != PorousModel::Pec) return baseline_pore_pressure();
  const CubicSpline<Real> kern(h_);
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a) {
    const std::uint32_t p = solids_[a];
    if (!is_porous(p)) continue;
    const PorousTable<Real>& m = porous_table_[material_[p]];
    const Real shepard = m.microscale ? pore_shepard(p, kern) : Real(1);
    const Real fill = gather_saturation(p, kern, pore_fraction(m, porosity_[p], shepard));
    pore_p_[p] = pec_pore_pressure(m, shepard, fill, dilation_[p], swell_[p]);
  }
}

// Eq. (19)'s sum, as volumes: sum_pp V_pp W_p,pp over p itself and the pore particles of its
// medium (the solid particles of its body) within its support.
template <typename Real>
Real CpuBackend<Real>::pore_shepard(std::size_t p, const CubicSpline<Real>& kern) {
  Real sum = volume_[p] * kern.W(Real(0));
  if (nb_offset_.size() != x_.size() + 1) return sum;  // no lists yet: itself
  for_each_neighbor(p, [&](std::uint32_t q) {
    if (kind_[q] == kind_[p] && material_[q] == material_[p])
      sum += volume_[q] * kern.W(norm(x_[p] - x_[q]));
  });
  return sum;
}

template <typename Real>
void CpuBackend<Real>::set_pec_material(std::size_t p, bool with_porosity) {
  if (model_ != PorousModel::Pec) return set_baseline_material(p);
  const PorousTable<Real>& m = porous_table_[material_[p]];
  const Real* sp = &sat_[p * phases_];
  soft_[p] = wetted_stiffness(soft_[p], softening_factor(m.softening, sp, phases_, m.min_stiffness),
                              m.softening_recovers);                                    // Eq. (13)
  swell_[p] = swelling_dilation(m.swelling, sp, phases_);                               // Eq. (14)
  if (with_porosity) porosity_[p] = porosity(m.porosity0, m.change, pore_p_[p], m.p0);  // Eq. (16)
}

template <typename Real>
void CpuBackend<Real>::pec_material() {
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a)
    if (is_porous(solids_[a])) set_pec_material(solids_[a], true);
}

template <typename Real>
PhaseView<Real> CpuBackend<Real>::phases_of(std::size_t f) {
  const int np = phases_;
  return phase_view(np, np > 1 ? &frac_[f * np] : nullptr, phase_rho_.data(), phase_mu_.data(),
                    rho_[f], mu_[f], &v_[f], np > 1 ? &phase_v_[f * np] : nullptr);
}

template <typename Real>
void CpuBackend<Real>::set_residual(std::size_t f) {
  residual_[f] = residual_fraction(&sat_[f * phases_], phases_);  // Eq. (18)
}

template <typename Real>
void CpuBackend<Real>::darcy_flux(double dt_d) {
  const int np = phases_;
  const Real dt = static_cast<Real>(dt_d);
  if (model_ != PorousModel::Pec) return baseline_darcy_flux(dt);
  const Real limit = static_cast<Real>(params_.max_saturation_change());
  const CubicSpline<Real> kern(h_);
  const bool lists = nb_offset_.size() == x_.size() + 1;
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  absorption_rate_.assign(n * np, Real(0));
  if (!lists) return;
#pragma omp parallel for schedule(runtime)
  for (std::int64_t f = 0; f < n; ++f) {
    if (!is_fluid(f)) continue;
    const PhaseView<Real> fp = phases_of(static_cast<std::size_t>(f));
    const Real* sf = &sat_[std::size_t(f) * np];
    Real* rate = &absorption_rate_[f * np];
    unsigned held = 0;
    for_each_neighbor(f, [&](std::uint32_t p) {
      if (!is_porous(p)) return;
      const PorousTable<Real>& m = porous_table_[material_[p]];
      const V3 r = x_[f] - x_[p];
      held |= add_pair_absorption(
          m, fp, sf, &sat_[std::size_t(p) * np], volume_[p], laplacian_weight(r, kern.gradW(r), h_),
          kozeny_carman(porosity_[p], m.porosity0), pore_p_[p], pressure_[f], rate);
    });
    release_unheld(rate, sf, held, np, dt, limit);
  }
}

// Eq. (6) with the Sec. 5.2 rate limit (update_fluid_saturation). Ren 2021 has no such limit,
// only the bounds [0, alpha_k]; Yan 2016 keeps it as the stability bound its explicit
// diffusion needs (D dt / h^2 reaches 1 at k = 1e-7 m^2).
template <typename Real>
void CpuBackend<Real>::update_saturation(double dt_d) {
  const int np = phases_;
  const Real dt = static_cast<Real>(dt_d);
  const Real limit = ren() ? Real(1) : static_cast<Real>(params_.max_saturation_change());
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t f = 0; f < n; ++f) {
    if (!is_fluid(f)) continue;
    residual_[f] = update_fluid_saturation(&sat_[f * np], &absorption_rate_[f * np],
                                           np > 1 ? &frac_[f * np] : nullptr, np, dt, limit);
  }
}

// Eq. (8) on the absorbed part of each phase k of fluid particle f (mass rho_k V S_f,k):
//   capillary: a = psi_c (S / alpha) sum_p (1 - S_p,k) V_p gradW_fp, toward drier pores
//     (explicit; the porous neighbours take the opposite momentum, shared by kernel weight);
//   pore drag: force c_fk (v_s - v_k), c_fk = rho_k V S_f,k lambda, lambda = psi_st +
//     eta_k phi / (rho_k k kappa) (the Darcy resistance of the pores; docs/physics.md says
//     why this replaces the paper's psi_st S v_k), shared among the porous neighbours by the
//     Shepard weights w_fp = W_fp / sum_q W_fq.
// The drag is stiff (lambda reaches 1e5 1/s) and acts on both sides, so it is implicit on
// both: each porous particle first relaxes toward its fluids,
//   v_p' = (m_p v_p + sum_f w_fp b_fk v_fk) / (m_p + sum_f w_fp b_fk),
//   b_fk = dt c_fk m_fk / (m_fk + dt c_fk),
// then each fluid phase toward its solids, v_fk' = (m_fk v_fk + dt c_fk sum_p w_fp v_p') /
// (m_fk + dt c_fk). Both are convex combinations (unconditionally stable), and the momentum
// f gains, sum_p w_fp b_fk (v_p' - v_fk), is exactly what its solids lose.
template <typename Real>
void CpuBackend<Real>::darcy_momentum(double dt_d) {
  const int np = phases_;
  const Real dt = static_cast<Real>(dt_d);
  if (model_ != PorousModel::Pec) return baseline_darcy_momentum(dt);
  const CubicSpline<Real> kern(h_);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  if (nb_offset_.size() != x_.size() + 1) return;
  if (multiphase()) sync_phase_velocities();
  pore_coupling_.assign(n, PoreCoupling<Real>());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t f = 0; f < n; ++f) {
    if (!is_fluid(f) || residual_[f] >= Real(1)) continue;  // nothing absorbed
    PhaseView<Real> fp = phases_of(f);
    V3 cap[kMaxPhases];
    Real drag[kMaxPhases] = {0, 0, 0, 0}, wsum = 0;
    for_each_neighbor(f, [&](std::uint32_t p) {
      if (!is_porous(p)) return;
      const PorousTable<Real>& m = porous_table_[material_[p]];
      const V3 r = x_[f] - x_[p];
      pore_coupling_gather(m, fp, &sat_[std::size_t(p) * np], volume_[p], porosity_[p],
                           kozeny_carman(porosity_[p], m.porosity0), pore_p_[p], kern.W(norm(r)),
                           kern.gradW(r), cap, drag, wsum);
    });
    pore_coupling_[f] =
        pore_coupling_finish(fp, &sat_[std::size_t(f) * np], volume_[f], dt, cap, drag, wsum);
  }
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
  std::vector<V3>& v_new = acc_;  // scratch: the porous particles' new velocities
  relax_pores(v_new, kern, [&](std::uint32_t f, Real& weight, V3& momentum, Real& mass) {
    const PoreCoupling<Real>& pc = pore_coupling_[f];
    weight = pc.weight;
    momentum = pc.drag_momentum - pc.capillary_momentum;
    mass = pc.drag_mass;
  });
#pragma omp parallel for schedule(runtime)
  for (std::int64_t f = 0; f < n; ++f) {
    const PoreCoupling<Real>& pc = pore_coupling_[f];
    if (!is_fluid(f) || !(pc.weight > Real(0))) continue;
    V3 vs;
    for_each_neighbor(f, [&](std::uint32_t p) {
      if (is_porous(p)) vs += kern.W(norm(x_[f] - x_[p])) * v_new[p];
    });
    PhaseView<Real> fp = phases_of(f);
    const V3 v = pore_drag_relax(fp, pc, volume_[f], dt, vs / pc.weight);
    if (np > 1) v_[f] = v;
  }
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a) v_[solids_[a]] = v_new[solids_[a]];
}

template PhaseView<float> CpuBackend<float>::phases_of(std::size_t);
template PhaseView<double> CpuBackend<double>::phases_of(std::size_t);
template void CpuBackend<float>::set_residual(std::size_t);
template void CpuBackend<float>::darcy_flux(double);
template void CpuBackend<float>::update_saturation(double);
template void CpuBackend<float>::darcy_momentum(double);
template void CpuBackend<double>::set_residual(std::size_t);
template void CpuBackend<double>::darcy_flux(double);
template void CpuBackend<double>::update_saturation(double);
template void CpuBackend<double>::darcy_momentum(double);
template void CpuBackend<float>::set_pec_material(std::size_t, bool);
template void CpuBackend<double>::set_pec_material(std::size_t, bool);
template float CpuBackend<float>::gather_saturation(std::size_t, const CubicSpline<float>&, float);
template double CpuBackend<double>::gather_saturation(std::size_t, const CubicSpline<double>&,
                                                      double);
template void CpuBackend<float>::pore_pressure();
template void CpuBackend<float>::pec_material();
template void CpuBackend<double>::pore_pressure();
template void CpuBackend<double>::pec_material();

}  // namespace pec::cpu
