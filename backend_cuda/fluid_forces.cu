// Non-pressure forces on fluid on the device (seed Alg. 1, lines 1-2): gravity, the Laplacian
// viscosity and XSPH of core/physics/viscosity.hpp, as backend_cpu/fluid_forces.cpp. One
// kernel gathers the change from the old velocities into acc, a second applies it, so every
// particle sees the same velocity field.

#include "backend_cuda/cuda_backend.cuh"
#include "core/kernels.hpp"
#include "core/physics/mixture.hpp"
#include "core/physics/viscosity.hpp"

namespace pec::cuda {

namespace {

template <typename Real>
__global__ void non_pressure_kernel(Particles<Real> p, Neighbors<Real> nb, Materials<Real> m,
                                    Real h, Real dt, Vec3<Real> g, Real eps, Vec3<Real>* acc) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i >= p.n || !p.fluid(i)) return;
  const CubicSpline<Real> k(h);
  const Vec3<Real> xi = p.x[i], vi = p.v[i];
  const Real mu_i = p.mu[i];
  const Real mass_i = p.mass[i];
  const Real vol_i = p.volume[i] / p.gamma[i];
  const Real free_i = xsph_free_share(p.porous ? p.residual : nullptr, i);
  Vec3<Real> smooth;
  ViscousSum<Real> viscous;
  for (std::uint64_t a = nb.offset[i]; a < nb.offset[i + 1]; ++a) {
    const std::uint32_t j = nb.index[a];
    const Vec3<Real> r = xi - p.x[j];
    const Vec3<Real> gw = k.gradW(r);
    const Real w = k.W(norm(r));
    const Vec3<Real> vj = p.v[j];
    if (p.fluid(j)) {
      const Real vol_j = p.volume[j] / p.gamma[j];
      viscous.add(Real(0.5) * (mu_i + p.mu[j]), vol_i, vol_j, p.volume[i], p.volume[j], r, vi - vj,
                  gw, h);
      smooth += xsph_pair_term(mass_i, p.mass[j], Real(0.5) * (vol_i + vol_j), vj - vi, w);
    } else if (p.solid(j)) {  // smooths like fluid and takes the reaction (solid_xsph_kernel)
      smooth +=
          free_i * xsph_pair_term(mass_i, p.mass[j], Real(0.5) * (vol_i + p.volume[j]), vj - vi, w);
    } else {
      viscous.add(m.wall_mu[p.material[j]], vol_i, p.volume[j], p.volume[i], p.volume[j], r,
                  vi - vj, gw, h);
      smooth += free_i * xsph_wall_term(p.volume[j], vj - vi, w);
    }
  }
  acc[i] = (g + viscous.acceleration(mass_i, dt)) * dt + eps * smooth;
}

// The solid's side of the fluid-solid XSPH pairs, m_f dv_f = -m_s dv_s (handles follow their
// script).
template <typename Real>
__global__ void solid_xsph_kernel(Particles<Real> p, Neighbors<Real> nb,
                                  const std::uint32_t* solids, std::int64_t ns, Real h, Real eps,
                                  Vec3<Real>* acc) {
  const std::int64_t a = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (a >= ns) return;
  const std::uint32_t s = solids[a];
  Vec3<Real> smooth;
  if (p.handle[s] < 0) {
    const CubicSpline<Real> k(h);
    const Vec3<Real> xs = p.x[s], vs = p.v[s];
    for (std::uint64_t c = nb.offset[s]; c < nb.offset[s + 1]; ++c) {
      const std::uint32_t j = nb.index[c];
      if (!p.fluid(j)) continue;
      const Real vol_j = p.volume[j] / p.gamma[j];
      const Real share = xsph_free_share(p.porous ? p.residual : nullptr, j);
      smooth += share * xsph_pair_term(p.mass[s], p.mass[j], Real(0.5) * (vol_j + p.volume[s]),
                                       p.v[j] - vs, k.W(norm(p.x[j] - xs)));
    }
  }
  acc[s] = eps * smooth;
}

template <typename Real>
__global__ void solid_add_kernel(Particles<Real> p, const std::uint32_t* solids, std::int64_t ns,
                                 const Vec3<Real>* acc) {
  const std::int64_t a = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (a < ns) p.v[solids[a]] += acc[solids[a]];
}

// Every phase takes the non-pressure change alike, then the interphase drag (M^I of Eq. 7).
template <typename Real>
__global__ void add_velocity_kernel(Particles<Real> p, Materials<Real> m, const Vec3<Real>* acc,
                                    Real dt, Real tau) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i >= p.n || !p.fluid(i)) return;
  p.v[i] += acc[i];
  if (p.phases == 1) return;
  Vec3<Real>* vk = p.phase_v + i * p.phases;
  for (int k = 0; k < p.phases; ++k) vk[k] += acc[i];
  p.v[i] = interphase_drag(p.frac + i * p.phases, m.phase_rho, vk, p.phases, p.rho[i], dt, tau);
}

}  // namespace

template <typename Real>
void CudaBackend<Real>::fluid_non_pressure(double dt) {
  pass_ = "fluid_non_pressure";
  if (n_ == 0) return;
  non_pressure_kernel<<<blocks_for(n_, 128), 128>>>(
      particles(), neighbors(), materials(), h_, static_cast<Real>(dt), V3(params_.gravity),
      static_cast<Real>(params_.solver.xsph), acc_.data());
  check_launch(pass_, "non_pressure_kernel");
  if (n_solid_ > 0) {
    solid_xsph_kernel<<<blocks_for(n_solid_, 128), 128>>>(
        particles(), neighbors(), solids_.data(), n_solid_, h_,
        static_cast<Real>(params_.solver.xsph), acc_.data());
    check_launch(pass_, "solid_xsph_kernel");
  }
  add_velocity_kernel<<<blocks_for(n_, 256), 256>>>(
      particles(), materials(), acc_.data(), static_cast<Real>(dt),
      static_cast<Real>(params_.mixture.relaxation_time));
  check_launch(pass_, "add_velocity_kernel");
  if (n_solid_ > 0) {
    solid_add_kernel<<<blocks_for(n_solid_, 256), 256>>>(particles(), solids_.data(), n_solid_,
                                                         acc_.data());
    check_launch(pass_, "solid_add_kernel");
  }
}

template void CudaBackend<float>::fluid_non_pressure(double);
template void CudaBackend<double>::fluid_non_pressure(double);

}  // namespace pec::cuda
