#pragma once
// CudaBackend<Real>: the production path. The state lives on the device between steps
// (structure of arrays, reordered by cell at every neighbour build); each pass is a
// gather-style kernel, one thread per particle, calling the same core/ functions as the CPU
// reference. Only upload/download and the solver's convergence scalars cross the bus.

#include <cstdint>
#include <string>
#include <vector>

#include "backend_cuda/device_array.cuh"
#include "core/backend.hpp"
#include "core/grid_index.hpp"
#include "core/physics/material_tables.hpp"
#include "core/physics/motion.hpp"

namespace pec::cuda {

// What a kernel sees of the particles: raw device pointers, passed by value.
template <typename Real>
struct Particles {
  using V3 = Vec3<Real>;
  V3* x;
  V3* v;
  V3* x_rest;
  V3* u;  // solid displacement from x_rest (ParticleState::displacement)
  Real* mass;
  Real* volume;
  std::uint8_t* kind;
  std::int32_t* material;
  std::int64_t* id;
  Real* gamma;
  Real* alpha;
  Real* kappa;
  Real* kappa_v;
  Real* pressure;
  std::int32_t* neighbor_count;
  // Fluid: rest density (rho_m for a mixture), the density the pressure solve sees
  // (1 / beta, core/physics/mixture.hpp) and the viscosity; multiphase: fractions and phase
  // velocities, phase k of particle i at [i * phases + k] (as the CPU reference)
  Real* rho;
  Real* rho_solve;
  Real* mu;
  Real* frac;
  V3* phase_v;
  // peridynamic solid
  Real* dilation;
  Real* damage;
  std::int32_t* handle;
  // porous scenes (null otherwise): saturation (phases per particle), porosity and pore
  // pressure; softening and swelling of porous particles; for fluid the residual volume
  // V_R / V^0 (Eq. 18) and the neighbour count that holds it up
  Real* sat;
  Real* porosity;
  Real* pore_p;
  Real* soft;
  Real* swell;
  Real* residual;
  Real* support_count;
  int phases;
  bool porous;
  std::int64_t n;

  __device__ bool fluid(std::int64_t i) const {
    return kind[i] == static_cast<std::uint8_t>(Kind::Fluid);
  }
  __device__ bool solid(std::int64_t i) const {
    return kind[i] == static_cast<std::uint8_t>(Kind::Solid);
  }
  __device__ bool is_porous(std::int64_t i) const { return porous && porosity[i] > Real(0); }
  // The share of j's volume that fluid particle f's pressure terms count (Eq. 17-18), as
  // CpuBackend::pair_share.
  __device__ Real pair_share(std::int64_t f, std::int64_t j) const {
    return is_porous(j) ? matrix_weight(residual[f], porosity[j]) : Real(1);
  }
};

// Four reals in one aligned load: what the pressure solve's neighbour loops read of a
// neighbour (dfsph.cu, solve_pack_kernel).
template <typename Real>
struct alignas(4 * sizeof(Real)) Real4 {
  Real x, y, z, w;
  __device__ Vec3<Real> xyz() const { return {x, y, z}; }
};

// Two reals in one aligned load: the pressure-velocity kernel's per-iteration view of a
// neighbour, (B, c) (dfsph.cu, residual_kernel and stiffness_pack_kernel).
template <typename Real>
struct alignas(2 * sizeof(Real)) Real2 {
  Real x, y;
};

// A Jacobi solve's convergence, decided on the device after each residual (dfsph.cu,
// ConvergeTest) and read by the host once per batch of iterations.
struct SolveFlag {
  double error;
  int iterations;
  int done;  // the kernels of the iterations after it return at once
};

// Peridynamic bonds by particle id (core/state.hpp) and where each id sits now.
template <typename Real>
struct BondsView {
  const std::uint64_t* offset;
  const std::uint64_t* reverse;
  // Per bond (rest length, a_q, c_q at its owner (peridynamics_fit.hpp), plastic extension):
  // one aligned load for the bond and one for its reverse end
  Real4<Real>* w;
  std::uint8_t* broken;
  const std::uint32_t* partner;  // each bond's partner's slot in the solid list
};

// What a bond reads of its two ends, by slot in the solid list (solids_), packed in four
// aligned 4-vectors: by position the solids' fields sit among many more fluid particles'
// (the cell order interleaves them), so a partner cost a cache line per field. rest and m
// are set by index_solids, u, V, v, s, swell and material at the start of solid_forces, u
// and v again by every kick, theta and D by every dilation (solid_forces.cu).
template <typename Real>
struct SolidPack {
  Real4<Real>* rest;  // (x_rest, m)
  Real4<Real>* du;    // (u, V)
  Real4<Real>* vs;    // (v, softening s)
  Real4<Real>* td;    // (theta, D, swelling strain, material index)
};

// CSR neighbour lists (fluid and solid particles) and the per-material tables.
template <typename Real>
struct Neighbors {
  const std::uint64_t* offset;
  const std::uint32_t* index;
};

template <typename Real>
struct Materials {
  const Real* fluid_rho0;
  const Real* fluid_mu;
  const Real* wall_mu;
  const Real* wall_friction;  // Coulomb coefficient of solid-wall contact, per wall body
  const Real* phase_rho;      // multiphase: rho_k, mu_k
  const Real* phase_mu;
  const SolidTable<Real>* solid;
  const PorousTable<Real>* porous;
  const RigidMotion<Real>* handle_motion;
};

template <typename Real>
class CudaBackend final : public Backend {
 public:
  using V3 = Vec3<Real>;

  CudaBackend();
  ~CudaBackend() override;
  std::string name() const override { return "cuda"; }
  Precision precision() const override;
  std::string device() const override { return device_; }
  double allocated_bytes() const override {
    return static_cast<double>(device_bytes().peak.load());
  }

  using Backend::upload;
  void upload(const ParticleState& s, const SimParams& p, double time) override;
  void download(ParticleState& s) override;
  void synchronize() override;
  void begin_step(std::size_t passes) override;
  bool end_pass(std::size_t k, bool check) override;
  StepMarks end_step() override;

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

  Reductions reduce() override;
  NonFinite find_non_finite() override;

 private:
  Particles<Real> particles();
  Neighbors<Real> neighbors() const { return {nb_offset_.data(), nb_index_.data()}; }
  Materials<Real> materials() const {
    return {fluid_rho0_.data(),    fluid_mu_.data(),     wall_mu_.data(),
            wall_friction_.data(), phase_rho_.data(),    phase_mu_.data(),
            solid_table_.data(),   porous_table_.data(), handle_motions_.data()};
  }
  BondsView<Real> bonds() {
    return {bond_offset_.data(), bond_reverse_.data(), bond_w_.data(), bond_broken_.data(),
            bond_partner_slot_.data()};
  }
  SolidPack<Real> solid_pack() {
    return {solid_rest_.data(), solid_du_.data(), solid_vs_.data(), solid_td_.data()};
  }
  bool porous() const { return porous_; }
  // Where each id sits and the positions of the solid particles, after every reorder.
  void index_solids();
  // The solid substeps (backend_cuda/solid_forces.cu): the dilation, with `update_bonds`
  // fused with the substep's bond update; each bond's partner slot after a reorder.
  void solid_dilation(bool update_bonds = false);
  void index_bond_partners();
  // Softening and swelling (Eq. 13, 14) of every porous particle, with `with_porosity` its
  // porosity too (Eq. 16).
  void set_pec_material(bool with_porosity);
  void reorder_by_cell();
  // Uploads every per-particle field of s.
  void upload_particles(const ParticleState& s);
  struct HostFields {
    std::vector<Real> rho, rho_solve, mu, mass, residual;
  };
  HostFields host_fields(const ParticleState& s) const;
  template <typename Put>
  void put_particle_fields(const ParticleState& s, const HostFields& d, Put put);
  void upload_bonds(const Bonds& b);
  void sync_phase_velocities();  // backend_cuda/mixture.cu
  void resize_scratch(std::size_t kept);
  void set_boundary_kinematics(Real t);
  // packed: the residual kernel wrote kappa into the solve's (B, c) pack already.
  void apply_pressure_velocity(const Real* kappa, Real* kappa_acc, Real* total_acc, Real dt,
                               bool packed);
  void residual(Real dt, bool density, Real cheb, int iteration, double scale, double tolerance);
  SolveInfo jacobi_solve(DeviceArray<Real>& kappa, Real dt, bool density);

  const char* pass_ = "upload";  // the pass running now, for error messages
  // Pipeline::step's bookkeeping on the device: an event before the step and two after each
  // pass (its end, its check's end), each check's first bad particle (id * 16 + field code),
  // read once, in end_step.
  std::vector<cudaEvent_t> step_events_;
  std::vector<char> step_checked_;
  std::size_t step_passes_ = 0;
  DeviceArray<std::int64_t> step_checks_;
  std::string device_;
  SimParams params_;
  GridIndex grid_;
  int id_bits_ = 1;
  Real h_ = 0;
  int free_surface_threshold_ = 20;
  Real time_ = 0;
  std::int64_t n_ = 0;
  bool any_moving_ = false;

  DeviceArray<Real> fluid_rho0_, fluid_mu_, wall_mu_, wall_friction_, phase_rho_, phase_mu_;
  int phases_ = 1;
  DeviceArray<RigidMotion<Real>> motions_;
  DeviceArray<std::uint8_t> moving_;
  // Wall face normals by particle id (wall_face_normals_by_id): at rest, and as the walls'
  // motions turn them (set_boundary_kinematics); empty without solids.
  DeviceArray<V3> wall_normal_rest_, wall_normal_;
  DeviceArray<V3> slot_x_, slot_v_;  // an emitter layer's slots, their velocities and which
                                     // are occupied
  DeviceArray<std::uint8_t> slot_flag_;

  // particle fields
  DeviceArray<V3> x_, v_, x_rest_, u_;
  DeviceArray<Real> mass_, volume_, gamma_, alpha_, kappa_, kappa_prior_, kappa_v_, pressure_;
  DeviceArray<std::uint8_t> kind_;
  DeviceArray<std::int32_t> material_, neighbor_count_;
  DeviceArray<std::int64_t> id_;
  DeviceArray<Real> rho_, rho_solve_, mu_, frac_, spare_frac_;
  DeviceArray<V3> phase_v_, spare_phase_v_;
  // peridynamic solid: per particle, then the bonds by id (only broken and plastic change)
  DeviceArray<Real> dilation_, damage_;
  DeviceArray<std::int32_t> handle_;
  Bonds host_bonds_;  // the bonds' constant part, for download
  DeviceArray<std::uint64_t> bond_offset_, bond_reverse_;
  DeviceArray<std::int64_t> bond_partner_;
  DeviceArray<Real4<Real>> bond_w_;                                       // BondsView::w
  DeviceArray<Real> weighted_volume_;                                     // by id, as uploaded
  DeviceArray<Real4<Real>> solid_rest_, solid_du_, solid_vs_, solid_td_;  // SolidPack, by slot
  DeviceArray<std::uint8_t> bond_broken_;
  DeviceArray<std::uint32_t> index_of_id_, solids_, solid_flag_, solid_slot_, bond_partner_slot_;
  std::int64_t n_solid_ = 0, max_id_ = -1;
  DeviceArray<SolidTable<Real>> solid_table_;
  DeviceArray<PorousTable<Real>> porous_table_;
  DeviceArray<RigidMotion<Real>> handle_motions_;
  // porous (backend_cuda/porous.cu)
  bool porous_ = false;
  DeviceArray<Real> sat_, spare_sat_, porosity_, pore_p_, soft_, swell_, residual_, support_count_;
  DeviceArray<Real> absorption_rate_;
  DeviceArray<PoreCoupling<Real>> pore_coupling_;
  // mixture transport scratch (backend_cuda/mixture.cu)
  DeviceArray<Real> frac_out_, frac_in_;
  DeviceArray<V3> phase_inflow_;
  DeviceArray<std::uint8_t> transport_flag_;
  // one spare per element type: a permutation gathers into it and swaps
  DeviceArray<V3> spare_v3_;
  DeviceArray<Real> spare_real_;
  DeviceArray<std::uint8_t> spare_u8_;
  DeviceArray<std::int32_t> spare_i32_;
  DeviceArray<std::int64_t> spare_i64_;

  // solver scratch
  DeviceArray<Real> dgamma_, dkappa_, dkappa_total_, kappa_prev_;
  // The solve's packed neighbour data, (x, A) and (v, B) (dfsph.cu, solve_pack_kernel), and
  // each iteration's (B, c) (residual_kernel, stiffness_pack_kernel)
  DeviceArray<Real4<Real>> solve_xa_, solve_vb_;
  DeviceArray<Real2<Real>> solve_bc_;
  DeviceArray<SolveFlag> solve_flag_;
  DeviceArray<V3> acc_;

  // neighbour search
  DeviceArray<std::uint64_t> keys_, keys_sorted_;
  DeviceArray<std::uint32_t> order_in_, order_;
  DeviceArray<std::uint32_t> cell_start_, cell_end_;
  DeviceArray<std::uint64_t> nb_count_, nb_offset_;
  DeviceArray<std::uint32_t> nb_index_;
  DeviceArray<unsigned char> temp_, reduce_scratch_;
};

// Calls f(j) for every particle j in the 27 cells around p, in the order of the CPU
// reference (z, y, then x rows; each cell in index order). Arrays are sorted by cell, so a
// cell's particles are the index range [cell_start, cell_end).
template <typename Real, typename F>
__device__ inline void for_each_candidate(const GridIndex& g, const std::uint32_t* cell_start,
                                          const std::uint32_t* cell_end, const Vec3<Real>& p,
                                          F&& f) {
  int c[3];
  g.coords(p, c);
  for (int dz = -1; dz <= 1; ++dz) {
    const int z = c[2] + dz;
    if (z < 0 || z >= g.dims[2]) continue;
    for (int dy = -1; dy <= 1; ++dy) {
      const int y = c[1] + dy;
      if (y < 0 || y >= g.dims[1]) continue;
      const int x0 = c[0] > 0 ? c[0] - 1 : 0;
      const int x1 = c[0] + 1 < g.dims[0] ? c[0] + 1 : g.dims[0] - 1;
      const std::int64_t row = g.linear(0, y, z);
      for (int x = x0; x <= x1; ++x) {
        const std::uint32_t b = cell_start[row + x];
        if (b == 0xffffffffu) continue;
        const std::uint32_t e = cell_end[row + x];
        for (std::uint32_t j = b; j < e; ++j) f(j);
      }
    }
  }
}

}  // namespace pec::cuda
