// The peridynamic solid (seed Eq. 9 and 14): dilation, per-bond plasticity and fracture,
// bond forces, gravity, and the solid's own symplectic Euler substeps. Formulas:
// core/physics/peridynamics.hpp; choices and the derivation of K and mu: docs/physics.md.
// Bonds are stored by particle id, so each loop maps a bond's partner id to its position.
// Bond lengths come from rest positions and displacements (pd_bond_geometry), never from x.

#include <algorithm>
#include <cmath>

#include "backend_cpu/cpu_backend.hpp"
#include "core/kernels.hpp"
#include "core/physics/contact.hpp"
#include "core/physics/peridynamics.hpp"

namespace pec::cpu {

// theta_p (Eq. 14) and D_p in one pass over the intact bonds (PdDilationSums).
template <typename Real>
void CpuBackend<Real>::solid_dilation() {
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
  dev_moment_.resize(x_.size());
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a) {
    const std::uint32_t i = solids_[a];
    const std::size_t id = static_cast<std::size_t>(id_[i]);
    const Real delta = solid_table_[material_[i]].horizon;
    PdDilationSums<Real> sums;
    for (std::uint64_t e = bonds_.offset[id]; e < bonds_.offset[id + 1]; ++e) {
      if (bonds_.broken[e]) continue;
      const std::uint32_t q = index_of_id_[static_cast<std::size_t>(bonds_.partner[e])];
      sums.add(delta, bond_rest_[e], bond_geometry(i, q, e).e, volume_[q], bond_shear_weight_[e],
               bond_dilation_weight_[e]);
    }
    dilation_[i] = sums.theta;
    dev_moment_[i] = sums.dev_moment();
  }
}

// Fracture at the critical stretch, then the plastic return mapping, on each particle's own
// bonds (the reverse bond gets the same decision from the same lengths).
template <typename Real>
void CpuBackend<Real>::solid_bond_update() {
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a) {
    const std::uint32_t i = solids_[a];
    const SolidTable<Real>& mat = solid_table_[material_[i]];
    const std::size_t id = static_cast<std::size_t>(id_[i]);
    std::uint64_t broken = 0;
    for (std::uint64_t e = bonds_.offset[id]; e < bonds_.offset[id + 1]; ++e) {
      if (!bonds_.broken[e]) {
        const std::uint32_t q = index_of_id_[static_cast<std::size_t>(bonds_.partner[e])];
        const Real x = bond_rest_[e], ext = bond_geometry(i, q, e).e;
        if (ext / x > mat.critical_stretch)
          bonds_.broken[e] = 1;
        else if (std::isfinite(mat.yield_stretch))
          bond_plastic_[e] =
              pd_plastic_update(dilation_[i], x, ext, bond_plastic_[e], mat.yield_stretch);
      }
      broken += bonds_.broken[e];
    }
    const std::uint64_t total = bonds_.offset[id + 1] - bonds_.offset[id];
    damage_[i] = total ? static_cast<Real>(broken) / static_cast<Real>(total) : Real(0);
  }
}

template <typename Real>
void CpuBackend<Real>::solid_velocity_update(Real h) {
  const V3 g(params_.gravity);
  const bool contacts = nb_offset_.size() == x_.size() + 1 && !wall_normal_.empty();
  const Real reach = static_cast<Real>(params_.spacing);
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a) {
    const std::uint32_t i = solids_[a];
    if (handle_[i] >= 0) continue;
    const SolidTable<Real>& mi = solid_table_[material_[i]];
    const std::size_t id = static_cast<std::size_t>(id_[i]);
    V3 f;
    for (std::uint64_t e = bonds_.offset[id]; e < bonds_.offset[id + 1]; ++e) {
      if (bonds_.broken[e]) continue;
      const std::size_t qid = static_cast<std::size_t>(bonds_.partner[e]);
      const std::uint32_t q = index_of_id_[qid];
      const SolidTable<Real>& mq = solid_table_[material_[q]];
      const PdBondGeometry<Real> b = bond_geometry(i, q, e);
      if (!(b.y > 0)) continue;
      const Real t = pd_bond_state(mi, bond_end(i, e), mq, bond_end(q, bonds_.reverse[e]),
                                   bond_rest_[e], b.e, dot(v_[q] - v_[i], b.r) / b.y);
      f += (t * volume_[q] / b.y) * b.r;
    }
    const Real rho = mass_[i] / volume_[i];
    V3 ai = f / rho + g;
    if (contacts) {
      WallContactSums<Real> walls;
      const Real omega = mi.wave_speed / reach;
      for_each_neighbor(i, [&](std::uint32_t j) {
        if (kind_[j] != static_cast<std::uint8_t>(Kind::Boundary)) return;
        walls.add(x_[i] - x_[j], v_[i] - v_[j], wall_normal_[static_cast<std::size_t>(id_[j])],
                  v_[j], wall_friction_[material_[j]], reach, omega);
      });
      const V3 contact = walls.contact();
      ai += contact;
      const Real mu = walls.mean_mu();
      if (mu > 0)
        ai +=
            wall_friction_acceleration(contact, mu, v_[i] + h * ai - walls.mean_wall_velocity(), h);
    }
    acc_[i] = ai;
  }
  // Applied after every acceleration is known: the bond damping reads the partners'
  // velocities, which an in-place update would mix from before and after.
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a)
    if (handle_[solids_[a]] < 0) v_[solids_[a]] += h * acc_[solids_[a]];
}

template <typename Real>
void CpuBackend<Real>::solid_position_update(Real h, Real t_end) {
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
  PEC_OMP_FOR_SOLIDS
  for (std::int64_t a = 0; a < ns; ++a) {
    const std::uint32_t i = solids_[a];
    if (handle_[i] >= 0) {
      const std::size_t k = solid_table_[material_[i]].first_handle + handle_[i];
      rigid_motion_pose(handle_motions_[k], x_rest_[i], t_end, x_[i], v_[i]);
      u_[i] = x_[i] - x_rest_[i];
    } else {
      u_[i] += h * v_[i];
      x_[i] = x_rest_[i] + u_[i];
    }
  }
}

template <typename Real>
void CpuBackend<Real>::solid_forces(double t, double dt) {
  if (solids_.empty()) return;
  const double step = params_.solid_substep();
  const int n = std::max(1, static_cast<int>(std::ceil(dt / step - 1e-9)));
  const Real h = static_cast<Real>(dt / n);
  for (int k = 0; k < n; ++k) {
    solid_dilation();
    solid_bond_update();
    solid_velocity_update(h);
    solid_position_update(h, static_cast<Real>(t + (k + 1) * (dt / n)));
  }
  solid_dilation();  // the dilation written out belongs to the final positions
}

#define PEC_INSTANTIATE(R)                                  \
  template void CpuBackend<R>::solid_dilation();            \
  template void CpuBackend<R>::solid_bond_update();         \
  template void CpuBackend<R>::solid_velocity_update(R);    \
  template void CpuBackend<R>::solid_position_update(R, R); \
  template void CpuBackend<R>::solid_forces(double, double);
PEC_INSTANTIATE(float)
PEC_INSTANTIATE(double)
#undef PEC_INSTANTIATE

}  // namespace pec::cpu
