#include "core/backend.hpp"

namespace pec {

const char* precision_name(Precision p) { return p == Precision::Float ? "float" : "double"; }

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
  for (const pec::BoundaryBody& b : s.boundaries) p.boundaries.push_back({b.viscosity, b.motion});
  return p;
}

}  // namespace pec
