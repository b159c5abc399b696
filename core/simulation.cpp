#include "core/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/kernels.hpp"
#include "core/physics/porous.hpp"

namespace pec {

Simulation::Simulation(const Scene& scene, Backend& backend, const ParticleState& initial)
    : scene_(scene),
      backend_(backend),
      pipeline_(backend, scene, first_free_id(initial)),
      particles_(initial.size()) {
  backend_.upload(initial, SimParams::from_scene(scene));
}

namespace {
// A checkpoint of the scene as it was: a scene edited since (a wall, a solid or a fluid body
// removed, phases changed) would leave particles pointing past the scene's tables, which the
// passes index unchecked.
void check_checkpoint_fits(const ParticleState& s, const Scene& scene) {
  try {
    s.check_bodies(scene.fluids.size() + scene.emitters.size(), scene.boundaries.size(),
                   scene.solids.size());
  } catch (const std::invalid_argument& e) {
    std::string m = e.what();
    if (m.rfind("state: ", 0) == 0) m.erase(0, 7);
    throw std::invalid_argument("the checkpoint's " + m +
                                " (was the scene edited since the checkpoint?)");
  }
}
}  // namespace

void Simulation::resume(const Checkpoint& c) {
  if (c.scene != scene_.name)
    throw std::invalid_argument("the checkpoint is of scene '" + c.scene + "', not '" +
                                scene_.name + "'");
  check_checkpoint_fits(c.state, scene_);
  backend_.upload(c.state, SimParams::from_scene(scene_), c.time);
  backend_.set_neighbor_builds(c.neighbor_builds);
  solver_scale_ = c.solver_scale;
  last_density_iterations_ = static_cast<int>(c.last_density_iterations);
  pipeline_.emitters().restore(c.next_id, c.travel);
  particles_ = c.state.size();
  start_ = c;
  start_.state = ParticleState();
  resumed_ = true;
}

std::int64_t first_free_id(const ParticleState& s) {
  std::int64_t m = -1;
  for (const std::int64_t id : s.id) m = std::max(m, id);
  return m + 1;
}

namespace {
// Every fluid material of the scene as f(name, phase, mu, rho): its phases where it has more
// than one (a body's mu / rho is then a mean of theirs weighted by alpha_k rho_k, so the
// phases bound it), else every fluid body and emitter (phase 0).
template <typename F>
void for_each_fluid_material(const Scene& scene, F&& f) {
  if (scene.phase_count() > 1) {
    for (std::size_t k = 0; k < scene.phases.size(); ++k)
      f(scene.phases[k].name, k, scene.phases[k].viscosity, scene.phases[k].density);
    return;
  }
  for (const FluidBody& b : scene.fluids) f(b.name, std::size_t(0), b.viscosity, b.density);
  for (const Emitter& e : scene.emitters) f(e.name, std::size_t(0), e.viscosity, e.density);
}
}  // namespace

double xsph_second_moment(double spacing, double h) {
  const CubicSpline<double> k(h);
  const int reach = static_cast<int>(std::ceil(h / spacing));
  double m2 = 0;
  for (int a = -reach; a <= reach; ++a)
    for (int b = -reach; b <= reach; ++b)
      for (int c = -reach; c <= reach; ++c) {
        const double r2 = (a * a + b * b + c * c) * spacing * spacing;
        m2 += spacing * spacing * spacing * k.W(std::sqrt(r2)) * r2;
      }
  return m2;
}

XsphViscosity xsph_viscosity(const Scene& scene, double dt) {
  XsphViscosity out;
  if (!(dt > 0)) return out;
  out.nu =
      scene.solver.xsph * xsph_second_moment(scene.spacing, scene.support_radius()) / (6.0 * dt);
  bool first = true;
  for_each_fluid_material(scene, [&](const std::string& name, std::size_t, double mu, double rho) {
    const double nu = rho > 0 ? mu / rho : 0;
    if (first || nu < out.fluid_nu) out.fluid_nu = nu, out.fluid = name;
    first = false;
  });
  return out;
}

PoreDrag fastest_pore_drag(const Scene& scene) {
  PoreDrag out;
  for (std::size_t b = 0; b < scene.solids.size(); ++b) {
    const PorousMaterial& m = scene.solids[b].porous;
    if (!m.active) continue;
    for_each_fluid_material(scene, [&](const std::string&, std::size_t k, double eta, double rho) {
      if (k >= m.permeability.size() || !(m.permeability[k] > 0)) return;
      const double rate = pore_drag_rate(m.pore_drag, eta, m.porosity, rho, m.permeability[k], 1.0);
      if (rate > out.rate) out = {rate, b};
    });
  }
  return out;
}

namespace {
// The adaptive rule, whatever the scene's fixed dt.
double adaptive_step(const Scene& scene, double max_speed, double solver_scale) {
  const TimeSettings& t = scene.time;
  double dt = max_speed > 0 ? t.cfl * scene.spacing / max_speed : t.dt_max;
  // Gravity moves a particle at rest by g dt^2 in a step; keeping that under 1 % of the
  // spacing (dt <= 0.1 sqrt(spacing / g)) keeps the compression one density solve must
  // remove small. A column at rest needs this: the CFL bound alone is dt_max there, and a
  // 40-layer tank at dt = 4 ms (3 % per step) went through its floor.
  const double g = norm(scene.gravity);
  if (g > 0) dt = std::min(dt, 0.1 * std::sqrt(scene.spacing / g));
  // Explicit fraction diffusion (Brookshaw's Laplacian) is stable for D dt / h^2 below ~0.1
  // (docs/physics.md, "Mixture").
  const double h = scene.support_radius();
  if (scene.phase_count() > 1 && scene.mixture.diffusion > 0)
    dt = std::min(dt, 0.05 * h * h / scene.mixture.diffusion);
  // Explicit viscosity: dt <= 0.0625 l^2 / nu (l = h / 2), half Morris et al.'s (1997)
  // 0.125. At 0.125 our pair form's largest rate on a rest lattice already reaches
  // dt lambda = 1.78 of Euler's 2 (a Fourier scan, docs/physics.md), a moving fluid's
  // disorder went past it (the stability suite's viscosity_100: ~700 particles over 0.5 m/s
  // at 0.2 s, energy growth 0.18); at 0.0625 the lattice reads 0.89 and the probe passes.
  // Water of 100 Pa s at h = 2 cm needs 6.25e-5 s; water at 1e-3 Pa s never sees it.
  for_each_fluid_material(scene, [&](const std::string&, std::size_t, double mu, double rho) {
    if (mu > 0 && rho > 0) dt = std::min(dt, 0.0625 * 0.25 * h * h * rho / mu);
  });
  // The factor scales the step the run would take, dt_max included: applied before that
  // clamp, the first shrinks of a step held at dt_max would change nothing.
  const double scale = t.solver_limited || t.max_compression > 0 ? solver_scale : 1.0;
  return std::max(std::min(dt, t.dt_max) * scale, t.dt_min);
}
}  // namespace

double adaptive_time_step(const Scene& scene, double max_speed) {
  return adaptive_step(scene, max_speed, 1.0);
}

double choose_time_step(const Scene& scene, double max_speed, double solver_scale) {
  return scene.time.dt > 0 ? scene.time.dt : adaptive_step(scene, max_speed, solver_scale);
}

double next_solver_scale(double scale, int iterations, int previous_iterations, double unscaled_dt,
                         const Scene& scene, double compression) {
  const TimeSettings& t = scene.time;
  if (t.dt > 0) return 1.0;
  const SolverSettings& s = scene.solver;
  const double cap = s.max_iterations;
  // A solve made to iterate past half its cap says nothing about how hard it works.
  const bool by_solver = t.solver_limited && s.min_iterations < kSolverShrinkAbove * cap;
  const bool by_compression = t.max_compression > 0;
  if (!by_solver && !by_compression) return 1.0;
  const double load = std::max(iterations, previous_iterations);
  // Below dt_min / unscaled_dt a factor shortens nothing: it would only make the step wait
  // longer to grow back once the solve calms.
  const double floor = std::max(kMinSolverScale, t.dt_min / unscaled_dt);
  if ((by_solver && load > kSolverShrinkAbove * cap) ||
      (by_compression && compression > t.max_compression))
    return std::max(floor, kSolverScaleShrink * scale);
  // Growing needs a load below a quarter of the cap, or at the solve's minimum where that
  // is above a quarter, and a compression below half its bound.
  const bool calm_solve =
      !by_solver || load < std::max(kSolverGrowBelow * cap, s.min_iterations + 1.0);
  const bool calm_fluid =
      !by_compression || compression < kCompressionGrowBelow * t.max_compression;
  if (calm_solve && calm_fluid) return std::min(1.0, kSolverScaleGrowth * scale);
  return scale;
}

namespace {
void print_progress(const FrameInfo& f, double steps_per_s, double particle_steps_per_s,
                    double eta_s) {
  std::fprintf(
      stderr,
      "frame %d/%d  t = %.4f s  step %lld  %.1f steps/s  %.3g particle-steps/s  ETA %.0f s\n",
      f.frame, f.frames_total - 1, f.time, static_cast<long long>(f.step), steps_per_s,
      particle_steps_per_s, eta_s);
}
}  // namespace

RunTotals Simulation::run(const RunOptions& opt, const FrameCallback& on_frame,
                          const CheckpointCallback& on_checkpoint) {
  const auto start = std::chrono::steady_clock::now();
  auto wall = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const double frame_dt = scene_.time.frame_dt;
  const int frames = opt.frames > 0
                         ? opt.frames
                         : static_cast<int>(std::floor(scene_.time.end / frame_dt + 1e-9)) + 1;

  RunTotals& tot = totals_;
  tot = RunTotals();
  FrameInfo f;
  f.frames_total = frames;
  ParticleState snapshot;
  auto emit = [&](int frame, double t) {
    f.frame = frame;
    f.time = t;
    f.wall_s = wall();
    f.red = backend_.reduce();
    backend_.download(snapshot);
    on_frame(snapshot, f);
    ++tot.frames;
  };

  double t = 0;
  std::int64_t iters_p = 0, iters_v = 0, steps_in_frame = 0;
  int first_frame = 1;
  if (resumed_) {
    t = start_.time;
    tot.steps = start_.step;
    tot.frames = first_frame = start_.next_frame;
    steps_in_frame = start_.frame_steps;
    iters_p = start_.frame_density_iterations;
    iters_v = start_.frame_divergence_iterations;
  } else {
    // Densities of the initial state, so frame 0 shows them too.
    backend_.build_neighbors();
    backend_.compute_density();
    emit(0, 0.0);
  }
  const double t_start = t;
  auto checkpoint = [&](int next_frame) {
    Checkpoint c;
    c.scene = scene_.name;
    c.time = t;
    c.step = tot.steps;
    c.next_frame = next_frame;
    c.frame_steps = steps_in_frame;
    c.frame_density_iterations = iters_p;
    c.frame_divergence_iterations = iters_v;
    c.next_id = pipeline_.emitters().next_id();
    c.travel = pipeline_.emitters().travel();
    c.neighbor_builds = backend_.neighbor_builds();
    c.solver_scale = solver_scale_;
    c.last_density_iterations = last_density_iterations_;
    backend_.download(c.state);
    on_checkpoint(c);
  };

  bool stop = false;
  // The state's reductions, taken again after every step (nothing changes them before the
  // next one): its speeds set the next step, and its compression (gamma from the start of
  // the step just taken: compute_density is the only pass that writes it) the factor after it.
  Reductions red = backend_.reduce();
  for (int frame = first_frame; frame < frames && !stop; ++frame) {
    const double t_frame = frame * frame_dt;
    while (t < t_frame - 1e-12 * frame_dt) {
      const double speed = std::max(red.max_speed, red.max_wall_speed);
      double dt = choose_dt(speed);
      const double unscaled = choose_time_step(scene_, speed, 1.0);
      // Equal steps that end exactly on the frame time.
      const double remaining = t_frame - t;
      const double n_sub = std::max(1.0, std::ceil(remaining / dt - 1e-9));
      dt = remaining / n_sub;
      const StepInfo info = pipeline_.step(t, dt);
      red = backend_.reduce();
      t = n_sub <= 1 ? t_frame : t + dt;
      tot.sim_time = t;
      tot.run_sim_time = t - t_start;
      tot.wall_s = wall();
      ++tot.steps;
      ++tot.run_steps;
      particles_ += info.emitted;
      tot.particle_steps += double(particles_);
      ++steps_in_frame;
      iters_p += info.density.iterations;
      iters_v += info.divergence.iterations;
      solver_scale_ =
          next_solver_scale(solver_scale_, info.density.iterations, last_density_iterations_,
                            unscaled, scene_, red.max_density_error);
      last_density_iterations_ = info.density.iterations;
      f.dt = dt;
      f.step = tot.steps;
      const bool interrupted = opt.interrupt && *opt.interrupt;
      if (on_checkpoint &&
          (interrupted || (opt.checkpoint_every > 0 && tot.steps % opt.checkpoint_every == 0)))
        checkpoint(frame);
      if (interrupted) {
        tot.interrupted = stop = true;
        break;
      }
      if (opt.steps > 0 && tot.steps >= opt.steps) {
        stop = true;
        break;
      }
    }
    f.pressure_iterations = steps_in_frame ? double(iters_p) / double(steps_in_frame) : 0.0;
    f.divergence_iterations = steps_in_frame ? double(iters_v) / double(steps_in_frame) : 0.0;
    iters_p = iters_v = steps_in_frame = 0;
    emit(frame, t);
    if (opt.progress) {  // rates of this run (a resumed one starts at the checkpoint)
      const double w = wall(), done = t - t_start;
      const double sps = w > 0 ? double(tot.run_steps) / w : 0.0;
      const double psps = w > 0 ? tot.particle_steps / w : 0.0;
      const double eta = done > 0 ? w * (double(frames - 1) * frame_dt - t) / done : 0.0;
      print_progress(f, sps, psps, stop ? 0.0 : eta);
    }
  }
  tot.sim_time = t;
  tot.run_sim_time = t - t_start;
  tot.wall_s = wall();
  return tot;
}

}  // namespace pec
