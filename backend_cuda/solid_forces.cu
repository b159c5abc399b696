// The peridynamic solid on the device: the passes of backend_cpu/solid_forces.cpp (seed
// Eq. 9, 14; the reasons are written there), one thread per solid particle over the compact
// list of solid positions, formulas from core/physics/peridynamics.hpp. Bonds are stored by
// id; each kernel maps a partner's id to its position with index_of_id. Bond lengths come
// from rest positions and displacements (pd_bond_geometry), never from x.

#include <cmath>

#include "backend_cuda/cuda_backend.cuh"
#include "core/kernels.hpp"
#include "core/physics/contact.hpp"
#include "core/physics/peridynamics.hpp"

namespace pec::cuda {

namespace {

constexpr unsigned kThreads = 128;

template <typename Real>
__device__ PdBondEnd<Real> bond_end(const Particles<Real>& p, const BondsView<Real>& b,
                                    std::uint32_t i, std::uint64_t e) {
  const std::int64_t id = p.id[i];
  return {b.weighted_volume[id],
          b.dilation_weight[e],
          b.shear_weight[e],
          p.dilation[i],
          b.dev_moment[i],
          b.plastic[e],
          p.porous ? p.soft[i] : Real(1),
          p.porous ? p.swell[i] : Real(0)};
}

template <typename Real>
__device__ PdBondGeometry<Real> bond_geometry(const Particles<Real>& p, const BondsView<Real>& b,
                                              std::uint32_t i, std::uint32_t q, std::uint64_t e) {
  return pd_bond_geometry(p.x_rest[q] - p.x_rest[i], p.u[q] - p.u[i], b.rest[e]);
}

template <typename Real>
__global__ void dilation_kernel(Particles<Real> p, BondsView<Real> b, Materials<Real> m,
                                const std::uint32_t* solids, std::int64_t ns) {
  const std::int64_t a = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (a >= ns) return;
  const std::uint32_t i = solids[a];
  const std::int64_t id = p.id[i];
  const Real delta = m.solid[p.material[i]].horizon;
  PdDilationSums<Real> sums;
  for (std::uint64_t e = b.offset[id]; e < b.offset[id + 1]; ++e) {
    if (b.broken[e]) continue;
    const std::uint32_t q = b.index_of_id[b.partner[e]];
    sums.add(delta, b.rest[e], bond_geometry(p, b, i, q, e).e, p.volume[q], b.shear_weight[e],
             b.dilation_weight[e]);
  }
  p.dilation[i] = sums.theta;
  b.dev_moment[i] = sums.dev_moment();
}

// Fracture at the critical stretch, then the plastic return mapping, on i's own bonds.
template <typename Real>
__global__ void bond_update_kernel(Particles<Real> p, BondsView<Real> b, Materials<Real> m,
                                   const std::uint32_t* solids, std::int64_t ns) {
  const std::int64_t a = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (a >= ns) return;
  const std::uint32_t i = solids[a];
  const SolidTable<Real> mat = m.solid[p.material[i]];
  const std::int64_t id = p.id[i];
  std::uint64_t broken = 0;
  for (std::uint64_t e = b.offset[id]; e < b.offset[id + 1]; ++e) {
    if (!b.broken[e]) {
      const std::uint32_t q = b.index_of_id[b.partner[e]];
      const Real x = b.rest[e], ext = bond_geometry(p, b, i, q, e).e;
      if (ext / x > mat.critical_stretch)
        b.broken[e] = 1;
      else if (isfinite(mat.yield_stretch))
        b.plastic[e] = pd_plastic_update(p.dilation[i], x, ext, b.plastic[e], mat.yield_stretch);
    }
    broken += b.broken[e];
  }
  const std::uint64_t total = b.offset[id + 1] - b.offset[id];
  p.damage[i] = total ? static_cast<Real>(broken) / static_cast<Real>(total) : Real(0);
}

template <typename Real>
__global__ void solid_velocity_kernel(Particles<Real> p, BondsView<Real> b, Materials<Real> m,
                                      Neighbors<Real> nb, const std::uint32_t* solids,
                                      std::int64_t ns, Vec3<Real> g, Real reach, Vec3<Real>* acc) {
  const std::int64_t a = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (a >= ns) return;
  const std::uint32_t i = solids[a];
  if (p.handle[i] >= 0) return;
  const SolidTable<Real> mi = m.solid[p.material[i]];
  const std::int64_t id = p.id[i];
  const Vec3<Real> xi = p.x[i], vi = p.v[i];
  Vec3<Real> f;
  for (std::uint64_t e = b.offset[id]; e < b.offset[id + 1]; ++e) {
    if (b.broken[e]) continue;
    const std::uint32_t q = b.index_of_id[b.partner[e]];
    const PdBondGeometry<Real> g = bond_geometry(p, b, i, q, e);
    if (!(g.y > 0)) continue;
    const Real t =
        pd_bond_state(mi, bond_end(p, b, i, e), m.solid[p.material[q]],
                      bond_end(p, b, q, b.reverse[e]), b.rest[e], g.e, dot(p.v[q] - vi, g.r) / g.y);
    f += (t * p.volume[q] / g.y) * g.r;
  }
  const Real rho = p.mass[i] / p.volume[i];
  Vec3<Real> contact;
  const Real omega = mi.wave_speed / reach;
  for (std::uint64_t c = nb.offset[i]; c < nb.offset[i + 1]; ++c) {
    const std::uint32_t j = nb.index[c];
    if (p.kind[j] == static_cast<std::uint8_t>(Kind::Boundary))
      contact += wall_contact_acceleration(xi - p.x[j], vi - p.v[j], reach, omega);
  }
  acc[i] = f / rho + g + contact;
}

// After every acceleration is known (the damping reads the partners' velocities).
template <typename Real>
__global__ void solid_kick_kernel(Particles<Real> p, const std::uint32_t* solids, std::int64_t ns,
                                  const Vec3<Real>* acc, Real h) {
  const std::int64_t a = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (a >= ns) return;
  const std::uint32_t i = solids[a];
  if (p.handle[i] < 0) p.v[i] += h * acc[i];
}

template <typename Real>
__global__ void solid_position_kernel(Particles<Real> p, Materials<Real> m,
                                      const std::uint32_t* solids, std::int64_t ns, Real h,
                                      Real t_end) {
  const std::int64_t a = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (a >= ns) return;
  const std::uint32_t i = solids[a];
  if (p.handle[i] >= 0) {
    const int k = m.solid[p.material[i]].first_handle + p.handle[i];
    rigid_motion_pose(m.handle_motion[k], p.x_rest[i], t_end, p.x[i], p.v[i]);
    p.u[i] = p.x[i] - p.x_rest[i];
  } else {
    p.u[i] += h * p.v[i];
    p.x[i] = p.x_rest[i] + p.u[i];
  }
}

}  // namespace

template <typename Real>
void CudaBackend<Real>::solid_dilation() {
  dilation_kernel<<<blocks_for(n_solid_, kThreads), kThreads>>>(particles(), bonds(), materials(),
                                                                solids_.data(), n_solid_);
  check_launch(pass_, "dilation_kernel");
}

// The substeps of CpuBackend::solid_forces, each four kernels.
template <typename Real>
void CudaBackend<Real>::solid_forces(double t, double dt) {
  pass_ = "solid_forces";
  if (n_solid_ == 0) return;
  const double step = params_.solid_substep();
  const int n = std::max(1, static_cast<int>(std::ceil(dt / step - 1e-9)));
  const Real h = static_cast<Real>(dt / n);
  const Vec3<Real> g(params_.gravity);
  const Real reach = static_cast<Real>(params_.spacing);
  const unsigned blocks = blocks_for(n_solid_, kThreads);
  for (int k = 0; k < n; ++k) {
    solid_dilation();
    bond_update_kernel<<<blocks, kThreads>>>(particles(), bonds(), materials(), solids_.data(),
                                             n_solid_);
    check_launch(pass_, "bond_update_kernel");
    solid_velocity_kernel<<<blocks, kThreads>>>(particles(), bonds(), materials(), neighbors(),
                                                solids_.data(), n_solid_, g, reach, acc_.data());
    check_launch(pass_, "solid_velocity_kernel");
    solid_kick_kernel<<<blocks, kThreads>>>(particles(), solids_.data(), n_solid_, acc_.data(), h);
    check_launch(pass_, "solid_kick_kernel");
    solid_position_kernel<<<blocks, kThreads>>>(particles(), materials(), solids_.data(), n_solid_,
                                                h, static_cast<Real>(t + (k + 1) * (dt / n)));
    check_launch(pass_, "solid_position_kernel");
  }
  solid_dilation();  // the dilation written out belongs to the final positions
}

#define PEC_INSTANTIATE(R)                        \
  template void CudaBackend<R>::solid_dilation(); \
  template void CudaBackend<R>::solid_forces(double, double);
PEC_INSTANTIATE(float)
PEC_INSTANTIATE(double)
#undef PEC_INSTANTIATE

}  // namespace pec::cuda
