// Volume-based DFSPH (Bender & Koschier 2017) with the compression ratio of the seed paper's
// Sec. 4.2, gamma_i = sum_j V_j^0 W_ij. Formulas: core/physics/dfsph.hpp; derivation and
// choices: docs/physics.md, "Pressure solve".

#include <algorithm>

#include "backend_cpu/cpu_backend.hpp"
#include "core/kernels.hpp"
#include "core/physics/dfsph.hpp"

namespace pec::cpu {

template <typename Real>
void CpuBackend<Real>::compute_density() {
  const CubicSpline<Real> k(h_);
  const Real w0 = k.W(Real(0));
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_fluid(i)) continue;
    const Real vi = volume_[i];
    Real gamma = vi * w0;
    V3 sum_grad;
    Real sum2 = 0;
    for_each_neighbor(i, [&](std::uint32_t j) {
      const V3 r = x_[i] - x_[j];
      gamma += volume_[j] * k.W(norm(r));
      const V3 gw = k.gradW(r);
      sum_grad += volume_[j] * gw;
      if (is_fluid(j)) sum2 += vi * volume_[j] / fluid_rho0_[material_[j]] * norm2(gw);
    });
    gamma_[i] = gamma;
    alpha_[i] = dfsph_factor(sum_grad, sum2, fluid_rho0_[material_[i]]);
  }
}

template <typename Real>
void CpuBackend<Real>::compute_compression_rate() {
  const CubicSpline<Real> k(h_);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_fluid(i)) continue;
    Real rate = 0;
    for_each_neighbor(i, [&](std::uint32_t j) {
      rate += volume_[j] * dot(v_[i] - v_[j], k.gradW(x_[i] - x_[j]));
    });
    dgamma_[i] = rate;
  }
}

template <typename Real>
void CpuBackend<Real>::apply_pressure_velocity(const std::vector<Real>& kap, Real dt) {
  const CubicSpline<Real> k(h_);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_fluid(i)) continue;
    V3 acc;
    for_each_neighbor(i, [&](std::uint32_t j) {
      const Real kj = is_fluid(j) ? kap[i] + kap[j] : kap[i];
      acc -= (volume_[j] * kj) * k.gradW(x_[i] - x_[j]);
    });
    v_[i] += (dt / fluid_rho0_[material_[i]]) * acc;
  }
}

template <typename Real>
SolveInfo CpuBackend<Real>::divergence_solve(double dt_d) {
  const Real dt = static_cast<Real>(dt_d);
  const SolverSettings& s = params_.solver;
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  if (!s.divergence_solve) return {};
  if (s.warm_start)
    apply_pressure_velocity(kappa_v_, dt);
  else
    std::fill(kappa_v_.begin(), kappa_v_.end(), Real(0));

  SolveInfo info;
  for (int it = 0;; ++it) {
    compute_compression_rate();
    double sum = 0;
    std::size_t nf = 0;
#pragma omp parallel for schedule(static) reduction(+ : sum, nf)
    for (std::int64_t i = 0; i < n; ++i) {
      if (!is_fluid(i)) continue;
      // Only compression is corrected; expansion at a free surface is physical.
      Real d = std::max(dgamma_[i], Real(0));
      if (neighbor_count_[i] < free_surface_threshold_) d = 0;
      dgamma_[i] = d;
      sum += d;
      ++nf;
    }
    info.error = nf ? sum / static_cast<double>(nf) * dt_d : 0.0;
    info.iterations = it;
    if ((it >= s.min_iterations && info.error <= s.divergence_tolerance) || it >= s.max_iterations)
      break;
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
      dkappa_[i] = is_fluid(i) ? divergence_kappa(dgamma_[i], alpha_[i], dt) : Real(0);
      kappa_v_[i] += dkappa_[i];
    }
    apply_pressure_velocity(dkappa_, dt);
  }
  return info;
}

template <typename Real>
SolveInfo CpuBackend<Real>::density_solve(double dt_d) {
  const Real dt = static_cast<Real>(dt_d);
  const SolverSettings& s = params_.solver;
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  if (s.warm_start)
    apply_pressure_velocity(kappa_, dt);
  else
    std::fill(kappa_.begin(), kappa_.end(), Real(0));

  SolveInfo info;
  for (int it = 0;; ++it) {
    compute_compression_rate();
    double sum = 0;
    std::size_t nf = 0;
#pragma omp parallel for schedule(static) reduction(+ : sum, nf)
    for (std::int64_t i = 0; i < n; ++i) {
      if (!is_fluid(i)) continue;
      // Predicted compression after the step; a deficit (free surface) is not corrected.
      const Real err = std::max(gamma_[i] + dt * dgamma_[i] - Real(1), Real(0));
      dgamma_[i] = err;
      sum += err;
      ++nf;
    }
    info.error = nf ? sum / static_cast<double>(nf) : 0.0;
    info.iterations = it;
    if ((it >= s.min_iterations && info.error <= s.density_tolerance) || it >= s.max_iterations)
      break;
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
      dkappa_[i] = is_fluid(i) ? density_kappa(dgamma_[i], alpha_[i], dt) : Real(0);
      kappa_[i] += dkappa_[i];
    }
    apply_pressure_velocity(dkappa_, dt);
  }
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i)
    pressure_[i] = is_fluid(i) ? kappa_[i] * gamma_[i] * gamma_[i] : Real(0);
  return info;
}

template void CpuBackend<float>::compute_density();
template void CpuBackend<float>::compute_compression_rate();
template void CpuBackend<float>::apply_pressure_velocity(const std::vector<float>&, float);
template SolveInfo CpuBackend<float>::divergence_solve(double);
template SolveInfo CpuBackend<float>::density_solve(double);
template void CpuBackend<double>::compute_density();
template void CpuBackend<double>::compute_compression_rate();
template void CpuBackend<double>::apply_pressure_velocity(const std::vector<double>&, double);
template SolveInfo CpuBackend<double>::divergence_solve(double);
template SolveInfo CpuBackend<double>::density_solve(double);

}  // namespace pec::cpu
