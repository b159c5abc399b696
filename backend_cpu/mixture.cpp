// The multiphase mixture of Xu et al. 2023 as the seed paper uses it (Eq. 5, 7): the split of
// the pressure acceleration to the phases, and the transport of the volume fractions by the
// drift and diffusion fluxes with the correction of Sec. 5.2 (after Jiang & Lan 2021).
// Formulas: core/physics/mixture.hpp; choices: docs/physics.md, "Mixture".

#include "core/physics/mixture.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "backend_cpu/cpu_backend.hpp"
#include "core/kernels.hpp"

namespace pec::cpu {

template <typename Real>
void CpuBackend<Real>::set_fluid_properties(std::size_t i) {
  if (!multiphase()) {
    rho_[i] = rho_solve_[i] = fluid_rho0_[material_[i]];
    mu_[i] = fluid_mu_[material_[i]];
    return;
  }
  mixture_properties(&frac_[i * phases_], phase_rho_.data(), phase_mu_.data(), phases_,
                     static_cast<Real>(params_.mixture.drift), rho_[i], rho_solve_[i], mu_[i]);
  mass_[i] = rho_[i] * volume_[i];
}

template <typename Real>
void CpuBackend<Real>::sync_phase_velocities() {
  const int np = phases_;
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (is_fluid(i)) follow_mixture_velocity(&frac_[i * np], &phase_v_[i * np], np, v_[i]);
  }
}

// Xu et al. 2023: a_k = f_k a_p. The solve changed the mixture velocity by dv = beta F / V
// (its mobility beta, core/physics/mixture.hpp); phase k takes s_k dv.
template <typename Real>
void CpuBackend<Real>::split_pressure_to_phases() {
  if (!multiphase()) return;
  const int np = phases_;
  const Real drift = static_cast<Real>(params_.mixture.drift);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_fluid(i)) continue;
    v_[i] = split_pressure_change(&frac_[i * np], phase_rho_.data(), &phase_v_[i * np], np, v_[i],
                                  rho_[i], rho_solve_[i], drift);
  }
}

// The fraction change of every unflagged particle from its unflagged neighbours, split into
// what flows out and what flows in, and the phase momentum the inflow brings: inflow carries
// the velocity of the phase it left, outflow takes the particle's own (upwind), so a pair
// moves momentum, never makes it.
template <typename Real>
void CpuBackend<Real>::predict_phase_transport(Real dt) {
  const int np = phases_;
  const CubicSpline<Real> kern(h_);
  const Real diffusion = static_cast<Real>(params_.mixture.diffusion);
  const bool drift_on = params_.mixture.drift > 0;
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_fluid(i) || transport_flag_[i]) continue;
    Real* out = &frac_out_[i * np];
    Real* in = &frac_in_[i * np];
    V3* inflow = &phase_inflow_[i * np];
    for (int k = 0; k < np; ++k) out[k] = in[k] = 0, inflow[k] = V3();
    for_each_neighbor(i, [&](std::uint32_t j) {
      if (!is_fluid(j) || transport_flag_[j]) return;
      const V3 r = x_[i] - x_[j];
      const V3 gw = kern.gradW(r);
      const std::size_t i0 = std::size_t(i) * np, j0 = std::size_t(j) * np;
      Real d[kMaxPhases];
      pair_fraction_changes(dt, diffusion, drift_on, volume_[j], &frac_[i0], &phase_v_[i0], v_[i],
                            &frac_[j0], &phase_v_[j0], v_[j], r, gw, h_, np, d);
      for (int k = 0; k < np; ++k) {
        if (d[k] < 0) {
          out[k] += d[k];
        } else {
          in[k] += d[k];
          inflow[k] += d[k] * phase_v_[j0 + k];
        }
      }
    });
  }
}

template <typename Real>
void CpuBackend<Real>::phase_transport(double dt_d) {
  if (!multiphase()) return;
  const int np = phases_;
  const Real dt = static_cast<Real>(dt_d);
  const Real max_change = static_cast<Real>(params_.mixture.max_fraction_change);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  sync_phase_velocities();
  frac_out_.assign(n * np, Real(0));
  frac_in_.assign(n * np, Real(0));
  phase_inflow_.assign(n * np, V3());
  transport_flag_.assign(n, 0);
  // Sec. 5.2: predict, flag every particle whose outflow alone would take a fraction below
  // zero or whose change passes the threshold, and predict again without the flagged ones
  // (their scaling factor is 0) until none is flagged. Flags only grow, so this ends.
  // Testing the outflow alone (Xu et al. test the net change) keeps what remains of the
  // phase, alpha + out >= 0, so the new phase velocity is a convex combination of the
  // velocities that met in the particle: a phase that nearly empties while its neighbours
  // refill it cannot get a huge velocity from the momentum balance.
  for (;;) {
    predict_phase_transport(dt);
    std::int64_t flagged = 0;
#pragma omp parallel for schedule(runtime) reduction(+ : flagged)
    for (std::int64_t i = 0; i < n; ++i) {
      if (!is_fluid(i) || transport_flag_[i]) continue;
      // Absorbed fluid sits in the pores: only the residual R = alpha - S drifts.
      const std::size_t i0 = std::size_t(i) * np;
      if (transport_flagged(&frac_[i0], &frac_out_[i0], &frac_in_[i0],
                            porous() ? &sat_[i0] : nullptr, np, max_change)) {
        transport_flag_[i] = 1;
        ++flagged;
      }
    }
    if (flagged == 0) break;
  }
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_fluid(i)) continue;
    const std::size_t i0 = std::size_t(i) * np;
    V3* vk = &phase_v_[i0];
    if (transport_flag_[i]) {
      // No transport this step: the drift that asked for it is taken back to the particle's
      // mass-averaged velocity, which keeps its momentum.
      const V3 vbar = mass_averaged_velocity(&frac_[i0], phase_rho_.data(), vk, np, rho_[i]);
      for (int k = 0; k < np; ++k) vk[k] = vbar;
      v_[i] = vbar;
      continue;
    }
    v_[i] = apply_phase_transport(&frac_[i0], vk, &frac_out_[i0], &frac_in_[i0], &phase_inflow_[i0],
                                  np, v_[i]);
    set_fluid_properties(static_cast<std::size_t>(i));
  }
}

template <typename Real>
void CpuBackend<Real>::add_particles(const ParticleState& e) {
  if (e.n_phases != phases_)
    throw std::invalid_argument("added particles have " + std::to_string(e.n_phases) +
                                " phases, the scene " + std::to_string(phases_));
  e.check_layer_sizes();
  const std::size_t n0 = x_.size(), m = e.size();
  const std::int64_t max_id = static_cast<std::int64_t>(index_of_id_.size()) - 1;
  for (std::size_t a = 0; a < m; ++a)
    if (e.id[a] <= max_id)
      throw std::invalid_argument("add_particles: id " + std::to_string(e.id[a]) +
                                  " is not new (the state's ids reach " + std::to_string(max_id) +
                                  ")");
  e.check_bodies(params_.fluids.size(), params_.boundaries.size(), params_.solids.size());
  for (std::size_t a = 0; a < m; ++a) {
    x_.push_back(V3(e.x[a]));
    v_.push_back(V3(e.v[a]));
    x_rest_.push_back(V3(e.x_rest[a]));
    u_.push_back(V3(e.displacement[a]));
    mass_.push_back(static_cast<Real>(e.mass[a]));
    volume_.push_back(static_cast<Real>(e.rest_volume[a]));
    kind_.push_back(e.kind[a]);
    material_.push_back(e.material[a]);
    id_.push_back(e.id[a]);
    gamma_.push_back(static_cast<Real>(e.density[a]));
    alpha_.push_back(static_cast<Real>(e.factor[a]));
    kappa_.push_back(static_cast<Real>(e.kappa[a]));
    kappa_prior_.push_back(static_cast<Real>(e.kappa_prior[a]));
    kappa_v_.push_back(static_cast<Real>(e.kappa_v[a]));
    pressure_.push_back(static_cast<Real>(e.pressure[a]));
    neighbor_count_.push_back(e.neighbor_count[a]);
    dilation_.push_back(static_cast<Real>(e.dilation[a]));
    damage_.push_back(static_cast<Real>(e.damage[a]));
    handle_.push_back(e.handle[a]);
    for (int k = 0; k < (multiphase() ? phases_ : 0); ++k) {
      frac_.push_back(static_cast<Real>(e.fraction[a * phases_ + k]));
      phase_v_.push_back(V3(e.phase_velocity[a * phases_ + k]));
    }
    if (porous()) {
      for (int k = 0; k < phases_; ++k)
        sat_.push_back(e.porous ? static_cast<Real>(e.saturation[a * phases_ + k]) : Real(0));
      porosity_.push_back(e.porous ? static_cast<Real>(e.porosity[a]) : Real(0));
      pore_p_.push_back(e.porous ? static_cast<Real>(e.pore_pressure[a]) : Real(0));
      soft_.push_back(1);  // emitted layers are fluid (core/scene/emitter.cpp)
      swell_.push_back(0);
      residual_.push_back(1);
      for (int k = 0; k < phases_; ++k) absorption_rate_.push_back(0);
      support_count_.push_back(0);
      if (model_ != PorousModel::Pec) shepard_.push_back(0);
      if (ren()) {
        held_mass_.push_back(0);
        measure_.push_back(1);
      }
    }
    rho_.push_back(0);
    rho_solve_.push_back(0);
    mu_.push_back(0);
    if (is_fluid(n0 + a)) {
      set_fluid_properties(n0 + a);
      if (porous()) set_residual(n0 + a);
    }
  }
  const std::size_t n = x_.size();
  dgamma_.resize(n, 0);
  dkappa_.resize(n, 0);
  dkappa_total_.resize(n, 0);
  kappa_prev_.resize(n, 0);
  acc_.resize(n, V3());
  update_index_of_id();
  // The lists are stale until the next build_neighbors: offsets for the new particles are
  // empty, so any pass before it sees no neighbours for them.
  if (nb_offset_.size() == n0 + 1) nb_offset_.resize(n + 1, nb_offset_[n0]);
}

template void CpuBackend<float>::set_fluid_properties(std::size_t);
template void CpuBackend<float>::sync_phase_velocities();
template void CpuBackend<float>::split_pressure_to_phases();
template void CpuBackend<float>::predict_phase_transport(float);
template void CpuBackend<float>::phase_transport(double);
template void CpuBackend<float>::add_particles(const ParticleState&);
template void CpuBackend<double>::set_fluid_properties(std::size_t);
template void CpuBackend<double>::sync_phase_velocities();
template void CpuBackend<double>::split_pressure_to_phases();
template void CpuBackend<double>::predict_phase_transport(double);
template void CpuBackend<double>::phase_transport(double);
template void CpuBackend<double>::add_particles(const ParticleState&);

}  // namespace pec::cpu
