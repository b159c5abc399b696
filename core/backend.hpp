#pragma once
// The abstract Backend: one virtual per pass of the seed paper's Algorithm 1 (DESIGN.md §3).
// The CPU backend (backend_cpu/) is the readable reference, the CUDA backend (backend_cuda/)
// the production path; the Pipeline calls passes only through this interface.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/scene/scene.hpp"
#include "core/state.hpp"

namespace pec {

enum class Precision { Float, Double };
const char* precision_name(Precision p);

// What the passes need from the scene, in plain numbers.
struct SimParams {
  struct FluidMaterial {
    double density;    // rho_0 [kg/m^3]
    double viscosity;  // mu [Pa s]
  };
  struct BoundaryBody {
    double viscosity;  // fluid-wall friction mu [Pa s]
    Motion motion;
    double friction = 0;  // Coulomb coefficient of solid-wall contact
  };
  struct SolidMaterial {
    double density;           // [kg/m^3]
    double bulk, shear;       // K, mu [Pa] from E and nu
    double critical_stretch;  // inf: no fracture
    double yield_stretch;     // inf: elastic
    double horizon;           // bond horizon delta [m]
    double damping_time;      // Kelvin-Voigt time of the bonds [s]
    std::vector<Motion> handles;
    PorousMaterial porous;  // porous.active: its particles are REVs (Eq. 12-16)
  };
  struct PhaseMaterial {
    double density;    // rho_k [kg/m^3]
    double viscosity;  // mu_k [Pa s]
  };
  double spacing = 0;
  double support_radius = 0;
  Vec3d gravity;
  Vec3d domain_min, domain_max;
  double max_speed = 100;
  SolverSettings solver;
  std::vector<FluidMaterial> fluids;  // the scene's fluid bodies, then one per emitter
  std::vector<PhaseMaterial> phases;  // empty: single-phase fluid, no mixture passes
  MixtureSettings mixture;
  std::vector<BoundaryBody> boundaries;
  std::vector<SolidMaterial> solids;
  double solid_cfl = 0.4;
  PorousModel porous_model = PorousModel::Pec;  // which porous passes run (Scene::porous_model)

  // The explicit solid substep: solid_cfl * spacing / (fastest P-wave speed); 0 if no solid.
  double solid_substep() const;
  // Sec. 5.2 for absorption: the smallest max_saturation_change of the porous materials (1 if
  // none).
  double max_saturation_change() const;

  static SimParams from_scene(const Scene& s);
};

struct SolveInfo {
  int iterations = 0;
  double error = 0;  // the solve's mean error when it stopped
};

// Sums over fluid particles, for stats.csv, the time step and the validation cases.
struct Reductions {
  std::size_t n_fluid = 0;
  double fluid_mass = 0;
  double kinetic_energy = 0;
  Vec3d momentum;
  double max_speed = 0;
  double max_wall_speed = 0;     // of kinematic boundary particles (the time step needs it)
  double max_density_error = 0;  // max (gamma - 1)
  double avg_compression = 0;    // mean max(gamma - 1, 0)
  // Porous scenes: porous particles, absorbed volume sum_f V_f sum_k S_f,k [m^3], and the
  // mean compression of fluid holding absorbed fluid (inside) and of the rest (outside).
  std::size_t n_porous = 0;
  double absorbed_volume = 0;
  double avg_compression_inside = 0, avg_compression_outside = 0;
  // Multiphase: sum_i V_i^0 alpha_ik per phase [m^3] (empty for one phase). Mass, momentum
  // and kinetic energy are then sums over the phases, m_ik = alpha_ik rho_k V_i^0 with v_ik.
  std::vector<double> phase_volume;
};

// The first particle with a non-finite field or a speed above SimParams::max_speed.
struct NonFinite {
  std::int64_t index = -1;  // position in the backend's current order; -1: none, or see id
  std::string field;
  // The particle's id where the check ran before the backend reordered its particles (the
  // CUDA backend's per-pass checks, read at the step's end); then index is -1.
  std::int64_t id = -1;
};

// What a step's passes took and what the state checks after them found (Backend::end_step).
struct StepMarks {
  std::vector<double> seconds;  // one per pass that ran, in order
  double check_seconds = 0;     // the state checks after them, together
  int bad_pass = -1;            // the first pass after which the check found `bad`; -1: none
  NonFinite bad;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;
  virtual Precision precision() const = 0;
  virtual std::string device() const = 0;
  // The most bytes the backend's arrays have held on its device (0: not counted; the CPU
  // reference's are host vectors, which `pec check`'s estimate counts).
  virtual double allocated_bytes() const { return 0; }

  // Copies a state in (in any order) and prepares the passes for it; kinematic boundaries
  // take their scripted pose and velocity at `time`.
  virtual void upload(const ParticleState& s, const SimParams& p, double time) = 0;
  void upload(const ParticleState& s, const SimParams& p) { upload(s, p, 0.0); }
  // Copies every field out, in the backend's current particle order (see ParticleState::id).
  virtual void download(ParticleState& s) = 0;
  // Waits for queued work (a no-op on the CPU).
  virtual void synchronize() {}

  // The bookkeeping of one step (Pipeline::step): begin_step, end_pass after each pass (with
  // the state check of find_non_finite when `check`), end_step for the passes' times and the
  // first failed check. Here: host clocks after synchronize() and the check at once, so
  // end_pass returns false as soon as a check fails and the step stops there. A backend with
  // a queue may keep both on its device and wait once, in end_step (the CUDA backend: events
  // and a check result per pass); its end_pass then returns true and the passes after a
  // failed check run before end_step names it.
  virtual void begin_step(std::size_t passes);
  virtual bool end_pass(std::size_t k, bool check);
  virtual StepMarks end_step();

  // Uniform grid with cell size h, counting sort by cell, neighbour lists; particles are
  // reordered by cell every few calls for locality.
  virtual void build_neighbors() = 0;
  // Compression ratio gamma_i = sum_j V_j^0 W_ij (seed Sec. 4.2) and the DFSPH factor.
  virtual void compute_density() = 0;
  // DFSPH divergence-free solve on the current velocities (Bender & Koschier 2017, Alg. 2).
  virtual SolveInfo divergence_solve(double dt) = 0;
  // Gravity and viscosity on fluid (Alg. 1, lines 1-2).
  virtual void fluid_non_pressure(double dt) = 0;
  // DFSPH constant-density solve on the predicted velocities (Bender & Koschier 2017, Alg. 3).
  virtual SolveInfo density_solve(double dt) = 0;
  // x += v dt for fluid; kinematic boundaries moved to their scripted pose at t_new.
  virtual void integrate(double dt, double t_new) = 0;
  // Peridynamic solid from t to t + dt (Eq. 9, 14): dilation, plasticity and bond breaking,
  // forces, gravity and the solid's own symplectic Euler updates, in substeps of at most
  // SimParams::solid_substep(); handles follow their scripts. Backends without solids throw.
  virtual void solid_forces(double t, double dt);

  // Porous solid (docs/physics.md, "Porous solid"). Backends without these passes throw.
  // Each porous particle's saturation S_p,k (what it holds from the start plus the absorbed
  // fluid around it, Eq. 23) and its pore pressure p^D (Eq. 12).
  virtual void pore_pressure();
  // The absorption rate dS_f,k/dt of every fluid particle from its porous neighbours: a
  // pairwise Darcy law (Eq. 10, 11) with Kozeny-Carman permeability (Eq. 15, 22); absorbed
  // fluid with no porous neighbour to hold it is released within the step dt
  // (release_unheld).
  virtual void darcy_flux(double dt);
  // S_f,k += dt rate within [0, alpha_k], limited by Sec. 5.2; the residual volume V_R (Eq. 18).
  virtual void update_saturation(double dt);
  // The capillary and pore (drag) momentum sources of Eq. (8) on the absorbed fluid, with
  // the equal and opposite forces on the porous solid.
  virtual void darcy_momentum(double dt);
  // Softening s_p (Eq. 13), swelling strain theta^PEC (Eq. 14) and porosity (Eq. 16) of each
  // porous particle, which solid_forces then uses.
  virtual void pec_material();

  // Multiphase fluid (Xu et al. 2023; docs/physics.md, "Mixture"). Backends without these
  // passes throw. Gives every phase its share of the velocity the last pressure solve added
  // to the mixture, v_k += s_k dv (core/physics/mixture.hpp), and sets v = sum_k alpha_k v_k.
  virtual void split_pressure_to_phases();
  // Moves volume fractions between neighbours by the drift and diffusion fluxes, pairwise
  // antisymmetric, with the correction of seed Sec. 5.2 (no fraction below zero, no change
  // above max_fraction_change); masses, mixture density and viscosity follow.
  virtual void phase_transport(double dt);
  // Appends fluid particles (an emitter's new layer) with every field of `extra`; their ids
  // must be new.
  virtual void add_particles(const ParticleState& extra);
  // For each of `points` leaving at `velocities`, 1 if a particle of any kind but Removed
  // comes closer than `clearance` [m] within `horizon` [s], both moving at their present
  // velocities, else 0: an emitter leaves those slots of its next layer empty
  // (core/physics/emitter_slots.hpp).
  virtual std::vector<std::uint8_t> occupied(const std::vector<Vec3d>& points,
                                             const std::vector<Vec3d>& velocities, double horizon,
                                             double clearance) = 0;

  // Neighbour builds since upload: the CPU backend reorders its particles every few builds,
  // so a resumed run restores the count to continue the same schedule (and the same sums);
  // the CUDA backend reorders at every build and ignores it.
  virtual std::int64_t neighbor_builds() const { return 0; }
  virtual void set_neighbor_builds(std::int64_t) {}

  virtual Reductions reduce() = 0;
  virtual NonFinite find_non_finite() = 0;

 private:
  std::chrono::steady_clock::time_point pass_start_;  // the default step bookkeeping
  StepMarks marks_;
};

// "cpu" or "cuda"; throws std::invalid_argument for an unknown or unavailable backend.
std::unique_ptr<Backend> make_backend(const std::string& name, Precision p);

}  // namespace pec
