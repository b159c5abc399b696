// The peridynamic solid on the device: the passes of backend_cpu/solid_forces.cpp (seed
// Eq. 9, 14; the reasons are written there), one warp per solid particle over the compact
// list of solid positions, formulas from core/physics/peridynamics.hpp. A particle's bonds
// are contiguous, so the warp's lanes take consecutive bonds and their loads coalesce (one
// thread per particle read each bond array with a stride of the bond count); the lanes'
// sums meet in a butterfly (warp_sum). A bond's rest length, weights and plastic extension
// are one 4-vector (BondsView::w), so that the reverse end costs one sector, not three; what
// a bond reads of its partner is four 4-vectors by slot in the solid list (SolidPack), the
// slot of each bond's partner refreshed by index_solids after every reorder. Bond lengths
// come from rest positions and displacements (pd_bond_geometry), never from x.

#include <cmath>

#include "backend_cuda/cuda_backend.cuh"
#include "backend_cuda/warp.cuh"
#include "core/kernels.hpp"
#include "core/physics/contact.hpp"
#include "core/physics/peridynamics.hpp"

namespace pec::cuda {

namespace {

constexpr unsigned kThreads = 128;
// End a of a bond whose packed data (BondsView::w) is w.
template <typename Real>
__device__ PdBondEnd<Real> bond_end(const SolidPack<Real>& k, std::uint32_t a,
                                    const Real4<Real>& w) {
  const Real4<Real> td = k.td[a];
  return {k.rest[a].w, w.y, w.z, td.x, td.y, w.w, k.vs[a].w, td.z};
}

template <typename Real>
__device__ PdBondGeometry<Real> bond_geometry(const Real4<Real>& rest_a, const Real4<Real>& du_a,
                                              const Real4<Real>& rest_q, const Real4<Real>& du_q,
                                              Real rest) {
  return pd_bond_geometry(rest_q.xyz() - rest_a.xyz(), du_q.xyz() - du_a.xyz(), rest);
}

// The slot's fields that change outside the substeps, at the start of solid_forces.
template <typename Real>
__global__ void solid_pack_kernel(Particles<Real> p, SolidPack<Real> k, const std::uint32_t* solids,
                                  std::int64_t ns) {
  const std::int64_t a = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (a >= ns) return;
  const std::uint32_t i = solids[a];
  const Vec3<Real> u = p.u[i], v = p.v[i];
  k.du[a] = {u.x, u.y, u.z, p.volume[i]};
  k.vs[a] = {v.x, v.y, v.z, p.porous ? p.soft[i] : Real(1)};
  k.td[a] = {Real(0), Real(0), p.porous ? p.swell[i] : Real(0), static_cast<Real>(p.material[i])};
}

// The dilation theta_i and deviatoric moment of i (slot a) over its unbroken bonds; with
// `update` also the bond update that follows it in a substep (CpuBackend::solid_forces):
// fracture at the critical stretch and the plastic return mapping, on i's own bonds only.
// The update reads no other particle's dilation or bonds, so one pass over the bonds serves
// both: a bond breaking now still counts in this theta, as when the two ran one after the
// other. Called by the whole warp of i; lane l takes bonds l, l + 32, ...
template <typename Real>
__device__ void dilation_and_bonds(Particles<Real>& p, BondsView<Real>& b, SolidPack<Real>& k,
                                   const Materials<Real>& m, std::uint32_t i, std::uint32_t a,
                                   unsigned lane, bool update) {
  const std::int64_t id = p.id[i];
  const SolidTable<Real>& mat = m.solid[p.material[i]];
  const std::uint64_t first = b.offset[id], end = b.offset[id + 1];
  const Real4<Real> rest_a = k.rest[a], du_a = k.du[a];
  PdDilationSums<Real> sums;
  unsigned broken = 0;
  for (std::uint64_t e = first + lane; e < end; e += kLanes) {
    if (b.broken[e]) {
      ++broken;
      continue;
    }
    const std::uint32_t q = b.partner[e];
    const Real4<Real> w = b.w[e], du_q = k.du[q];
    const Real x = w.x, ext = bond_geometry(rest_a, du_a, k.rest[q], du_q, x).e;
    sums.add(mat.horizon, x, ext, du_q.w, w.z, w.y);
    if (update && ext / x > mat.critical_stretch) {
      b.broken[e] = 1;
      ++broken;
    }
  }
  sums.theta = warp_sum(sums.theta);
  sums.moment = warp_sum(sums.moment);
  sums.rest_moment = warp_sum(sums.rest_moment);
  if (lane == 0) {
    p.dilation[i] = sums.theta;
    k.td[a].x = sums.theta;
    k.td[a].y = sums.dev_moment();
  }
  if (!update) return;
  broken = warp_sum(broken);
  if (isfinite(mat.yield_stretch))  // needs the whole theta_i
    for (std::uint64_t e = first + lane; e < end; e += kLanes)
      if (!b.broken[e]) {
        const Real4<Real> w = b.w[e];
        const std::uint32_t q = b.partner[e];
        const Real ext = bond_geometry(rest_a, du_a, k.rest[q], k.du[q], w.x).e;
        b.w[e].w = pd_plastic_update(sums.theta, w.x, ext, w.w, mat.yield_stretch);
      }
  if (lane == 0)
    p.damage[i] =
        end > first ? static_cast<Real>(broken) / static_cast<Real>(end - first) : Real(0);
}

template <typename Real>
__global__ void dilation_kernel(Particles<Real> p, BondsView<Real> b, SolidPack<Real> k,
                                Materials<Real> m, const std::uint32_t* solids, std::int64_t ns,
                                bool update) {
  unsigned lane;
  const std::int64_t a = warp_item(lane);
  if (a < ns)
    dilation_and_bonds(p, b, k, m, solids[a], static_cast<std::uint32_t>(a), lane, update);
}

// Each bond's partner slot, after a reorder moved the particles.
__global__ void partner_slot_kernel(const std::int64_t* partner, const std::uint32_t* index_of_id,
                                    const std::uint32_t* solid_slot, std::uint64_t bonds,
                                    std::uint32_t* partner_slot) {
  const std::uint64_t e = blockIdx.x * std::uint64_t(blockDim.x) + threadIdx.x;
  if (e < bonds) partner_slot[e] = solid_slot[index_of_id[partner[e]]];
}

template <typename Real>
__global__ void solid_velocity_kernel(Particles<Real> p, BondsView<Real> b, SolidPack<Real> k,
                                      Materials<Real> m, Neighbors<Real> nb,
                                      const std::uint32_t* solids, std::int64_t ns, Vec3<Real> g,
                                      Real reach, Real h, const Vec3<Real>* wall_normal,
                                      Vec3<Real>* acc) {
  unsigned lane;
  const std::int64_t a = warp_item(lane);
  if (a >= ns) return;
  const std::uint32_t i = solids[a];
  if (p.handle[i] >= 0) return;
  const SolidTable<Real> mi = m.solid[p.material[i]];
  const std::int64_t id = p.id[i];
  const Vec3<Real> xi = p.x[i], vi = p.v[i];
  const Real4<Real> rest_a = k.rest[a], du_a = k.du[a];
  Vec3<Real> f;
  for (std::uint64_t e = b.offset[id] + lane; e < b.offset[id + 1]; e += kLanes) {
    if (b.broken[e]) continue;
    const std::uint32_t q = b.partner[e];
    const Real4<Real> w = b.w[e], du_q = k.du[q];
    const PdBondGeometry<Real> gq = bond_geometry(rest_a, du_a, k.rest[q], du_q, w.x);
    if (!(gq.y > 0)) continue;
    const Real4<Real> wq = b.w[b.reverse[e]];  // one vector load of the reverse end
    const PdBondEnd<Real> end_q = bond_end(k, q, wq);
    const Real t = pd_bond_state(mi, bond_end(k, static_cast<std::uint32_t>(a), w),
                                 m.solid[static_cast<int>(k.td[q].w)], end_q, w.x, gq.e,
                                 dot(k.vs[q].xyz() - vi, gq.r) / gq.y);
    f += (t * du_q.w / gq.y) * gq.r;
  }
  WallContactSums<Real> walls;
  if (wall_normal) {
    const Real omega = mi.wave_speed / reach;
    for (std::uint64_t c = nb.offset[i] + lane; c < nb.offset[i + 1]; c += kLanes) {
      const std::uint32_t j = nb.index[c];
      if (p.kind[j] != static_cast<std::uint8_t>(Kind::Boundary)) continue;
      walls.add(xi - p.x[j], vi - p.v[j], wall_normal[p.id[j]], p.v[j],
                m.wall_friction[p.material[j]], reach, omega);
    }
  }
  f = warp_sum(f);
  walls.push = warp_sum(walls.push);
  walls.weight = warp_sum(walls.weight);
  walls.mu = warp_sum(walls.mu);
  if (walls.mu > Real(0)) walls.wall_v = warp_sum(walls.wall_v);  // the same on every lane
  if (lane != 0) return;
  const Vec3<Real> contact = walls.contact();
  Vec3<Real> ai = f / (p.mass[i] / p.volume[i]) + g + contact;
  const Real mu = walls.mean_mu();
  if (mu > Real(0))
    ai += wall_friction_acceleration(contact, mu, vi + h * ai - walls.mean_wall_velocity(), h);
  acc[i] = ai;
}

// After every acceleration is known (the damping reads the partners' velocities): the kick
// of CpuBackend::solid_velocity_update, then solid_position_update from the particle's own
// new velocity; one kernel, since neither reads another particle.
template <typename Real>
__global__ void solid_kick_position_kernel(Particles<Real> p, SolidPack<Real> pack,
                                           Materials<Real> m, const std::uint32_t* solids,
                                           std::int64_t ns, const Vec3<Real>* acc, Real h,
                                           Real t_end) {
  const std::int64_t a = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (a >= ns) return;
  const std::uint32_t i = solids[a];
  if (p.handle[i] >= 0) {
    const int k = m.solid[p.material[i]].first_handle + p.handle[i];
    rigid_motion_pose(m.handle_motion[k], p.x_rest[i], t_end, p.x[i], p.v[i]);
    p.u[i] = p.x[i] - p.x_rest[i];
  } else {
    const Vec3<Real> v = p.v[i] + h * acc[i];
    p.v[i] = v;
    p.u[i] += h * v;
    p.x[i] = p.x_rest[i] + p.u[i];
  }
  const Vec3<Real> u = p.u[i], v = p.v[i];
  pack.du[a] = {u.x, u.y, u.z, pack.du[a].w};
  pack.vs[a] = {v.x, v.y, v.z, pack.vs[a].w};
}

}  // namespace

template <typename Real>
void CudaBackend<Real>::solid_dilation(bool update_bonds) {
  dilation_kernel<<<blocks_for(n_solid_ * kLanes, kThreads), kThreads>>>(
      particles(), bonds(), solid_pack(), materials(), solids_.data(), n_solid_, update_bonds);
  check_launch(pass_, "dilation_kernel");
}

template <typename Real>
void CudaBackend<Real>::index_bond_partners() {
  const std::uint64_t bonds = bond_partner_.size();
  bond_partner_slot_.resize(bonds, pass_, "bond partner slots");
  if (bonds == 0) return;
  partner_slot_kernel<<<static_cast<unsigned>((bonds + 255) / 256), 256>>>(
      bond_partner_.data(), index_of_id_.data(), solid_slot_.data(), bonds,
      bond_partner_slot_.data());
  check_launch(pass_, "partner_slot_kernel");
}

// The substeps of CpuBackend::solid_forces, each three kernels, after the solids' pack takes
// what the other passes changed.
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
  solid_pack_kernel<<<blocks, kThreads>>>(particles(), solid_pack(), solids_.data(), n_solid_);
  check_launch(pass_, "solid_pack_kernel");
  for (int k = 0; k < n; ++k) {
    solid_dilation(true);
    solid_velocity_kernel<<<blocks_for(n_solid_ * kLanes, kThreads), kThreads>>>(
        particles(), bonds(), solid_pack(), materials(), neighbors(), solids_.data(), n_solid_, g,
        reach, h, wall_normal_.size() ? wall_normal_.data() : nullptr, acc_.data());
    check_launch(pass_, "solid_velocity_kernel");
    solid_kick_position_kernel<<<blocks, kThreads>>>(particles(), solid_pack(), materials(),
                                                     solids_.data(), n_solid_, acc_.data(), h,
                                                     static_cast<Real>(t + (k + 1) * (dt / n)));
    check_launch(pass_, "solid_kick_position_kernel");
  }
  solid_dilation();  // the dilation written out belongs to the final positions
}

#define PEC_INSTANTIATE(R)                             \
  template void CudaBackend<R>::solid_dilation(bool);  \
  template void CudaBackend<R>::index_bond_partners(); \
  template void CudaBackend<R>::solid_forces(double, double);
PEC_INSTANTIATE(float)
PEC_INSTANTIATE(double)
#undef PEC_INSTANTIATE

}  // namespace pec::cuda
