// Volume-based DFSPH (Bender & Koschier 2017) with the compression ratio of the seed paper's
// Sec. 4.2, gamma_i = sum_j V_j^0 W_ij. Formulas: core/physics/dfsph.hpp; derivation and
// choices: docs/physics.md, "Pressure solve".

#include "core/physics/dfsph.hpp"

#include <algorithm>
#include <cmath>

#include "backend_cpu/blocked_reduce.hpp"
#include "backend_cpu/cpu_backend.hpp"
#include "core/kernels.hpp"

namespace pec::cpu {

template <typename Real>
void CpuBackend<Real>::compute_density() {
  if (ren() && nb_offset_.size() == x_.size() + 1) ren_content();  // coupling_mass
  const CubicSpline<Real> k(h_);
  const Real w0 = k.W(Real(0));
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_fluid(i)) continue;
    const Real vi = volume_[i];
    Real gamma = solve_share(i) * vi * w0;
    Real physical = vi * w0;  // Ren 2021 only: the compression as the PEC solve counts it
    V3 sum_grad;
    Real sum2 = 0;
    // Eq. (17)-(18): a porous neighbour counts by the share of it that excludes i
    // (pair_share).
    Real count = 0;  // neighbours that hold i up, porous ones by that share
    for_each_neighbor(i, [&](std::uint32_t j) {
      const V3 r = x_[i] - x_[j];
      const Real wj = pair_share(i, j);
      const Real vj = wj * volume_[j];
      count += wj;
      const Real wij = k.W(norm(r));
      gamma += vj * wij;
      if (ren())
        physical +=
            (is_porous(j) ? matrix_weight(residual_[i], porosity_[j]) : Real(1)) * volume_[j] * wij;
      const V3 gw = k.gradW(r);
      sum_grad += vj * gw;
      if (is_fluid(j))
        sum2 += wj * wj * vi * volume_[j] / rho_solve_[j] * norm2(gw);
      else if (is_free_solid(j))  // it yields to i's pressure too (solid_pressure_reaction)
        sum2 += vi * wj * wj * volume_[j] * volume_[j] / coupling_mass(j) * norm2(gw);
    });
    gamma_[i] = gamma;
    // The factor of a particle whose solve share is s_i: its constraint and its pressure
    // force both scale with s_i (Ren 2021's free volume); s_i = 1 leaves it as it is.
    const Real si = solve_share(i);
    alpha_[i] = si > Real(0) ? dfsph_factor(sum_grad, sum2, rho_solve_[i]) / si : Real(0);
    if (porous()) support_count_[i] = count;
    if (ren()) measure_[i] = physical;
  }
}

template <typename Real>
void CpuBackend<Real>::compute_compression_rate() {
  const CubicSpline<Real> k(h_);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_fluid(i)) continue;
    Real rate = 0;
    // The rate of the same gamma as compute_density: a porous neighbour by its matrix weight.
    for_each_neighbor(i, [&](std::uint32_t j) {
      const Real vj = pair_share(i, j) * volume_[j];
      rate += vj * dot(v_[i] - v_[j], k.gradW(x_[i] - x_[j]));
    });
    dgamma_[i] = rate;
  }
}

template <typename Real>
void CpuBackend<Real>::extrapolate_wall_stiffness(const std::vector<Real>& kap) {
  const CubicSpline<Real> k(h_);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  wall_kappa_.resize(x_.size());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t b = 0; b < n; ++b) {
    if (kind_[b] != static_cast<std::uint8_t>(Kind::Boundary)) continue;
    Real weighted = 0, weight = 0;
    for_each_neighbor(b, [&](std::uint32_t f) {  // a wall lists its fluid neighbours only
      const Real w = volume_[f] * k.W(norm(x_[b] - x_[f]));
      weighted += w * kap[f];
      weight += w;
    });
    wall_kappa_[b] = extrapolated_wall_stiffness(weighted, weight);
  }
}

template <typename Real>
void CpuBackend<Real>::apply_pressure_velocity(const std::vector<Real>& kap, Real dt) {
  const CubicSpline<Real> k(h_);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  const bool walls = params_.solver.wall_pressure == WallPressure::Extrapolated;
  if (walls) extrapolate_wall_stiffness(kap);
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_fluid(i)) continue;
    V3 acc;
    const Real ri = porous() ? residual_[i] : Real(1);
    for_each_neighbor(i, [&](std::uint32_t j) {
      const Real kj =
          is_fluid(j)    ? kap[i] + kap[j]
          : is_porous(j) ? (ren() ? pair_share(i, j) : matrix_weight(ri, porosity_[j])) * kap[i]
          : walls && kind_[j] == static_cast<std::uint8_t>(Kind::Boundary) ? kap[i] + wall_kappa_[j]
                                                                           : kap[i];
      const Real sj = is_fluid(j) ? solve_share(j) : Real(1);
      acc -= (sj * volume_[j] * kj) * k.gradW(x_[i] - x_[j]);
    });
    v_[i] += (dt * solve_share(i) / rho_solve_[i]) * acc;
  }
  solid_pressure_reaction(kap, dt);
}

// Two-way coupling, the solid's side of seed Eq. (17b), inside every solver update: each
// fluid particle f pushes the solid particle s with F_fs = -V_f V_s kappa_f gradW(x_f - x_s)
// (the wall form of apply_pressure_velocity); s takes the opposite impulse at once, so the
// next iteration's compression rate sees the solid yield, and fluid + solid momentum is
// conserved. Applying it after the solve instead (the first version) let the fluid push a
// light solid as if it were a wall and then move it all at once: a sponge of density 300
// in water went unstable at 5 mm spacing (the added-mass instability of staggered coupling).
template <typename Real>
void CpuBackend<Real>::solid_pressure_reaction(const std::vector<Real>& kap, Real dt) {
  if (nb_offset_.size() != x_.size() + 1) return;  // no neighbour search: no fluid in reach
  const CubicSpline<Real> k(h_);
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a) {
    const std::uint32_t s = solids_[a];
    if (handle_[s] >= 0) continue;
    V3 impulse;
    for_each_neighbor(s, [&](std::uint32_t j) {
      if (!is_fluid(j)) return;
      impulse += (pair_share(j, s) * solve_share(j) * volume_[j] * kap[j]) *
                 k.gradW(x_[j] - x_[s]);  // Eq. (17b)
    });
    v_[s] += (dt * volume_[s] / coupling_mass(s)) * impulse;
  }
}

template <typename Real>
double CpuBackend<Real>::residual(Real dt, bool density, Real cheb) {
  compute_compression_rate();
  const SolverSettings& s = params_.solver;
  const bool projected = density && s.density_scheme == DensityScheme::Projected;
  const Real omega = density ? static_cast<Real>(s.relaxation) : Real(1);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  struct Mean {
    double sum = 0;
    std::size_t n = 0;
    void merge(const Mean& o) {
      sum += o.sum;
      n += o.n;
    }
  };
  const Mean mean = blocked_reduce<Mean>(n, [&](std::int64_t i, Mean& acc) {
    if (!is_fluid(i)) {
      dkappa_[i] = 0;
      return;
    }
    if (density) {  // the compression predicted at the end of the step
      const Real e = gamma_[i] + dt * dgamma_[i] - Real(1);
      dkappa_[i] = density_stiffness_increment(density_kappa(e, alpha_[i], dt), dkappa_total_[i],
                                               kappa_prev_[i], omega, cheb, projected);
      dgamma_[i] = density_residual(e, dkappa_total_[i], projected);
    } else {  // a free-surface particle's expansion is physical: its divergence is not corrected
      // Absorbed fluid is held up by its fluid neighbours only (Eq. 17): inside a pore it is
      // at a free surface of its own.
      const Real count = porous() ? support_count_[i] : static_cast<Real>(neighbor_count_[i]);
      dgamma_[i] = count < Real(free_surface_threshold_) ? Real(0) : std::max(dgamma_[i], Real(0));
      dkappa_[i] = divergence_kappa(dgamma_[i], alpha_[i], dt);
    }
    if (ren())  // the authors' pressure cap (Ren2021Params::max_pressure)
      dkappa_[i] = std::min(dkappa_[i], std::max(ren_max_pressure_ - dkappa_total_[i], Real(0)));
    acc.sum += dgamma_[i];
    ++acc.n;
  });
  return mean.n ? mean.sum / static_cast<double>(mean.n) : 0.0;
}

// Both solves are the Jacobi iterations of Bender & Koschier (2017): the stiffness of each
// particle only grows within a step (the residual is clamped at zero: a free surface may
// expand). The density solve is warm-started before its first iteration (their Sec. 4.4;
// warm_start below); the pressure that acted during the step is the warm start plus the
// increments.
template <typename Real>
SolveInfo CpuBackend<Real>::jacobi_solve(std::vector<Real>& kap, Real dt, bool density) {
  const SolverSettings& s = params_.solver;
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  const double tolerance = density ? s.density_tolerance : s.divergence_tolerance;
  const bool projected = density && s.density_scheme == DensityScheme::Projected;
  const bool bounded = s.warm_start_mode == WarmStart::Bounded;
  const double rho = density ? s.chebyshev : 0.0;
  std::vector<Real>& total = dkappa_total_;
  total.assign(n, Real(0));
  // The divergence solve starts cold: warm-starting it as well feeds energy into a fluid at
  // rest (measured: rms velocity 0.08 m/s in a 0.2 m tank after 2 s, against 0.005 m/s).
  if (s.warm_start && density) {
    warm_start(kap, total);
    apply_pressure_velocity(total, dt);
  }
  std::fill(kap.begin(), kap.end(), Real(0));
  kappa_prev_ = total;

  SolveInfo info;
  double w = 1.0, previous_error = 0;
  for (int it = 0;; ++it) {
    w = chebyshev_weight(it, rho, w);
    info.error = residual(dt, density, static_cast<Real>(w)) * (density ? 1.0 : dt);
    info.iterations = it;
    if ((it >= s.min_iterations && info.error <= tolerance) || it >= s.max_iterations) break;
    // Ren 2021 also stops once the error no longer falls (relative change below 1e-3, the
    // authors' criterion): its capped pressures leave some errors that no iteration removes.
    if (ren() && it >= s.min_iterations &&
        std::abs(previous_error - info.error) < 1e-3 * previous_error)
      break;
    previous_error = info.error;
#pragma omp parallel for schedule(runtime)
    for (std::int64_t i = 0; i < n; ++i) {
      kap[i] += dkappa_[i];
      kappa_prev_[i] = total[i];
      total[i] += dkappa_[i];
    }
    apply_pressure_velocity(dkappa_, dt);
  }
  // The next step starts from this step's total (bounded warm start, or the projected
  // scheme's last total) or from its increments (kap: the clamped scheme's last increments).
  if (projected || (density && bounded)) kap = total;
  return info;
}

// The density solve's first stiffness, written to `total`. Bounded (opt-in): beta
// min(m_i, <m>_i) (core/physics/dfsph.hpp, bounded_warm_start; docs/physics.md, "Warm
// start"), with m the smaller of the last two totals (kap and kappa_prior_), and the last
// total kept as the next step's prior. Last: beta kap, the clamped scheme's last increments,
// which each step applies again and rebuilds half of (docs/validation.md).
template <typename Real>
void CpuBackend<Real>::warm_start(const std::vector<Real>& kap, std::vector<Real>& total) {
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  const Real beta = static_cast<Real>(params_.solver.warm_start_factor);
  if (params_.solver.warm_start_mode == WarmStart::Last) {
#pragma omp parallel for schedule(runtime)
    for (std::int64_t i = 0; i < n; ++i) total[i] = is_fluid(i) ? beta * kap[i] : Real(0);
    return;
  }
  std::vector<Real>& m = dkappa_;  // free until the first residual
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i)
    m[i] = is_fluid(i) ? warm_start_minimum(kap[i], kappa_prior_[i]) : Real(0);
  const CubicSpline<Real> k(h_);
  const Real w0 = k.W(Real(0));
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!is_fluid(i)) continue;
    Real sum = volume_[i] * w0, weighted = sum * m[i];
    for_each_neighbor(i, [&](std::uint32_t j) {
      if (!is_fluid(j)) return;
      const Real w = volume_[j] * k.W(norm(x_[i] - x_[j]));
      sum += w;
      weighted += w * m[j];
    });
    total[i] = bounded_warm_start(beta, m[i], weighted, sum);
  }
  kappa_prior_ = kap;
}

template <typename Real>
SolveInfo CpuBackend<Real>::divergence_solve(double dt) {
  if (!params_.solver.divergence_solve) return {};
  return jacobi_solve(kappa_v_, static_cast<Real>(dt), false);
}

template <typename Real>
SolveInfo CpuBackend<Real>::density_solve(double dt) {
  const SolveInfo info = jacobi_solve(kappa_, static_cast<Real>(dt), true);
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i)
    pressure_[i] = is_fluid(i) ? dkappa_total_[i] * gamma_[i] * gamma_[i] : Real(0);
  return info;
}

template void CpuBackend<float>::solid_pressure_reaction(const std::vector<float>&, float);
template void CpuBackend<double>::solid_pressure_reaction(const std::vector<double>&, double);
template void CpuBackend<float>::compute_density();
template void CpuBackend<float>::compute_compression_rate();
template void CpuBackend<float>::apply_pressure_velocity(const std::vector<float>&, float);
template double CpuBackend<float>::residual(float, bool, float);
template SolveInfo CpuBackend<float>::jacobi_solve(std::vector<float>&, float, bool);
template void CpuBackend<float>::warm_start(const std::vector<float>&, std::vector<float>&);
template SolveInfo CpuBackend<float>::divergence_solve(double);
template SolveInfo CpuBackend<float>::density_solve(double);
template void CpuBackend<double>::compute_density();
template void CpuBackend<double>::compute_compression_rate();
template void CpuBackend<double>::apply_pressure_velocity(const std::vector<double>&, double);
template double CpuBackend<double>::residual(double, bool, double);
template SolveInfo CpuBackend<double>::jacobi_solve(std::vector<double>&, double, bool);
template void CpuBackend<double>::warm_start(const std::vector<double>&, std::vector<double>&);
template SolveInfo CpuBackend<double>::divergence_solve(double);
template SolveInfo CpuBackend<double>::density_solve(double);

}  // namespace pec::cpu
