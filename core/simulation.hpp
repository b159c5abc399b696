#pragma once
// The time loop: CFL-adaptive (or fixed) steps that land exactly on frame times, a callback
// per frame, the progress line.

#include <csignal>
#include <cstdint>
#include <functional>

#include "core/backend.hpp"
#include "core/io/checkpoint.hpp"
#include "core/pipeline.hpp"
#include "core/scene/scene.hpp"
#include "core/state.hpp"

namespace pec {

struct RunOptions {
  int frames = 0;           // frames to produce, the initial state included; 0: from the scene
  std::int64_t steps = -1;  // > 0: stop after this many steps in all (a last frame is written)
  bool progress = false;    // a progress line on stderr after every frame
  std::int64_t checkpoint_every = 0;  // > 0: a checkpoint after every this many steps
  // Set (by a signal handler) to stop after the current step: a checkpoint (when there is a
  // checkpoint callback) and a last frame are written, and run() returns with interrupted.
  const volatile std::sig_atomic_t* interrupt = nullptr;
};

struct FrameInfo {
  int frame = 0;
  int frames_total = 0;
  std::int64_t step = 0;
  double time = 0;
  double wall_s = 0;  // since the run started
  double dt = 0;      // last step
  Reductions red;
  double pressure_iterations = 0;  // mean density-solve iterations per step since the last frame
  double divergence_iterations =
      0;  // mean divergence-solve iterations per step since the last frame
};

struct RunTotals {
  bool interrupted = false;
  std::int64_t steps = 0;      // since t = 0 (a resumed run starts at the checkpoint's)
  std::int64_t run_steps = 0;  // taken by this run
  int frames = 0;
  double sim_time = 0;
  double run_sim_time = 0;  // simulated by this run (a resumed run from its checkpoint on)
  double wall_s = 0;
  // Sum over this run's steps of the particles each step moved (emitters add some): the
  // numerator of particle-steps per second, also for a resumed run or a growing scene.
  double particle_steps = 0;
};

// CFL step dt = cfl * spacing / v_max, at most 0.1 sqrt(spacing / |g|) and dt_max, times the
// solver's scale (next_solver_scale; 1 unless time.solver_limited or time.max_compression),
// at least dt_min; or the scene's fixed dt.
double choose_time_step(const Scene& scene, double max_speed, double solver_scale = 1.0);
// The step choose_time_step would take were the scene's dt 0 (the adaptive rule, unscaled):
// what a fixed dt is measured against.
double adaptive_time_step(const Scene& scene, double max_speed);

// The factor on the adaptive step after a step whose density solve took `iterations`, the
// one before it `previous_iterations`, the step before the factor `unscaled_dt`
// (time.solver_limited; docs/physics.md, "Time step"): times kSolverScaleShrink, down to
// kMinSolverScale or dt_min / unscaled_dt, whichever is larger, when either took more than
// kSolverShrinkAbove of solver.max_iterations; times kSolverScaleGrowth, up to 1, when both
// took less than kSolverGrowBelow (or stopped at solver.min_iterations, where that is more);
// 1 where min_iterations is half the cap or more. Two, because the clamped warm start makes the
// iterations alternate from step to step (docs/validation.md): judged by one, the step jittered.
// Why: the Jacobi iterations a step needs grow faster than its length (an 80-layer column at 1 cm:
// 55-83 a step at 1.5 ms, 22-46 at 1 ms), and at the CFL step that column went through its
// floor while each solve still met its mean tolerance at 40-56 iterations.
// With time.max_compression > 0 the same factor also shrinks when `compression`, the fluid's
// largest gamma - 1 at the start of the step just taken (what the step before it left: the
// density is computed at a step's start), exceeds it, and grows only while it is below
// kCompressionGrowBelow of it, whether or not time.solver_limited is on. Why: the peak compression
// of single particles grows steeply with the step where a fluid front meets a wall or a body (the
// stability suite at 1 cm: where a front meets the block 0.09-0.28 at the CFL step, 0.04-0.17 at a
// fixed 1.5 ms, 0.02-0.09 at 1 ms, under 0.045 at 0.5 ms, while the solve meets its mean tolerance
// at every step; docs/validation.md). A feedback target, not a bound: the step shrinks after the
// compression is seen (the suite's peaks at 0.01 reach 0.028 at its frames).
constexpr double kSolverShrinkAbove = 0.5, kSolverGrowBelow = 0.25, kCompressionGrowBelow = 0.5;
constexpr double kSolverScaleShrink = 0.8, kSolverScaleGrowth = 1.05, kMinSolverScale = 1.0 / 64;
double next_solver_scale(double scale, int iterations, int previous_iterations, double unscaled_dt,
                         const Scene& scene, double compression);

// Eq. (8)'s pore drag rate at rest porosity, lambda = psi_st + eta phi_0 / (rho k)
// (pore_drag_rate at kappa = 1), the fastest over the scene's porous bodies and the fluids
// each lets in (rate 0: no permeable body), and that body's index. The step should keep
// lambda dt below kPoreDragStep for the imbibition rate (`washburn` read 14 % fast at
// lambda dt = 0.5 and within 2 % at 0.25, docs/validation.md). choose_time_step does not
// bound it, since a low permeability would make every step tiny for an accuracy the scene
// may not need; `pec check` warns.
constexpr double kPoreDragStep = 0.25;
struct PoreDrag {
  double rate = 0;  // [1/s]
  std::size_t solid = 0;
};
PoreDrag fastest_pore_drag(const Scene& scene);

// XSPH (solver.xsph = eps, applied once a step) as a viscosity: v_i += eps sum_j V_j W_ij
// (v_j - v_i) ~ eps (M2 / 6) lap v with M2 = sum_j V_j W_ij r_ij^2 over a particle's lattice
// neighbours, so nu = eps M2 / (6 dt) (0.2245 h^2 at h = 2 dx; docs/physics.md, "XSPH").
// `fluid_nu` is the smallest kinematic viscosity mu / rho of the scene's fluids and phases,
// where XSPH weighs most; `pec check` reports both and warns above 10 times.
struct XsphViscosity {
  double nu = 0;        // [m^2/s]
  double fluid_nu = 0;  // [m^2/s]; 0 without fluid or with an inviscid one
  std::string fluid;    // the fluid body or phase it belongs to
};
double xsph_second_moment(double spacing, double h);
XsphViscosity xsph_viscosity(const Scene& scene, double dt);

// One past the largest particle id of s (emitted particles get ids from there on).
std::int64_t first_free_id(const ParticleState& s);

class Simulation {
 public:
  Simulation(const Scene& scene, Backend& backend, const ParticleState& initial);

  using FrameCallback = std::function<void(const ParticleState&, const FrameInfo&)>;
  using CheckpointCallback = std::function<void(const Checkpoint&)>;
  RunTotals run(const RunOptions& opt, const FrameCallback& on_frame,
                const CheckpointCallback& on_checkpoint = {});

  // Continues from a checkpoint of this scene instead of the initial state: the next run()
  // starts at its time, step and frame (throws std::invalid_argument for another scene).
  void resume(const Checkpoint& c);

  Pipeline& pipeline() { return pipeline_; }
  // Totals so far: kept up to date during run(), so a run stopped by an exception can
  // still report how far it got.
  const RunTotals& totals() const { return totals_; }
  double choose_dt(double max_speed) const {
    return choose_time_step(scene_, max_speed, solver_scale_);
  }

 private:
  const Scene& scene_;
  Backend& backend_;
  Pipeline pipeline_;
  RunTotals totals_;
  bool resumed_ = false;
  std::size_t particles_ = 0;        // in the backend now
  double solver_scale_ = 1.0;        // next_solver_scale
  int last_density_iterations_ = 0;  // the last step's, for the next next_solver_scale
  Checkpoint start_;  // where a resumed run starts (its state is uploaded, then dropped)
};

}  // namespace pec
