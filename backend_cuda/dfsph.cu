// Volume-based DFSPH on the device: the same passes as backend_cpu/dfsph.cpp, with the
// formulas of core/physics/dfsph.hpp. Each Jacobi iteration is three launches: the residual
// with the stiffness increment (two lanes a particle); its mean, tested for convergence
// (ConvergeTest) by the reduction's last block; the pressure velocity update of fluid and solids
// (with extrapolated walls, stiffness_pack_kernel before it). The host reads the test's flag once
// per kSolveBatch iterations. The neighbour loops read a neighbour through two packed loads
// (solve_pack_kernel once a solve; the residual kernel each iteration).

#include <algorithm>

#include "backend_cuda/cuda_backend.cuh"
#include "backend_cuda/reduce.cuh"
#include "backend_cuda/warp.cuh"
#include "core/kernels.hpp"
#include "core/physics/dfsph.hpp"
#include "core/physics/porous.hpp"

namespace pec::cuda {

namespace {

template <typename Real>
__global__ void density_kernel(Particles<Real> p, Neighbors<Real> nb, Materials<Real> m, Real h) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i >= p.n || !p.fluid(i)) return;
  const CubicSpline<Real> k(h);
  const Vec3<Real> xi = p.x[i];
  const Real vi = p.volume[i];
  Real gamma = vi * k.W(Real(0));
  Vec3<Real> sum_grad;
  Real sum2 = 0, count = 0;
  // Eq. (17)-(18): a porous neighbour counts by the share of it that excludes i.
  for (std::uint64_t a = nb.offset[i]; a < nb.offset[i + 1]; ++a) {
    const std::uint32_t j = nb.index[a];
    const Vec3<Real> r = xi - p.x[j];
    const Real wj = p.pair_share(i, j);
    const Real vj = wj * p.volume[j];
    count += wj;
    gamma += vj * k.W(norm(r));
    const Vec3<Real> gw = k.gradW(r);
    sum_grad += vj * gw;
    if (p.fluid(j))
      sum2 += vi * p.volume[j] / p.rho_solve[j] * norm2(gw);
    else if (p.solid(j) && p.handle[j] < 0)  // it yields too (solid_pressure_reaction)
      sum2 += vi * wj * wj * p.volume[j] * p.volume[j] / p.mass[j] * norm2(gw);
  }
  p.gamma[i] = gamma;
  p.alpha[i] = dfsph_factor(sum_grad, sum2, p.rho_solve[i]);
  if (p.porous) p.support_count[i] = count;
}

// The solve's view of particle i, packed once per solve (positions, volumes, porosities and
// residual volumes do not change within it) so that a neighbour costs two aligned loads:
// xa = (x, A), vb = (v, B), with pair_share(f, j) V_j = A_j + B_j r_f for every pair: V
// times matrix_terms(phi) for a porous j, A = V, B = 0 else (phi 0). B goes into bc.x too
// (the residual kernel fills bc.y each iteration, stiffness_pack_kernel for extrapolated
// walls and the warm start).
template <typename Real>
__global__ void solve_pack_kernel(Particles<Real> p, Real4<Real>* xa, Real4<Real>* vb,
                                  Real2<Real>* bc) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i >= p.n) return;
  const Real vol = p.volume[i];
  const MatrixTerms<Real> t = matrix_terms(p.is_porous(i) ? p.porosity[i] : Real(0));
  const Vec3<Real> x = p.x[i], v = p.v[i];
  xa[i] = {x.x, x.y, x.z, vol * t.skeleton};
  vb[i] = {v.x, v.y, v.z, vol * t.pores};
  bc[i] = {vol * t.pores, Real(0)};
}

// A velocity change of particle i inside the solve: the state and its packed copy.
template <typename Real>
__device__ inline void add_solve_velocity(Particles<Real> p, Real4<Real>* vb, std::int64_t i,
                                          const Vec3<Real>& dv) {
  const Vec3<Real> v = p.v[i] + dv;
  p.v[i] = v;
  // Not .w: B stays as solve_pack_kernel wrote it.
  vb[i].x = v.x;
  vb[i].y = v.y;
  vb[i].z = v.z;
}

// The solves' mean residual over the particles that are fluid now (fluid that left the
// domain is Removed), summed and counted in one reduction, as the CPU's Mean.
struct MeanAcc {
  double sum, n;
};
struct MeanOp {
  __device__ void operator()(MeanAcc& acc, const MeanAcc& x) const {
    acc.sum += x.sum;
    acc.n += x.n;
  }
};

// After each residual, in the reduction's last block: the mean (the host's formula, in
// double, so both decide alike), the iteration it belongs to, and whether the solve stops
// there (jacobi_solve's test).
struct ConvergeTest {
  int iteration;
  double scale, tolerance;
  int min_iterations, max_iterations;
  SolveFlag* f;
  __device__ void operator()(unsigned, const MeanAcc& mean) const {
    const double error = (mean.n > 0 ? mean.sum / mean.n : 0.0) * scale;
    f->error = error;
    f->iterations = iteration;
    if ((iteration >= min_iterations && error <= tolerance) || iteration >= max_iterations)
      f->done = 1;
  }
};

constexpr unsigned kThreads = 128;

// Lanes a particle in the residual kernel: lane l of i's group takes neighbours l, l + L, ...
// One thread a particle runs each warp as long as its longest list and loads 32 lists'
// indices apart; two lanes cut the kernel on the duck late in its run (an H100, Nsight
// Compute) from 150 to 120 us and its L2 traffic from 620 to 364 MB; four lanes 124 us, eight
// 149 us. The pressure-velocity kernel keeps one thread a particle: two lanes made it 154 ->
// 158 us, four 184 us (docs/performance.md).
constexpr unsigned kResidualLanes = 2;

// Every particle's residual into dgamma and the Jacobi stiffness increment it asks for into
// dkappa (core/physics/dfsph.hpp), kResidualLanes threads a particle. (Reducing the mean in
// this kernel's last block instead, with grid_reduce_then, made an iteration ~6 us slower on
// an H100 than the separate reduction, most likely because the block's barrier holds warps
// that finished early; docs/performance.md.)
template <typename Real>
__global__ void residual_kernel(Particles<Real> p, Neighbors<Real> nb, const Real4<Real>* xa,
                                const Real4<Real>* vb, Real h, Real dt, bool density,
                                int free_surface_threshold, bool projected, Real omega, Real cheb,
                                const Real* total, const Real* previous, Real* dgamma, Real* dkappa,
                                Real2<Real>* bc, const SolveFlag* flag) {
  constexpr unsigned L = kResidualLanes;
  const std::int64_t t = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  const std::int64_t i = t / L;
  const unsigned lane = static_cast<unsigned>(t % L);
  if (i >= p.n || flag->done) return;  // uniform over i's lanes
  if (!p.fluid(i)) {
    if (lane == 0) {
      dgamma[i] = 0;
      dkappa[i] = 0;
      bc[i].y = 0;
    }
    return;
  }
  const CubicSpline<Real> k(h);
  const Vec3<Real> xi = xa[i].xyz(), vi = vb[i].xyz();
  const Real ri = p.porous ? p.residual[i] : Real(1);
  Real rate = 0;
  for (std::uint64_t a = nb.offset[i] + lane; a < nb.offset[i + 1]; a += L) {
    const std::uint32_t j = nb.index[a];
    const Real4<Real> xj = xa[j], vj = vb[j];
    rate += (xj.w + vj.w * ri) * dot(vi - vj.xyz(), k.gradW(xi - xj.xyz()));
  }
  rate = group_sum<L>(rate);
  if (lane != 0) return;
  Real dk, r;
  if (density) {
    const Real e = p.gamma[i] + dt * rate - Real(1);
    dk = density_stiffness_increment(density_kappa(e, p.alpha[i], dt), total[i], previous[i], omega,
                                     cheb, projected);
    r = density_residual(e, total[i], projected);
  } else {
    // A free-surface particle's expansion is physical: its divergence is not corrected
    // ((x < 0 ? 0 : x) is std::max(x, 0) of the reference, NaN passing through alike).
    // Absorbed fluid is held up by its fluid neighbours only (Eq. 17).
    const Real count = p.porous ? p.support_count[i] : static_cast<Real>(p.neighbor_count[i]);
    r = count < Real(free_surface_threshold) ? Real(0) : (rate < Real(0) ? Real(0) : rate);
    dk = divergence_kappa(r, p.alpha[i], dt);
  }
  dkappa[i] = dk;
  bc[i].y = dk;
  dgamma[i] = r;
}

template <typename Real>
struct ResidualGen {
  const Real* r;
  const std::uint8_t* kind;
  __device__ MeanAcc operator()(std::int64_t i) const {
    return kind[i] == static_cast<std::uint8_t>(Kind::Fluid)
               ? MeanAcc{static_cast<double>(r[i]), 1.0}
               : MeanAcc{0.0, 0.0};
  }
};

// The neighbour term c of every pair in bc.y: kap (copied with `copy`; else the residual
// kernel wrote it), but a wall's extrapolated stiffness when the walls extrapolate
// (CpuBackend::extrapolate_wall_stiffness), so that the pressure-velocity kernel reads a
// neighbour as xa and bc, two aligned loads.
template <typename Real>
__global__ void stiffness_pack_kernel(Particles<Real> p, Neighbors<Real> nb, Real h,
                                      bool extrapolate, bool copy, const Real* kap, Real2<Real>* bc,
                                      const SolveFlag* flag) {
  const std::int64_t b = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (b >= p.n || flag->done) return;
  if (!extrapolate || p.kind[b] != static_cast<std::uint8_t>(Kind::Boundary)) {
    if (copy) bc[b].y = kap[b];
    return;
  }
  const CubicSpline<Real> k(h);
  const Vec3<Real> xb = p.x[b];
  Real weighted = 0, weight = 0;
  for (std::uint64_t a = nb.offset[b]; a < nb.offset[b + 1]; ++a) {  // fluid neighbours only
    const std::uint32_t f = nb.index[a];
    const Real w = p.volume[f] * k.W(norm(xb - p.x[f]));
    weighted += w * kap[f];
    weight += w;
  }
  bc[b].y = extrapolated_wall_stiffness(weighted, weight);
}

// v_i += -dt sum_j (V_j / rho0_i)(kappa_i + kappa_j) gradW_ij: walls kappa_i (plus their
// extrapolated stiffness when given), a porous j matrix_weight(r_i, phi_j) kappa_i. With the
// packed shares every pair reads (A_j + B_j r_i) kappa_i + A_j c_j, (B_j, c_j) = bc_j, c_j
// the neighbour's stiffness (zero but for fluid and extrapolated walls, where B_j = 0 and
// A_j = V_j). The increments are added to the stiffness accumulators (when given) in the
// same pass, the total before them kept in previous.
template <typename Real>
__device__ void fluid_pressure_velocity(Particles<Real> p, Neighbors<Real> nb,
                                        const Real4<Real>* xa, Real4<Real>* vb,
                                        const Real2<Real>* bc, Real h, Real dt, const Real* kap,
                                        Real* kap_acc, Real* total_acc, Real* previous,
                                        std::int64_t i) {
  const CubicSpline<Real> k(h);
  const Vec3<Real> xi = xa[i].xyz();
  const Real ki = kap[i];
  const Real ri = p.porous ? p.residual[i] : Real(1);
  Vec3<Real> acc;
  for (std::uint64_t a = nb.offset[i]; a < nb.offset[i + 1]; ++a) {
    const std::uint32_t j = nb.index[a];
    const Real4<Real> xj = xa[j];
    const Real2<Real> bcj = bc[j];
    acc -= ((xj.w + bcj.x * ri) * ki + xj.w * bcj.y) * k.gradW(xi - xj.xyz());
  }
  add_solve_velocity(p, vb, i, (dt / p.rho_solve[i]) * acc);
  if (kap_acc) kap_acc[i] += ki;
  if (total_acc) {
    previous[i] = total_acc[i];
    total_acc[i] += ki;
  }
}

// The free solid particle s's reaction to the push of stiffness kap (Eq. 17b), in the same
// update (CpuBackend::solid_pressure_reaction says why), by the lanes of one warp
// (warp.cuh): the few solids, each with a long list, would leave most of the card idle a
// thread apiece.
template <typename Real>
__device__ void solid_pressure_reaction(Particles<Real> p, Neighbors<Real> nb, Real4<Real>* vb,
                                        std::uint32_t s, unsigned lane, Real h, Real dt,
                                        const Real* kap) {
  if (p.handle[s] >= 0) return;  // uniform over the warp
  const CubicSpline<Real> k(h);
  const Vec3<Real> xs = p.x[s];
  Vec3<Real> impulse;
  for (std::uint64_t c = nb.offset[s] + lane; c < nb.offset[s + 1]; c += kLanes) {
    const std::uint32_t j = nb.index[c];
    if (!p.fluid(j)) continue;
    impulse += (p.pair_share(j, s) * p.volume[j] * kap[j]) * k.gradW(p.x[j] - xs);
  }
  impulse = warp_sum(impulse);
  if (lane == 0) add_solve_velocity(p, vb, s, (dt * p.volume[s] / p.mass[s]) * impulse);
}

// Both in one launch: the first fluid_blocks blocks take the fluid a thread each, the rest
// the solids a warp each. Neither reads what the other writes (a fluid's velocity, a
// solid's); the solids' warps fill the card in the fluid's tail instead of running alone
// after it (the duck on an H100: 0.25 ms a step less than with the solids' blocks first,
// 0.4 ms less than two launches; docs/performance.md).
template <typename Real>
__global__ void pressure_velocity_kernel(Particles<Real> p, Neighbors<Real> nb,
                                         const Real4<Real>* xa, Real4<Real>* vb,
                                         const Real2<Real>* bc, Real h, Real dt, const Real* kap,
                                         Real* kap_acc, Real* total_acc, Real* previous,
                                         const std::uint32_t* solids, std::int64_t ns,
                                         unsigned fluid_blocks, const SolveFlag* flag) {
  if (flag->done) return;
  if (blockIdx.x >= fluid_blocks) {  // uniform over the block
    const unsigned lane = threadIdx.x % kLanes;
    const std::int64_t a =
        ((blockIdx.x - fluid_blocks) * std::int64_t(blockDim.x) + threadIdx.x) / kLanes;
    if (a < ns) solid_pressure_reaction(p, nb, vb, solids[a], lane, h, dt, kap);
    return;
  }
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i < p.n && p.fluid(i))
    fluid_pressure_velocity(p, nb, xa, vb, bc, h, dt, kap, kap_acc, total_acc, previous, i);
}

// The warm start "last": beta times what kap holds (the clamped scheme's last increments,
// the projected one's last total).
template <typename Real>
__global__ void warm_start_kernel(Particles<Real> p, Real beta, Real* kap, Real* total,
                                  Real* previous) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i >= p.n) return;
  total[i] = previous[i] = p.fluid(i) ? beta * kap[i] : Real(0);
  kap[i] = 0;
}

// The bounded warm start (core/physics/dfsph.hpp), first half: m = min(T^(n-1), T^(n-2)),
// and the last total becomes the prior.
template <typename Real>
__global__ void warm_start_minimum_kernel(Particles<Real> p, const Real* kap, Real* prior,
                                          Real* m) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i >= p.n) return;
  m[i] = p.fluid(i) ? warm_start_minimum(kap[i], prior[i]) : Real(0);
  prior[i] = kap[i];
}

// Second half: beta min(m_i, <m>_i) over i and its fluid neighbours.
template <typename Real>
__global__ void bounded_warm_start_kernel(Particles<Real> p, Neighbors<Real> nb, Real h, Real beta,
                                          const Real* m, Real* kap, Real* total, Real* previous) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i >= p.n) return;
  kap[i] = 0;
  if (!p.fluid(i)) {
    total[i] = previous[i] = 0;
    return;
  }
  const CubicSpline<Real> k(h);
  const Vec3<Real> xi = p.x[i];
  Real sum = p.volume[i] * k.W(Real(0));
  Real weighted = sum * m[i];
  for (std::uint64_t a = nb.offset[i]; a < nb.offset[i + 1]; ++a) {
    const std::uint32_t j = nb.index[a];
    if (!p.fluid(j)) continue;
    const Real w = p.volume[j] * k.W(norm(xi - p.x[j]));
    sum += w;
    weighted += w * m[j];
  }
  total[i] = previous[i] = bounded_warm_start(beta, m[i], weighted, sum);
}

template <typename Real>
__global__ void pressure_kernel(Particles<Real> p, const Real* total) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i < p.n) p.pressure[i] = p.fluid(i) ? total[i] * p.gamma[i] * p.gamma[i] : Real(0);
}

// Iterations launched before the host reads the flag: each read is a round trip that leaves
// the device idle (reading once per 4 saved ~7 us an iteration on an H100, docs/performance.md);
// the iterations launched past convergence return at once.
constexpr int kSolveBatch = 4;

}  // namespace

template <typename Real>
void CudaBackend<Real>::compute_density() {
  pass_ = "compute_density";
  if (n_ == 0) return;
  density_kernel<<<blocks_for(n_, kThreads), kThreads>>>(particles(), neighbors(), materials(), h_);
  check_launch(pass_, "density_kernel");
}

template <typename Real>
void CudaBackend<Real>::apply_pressure_velocity(const Real* kap, Real* kap_acc, Real* total_acc,
                                                Real dt, bool packed) {
  const bool extrapolate = params_.solver.wall_pressure == WallPressure::Extrapolated;
  if (extrapolate || !packed) {
    stiffness_pack_kernel<<<blocks_for(n_, kThreads), kThreads>>>(
        particles(), neighbors(), h_, extrapolate, !packed, kap, solve_bc_.data(),
        solve_flag_.data());
    check_launch(pass_, "stiffness_pack_kernel");
  }
  const unsigned fluid_blocks = blocks_for(n_, kThreads);
  pressure_velocity_kernel<<<fluid_blocks + blocks_for(n_solid_ * kLanes, kThreads), kThreads>>>(
      particles(), neighbors(), solve_xa_.data(), solve_vb_.data(), solve_bc_.data(), h_, dt, kap,
      kap_acc, total_acc, kappa_prev_.data(), solids_.data(), n_solid_, fluid_blocks,
      solve_flag_.data());
  check_launch(pass_, "pressure_velocity_kernel");
}

template <typename Real>
void CudaBackend<Real>::residual(Real dt, bool density, Real cheb, int iteration, double scale,
                                 double tolerance) {
  const SolverSettings& s = params_.solver;
  const bool projected = density && s.density_scheme == DensityScheme::Projected;
  const Real omega = density ? static_cast<Real>(s.relaxation) : Real(1);
  SolveFlag* flag = solve_flag_.data();
  residual_kernel<<<blocks_for(n_ * kResidualLanes, kThreads), kThreads>>>(
      particles(), neighbors(), solve_xa_.data(), solve_vb_.data(), h_, dt, density,
      free_surface_threshold_, projected, omega, cheb, dkappa_total_.data(), kappa_prev_.data(),
      dgamma_.data(), dkappa_.data(), solve_bc_.data(), flag);
  check_launch(pass_, "residual_kernel");
  device_reduce_then(
      n_, ResidualGen<Real>{dgamma_.data(), kind_.data()}, MeanOp{}, MeanAcc{0.0, 0.0},
      ConvergeTest{iteration, scale, tolerance, s.min_iterations, s.max_iterations, flag},
      reduce_scratch_, pass_, &flag->done);
}

// The Jacobi iterations of backend_cpu/dfsph.cpp (the reference and its reasons are there):
// cold divergence solve, warm-started density solve (CpuBackend::warm_start).
template <typename Real>
SolveInfo CudaBackend<Real>::jacobi_solve(DeviceArray<Real>& kap, Real dt, bool density) {
  const SolverSettings& s = params_.solver;
  const double tolerance = density ? s.density_tolerance : s.divergence_tolerance;
  const bool projected = density && s.density_scheme == DensityScheme::Projected;
  const double rho = density ? s.chebyshev : 0.0;
  const bool bounded = s.warm_start_mode == WarmStart::Bounded;
  const bool warm = s.warm_start && density;
  const Real beta = static_cast<Real>(s.warm_start_factor);
  solve_pack_kernel<<<blocks_for(n_, 256), 256>>>(particles(), solve_xa_.data(), solve_vb_.data(),
                                                  solve_bc_.data());
  check_launch(pass_, "solve_pack_kernel");
  solve_flag_.zero(pass_, "solve convergence");
  if (warm && bounded) {
    Real* m = dkappa_.data();  // free until the first residual
    warm_start_minimum_kernel<<<blocks_for(n_, 256), 256>>>(particles(), kap.data(),
                                                            kappa_prior_.data(), m);
    check_launch(pass_, "warm_start_minimum_kernel");
    bounded_warm_start_kernel<<<blocks_for(n_, kThreads), kThreads>>>(
        particles(), neighbors(), h_, beta, m, kap.data(), dkappa_total_.data(),
        kappa_prev_.data());
    check_launch(pass_, "bounded_warm_start_kernel");
    apply_pressure_velocity(dkappa_total_.data(), nullptr, nullptr, dt, false);
  } else if (warm) {
    warm_start_kernel<<<blocks_for(n_, 256), 256>>>(particles(), beta, kap.data(),
                                                    dkappa_total_.data(), kappa_prev_.data());
    check_launch(pass_, "warm_start_kernel");
    apply_pressure_velocity(dkappa_total_.data(), nullptr, nullptr, dt, false);
  } else {
    dkappa_total_.zero(pass_, "solver totals");
    kappa_prev_.zero(pass_, "solver totals");
    kap.zero(pass_, "stiffness");
  }
  // The reference's loop, decided on the device (ConvergeTest) and read once a batch.
  const double scale = density ? 1.0 : static_cast<double>(dt);
  const int max_iterations = std::max(0, s.max_iterations);  // at least one residual, as the CPU
  SolveFlag f{0.0, 0, 0};
  double w = 1.0;
  for (int it = 0; !f.done;) {
    for (int k = 0; k < kSolveBatch && it <= max_iterations; ++k, ++it) {
      w = chebyshev_weight(it, rho, w);
      residual(dt, density, static_cast<Real>(w), it, scale, tolerance);
      if (it < max_iterations)
        apply_pressure_velocity(dkappa_.data(), kap.data(), dkappa_total_.data(), dt, true);
    }
    check(cudaMemcpy(&f, solve_flag_.data(), sizeof f, cudaMemcpyDeviceToHost), pass_,
          "solve convergence");
  }
  SolveInfo info;
  info.error = f.error;
  info.iterations = f.iterations;
  // The next step starts from this step's total (bounded warm start, or the projected
  // scheme's last total) or from its increments (kap: the clamped scheme's last increments).
  if (projected || (density && bounded))
    check(cudaMemcpy(kap.data(), dkappa_total_.data(), n_ * sizeof(Real), cudaMemcpyDeviceToDevice),
          pass_, "stiffness total");
  return info;
}

template <typename Real>
SolveInfo CudaBackend<Real>::divergence_solve(double dt) {
  pass_ = "divergence_solve";
  if (!params_.solver.divergence_solve || n_ == 0) return {};
  return jacobi_solve(kappa_v_, static_cast<Real>(dt), false);
}

template <typename Real>
SolveInfo CudaBackend<Real>::density_solve(double dt) {
  pass_ = "density_solve";
  if (n_ == 0) return {};
  const SolveInfo info = jacobi_solve(kappa_, static_cast<Real>(dt), true);
  pressure_kernel<<<blocks_for(n_, 256), 256>>>(particles(), dkappa_total_.data());
  check_launch(pass_, "pressure_kernel");
  return info;
}

#define PEC_INSTANTIATE(R)                                                          \
  template void CudaBackend<R>::compute_density();                                  \
  template void CudaBackend<R>::apply_pressure_velocity(const R*, R*, R*, R, bool); \
  template void CudaBackend<R>::residual(R, bool, R, int, double, double);          \
  template SolveInfo CudaBackend<R>::jacobi_solve(DeviceArray<R>&, R, bool);        \
  template SolveInfo CudaBackend<R>::divergence_solve(double);                      \
  template SolveInfo CudaBackend<R>::density_solve(double);
PEC_INSTANTIATE(float)
PEC_INSTANTIATE(double)
#undef PEC_INSTANTIATE

}  // namespace pec::cuda
