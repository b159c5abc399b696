// The multiphase mixture on the device: the same passes as backend_cpu/mixture.cpp (Xu et
// al. 2023; seed Eq. 5, 7, Sec. 5.2), one thread per particle, formulas from
// core/physics/mixture.hpp. The Sec. 5.2 flag loop runs on the host: each round predicts
// the transport (one gather kernel), flags, and brings back one count.

#include "backend_cuda/cuda_backend.cuh"
#include "backend_cuda/reduce.cuh"
#include "core/kernels.hpp"
#include "core/physics/mixture.hpp"

namespace pec::cuda {

namespace {

template <typename Real>
__global__ void sync_phases_kernel(Particles<Real> p) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i < p.n && p.fluid(i))
    follow_mixture_velocity(p.frac + i * p.phases, p.phase_v + i * p.phases, p.phases, p.v[i]);
}

template <typename Real>
__global__ void split_kernel(Particles<Real> p, Materials<Real> m, Real drift) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i >= p.n || !p.fluid(i)) return;
  p.v[i] = split_pressure_change(p.frac + i * p.phases, m.phase_rho, p.phase_v + i * p.phases,
                                 p.phases, p.v[i], p.rho[i], p.rho_solve[i], drift);
}

template <typename Real>
__global__ void predict_kernel(Particles<Real> p, Neighbors<Real> nb, Real h, Real dt,
                               Real diffusion, bool drift_on, const std::uint8_t* flag, Real* out,
                               Real* in, Vec3<Real>* inflow) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i >= p.n || !p.fluid(i) || flag[i]) return;
  const int np = p.phases;
  const CubicSpline<Real> kern(h);
  Real o[kMaxPhases] = {0, 0, 0, 0}, n_in[kMaxPhases] = {0, 0, 0, 0};
  Vec3<Real> f[kMaxPhases];
  const Vec3<Real> xi = p.x[i], vi = p.v[i];
  for (std::uint64_t a = nb.offset[i]; a < nb.offset[i + 1]; ++a) {
    const std::uint32_t j = nb.index[a];
    if (!p.fluid(j) || flag[j]) continue;
    const Vec3<Real> r = xi - p.x[j];
    const Vec3<Real> gw = kern.gradW(r);
    const std::int64_t i0 = i * np, j0 = std::int64_t(j) * np;
    Real d[kMaxPhases];
    pair_fraction_changes(dt, diffusion, drift_on, p.volume[j], p.frac + i0, p.phase_v + i0, vi,
                          p.frac + j0, p.phase_v + j0, p.v[j], r, gw, h, np, d);
    for (int k = 0; k < np; ++k) {
      if (d[k] < 0) {
        o[k] += d[k];
      } else {
        n_in[k] += d[k];
        f[k] += d[k] * p.phase_v[j0 + k];
      }
    }
  }
  for (int k = 0; k < np; ++k) {
    out[i * np + k] = o[k];
    in[i * np + k] = n_in[k];
    inflow[i * np + k] = f[k];
  }
}

template <typename Real>
struct NewFlagGen {
  Particles<Real> p;
  const Real* out;
  const Real* in;
  std::uint8_t* flag;
  Real max_change;
  // Flags particle i (a side effect of the reduction's generator, each i visited once) and
  // counts it.
  __device__ std::int64_t operator()(std::int64_t i) const {
    if (!p.fluid(i) || flag[i]) return 0;
    const std::int64_t i0 = i * p.phases;
    // Absorbed fluid sits in the pores: only the residual R = alpha - S drifts.
    if (!transport_flagged(p.frac + i0, out + i0, in + i0,
                           p.porous ? static_cast<const Real*>(p.sat + i0) : nullptr, p.phases,
                           max_change))
      return 0;
    flag[i] = 1;
    return 1;
  }
};

template <typename Real>
__global__ void apply_kernel(Particles<Real> p, Materials<Real> m, Real drift,
                             const std::uint8_t* flag, const Real* out, const Real* in,
                             const Vec3<Real>* inflow) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i >= p.n || !p.fluid(i)) return;
  const int np = p.phases;
  const std::int64_t i0 = i * np;
  Real* a = p.frac + i0;
  Vec3<Real>* vk = p.phase_v + i0;
  if (flag[i]) {
    const Vec3<Real> vbar = mass_averaged_velocity(a, m.phase_rho, vk, np, p.rho[i]);
    for (int k = 0; k < np; ++k) vk[k] = vbar;
    p.v[i] = vbar;
    return;
  }
  p.v[i] = apply_phase_transport(a, vk, out + i0, in + i0, inflow + i0, np, p.v[i]);
  mixture_properties(a, m.phase_rho, m.phase_mu, np, drift, p.rho[i], p.rho_solve[i], p.mu[i]);
  p.mass[i] = p.rho[i] * p.volume[i];
}

}  // namespace

template <typename Real>
void CudaBackend<Real>::sync_phase_velocities() {
  sync_phases_kernel<<<blocks_for(n_, 256), 256>>>(particles());
  check_launch(pass_, "sync_phases_kernel");
}

template <typename Real>
void CudaBackend<Real>::split_pressure_to_phases() {
  pass_ = "split_pressure_to_phases";
  if (phases_ == 1 || n_ == 0) return;
  split_kernel<<<blocks_for(n_, 256), 256>>>(particles(), materials(),
                                             static_cast<Real>(params_.mixture.drift));
  check_launch(pass_, "split_kernel");
}

template <typename Real>
void CudaBackend<Real>::phase_transport(double dt) {
  pass_ = "phase_transport";
  if (phases_ == 1 || n_ == 0) return;
  const std::size_t nk = static_cast<std::size_t>(n_) * phases_;
  frac_out_.resize(nk, pass_, "fraction outflow");
  frac_in_.resize(nk, pass_, "fraction inflow");
  phase_inflow_.resize(nk, pass_, "phase inflow momentum");
  transport_flag_.resize(static_cast<std::size_t>(n_), pass_, "transport flags");
  transport_flag_.zero(pass_, "transport flags");
  sync_phase_velocities();
  const MixtureSettings& mx = params_.mixture;
  for (;;) {
    predict_kernel<<<blocks_for(n_, 128), 128>>>(
        particles(), neighbors(), h_, static_cast<Real>(dt), static_cast<Real>(mx.diffusion),
        mx.drift > 0, transport_flag_.data(), frac_out_.data(), frac_in_.data(),
        phase_inflow_.data());
    check_launch(pass_, "predict_kernel");
    const std::int64_t flagged = device_reduce(
        n_,
        NewFlagGen<Real>{particles(), frac_out_.data(), frac_in_.data(), transport_flag_.data(),
                         static_cast<Real>(mx.max_fraction_change)},
        SumOp{}, std::int64_t(0), reduce_scratch_, pass_);
    if (flagged == 0) break;
  }
  apply_kernel<<<blocks_for(n_, 256), 256>>>(particles(), materials(), static_cast<Real>(mx.drift),
                                             transport_flag_.data(), frac_out_.data(),
                                             frac_in_.data(), phase_inflow_.data());
  check_launch(pass_, "apply_kernel");
}

template void CudaBackend<float>::sync_phase_velocities();
template void CudaBackend<float>::split_pressure_to_phases();
template void CudaBackend<float>::phase_transport(double);
template void CudaBackend<double>::sync_phase_velocities();
template void CudaBackend<double>::split_pressure_to_phases();
template void CudaBackend<double>::phase_transport(double);

}  // namespace pec::cuda
