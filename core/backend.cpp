#include "core/backend.hpp"

#include <algorithm>
#include <stdexcept>

#include "core/physics/peridynamics.hpp"

namespace pec {

const char* precision_name(Precision p) { return p == Precision::Float ? "float" : "double"; }

void Backend::begin_step(std::size_t passes) {
  marks_ = StepMarks{};
  marks_.seconds.reserve(passes);
  pass_start_ = std::chrono::steady_clock::now();
}

bool Backend::end_pass(std::size_t k, bool check) {
  synchronize();
  const auto now = std::chrono::steady_clock::now();
  marks_.seconds.push_back(std::chrono::duration<double>(now - pass_start_).count());
  if (check && marks_.bad_pass < 0) {
    NonFinite bad = find_non_finite();
    if (bad.index >= 0) {
      marks_.bad_pass = static_cast<int>(k);
      marks_.bad = std::move(bad);
    }
  }
  pass_start_ = std::chrono::steady_clock::now();
  marks_.check_seconds += std::chrono::duration<double>(pass_start_ - now).count();
  return marks_.bad_pass < 0;
}

StepMarks Backend::end_step() { return std::move(marks_); }

void Backend::solid_forces(double, double) {
  throw std::invalid_argument("the " + name() + " backend has no solid passes yet");
}

void Backend::pore_pressure() {
  throw std::invalid_argument("the " + name() + " backend has no porous passes yet");
}
void Backend::darcy_flux(double) {
  throw std::invalid_argument("the " + name() + " backend has no porous passes yet");
}
void Backend::update_saturation(double) {
  throw std::invalid_argument("the " + name() + " backend has no porous passes yet");
}
void Backend::darcy_momentum(double) {
  throw std::invalid_argument("the " + name() + " backend has no porous passes yet");
}
void Backend::pec_material() {
  throw std::invalid_argument("the " + name() + " backend has no porous passes yet");
}
void Backend::split_pressure_to_phases() {
  throw std::invalid_argument("the " + name() + " backend has no multiphase passes yet");
}
void Backend::phase_transport(double) {
  throw std::invalid_argument("the " + name() + " backend has no multiphase passes yet");
}
void Backend::add_particles(const ParticleState&) {
  throw std::invalid_argument("the " + name() + " backend cannot add particles (emitters) yet");
}

double SimParams::solid_substep() const {
  double c = 0;
  for (const SolidMaterial& m : solids) c = std::max(c, p_wave_speed(m.bulk, m.shear, m.density));
  return c > 0 ? solid_cfl * spacing / c : 0.0;
}

double SimParams::max_saturation_change() const {
  double limit = 1;
  for (const SolidMaterial& m : solids)
    if (m.porous.active) limit = std::min(limit, m.porous.max_saturation_change);
  return limit;
}

SimParams SimParams::from_scene(const Scene& s) {
  SimParams p;
  p.spacing = s.spacing;
  p.support_radius = s.support_radius();
  p.gravity = s.gravity;
  p.domain_min = s.domain_min;
  p.domain_max = s.domain_max;
  p.max_speed = s.max_speed;
  p.solver = s.solver;
  for (const pec::FluidBody& f : s.fluids) p.fluids.push_back({f.density, f.viscosity});
  for (const pec::Emitter& e : s.emitters) p.fluids.push_back({e.density, e.viscosity});
  if (s.phase_count() > 1)
    for (const Phase& ph : s.phases) p.phases.push_back({ph.density, ph.viscosity});
  p.mixture = s.mixture;
  for (const pec::BoundaryBody& b : s.boundaries)
    p.boundaries.push_back({b.viscosity, b.motion, b.friction});
  for (const pec::SolidBody& b : s.solids) {
    const double K = bulk_modulus(b.young, b.poisson), mu = shear_modulus(b.young, b.poisson);
    SolidMaterial m{b.density,
                    K,
                    mu,
                    b.critical_stretch,
                    b.yield_stretch,
                    b.horizon * s.spacing,
                    b.damping * s.spacing / p_wave_speed(K, mu, b.density),
                    {},
                    b.porous};
    for (const SolidHandle& h : b.handles) m.handles.push_back(h.motion);
    p.solids.push_back(m);
  }
  p.solid_cfl = s.solid_cfl;
  p.porous_model = s.porous_model;
  return p;
}

}  // namespace pec
