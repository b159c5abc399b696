#pragma once
// CpuBackend<Real>: the readable OpenMP reference of every pass. Each pass is a plain loop
// over particles that a reader can check against the equation it cites; the pointwise
// formulas come from core/physics and core/kernels.hpp.

#include <cstdint>
#include <vector>

#include "backend_cpu/loop_schedule.hpp"
#include "backend_cpu/neighbor_grid.hpp"
#include "core/backend.hpp"
#include "core/kernels.hpp"
#include "core/physics/material_tables.hpp"
#include "core/physics/motion.hpp"
#include "core/physics/porous.hpp"
#include "core/physics/porous_baselines.hpp"

namespace pec::cpu {

template <typename Real>
class CpuBackend final : public Backend {
 public:
  using V3 = Vec3<Real>;

  std::string name() const override { return "cpu"; }
  Precision precision() const override;
  std::string device() const override;

  using Backend::upload;
  void upload(const ParticleState& s, const SimParams& p, double time) override;
  void download(ParticleState& s) override;

  void build_neighbors() override;
  void compute_density() override;
  SolveInfo divergence_solve(double dt) override;
  void fluid_non_pressure(double dt) override;
  SolveInfo density_solve(double dt) override;
  void integrate(double dt, double t_new) override;
  void solid_forces(double t, double dt) override;
  void pore_pressure() override;
  void darcy_flux(double dt) override;
  void update_saturation(double dt) override;
  void darcy_momentum(double dt) override;
  void pec_material() override;
  void split_pressure_to_phases() override;
  void phase_transport(double dt) override;
  void add_particles(const ParticleState& extra) override;
  std::vector<std::uint8_t> occupied(const std::vector<Vec3d>& points,
                                     const std::vector<Vec3d>& velocities, double horizon,
                                     double clearance) override;

  std::int64_t neighbor_builds() const override { return builds_; }
  void set_neighbor_builds(std::int64_t n) override { builds_ = n; }

  Reductions reduce() override;
  NonFinite find_non_finite() override;

  // Neighbour lists of the last build_neighbors (tests compare them with brute force).
  const std::vector<std::uint64_t>& neighbor_offsets() const { return nb_offset_; }
  const std::vector<std::uint32_t>& neighbor_indices() const { return nb_index_; }

  // Particles are reordered by cell every `interval` neighbour builds (0: never).
  void set_reorder_interval(int interval) { reorder_interval_ = interval; }

 private:
  bool is_fluid(std::size_t i) const { return kind_[i] == static_cast<std::uint8_t>(Kind::Fluid); }
  void reorder_by_cell();
  void set_boundary_kinematics(Real t);
  void set_handle_poses(Real t);
  void update_index_of_id();
  // Multiphase (backend_cpu/mixture.cpp). Mixture density, the density the pressure solve
  // sees, viscosity and mass of fluid particle i from its material or its fractions.
  void set_fluid_properties(std::size_t i);
  // Adds any mixture velocity change since the phases were last in step to every phase
  // (non-pressure changes act on all phases alike), so v = sum_k alpha_k v_k.
  void sync_phase_velocities();
  // Predicted fraction outflow, inflow and inflow momentum between unflagged particles.
  void predict_phase_transport(Real dt);
  bool multiphase() const { return phases_ > 1; }
  // The solid substeps of solid_forces (backend_cpu/solid_forces.cpp).
  void solid_dilation();
  void solid_bond_update();
  void solid_velocity_update(Real h);
  void solid_position_update(Real h, Real t_end);
  // Bond e from i to q: its deformed vector, length and extension from the rest vector and
  // the displacement difference (core/physics/peridynamics.hpp).
  PdBondGeometry<Real> bond_geometry(std::size_t i, std::size_t q, std::uint64_t e) const {
    return pd_bond_geometry(x_rest_[q] - x_rest_[i], u_[q] - u_[i], bond_rest_[e]);
  }
  // Solid particle i's end of its bond e (core/physics/peridynamics.hpp).
  PdBondEnd<Real> bond_end(std::size_t i, std::uint64_t e) const {
    const std::size_t id = static_cast<std::size_t>(id_[i]);
    return {weighted_volume_[id],
            bond_dilation_weight_[e],
            bond_shear_weight_[e],
            dilation_[i],
            dev_moment_[i],
            bond_plastic_[e],
            porous() ? soft_[i] : Real(1),
            porous() ? swell_[i] : Real(0)};
  }
  // dgamma_i/dt = sum_j V_j (v_i - v_j) . gradW_ij for every fluid particle, into dgamma_.
  void compute_compression_rate();
  // v_i += -dt sum_j (V_j / rho0_i)(kappa_i + kappa_j) gradW_ij (walls: kappa_i, plus their
  // extrapolated kappa_b with solver.wall_pressure "extrapolated"), for the stiffness field k.
  void apply_pressure_velocity(const std::vector<Real>& k, Real dt);
  // wall_kappa_ from k (solver.wall_pressure "extrapolated"; core/physics/dfsph.hpp).
  void extrapolate_wall_stiffness(const std::vector<Real>& k);
  // The free solid particles' reaction to the fluid's push with stiffness k (Eq. 17b).
  void solid_pressure_reaction(const std::vector<Real>& k, Real dt);
  bool is_free_solid(std::size_t i) const {
    return kind_[i] == static_cast<std::uint8_t>(Kind::Solid) && handle_[i] < 0;
  }
  // Residual of the density (predicted compression) or divergence solve into dgamma_ and the
  // stiffness increment it asks for into dkappa_ (cheb: this iteration's Chebyshev weight);
  // returns the residual's mean over fluid particles.
  double residual(Real dt, bool density, Real cheb);
  // The DFSPH Jacobi iteration shared by the divergence (density = false) and the density
  // solve; kappa holds what the warm start starts from on entry, and on exit this step's
  // total (bounded warm start, projected scheme) or its increments.
  SolveInfo jacobi_solve(std::vector<Real>& kappa, Real dt, bool density);
  // The density solve's first stiffness from kappa (and kappa_prior_) into total.
  void warm_start(const std::vector<Real>& kappa, std::vector<Real>& total);
  template <typename F>
  void for_each_neighbor(std::size_t i, F&& f) const {
    for (std::uint64_t a = nb_offset_[i]; a < nb_offset_[i + 1]; ++a) f(nb_index_[a]);
  }

  SimParams params_;
  std::vector<RigidMotion<Real>> motions_;  // per boundary body
  std::vector<std::uint8_t> moving_;        // per boundary body
  std::vector<Real> fluid_rho0_, fluid_mu_, wall_mu_, wall_friction_;
  // Wall face normals by particle id (wall_face_normals_by_id): at rest, and as the walls'
  // motions turn them (set_boundary_kinematics); empty without solids.
  std::vector<V3> wall_normal_rest_, wall_normal_;
  int phases_ = 1;
  std::vector<Real> phase_rho_, phase_mu_;
  Real h_ = 0;
  int free_surface_threshold_ = 20;
  Real time_ = 0;

  // particle arrays (structure of arrays)
  std::vector<V3> x_, v_, x_rest_;
  std::vector<V3> u_;  // solid displacement from x_rest_ (ParticleState::displacement)
  std::vector<Real> mass_, volume_;
  std::vector<std::uint8_t> kind_;
  std::vector<std::int32_t> material_;
  std::vector<std::int64_t> id_;
  std::vector<Real> gamma_, alpha_, kappa_, kappa_prior_, kappa_v_, pressure_;
  std::vector<std::int32_t> neighbor_count_;
  std::vector<Real> dilation_, damage_;
  std::vector<std::int32_t> handle_;
  // Fluid: rest density (rho_m for a mixture), the density the pressure solve sees
  // (1 / beta, core/physics/mixture.hpp; rho_0 for one phase) and the viscosity.
  std::vector<Real> rho_, rho_solve_, mu_;
  // multiphase: phase k of particle i at [i * phases_ + k]
  std::vector<Real> frac_;
  std::vector<V3> phase_v_;
  std::vector<Real> frac_out_, frac_in_;  // predicted outflow (<= 0) and inflow (>= 0)
  std::vector<V3> phase_inflow_;          // phase momentum / (rho_k V) the inflow brings
  std::vector<std::uint8_t> transport_flag_;

  // peridynamic bonds, by particle id (core/state.hpp), and where each id sits now
  Bonds bonds_;
  std::vector<Real> bond_rest_, bond_plastic_, weighted_volume_;
  std::vector<Real> bond_dilation_weight_, bond_shear_weight_;  // a_q, c_q at the bond's owner
  std::vector<Real> dev_moment_;  // D_p of the last solid_dilation, by position
  std::vector<std::uint32_t> index_of_id_;
  std::vector<std::uint32_t> solids_;  // positions of the solid particles (after a reorder)
  std::vector<SolidTable<Real>> solid_table_;
  // porous solid (backend_cpu/porous.cpp), per solid material
  std::vector<PorousTable<Real>> porous_table_;
  // porous: saturation (phases_ per particle: fluid S_f,k, porous S_p,k), porosity, pore
  // pressure, and for solid_forces the softening s_p (Eq. 13) and swelling theta^PEC (Eq. 14)
  std::vector<Real> sat_, porosity_, pore_p_, soft_, swell_;
  // fluid: V_R / V^0 = sum_k R_k (Eq. 18), and the absorption rate dS_k/dt (darcy_flux)
  std::vector<Real> residual_, absorption_rate_;
  std::vector<Real> support_count_;  // neighbours, porous ones weighted by the residual
  // darcy_momentum: each fluid particle's coupling to its porous neighbours
  std::vector<PoreCoupling<Real>> pore_coupling_;
  void set_residual(std::size_t i);
  // Fluid particle f's phases for the porous passes (core/physics/porous.hpp).
  PhaseView<Real> phases_of(std::size_t f);
  // Softening and swelling of porous particle p from its saturation (Eq. 13, 14); with
  // `porosity`, its porosity from its pore pressure too (Eq. 16).
  void set_pec_material(std::size_t p, bool porosity);
  // Porous particle p's saturation of Eq. (23) as we read it (backend_cpu/porous.cpp), the
  // PEC model's and Yan 2016's; returns the fill's total.
  // Eq. (23) over p's fluid neighbours; pore_fraction: the divisor (pore_fraction()).
  Real gather_saturation(std::size_t p, const CubicSpline<Real>& kern, Real pore_fraction);
  Real pore_shepard(std::size_t p, const CubicSpline<Real>& kern);
  // The matrix side of an implicit pore coupling (PEC's pore drag, Yan 2016's): each free
  // porous particle p relaxes toward its coupled fluid neighbours,
  //   v_p' = (m_p v_p + sum_f w_fp P_f) / (m_p + sum_f w_fp B_f),  w_fp = W_fp / T_f,
  // where coupling(f, T_f, P_f, B_f) gives f's weight T_f (0: not coupled), momentum P_f and
  // mass B_f; a handle keeps its scripted velocity. Writes v_p' to v_new[p].
  template <typename F>
  void relax_pores(std::vector<V3>& v_new, const CubicSpline<Real>& kern, F&& coupling) {
    const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
    PEC_OMP_FOR_SOLIDS
    for (std::int64_t a = 0; a < ns; ++a) {
      const std::uint32_t p = solids_[a];
      v_new[p] = v_[p];
      if (!is_porous(p) || handle_[p] >= 0) continue;  // a handle follows its script
      V3 momentum = mass_[p] * v_[p];
      Real mass = mass_[p];
      for_each_neighbor(p, [&](std::uint32_t f) {
        if (!is_fluid(f)) return;
        Real weight = 0, b = 0;
        V3 pf;
        coupling(f, weight, pf, b);
        if (!(weight > Real(0))) return;
        const Real share = kern.W(norm(x_[f] - x_[p])) / weight;
        momentum += share * pf;
        mass += share * b;
      });
      v_new[p] = momentum / mass;
    }
  }
  bool porous() const { return !porosity_.empty(); }
  bool is_porous(std::size_t i) const { return porous() && porosity_[i] > Real(0); }
  // The share of neighbour j's volume that fluid particle f's pressure terms count: the
  // saturation-aware one for a porous j (Eq. 17-18, core/physics/porous.hpp), else 1. Ren
  // et al. 2021's coupling instead: a porous j is a wall to the free fluid (its material's
  // solid_pressure_factor of it) and a fluid j counts by its free part only (solve_share).
  Real pair_share(std::size_t f, std::size_t j) const {
    if (ren())
      return is_porous(j)  ? baseline_table_[material_[j]].solid_share
             : is_fluid(j) ? residual_[j]
                           : Real(1);
    return is_porous(j) ? matrix_weight(residual_[f], porosity_[j]) : Real(1);
  }
  // The share of fluid particle i's own volume in the pressure solve: all of it, or its free
  // part for Ren et al. 2021 (absorbed fluid takes no volume there; exactly 1 otherwise, so
  // the PEC arithmetic is unchanged).
  Real solve_share(std::size_t i) const { return ren() ? residual_[i] : Real(1); }

  // Baseline porous models (backend_cpu/porous_baselines.cpp, core/physics/porous_baselines.hpp)
  PorousModel model_ = PorousModel::Pec;
  bool ren() const { return model_ == PorousModel::Ren2021 && porous(); }
  std::vector<BaselineTable<Real>> baseline_table_;  // per solid material
  Real ren_max_pressure_ = 0;  // Ren 2021: the smallest max_pressure of the porous materials
  // fluid: T_f = sum_p W_fp over porous neighbours; Ren: porous particles' held mass
  // sum_k rho_k zeta_k V_p (their mass in the pressure coupling) and the compression the
  // reductions report, counted as the PEC solve counts it (physical_compression)
  std::vector<Real> shepard_, held_mass_, measure_;
  void baseline_shepard();
  // Ren 2021's content, once per neighbour build (compute_density's pressure coupling needs
  // the held mass, pore_pressure the saturation; nothing they read changes in between).
  void ren_content();
  long ren_content_build_ = -1;
  void baseline_pore_pressure();
  void baseline_darcy_flux(Real dt);
  void baseline_darcy_momentum(Real dt);
  void set_baseline_material(std::size_t p);
  // A solid particle's mass in the pressure coupling: its own, and for Ren 2021 also the
  // absorbed mass it holds (the authors' m_s + sum_k beta_k m_k).
  Real coupling_mass(std::size_t s) const { return ren() ? mass_[s] + held_mass_[s] : mass_[s]; }
  std::vector<RigidMotion<Real>> handle_motions_;

  // scratch
  std::vector<Real> dgamma_, dkappa_, dkappa_total_, kappa_prev_;
  std::vector<Real> wall_kappa_;  // extrapolate_wall_stiffness
  std::vector<V3> acc_;

  UniformGrid<Real> grid_;
  // Offsets are 64-bit: neighbour entries pass 2^32 at ~134 M particles (h = 2 spacing).
  std::vector<std::uint64_t> nb_offset_;
  std::vector<std::uint32_t> nb_index_;
  int reorder_interval_ = 16;
  long builds_ = 0;
};

}  // namespace pec::cpu
