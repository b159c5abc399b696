// `duck` (issue 5; seed Fig. 12): a porous block of density 500 (porosity 0.8) released half
// submerged in water. Impermeable (k = 0) it floats; permeable it drinks, gets heavier than
// water (500 + 0.8 x 1000 > 1000 at full pores) and sinks. Its carried mass must grow by the
// absorbed fluid's mass: the absorbed fluid has to be inside the body and move with it.

#include <algorithm>
#include <chrono>
#include <cmath>

#include "validation/cases/cases.hpp"

namespace pec::validation {

namespace {

struct DuckRun {
  double center_end = NAN;    // the block's mean height at the end [m]
  double center_float = NAN;  // its time mean over the last second [m]
  double absorbed_mass = 0;   // sum rho V S over all fluid at the end [kg]
  double carried_mass = 0;    // the same over fluid inside the block's box [kg]
  double solid_mass = 0;      // [kg]
};

DuckRun duck_run(const CaseOptions& opt, double permeability) {
  const double dx = opt.quick ? 0.01 : 0.005, end = opt.quick ? 3.0 : 4.0, rho = 1000;
  nlohmann::json porous = {{"porosity", 0.8}, {"permeability", permeability}, {"capillary", 1.0}};
  nlohmann::json scene = {
      {"name", "duck"},
      {"spacing", dx},
      {"gravity", {0, -9.81, 0}},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {0.35, 0.4, 0.25}}}},
      {"time", {{"end", end}, {"frame_dt", 0.05}, {"dt_max", 0.002}}},
      {"fluids",
       {{{"name", "water"},
         {"density", rho},
         {"viscosity", 1e-3},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.3, 0.15, 0.2}}}}}}},
      {"solids",
       {{{"name", "duck"},
         {"density", 500},
         {"young", 1e5},
         {"poisson", 0.25},
         {"damping", 0.3},
         {"shape", {{"type", "box"}, {"min", {0.11, 0.11, 0.06}}, {"max", {0.19, 0.19, 0.14}}}},
         {"porous", porous}}}},
      {"boundaries",
       {{{"name", "tank"},
         {"layers", 2},
         {"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {0.3, 0.35, 0.2}}}}}}},
  };
  DuckRun r;
  double sum = 0;
  int n = 0;
  run_case_scene(scene, "duck", opt, [&](const ParticleState& s, const FrameInfo& f) {
    Vec3d lo(1e30, 1e30, 1e30), hi(-1e30, -1e30, -1e30);
    double cy = 0, ms = 0;
    std::size_t ns = 0;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s.kind[i] == static_cast<std::uint8_t>(Kind::Solid)) {
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::min(lo[a], s.x[i][a]);
          hi[a] = std::max(hi[a], s.x[i][a]);
        }
        cy += s.x[i].y;
        ms += s.mass[i];
        ++ns;
      }
    cy /= static_cast<double>(ns);
    if (f.time >= end - 1.0 - 1e-9) {
      sum += cy;
      ++n;
    }
    if (f.frame != f.frames_total - 1) return;
    r.center_end = cy;
    r.solid_mass = ms;
    // Inside: within half a spacing of the block's particles' box.
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.kind[i] != static_cast<std::uint8_t>(Kind::Fluid) || !(s.saturation[i] > 0)) continue;
      const double m = rho * s.rest_volume[i] * s.saturation[i];
      r.absorbed_mass += m;
      bool inside = true;
      for (int a = 0; a < 3; ++a)
        inside = inside && s.x[i][a] >= lo[a] - 0.5 * dx && s.x[i][a] <= hi[a] + 0.5 * dx;
      if (inside) r.carried_mass += m;
    }
  });
  r.center_float = n ? sum / n : NAN;
  return r;
}

}  // namespace

CaseResult run_duck(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "duck";
  const double depth = 0.15, side = 0.08;
  const DuckRun dry = duck_run(opt, 0.0), wet = duck_run(opt, 1e-9);
  // Floating: the dry block's centre stays at the water level (half submerged), within a
  // quarter of its side; the soaked one ends within a quarter side of resting on the floor.
  r.bound("float_offset", std::abs(dry.center_float - depth) / side, 0.25);
  r.bound("sunk_height", (wet.center_end - 0.5 * side) / side, 0.25);
  r.bound_below("absorbed_mass", wet.absorbed_mass, 0.1 * 0.8 * side * side * side * 1000);
  r.bound("carried_mass_error",
          wet.absorbed_mass > 0 ? std::abs(wet.carried_mass - wet.absorbed_mass) / wet.absorbed_mass
                                : INFINITY,
          0.01);
  r.metrics["dry_center_height"] = dry.center_float;
  r.metrics["dry_absorbed_mass"] = dry.absorbed_mass;
  r.metrics["wet_center_height"] = wet.center_end;
  r.metrics["carried_mass"] = wet.carried_mass;
  r.metrics["pore_capacity_mass"] = 0.8 * side * side * side * 1000;
  r.metrics["solid_mass"] = wet.solid_mass;
  r.metrics["spacing"] = opt.quick ? 0.01 : 0.005;
  r.note = "block 8 cm, rho 500, porosity 0.8, k = 0 (floats) and 1e-9 m^2 (drinks, sinks)";
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

}  // namespace pec::validation
