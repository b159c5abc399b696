#include "core/pipeline.hpp"

#include <algorithm>
#include <exception>
#include <sstream>

namespace pec {

Pipeline::Pipeline(Backend& backend, const Scene& scene, std::int64_t first_new_id)
    : backend_(backend), emitters_(scene, first_new_id) {
  Backend& b = backend_;
  const bool fluid = !scene.fluids.empty() || !scene.emitters.empty();
  const bool mixture = scene.phase_count() > 1;
  if (!scene.emitters.empty())
    passes_.push_back(
        {"emit", [this](double t, double dt, StepInfo& s) {
           const ParticleState layer = emitters_.emit(
               t, dt,
               [this](const std::vector<Vec3d>& p, const std::vector<Vec3d>& v, double horizon,
                      double clearance) { return backend_.occupied(p, v, horizon, clearance); });
           if (layer.size() > 0) backend_.add_particles(layer);
           s.emitted = layer.size();
         }});
  // A solid alone needs neither the neighbour search nor DFSPH (its bonds are built once);
  // a solid next to walls needs the search for its contacts.
  if (fluid || (!scene.solids.empty() && !scene.boundaries.empty()))
    passes_.push_back(
        {"build_neighbors", [&b](double, double, StepInfo&) { b.build_neighbors(); }});
  if (fluid) {
    passes_.push_back(
        {"compute_density", [&b](double, double, StepInfo&) { b.compute_density(); }});
    if (scene.solver.divergence_solve) {
      passes_.push_back({"divergence_solve", [&b](double, double dt, StepInfo& s) {
                           s.divergence = b.divergence_solve(dt);
                         }});
      if (mixture)
        passes_.push_back({"divergence_phase_split",
                           [&b](double, double, StepInfo&) { b.split_pressure_to_phases(); }});
    }
    passes_.push_back(
        {"fluid_non_pressure", [&b](double, double dt, StepInfo&) { b.fluid_non_pressure(dt); }});
    // Alg. 1's porous flow and PEC lines, before the density solve so that it sees their
    // velocities and the new residual volumes.
    if (scene.has_porous()) add_porous_passes();
    passes_.push_back({"density_solve",
                       [&b](double, double dt, StepInfo& s) { s.density = b.density_solve(dt); }});
    if (mixture)
      passes_.push_back({"density_phase_split",
                         [&b](double, double, StepInfo&) { b.split_pressure_to_phases(); }});
  }
  if (!fluid && scene.has_porous()) add_porous_passes();
  if (!scene.solids.empty())
    passes_.push_back(
        {"solid_forces", [&b](double t, double dt, StepInfo&) { b.solid_forces(t, dt); }});
  passes_.push_back(
      {"integrate", [&b](double t, double dt, StepInfo&) { b.integrate(dt, t + dt); }});
  if (mixture)
    passes_.push_back(
        {"phase_transport", [&b](double, double dt, StepInfo&) { b.phase_transport(dt); }});
  for (const Pass& p : passes_) timers_.push_back({p.name, 0.0, 0});
  timers_.push_back({"state_check", 0.0, 0});
}

void Pipeline::add_porous_passes() {
  Backend& b = backend_;
  passes_.push_back({"pore_pressure", [&b](double, double, StepInfo&) { b.pore_pressure(); }});
  passes_.push_back({"darcy_flux", [&b](double, double dt, StepInfo&) { b.darcy_flux(dt); }});
  passes_.push_back(
      {"update_saturation", [&b](double, double dt, StepInfo&) { b.update_saturation(dt); }});
  passes_.push_back(
      {"darcy_momentum", [&b](double, double dt, StepInfo&) { b.darcy_momentum(dt); }});
  passes_.push_back({"pec_material", [&b](double, double, StepInfo&) { b.pec_material(); }});
}

std::vector<std::string> Pipeline::pass_names() const {
  std::vector<std::string> names;
  for (const Pass& p : passes_) names.push_back(p.name);
  return names;
}

void Pipeline::report(const std::string& pass, const NonFinite& bad) {
  ParticleState s;
  backend_.download(s);
  const std::size_t i =
      bad.index >= 0
          ? static_cast<std::size_t>(bad.index)
          : static_cast<std::size_t>(std::find(s.id.begin(), s.id.end(), bad.id) - s.id.begin());
  if (i >= s.size()) throw std::logic_error("a failed state check names no particle");
  std::ostringstream m;
  m.precision(9);
  const char* kind = s.kind[i] == static_cast<std::uint8_t>(Kind::Fluid)     ? "fluid"
                     : s.kind[i] == static_cast<std::uint8_t>(Kind::Solid)   ? "solid"
                     : s.kind[i] == static_cast<std::uint8_t>(Kind::Removed) ? "removed"
                                                                             : "boundary";
  m << "pass '" << pass << "' produced a bad " << bad.field << " at particle id " << s.id[i] << " ("
    << kind << ", material " << s.material[i] << "): x = (" << s.x[i].x << ", " << s.x[i].y << ", "
    << s.x[i].z << "), v = (" << s.v[i].x << ", " << s.v[i].y << ", " << s.v[i].z
    << ") (|v| = " << norm(s.v[i]) << " m/s), density = " << s.density[i]
    << ", factor = " << s.factor[i] << ", kappa = " << s.kappa[i]
    << ", neighbours = " << s.neighbor_count[i];
  if (s.porous) {
    m << ", saturation = (";
    for (int k = 0; k < s.n_phases; ++k)
      m << (k ? ", " : "") << s.saturation[i * static_cast<std::size_t>(s.n_phases) + k];
    m << ")";
  }
  throw NonFiniteError(m.str(), pass, s.id[i]);
}

StepInfo Pipeline::step(double t, double dt) {
  StepInfo info;
  backend_.begin_step(passes_.size());
  for (std::size_t k = 0; k < passes_.size(); ++k) {
    try {
      passes_[k].run(t, dt, info);
    } catch (...) {
      // A pass that throws after an earlier one's failed check (a backend that reads its
      // checks at the step's end ran it on the bad values): the earlier failure is the news.
      const std::exception_ptr failure = std::current_exception();
      StepMarks marks;
      try {
        marks = backend_.end_step();
      } catch (...) {
        std::rethrow_exception(failure);  // the backend cannot say more
      }
      if (marks.bad_pass >= 0 && static_cast<std::size_t>(marks.bad_pass) < k)
        report(passes_[static_cast<std::size_t>(marks.bad_pass)].name, marks.bad);
      std::rethrow_exception(failure);
    }
    if (!backend_.end_pass(k, check_finite_)) break;
  }
  const StepMarks marks = backend_.end_step();
  for (std::size_t k = 0; k < marks.seconds.size() && k < passes_.size(); ++k) {
    timers_[k].total_s += marks.seconds[k];
    ++timers_[k].calls;
  }
  if (check_finite_) {
    timers_.back().total_s += marks.check_seconds;
    ++timers_.back().calls;
  }
  if (marks.bad_pass >= 0)
    report(passes_.at(static_cast<std::size_t>(marks.bad_pass)).name, marks.bad);
  return info;
}

}  // namespace pec
