// CpuBackend: state transfer, neighbour search, integration and reductions. The solver passes
// are in dfsph.cpp, the non-pressure forces in fluid_forces.cpp.

#include "backend_cpu/cpu_backend.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "backend_cpu/blocked_reduce.hpp"
#include "core/physics/advect.hpp"
#include "core/physics/dfsph.hpp"
#include "core/physics/emitter_slots.hpp"
#include "core/physics/peridynamics.hpp"
#include "core/scene/particles.hpp"

namespace pec::cpu {

namespace {

// Permutes an array of `k` consecutive elements per particle (an empty one stays empty).
template <typename T>
void permute_blocks(std::vector<T>& a, const std::vector<std::uint32_t>& order, int k) {
  if (a.empty()) return;
  std::vector<T> out(a.size());
  const std::int64_t n = static_cast<std::int64_t>(order.size());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i)
    for (int c = 0; c < k; ++c) out[i * k + c] = a[std::size_t(order[i]) * k + c];
  a.swap(out);
}

template <typename T>
void permute(std::vector<T>& a, const std::vector<std::uint32_t>& order) {
  permute_blocks(a, order, 1);
}

template <typename Dst, typename Src>
void convert(std::vector<Dst>& dst, const std::vector<Src>& src) {
  dst.resize(src.size());
  for (std::size_t i = 0; i < src.size(); ++i) dst[i] = static_cast<Dst>(src[i]);
}

template <typename Dst, typename Src>
void convert_vec(std::vector<Vec3<Dst>>& dst, const std::vector<Vec3<Src>>& src) {
  dst.resize(src.size());
  for (std::size_t i = 0; i < src.size(); ++i) dst[i] = Vec3<Dst>(src[i]);
}

}  // namespace

template <typename Real>
Precision CpuBackend<Real>::precision() const {
  return sizeof(Real) == sizeof(float) ? Precision::Float : Precision::Double;
}

template <typename Real>
std::string CpuBackend<Real>::device() const {
  return "CPU, OpenMP, " + std::to_string(omp_get_max_threads()) + " threads";
}

template <typename Real>
void CpuBackend<Real>::upload(const ParticleState& s, const SimParams& p, double time) {
  s.check_displacement();
  s.check_bodies(p.fluids.size(), p.boundaries.size(), p.solids.size());
  s.check_porous_fields();
  use_particle_loop_schedule();
  params_ = p;
  h_ = static_cast<Real>(p.support_radius);
  free_surface_threshold_ = free_surface_neighbor_threshold(p.support_radius / p.spacing);
  fluid_rho0_.clear();
  fluid_mu_.clear();
  for (const auto& f : p.fluids) {
    fluid_rho0_.push_back(static_cast<Real>(f.density));
    fluid_mu_.push_back(static_cast<Real>(f.viscosity));
  }
  phases_ = p.phases.empty() ? 1 : static_cast<int>(p.phases.size());
  if (s.n_phases != phases_)
    throw std::invalid_argument("state has " + std::to_string(s.n_phases) + " phases, the scene " +
                                std::to_string(phases_));
  phase_rho_.clear();
  phase_mu_.clear();
  for (const auto& ph : p.phases) {
    phase_rho_.push_back(static_cast<Real>(ph.density));
    phase_mu_.push_back(static_cast<Real>(ph.viscosity));
  }
  wall_mu_.clear();
  wall_friction_.clear();
  motions_.clear();
  moving_.clear();
  for (const auto& b : p.boundaries) {
    wall_mu_.push_back(static_cast<Real>(b.viscosity));
    wall_friction_.push_back(static_cast<Real>(b.friction));
    motions_.push_back(rigid_motion<Real>(b.motion));
    moving_.push_back(b.motion.active ? 1 : 0);
  }

  convert_vec(wall_normal_rest_, wall_face_normals_by_id(s, p.support_radius));
  wall_normal_ = wall_normal_rest_;
  convert_vec(x_, s.x);
  convert_vec(v_, s.v);
  convert_vec(x_rest_, s.x_rest);
  convert_vec(u_, s.displacement);
  convert(mass_, s.mass);
  convert(volume_, s.rest_volume);
  kind_ = s.kind;
  material_ = s.material;
  id_ = s.id;
  convert(gamma_, s.density);
  convert(alpha_, s.factor);
  convert(kappa_, s.kappa);
  convert(kappa_prior_, s.kappa_prior);
  convert(kappa_v_, s.kappa_v);
  convert(pressure_, s.pressure);
  neighbor_count_ = s.neighbor_count;
  convert(dilation_, s.dilation);
  convert(damage_, s.damage);
  handle_ = s.handle;
  convert(frac_, s.fraction);
  convert_vec(phase_v_, s.phase_velocity);
  convert(sat_, s.saturation);
  convert(porosity_, s.porosity);
  convert(pore_p_, s.pore_pressure);
  convert(soft_, s.stiffness);
  swell_.assign(porous() ? x_.size() : 0, Real(0));
  residual_.assign(porous() ? x_.size() : 0, Real(1));
  // Zero at upload: an update_saturation before any darcy_flux (a benchmark, a test)
  // changes nothing.
  absorption_rate_.assign(porous() ? x_.size() * phases_ : 0, Real(0));
  support_count_.assign(porous() ? x_.size() : 0, Real(0));
  model_ = p.porous_model;
  const bool baseline = porous() && model_ != PorousModel::Pec;
  shepard_.assign(baseline ? x_.size() : 0, Real(0));
  held_mass_.assign(ren() ? x_.size() : 0, Real(0));
  measure_.assign(ren() ? x_.size() : 0, Real(1));
  for (std::size_t i = 0; i < residual_.size(); ++i)
    if (is_fluid(i)) set_residual(i);
  rho_.assign(x_.size(), 0);
  rho_solve_.assign(x_.size(), 0);
  mu_.assign(x_.size(), 0);
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (is_fluid(i)) set_fluid_properties(i);
  bonds_ = s.bonds;
  convert(bond_rest_, s.bonds.rest_length);
  convert(bond_plastic_, s.bonds.plastic);
  convert(weighted_volume_, s.bonds.weighted_volume);
  convert(bond_dilation_weight_, s.bonds.dilation_weight);
  convert(bond_shear_weight_, s.bonds.shear_weight);
  solid_table_.clear();
  porous_table_.clear();
  baseline_table_.clear();
  ren_max_pressure_ = std::numeric_limits<Real>::max();
  handle_motions_.clear();
  for (const auto& m : p.solids) {
    solid_table_.push_back(solid_table<Real>(m, static_cast<int>(handle_motions_.size())));
    porous_table_.push_back(porous_table<Real>(m.porous));
    baseline_table_.push_back(baseline_table<Real>(m.porous, m.bulk));
    if (m.porous.active)
      ren_max_pressure_ =
          std::min(ren_max_pressure_, static_cast<Real>(m.porous.ren2021.max_pressure));
    for (const Motion& h : m.handles) handle_motions_.push_back(rigid_motion<Real>(h));
  }
  // Softening and swelling follow from the saturation the state holds (as pec_material
  // left them), so a resumed or re-uploaded state carries on where it was.
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (is_porous(i) && kind_[i] == static_cast<std::uint8_t>(Kind::Solid))
      set_pec_material(i, false);
  update_index_of_id();
  const std::size_t n = x_.size();
  dgamma_.assign(n, 0);
  dkappa_.assign(n, 0);
  dkappa_total_.assign(n, 0);  // no solve has acted yet (the solid's pressure impulse reads it)
  acc_.assign(n, V3());
  builds_ = 0;
  ren_content_build_ = -1;
  time_ = static_cast<Real>(time);
  set_boundary_kinematics(time_);
}

template <typename Real>
void CpuBackend<Real>::download(ParticleState& s) {
  const std::size_t n = x_.size();
  s.resize(n);
  convert_vec(s.x, x_);
  convert_vec(s.v, v_);
  convert_vec(s.x_rest, x_rest_);
  convert_vec(s.displacement, u_);
  convert(s.mass, mass_);
  convert(s.rest_volume, volume_);
  s.kind = kind_;
  s.material = material_;
  s.id = id_;
  convert(s.density, gamma_);
  convert(s.factor, alpha_);
  convert(s.kappa, kappa_);
  convert(s.kappa_prior, kappa_prior_);
  convert(s.kappa_v, kappa_v_);
  convert(s.pressure, pressure_);
  s.neighbor_count = neighbor_count_;
  convert(s.dilation, dilation_);
  convert(s.damage, damage_);
  s.handle = handle_;
  s.n_phases = phases_;
  convert(s.fraction, frac_);
  convert_vec(s.phase_velocity, phase_v_);
  s.porous = porous();
  convert(s.saturation, sat_);
  convert(s.porosity, porosity_);
  convert(s.pore_pressure, pore_p_);
  convert(s.stiffness, soft_);
  s.bonds = bonds_;
  convert(s.bonds.plastic, bond_plastic_);
}

template <typename Real>
void CpuBackend<Real>::update_index_of_id() {
  std::int64_t max_id = -1;
  for (const std::int64_t id : id_) max_id = std::max(max_id, id);
  index_of_id_.assign(static_cast<std::size_t>(max_id + 1), 0);
  solids_.clear();
  for (std::size_t i = 0; i < id_.size(); ++i) {
    index_of_id_[static_cast<std::size_t>(id_[i])] = static_cast<std::uint32_t>(i);
    if (kind_[i] == static_cast<std::uint8_t>(Kind::Solid))
      solids_.push_back(static_cast<std::uint32_t>(i));
  }
}

template <typename Real>
void CpuBackend<Real>::reorder_by_cell() {
  const auto& order = grid_.sorted();
  permute(x_, order);
  permute(v_, order);
  permute(x_rest_, order);
  permute(u_, order);
  permute(mass_, order);
  permute(volume_, order);
  permute(kind_, order);
  permute(material_, order);
  permute(id_, order);
  permute(gamma_, order);
  permute(alpha_, order);
  permute(kappa_, order);
  permute(kappa_prior_, order);
  permute(kappa_v_, order);
  permute(pressure_, order);
  permute(neighbor_count_, order);
  permute(dilation_, order);
  permute(damage_, order);
  permute(handle_, order);
  permute(rho_, order);
  permute(rho_solve_, order);
  permute(mu_, order);
  permute_blocks(frac_, order, phases_);
  permute_blocks(phase_v_, order, phases_);
  permute_blocks(sat_, order, phases_);
  permute_blocks(absorption_rate_, order, phases_);
  permute(porosity_, order);
  permute(pore_p_, order);
  permute(soft_, order);
  permute(swell_, order);
  permute(residual_, order);
  permute(support_count_, order);
  permute(shepard_, order);
  permute(held_mass_, order);
  permute(measure_, order);
  update_index_of_id();
}

template <typename Real>
void CpuBackend<Real>::build_neighbors() {
  const double h = params_.support_radius;
  grid_.build(x_, params_.domain_min, params_.domain_max, h);
  if (reorder_interval_ > 0 && builds_ % reorder_interval_ == 0) {
    reorder_by_cell();
    grid_.build(x_, params_.domain_min, params_.domain_max, h);
  }
  ++builds_;

  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  const Real h2 = h_ * h_;
  // Two passes, count then fill, so the lists are one contiguous array (CSR).
  nb_offset_.assign(n + 1, 0);
  // Who keeps a list and whom it lists: keeps_neighbor_list, lists_neighbor (core/state.hpp).
  const bool walls = params_.solver.wall_pressure == WallPressure::Extrapolated;
  auto needs_list = [&](std::int64_t i) { return keeps_neighbor_list(kind_[i], walls); };
  auto listed = [&](std::int64_t i, std::uint32_t j) { return lists_neighbor(kind_[i], kind_[j]); };
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!needs_list(i)) continue;
    std::uint32_t c = 0;
    grid_.for_each_candidate(x_[i], [&](std::uint32_t j) {
      if (j != i && listed(i, j) && within_support(x_[i], x_[j], h2)) ++c;
    });
    nb_offset_[i + 1] = c;
  }
  for (std::int64_t i = 0; i < n; ++i) nb_offset_[i + 1] += nb_offset_[i];
  nb_index_.resize(nb_offset_[n]);
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!needs_list(i)) {
      neighbor_count_[i] = 0;
      continue;
    }
    std::uint64_t a = nb_offset_[i];
    grid_.for_each_candidate(x_[i], [&](std::uint32_t j) {
      if (j != i && listed(i, j) && within_support(x_[i], x_[j], h2)) nb_index_[a++] = j;
    });
    neighbor_count_[i] = static_cast<std::int32_t>(nb_offset_[i + 1] - nb_offset_[i]);
  }
}

template <typename Real>
void CpuBackend<Real>::set_boundary_kinematics(Real t) {
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) {
    if (kind_[i] != static_cast<std::uint8_t>(Kind::Boundary) || !moving_[material_[i]]) continue;
    const RigidMotion<Real>& m = motions_[material_[i]];
    rigid_motion_pose(m, x_rest_[i], t, x_[i], v_[i]);
    if (wall_normal_.empty()) continue;
    const std::size_t id = static_cast<std::size_t>(id_[i]);
    wall_normal_[id] = rigid_motion_turn(m, wall_normal_rest_[id], t);
  }
}

template <typename Real>
void CpuBackend<Real>::integrate(double dt, double t_new) {
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  const Real d = static_cast<Real>(dt);
  const V3 lo(params_.domain_min), hi(params_.domain_max);
  const int np = phases_;
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i)
    if (is_fluid(i) && advect_fluid(x_[i], v_[i], d, lo, hi)) {
      kind_[i] = static_cast<std::uint8_t>(Kind::Removed);
      if (np > 1)  // one phase keeps no phase velocities
        for (int k = 0; k < np; ++k) phase_v_[i * np + k] = V3();
    }
  time_ = static_cast<Real>(t_new);
  set_boundary_kinematics(time_);
}

namespace {
// The sums and maxima of CpuBackend::reduce over one block of particles.
struct StepSums {
  double mass = 0, ke = 0, px = 0, py = 0, pz = 0, comp = 0, absorbed = 0, comp_in = 0,
         comp_out = 0, vmax2 = 0, wmax2 = 0, emax = -1e300;
  double pv[kMaxPhases] = {0, 0, 0, 0};
  std::size_t nf = 0, n_in = 0, n_por = 0;
  void merge(const StepSums& o) {
    mass += o.mass;
    ke += o.ke;
    px += o.px;
    py += o.py;
    pz += o.pz;
    comp += o.comp;
    absorbed += o.absorbed;
    comp_in += o.comp_in;
    comp_out += o.comp_out;
    for (std::size_t k = 0; k < kMaxPhases; ++k) pv[k] += o.pv[k];
    vmax2 = std::max(vmax2, o.vmax2);
    wmax2 = std::max(wmax2, o.wmax2);
    emax = std::max(emax, o.emax);
    nf += o.nf;
    n_in += o.n_in;
    n_por += o.n_por;
  }
};
}  // namespace

template <typename Real>
Reductions CpuBackend<Real>::reduce() {
  Reductions r;
  const int np = phases_;
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  const StepSums t = blocked_reduce<StepSums>(n, [&](std::int64_t i, StepSums& a) {
    if (!is_fluid(i)) {
      a.wmax2 = std::max(a.wmax2, norm2(Vec3d(v_[i])));
      if (is_porous(i)) ++a.n_por;
      return;
    }
    ++a.nf;
    // One phase: the particle; a mixture: each phase with its mass and velocity (the phases
    // also bound the time step, as the fractions move with them).
    for (int k = 0; k < np; ++k) {
      const double m = np == 1 ? double(mass_[i])
                               : double(frac_[i * np + k]) * phase_rho_[k] * double(volume_[i]);
      const Vec3d v(np == 1 ? v_[i] : phase_v_[i * np + k]);
      a.mass += m;
      a.ke += 0.5 * m * norm2(v);
      a.px += m * v.x;
      a.py += m * v.y;
      a.pz += m * v.z;
      a.vmax2 = std::max(a.vmax2, norm2(v));
      if (np > 1) a.pv[k] += double(volume_[i]) * double(frac_[i * np + k]);
    }
    a.vmax2 = std::max(a.vmax2, norm2(Vec3d(v_[i])));
    // Ren 2021's solve does not count absorbed volume: its compression is reported as the
    // PEC solve counts it, fluid plus skeleton in the pores (measure_).
    const double e = static_cast<double>(ren() ? measure_[i] : gamma_[i]) - 1.0;
    a.emax = std::max(a.emax, e);
    a.comp += std::max(e, 0.0);
    // Porous scenes: "inside" is fluid holding absorbed fluid.
    const double held = porous() ? 1.0 - double(residual_[i]) : 0.0;
    a.absorbed += double(volume_[i]) * held;
    if (held > 0) {
      a.comp_in += std::max(e, 0.0);
      ++a.n_in;
    } else {
      a.comp_out += std::max(e, 0.0);
    }
  });
  const std::size_t nf = t.nf;
  r.n_fluid = nf;
  r.fluid_mass = t.mass;
  r.kinetic_energy = t.ke;
  r.momentum = Vec3d(t.px, t.py, t.pz);
  r.max_speed = std::sqrt(t.vmax2);
  r.max_wall_speed = std::sqrt(t.wmax2);
  r.max_density_error = nf ? t.emax : 0.0;
  r.avg_compression = nf ? t.comp / static_cast<double>(nf) : 0.0;
  r.n_porous = t.n_por;
  r.absorbed_volume = t.absorbed;
  r.avg_compression_inside = t.n_in ? t.comp_in / double(t.n_in) : 0.0;
  r.avg_compression_outside = nf > t.n_in ? t.comp_out / double(nf - t.n_in) : 0.0;
  if (np > 1) r.phase_volume.assign(t.pv, t.pv + np);
  return r;
}

template <typename Real>
NonFinite CpuBackend<Real>::find_non_finite() {
  // Runs after every pass: a parallel scan for the lowest bad index, then its field.
  const Real vmax2 = static_cast<Real>(params_.max_speed * params_.max_speed);
  auto bad_field = [&](std::size_t i) -> const char* {
    if (!is_finite(x_[i])) return "position";
    if (!is_finite(v_[i])) return "velocity";
    if (!is_fluid(i)) return nullptr;
    if (!std::isfinite(gamma_[i])) return "density";
    if (!std::isfinite(alpha_[i])) return "factor";
    if (!std::isfinite(kappa_[i])) return "kappa";
    if (!std::isfinite(kappa_v_[i])) return "kappa_v";
    for (int k = 0; k < (porous() ? phases_ : 0); ++k)
      if (!std::isfinite(sat_[i * phases_ + k])) return "saturation";
    for (int k = 0; k < phases_; ++k)
      if (phases_ > 1 &&
          (!std::isfinite(frac_[i * phases_ + k]) || !is_finite(phase_v_[i * phases_ + k])))
        return "phase fraction or velocity";
    if (norm2(v_[i]) > vmax2) return "speed above max_speed";
    return nullptr;
  };
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
  std::int64_t first = n;
#pragma omp parallel for schedule(runtime) reduction(min : first)
  for (std::int64_t i = 0; i < n; ++i)
    if (i < first && bad_field(i)) first = i;
  if (first == n) return {};
  return {first, bad_field(static_cast<std::size_t>(first))};
}

template <typename Real>
std::vector<std::uint8_t> CpuBackend<Real>::occupied(const std::vector<Vec3d>& points,
                                                     const std::vector<Vec3d>& velocities,
                                                     double horizon, double clearance) {
  std::vector<V3> slots, slot_v;
  convert_vec(slots, points);
  convert_vec(slot_v, velocities);
  require_slot_velocities(slots.size(), slot_v.size());
  const auto count = static_cast<std::int64_t>(slots.size());
  const SlotQuery<Real> q = make_slot_query(
      slots.data(), slot_v.data(), count, static_cast<Real>(horizon), static_cast<Real>(clearance));
  std::vector<std::uint8_t> flag(slots.size(), 0);
  // GCC's array-section reduction faults on an empty section.
  if (slots.empty() || x_.empty()) return flag;
  std::uint8_t* f = flag.data();
  const std::int64_t n = static_cast<std::int64_t>(x_.size());
#pragma omp parallel for schedule(runtime) reduction(| : f[:count])
  for (std::int64_t i = 0; i < n; ++i)
    if (kind_[i] != static_cast<std::uint8_t>(Kind::Removed))
      mark_occupied_slots(q, x_[i], v_[i], [f](std::int64_t s) { f[s] = 1; });
  return flag;
}

template class CpuBackend<float>;
template class CpuBackend<double>;

}  // namespace pec::cpu
