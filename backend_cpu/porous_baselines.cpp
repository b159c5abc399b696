// The porous passes of the two baseline models (scene key "porous_model"; docs/physics.md,
// "Baseline porous models"), run in place of the PEC ones by pore_pressure, darcy_flux,
// darcy_momentum and pec_material (backend_cpu/porous.cpp). Pointwise laws:
// core/physics/porous_baselines.hpp.

#include <algorithm>
#include <limits>

#include "backend_cpu/cpu_backend.hpp"
#include "core/kernels.hpp"

namespace pec::cpu {

// T_f = sum_p W_fp over each fluid particle's porous neighbours (Shepard weights of the
// pore coupling), at the current positions.
template <typename Real>
void CpuBackend<Real>::baseline_shepard() {
  const CubicSpline<Real> kern(h_);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t f = 0; f < n; ++f) {
    if (!is_fluid(f)) continue;
    Real t = 0;
    for_each_neighbor(f, [&](std::uint32_t p) {
      if (is_porous(p)) t += kern.W(norm(x_[f] - x_[p]));
    });
    shepard_[f] = t;
  }
}

// Ren 2021: each porous particle's fluid content zeta_k (the absorbed volume of its fluid
// neighbours shared out by W_fp / T_f), stored as the saturation S^0_k + zeta_k / phi_0, and
// the mass it holds, sum_k rho_k zeta_k V_p (coupling_mass). Computed once per neighbour
// build, by the first of compute_density and pore_pressure to need it: the pressure coupling
// of every step (a resumed one too) sees the held mass of the current state, and neither
// positions nor fluid saturations change between the two.
template <typename Real>
void CpuBackend<Real>::ren_content() {
  if (ren_content_build_ == builds_) return;
  ren_content_build_ = builds_;
  const int np = phases_;
  const CubicSpline<Real> kern(h_);
  baseline_shepard();
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a) {
    const std::uint32_t p = solids_[a];
    if (!is_porous(p)) continue;
    const PorousTable<Real>& m = porous_table_[material_[p]];
    Real zeta[kMaxPhases] = {0, 0, 0, 0}, held = 0;
    for_each_neighbor(p, [&](std::uint32_t f) {
      if (!is_fluid(f)) return;
      const PhaseView<Real> fp = phases_of(f);
      const Real w = kern.W(norm(x_[p] - x_[f]));
      for (int k = 0; k < np; ++k) {
        const Real z = ren_content_share(sat_[std::size_t(f) * np + k], volume_[f], w, shepard_[f],
                                         volume_[p]);
        zeta[k] += z;
        held += fp.rho[k] * z * volume_[p];
      }
    });
    held_mass_[p] = held;
    for (int k = 0; k < np; ++k)
      sat_[std::size_t(p) * np + k] = m.initial_saturation[k] + zeta[k] / m.porosity0;
  }
}

// The porous particles' state: Ren 2021 its content (ren_content) and the Biot pore pressure
// of its total content phi_0 sum_k S_p,k; Yan 2016 the saturation of Eq. (23) as the PEC model
// reads it (gather_saturation: the pores' concentration) and no pore pressure.
template <typename Real>
void CpuBackend<Real>::baseline_pore_pressure() {
  const int np = phases_;
  const CubicSpline<Real> kern(h_);
  if (nb_offset_.size() != x_.size() + 1) return;
  if (ren())
    ren_content();
  else
    baseline_shepard();
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a) {
    const std::uint32_t p = solids_[a];
    if (!is_porous(p)) continue;
    if (!ren()) {
      gather_saturation(p, kern, porosity_[p]);
      pore_p_[p] = 0;
      continue;
    }
    const PorousTable<Real>& m = porous_table_[material_[p]];
    const BaselineTable<Real>& b = baseline_table_[material_[p]];
    Real zeta_total = 0;
    for (int k = 0; k < np; ++k) zeta_total += m.porosity0 * sat_[std::size_t(p) * np + k];
    pore_p_[p] = ren_pore_pressure(b.biot_modulus, b.biot_coefficient, zeta_total, dilation_[p]);
  }
}

// The absorption rate dS_f,k/dt of every fluid particle: Ren 2021's Darcy flux q . g
// (ren_flux_gather) driven by the constant fluid-side pressure phi_0 M against the solid's
// Biot pressure, or Yan 2016's Fick law (yan_absorption_rate). Absorbed fluid with no porous
// neighbour that lets it through is released: Ren at once (the authors return it in the
// step), Yan as the PEC model does.
template <typename Real>
void CpuBackend<Real>::baseline_darcy_flux(Real dt) {
  const int np = phases_;
  const CubicSpline<Real> kern(h_);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  absorption_rate_.assign(n * np, Real(0));
  if (nb_offset_.size() != x_.size() + 1) return;
  const Real limit = ren() ? Real(1) : static_cast<Real>(params_.max_saturation_change());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t f = 0; f < n; ++f) {
    if (!is_fluid(f)) continue;
    const PhaseView<Real> fp = phases_of(static_cast<std::size_t>(f));
    const Real* sf = &sat_[std::size_t(f) * np];
    Real* rate = &absorption_rate_[f * np];
    V3 q[kMaxPhases], g[kMaxPhases];
    unsigned held = 0;
    for_each_neighbor(f, [&](std::uint32_t p) {
      if (!is_porous(p)) return;
      const PorousTable<Real>& m = porous_table_[material_[p]];
      const BaselineTable<Real>& b = baseline_table_[material_[p]];
      const V3 r = x_[f] - x_[p];
      const V3 gw = kern.gradW(r);
      const Real* spk = &sat_[std::size_t(p) * np];
      for (int k = 0; k < np; ++k) {
        if (m.permeability[k] <= Real(0)) continue;  // impermeable to this phase
        held |= 1u << k;
        const Real eta = std::max(fp.mu[k], Real(1e-6));
        const Real free_fk = fp.alpha[k] - sf[k];
        if (ren()) {
          ren_flux_gather(b.flux_scale * m.permeability[k] / eta, free_fk, m.porosity0 * spk[k],
                          ren_fluid_pressure(b.biot_modulus, m.porosity0), pore_p_[p], volume_[p],
                          gw, q[k], g[k]);
        } else {
          const Real d = yan_diffusivity(b.diffusivity, m.permeability[k], fp.rho[k], m.capillary,
                                         fp.mu[k], m.porosity0);
          rate[k] +=
              yan_absorption_rate(d, volume_[p], laplacian_weight(r, gw, h_), free_fk, spk[k]);
        }
      }
    });
    if (ren())
      for (int k = 0; k < np; ++k) rate[k] = ren_absorption_rate(q[k], g[k]);
    release_unheld(rate, sf, held, np, dt, limit);
  }
}

// The absorbed part of each phase of fluid particle f (S_f,k / alpha_k of it) takes, within
// the step, the velocity of the pores around it (Shepard mean over its porous neighbours,
// weights w_fp = W_fp / T_f) plus an offset:
//  - Ren 2021: the seepage velocity -(K_k / (eta_k phi_0)) grad p; and the whole particle is
//    pulled toward the solid by dt c_a (sum_k S_f,k) sum_p V_p gradW_fp, its speed then
//    clamped (velocity_limit). As in the authors' code this acts on the fluid only (the solid
//    feels the absorbed fluid through its mass in the pressure coupling, coupling_mass).
//  - Yan 2016: the Fickian drift -D grad S / S. Its mixture conserves momentum, so the
//    absorbed mass b_fk = m_fk S_f,k / alpha_k and the solid meet at a common velocity
//    (implicit on both sides, as PEC's pore drag: an explicit exchange with a light solid
//    reached 190 m/s in porous_block): each free porous particle first takes
//      v_p' = (m_p v_p + sum_f w_fp (sum_k b_fk v_fk - d_f)) / (m_p + sum_f w_fp sum_k b_fk),
//    d_f = sum_k b_fk u_fk the drift's momentum, then each absorbed part v_fk' = sum_p w_fp v_p'
//    + u_fk; what f gains is what its pores lose.
template <typename Real>
void CpuBackend<Real>::baseline_darcy_momentum(Real dt) {
  const int np = phases_;
  const CubicSpline<Real> kern(h_);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  if (nb_offset_.size() != x_.size() + 1) return;
  if (multiphase()) sync_phase_velocities();
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
  std::vector<V3>& scratch = acc_;  // Ren: grad p / phi_0 at each porous particle; Yan: v_p'
  if (ren()) {
    PEC_OMP_FOR_SOLIDS
    for (std::int64_t a = 0; a < ns; ++a) {
      const std::uint32_t p = solids_[a];
      if (!is_porous(p)) continue;
      const Real phi0 = porous_table_[material_[p]].porosity0;
      V3 grad;
      for_each_neighbor(p, [&](std::uint32_t q) {
        if (is_porous(q) && material_[q] == material_[p])
          grad +=
              ren_seepage_term(volume_[q], pore_p_[q], pore_p_[p], phi0, kern.gradW(x_[p] - x_[q]));
      });
      scratch[p] = grad;
    }
  }
  const bool yan = !ren();
  std::vector<V3> offset(std::size_t(n) * np), exchanged(yan ? n : 0);  // per fluid (and phase)
  std::vector<Real> absorbed_mass(yan ? n : 0, Real(0));
  const auto coupled = [&](std::int64_t f) {
    return is_fluid(f) && residual_[f] < Real(1) && shepard_[f] > Real(0);
  };
  // The offsets; Ren's coupling at once (it needs no solid update).
#pragma omp parallel for schedule(runtime)
  for (std::int64_t f = 0; f < n; ++f) {
    if (!coupled(f)) continue;
    PhaseView<Real> fp = phases_of(f);
    const Real* sf = &sat_[std::size_t(f) * np];
    V3* off = &offset[std::size_t(f) * np];
    V3 vs, grad_s[kMaxPhases], pull;
    Real mean_s[kMaxPhases] = {0, 0, 0, 0}, diff[kMaxPhases] = {0, 0, 0, 0};
    Real limit = std::numeric_limits<Real>::max();  // Ren: the smallest velocity_limit around
    for_each_neighbor(f, [&](std::uint32_t p) {
      if (!is_porous(p)) return;
      const PorousTable<Real>& m = porous_table_[material_[p]];
      const BaselineTable<Real>& b = baseline_table_[material_[p]];
      const V3 r = x_[f] - x_[p];
      const Real w = kern.W(norm(r)) / shepard_[f];
      vs += w * v_[p];
      for (int k = 0; k < np; ++k) {
        if (ren()) {
          off[k] -= (w * m.permeability[k] / std::max(fp.mu[k], Real(1e-6))) * scratch[p];
        } else {
          mean_s[k] += w * sat_[std::size_t(p) * np + k];
          diff[k] += w * yan_diffusivity(b.diffusivity, m.permeability[k], fp.rho[k], m.capillary,
                                         fp.mu[k], m.porosity0);
        }
      }
      if (ren()) {
        pull += (b.adhesion * volume_[p]) * kern.gradW(r);
        limit = std::min(limit, b.velocity_limit);
      }
    });
    if (yan) {
      for_each_neighbor(f, [&](std::uint32_t p) {  // grad S about the Shepard mean
        if (!is_porous(p)) return;
        const V3 gw = kern.gradW(x_[f] - x_[p]);
        for (int k = 0; k < np; ++k)
          grad_s[k] += (volume_[p] * (sat_[std::size_t(p) * np + k] - mean_s[k])) * gw;
      });
      V3 exchange;
      Real mass = 0;
      for (int k = 0; k < np; ++k) {
        if (!(fp.alpha[k] > Real(0)) || !(sf[k] > Real(0))) continue;
        off[k] = yan_drift(diff[k], grad_s[k], mean_s[k], h_);
        const Real b = fp.rho[k] * volume_[f] * sf[k];  // m_fk S_f,k / alpha_k
        mass += b;
        exchange += b * (fp.v[k] - off[k]);
      }
      absorbed_mass[f] = mass;
      exchanged[f] = exchange;
      continue;
    }
    Real absorbed = 0;
    for (int k = 0; k < np; ++k) absorbed += sf[k];
    for (int k = 0; k < np; ++k) {
      if (!(fp.alpha[k] > Real(0))) continue;
      V3 v = fp.v[k] + (dt * absorbed) * pull;
      if (sf[k] > Real(0)) v += (sf[k] / fp.alpha[k]) * (vs + off[k] - fp.v[k]);
      fp.v[k] = ren_clamp_speed(v, limit);
    }
    if (np > 1) {
      V3 v;
      for (int k = 0; k < np; ++k) v += fp.alpha[k] * fp.v[k];
      v_[f] = v;
    }
  }
  if (ren()) return;
  relax_pores(scratch, kern, [&](std::uint32_t f, Real& weight, V3& momentum, Real& mass) {
    weight = coupled(f) ? shepard_[f] : Real(0);
    momentum = exchanged[f];
    mass = absorbed_mass[f];
  });
#pragma omp parallel for schedule(runtime)
  for (std::int64_t f = 0; f < n; ++f) {
    if (!coupled(f)) continue;
    PhaseView<Real> fp = phases_of(f);
    const Real* sf = &sat_[std::size_t(f) * np];
    V3 vs;
    for_each_neighbor(f, [&](std::uint32_t p) {
      if (is_porous(p)) vs += (kern.W(norm(x_[f] - x_[p])) / shepard_[f]) * scratch[p];
    });
    V3 v;
    for (int k = 0; k < np; ++k) {
      if (fp.alpha[k] > Real(0) && sf[k] > Real(0))
        fp.v[k] += (sf[k] / fp.alpha[k]) * (vs + offset[std::size_t(f) * np + k] - fp.v[k]);
      v += fp.alpha[k] * fp.v[k];
    }
    if (np > 1) v_[f] = v;
  }
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a) v_[solids_[a]] = scratch[solids_[a]];
}

// Neither baseline softens its solid (its stiffness is constant) nor changes its porosity;
// Ren 2021 swells it through the stress term -b alpha_B p I, a stress-free dilation
// b alpha_B p / K (ren_swelling_dilation), Yan 2016 not at all.
template <typename Real>
void CpuBackend<Real>::set_baseline_material(std::size_t p) {
  const PorousTable<Real>& m = porous_table_[material_[p]];
  const BaselineTable<Real>& b = baseline_table_[material_[p]];
  soft_[p] = 1;
  swell_[p] = ren()
                  ? ren_swelling_dilation(b.swelling_stress, b.biot_coefficient, pore_p_[p], b.bulk)
                  : Real(0);
  porosity_[p] = m.porosity0;
}

template void CpuBackend<float>::baseline_shepard();
template void CpuBackend<double>::baseline_shepard();
template void CpuBackend<float>::ren_content();
template void CpuBackend<double>::ren_content();
template void CpuBackend<float>::baseline_pore_pressure();
template void CpuBackend<double>::baseline_pore_pressure();
template void CpuBackend<float>::baseline_darcy_flux(float);
template void CpuBackend<double>::baseline_darcy_flux(double);
template void CpuBackend<float>::baseline_darcy_momentum(float);
template void CpuBackend<double>::baseline_darcy_momentum(double);
template void CpuBackend<float>::set_baseline_material(std::size_t);
template void CpuBackend<double>::set_baseline_material(std::size_t);

}  // namespace pec::cpu
