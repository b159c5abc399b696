// Non-pressure forces on fluid (seed Alg. 1, lines 1-2): gravity and the Laplacian viscosity
// of core/physics/viscosity.hpp, fluid-fluid and fluid-wall (wall friction, Akinci et al. 2012).

#include "backend_cpu/cpu_backend.hpp"
#include "core/kernels.hpp"
#include "core/physics/mixture.hpp"
#include "core/physics/viscosity.hpp"

namespace pec::cpu {

template <typename Real>
void CpuBackend<Real>::fluid_non_pressure(double dt_d) {
  const Real dt = static_cast<Real>(dt_d);
  const CubicSpline<Real> k(h_);
  const V3 g(params_.gravity);
  const Real eps = static_cast<Real>(params_.solver.xsph);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  const Real* residual = porous() ? residual_.data() : nullptr;
  // One neighbour loop for viscosity and XSPH (Schechter & Bridson 2012, Eq. 8). Both read
  // the velocities of the last step, so every particle sees the same field (Jacobi form);
  // the change is applied in a second loop. Wall particles take part in XSPH with their own
  // velocity: without them, a free-slip layer of fluid kept circulating along the walls of a
  // tank at rest (max speed 0.07 m/s after 2 s).
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_fluid(i)) continue;
    const Real mu_i = mu_[i];
    const Real vol_i = volume_[i] / gamma_[i];
    const Real free_i = xsph_free_share(residual, i);
    V3 smooth;
    ViscousSum<Real> viscous;
    for_each_neighbor(i, [&](std::uint32_t j) {
      const V3 r = x_[i] - x_[j];
      const V3 gw = k.gradW(r);
      const Real w = k.W(norm(r));
      if (is_fluid(j)) {
        const Real vol_j = volume_[j] / gamma_[j];
        viscous.add(Real(0.5) * (mu_i + mu_[j]), vol_i, vol_j, volume_[i], volume_[j], r,
                    v_[i] - v_[j], gw, h_);
        smooth += xsph_pair_term(mass_[i], mass_[j], Real(0.5) * (vol_i + vol_j), v_[j] - v_[i], w);
      } else if (kind_[j] == static_cast<std::uint8_t>(Kind::Solid)) {
        // A solid particle smooths i's free part like a fluid one, and takes the reaction
        // (below); no friction yet.
        smooth += free_i * xsph_pair_term(mass_[i], mass_[j], Real(0.5) * (vol_i + volume_[j]),
                                          v_[j] - v_[i], w);
      } else {
        viscous.add(wall_mu_[material_[j]], vol_i, volume_[j], volume_[i], volume_[j], r,
                    v_[i] - v_[j], gw, h_);
        smooth += free_i * xsph_wall_term(volume_[j], v_[j] - v_[i], w);
      }
    });
    acc_[i] = (g + viscous.acceleration(mass_[i], dt)) * dt + eps * smooth;
  }
  // The solid's side of the fluid-solid XSPH pairs: the same pair term with the roles
  // swapped, so m_f dv_f = -m_s dv_s for every pair (handles follow their script instead).
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
  const bool lists = nb_offset_.size() == x_.size() + 1;
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a) {
    const std::uint32_t s = solids_[a];
    V3 smooth;
    if (lists && handle_[s] < 0)
      for_each_neighbor(s, [&](std::uint32_t j) {
        if (!is_fluid(j)) return;
        const Real vol_j = volume_[j] / gamma_[j];
        const Real share = xsph_free_share(residual, j);
        smooth += share * xsph_pair_term(mass_[s], mass_[j], Real(0.5) * (vol_j + volume_[s]),
                                         v_[j] - v_[s], k.W(norm(x_[j] - x_[s])));
      });
    acc_[s] = eps * smooth;
  }
  // Every phase takes the non-pressure change alike (the seed's uniform-viscosity mixture),
  // then the interphase drag M^I of Eq. (7) (core/physics/mixture.hpp).
  const int np = phases_;
  const Real tau = static_cast<Real>(params_.mixture.relaxation_time);
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_fluid(i)) continue;
    v_[i] += acc_[i];
    if (np == 1) continue;
    V3* vk = &phase_v_[i * np];
    for (int k = 0; k < np; ++k) vk[k] += acc_[i];
    v_[i] = interphase_drag(&frac_[i * np], phase_rho_.data(), vk, np, rho_[i], dt, tau);
  }
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a) v_[solids_[a]] += acc_[solids_[a]];
}

template void CpuBackend<float>::fluid_non_pressure(double);
template void CpuBackend<double>::fluid_non_pressure(double);

}  // namespace pec::cpu
