// Porous-media cases with fluid (issue 5; docs/physics.md, "Porous solid"): absorption
// conserves mass and every phase's volume, and an impermeable medium absorbs nothing.

#include <algorithm>
#include <chrono>
#include <cmath>

#include "validation/cases/cases.hpp"

namespace pec::validation {

namespace {

using nlohmann::json;

// A tank with a pool around a porous block resting on the floor. `phases` empty: one water
// phase; else the fluid is `fractions` of them. `porous` is the block's porous object.
json soak_scene(double dx, const json& phases, const json& fractions, const json& porous,
                double end, double dt) {
  json fluid = {{"name", "pool"},
                {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.2, 0.05, 0.1}}}}};
  json j = {
      {"name", "soak"},
      {"spacing", dx},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {0.25, 0.3, 0.15}}}},
      {"time", {{"end", end}, {"frame_dt", end / 20}}},
      {"solids",
       {{{"name", "sponge"},
         {"density", 300},
         {"young", 2e4},
         {"poisson", 0.25},
         {"damping", 0.3},
         {"shape", {{"type", "box"}, {"min", {0.07, 0.03, 0.02}}, {"max", {0.13, 0.12, 0.08}}}},
         {"handles",
          {{{"region", {{"type", "box"}, {"min", {0, 0.1, 0}}, {"max", {1, 1, 1}}}},
            {"motion", {{"velocity", {0, 0, 0}}}}}}},
         {"porous", porous}}}},
      {"boundaries",
       {{{"name", "tank"},
         {"layers", 2},
         {"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {0.2, 0.2, 0.1}}}}}}},
  };
  if (dt > 0) j["time"]["dt"] = dt;
  if (!phases.is_null()) {
    j["phases"] = phases;
    j["mixture"] = {{"drift", 1.0}};
    fluid["fractions"] = fractions;
  }
  j["fluids"] = json::array({fluid});
  return j;
}

json water_oil() {
  return json::array({{{"name", "water"}, {"density", 1000}, {"viscosity", 1e-3}},
                      {{"name", "oil"}, {"density", 800}, {"viscosity", 5e-3}}});
}

bool is_fluid(const ParticleState& s, std::size_t i) {
  return s.kind[i] == static_cast<std::uint8_t>(Kind::Fluid);
}

// Absorbed volume of phase k over the fluid particles, sum_f V_f S_f,k.
double absorbed(const ParticleState& s, int k) {
  double v = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (is_fluid(s, i)) v += s.rest_volume[i] * s.saturation[i * s.n_phases + k];
  return v;
}

}  // namespace

// `absorption_conservation`: water and oil (drift on) around a porous block that absorbs
// both at different permeabilities, 1000 fixed steps: the fluid's mass and every phase's
// volume stay put, no particle appears or vanishes, every saturation stays in its bounds.
CaseResult run_absorption_conservation(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "absorption_conservation";
  const double dx = opt.quick ? 0.01 : 0.005;
  const json scene = soak_scene(
      dx, water_oil(), {{"water", 0.7}, {"oil", 0.3}},
      {{"porosity", 0.8}, {"permeability", {{"water", 1e-9}, {"oil", 2e-10}}}}, 1.0, 1e-3);
  std::vector<double> v0;
  double m0 = 0, worst_fluid = 0, max_solid = 0, drift_v = 0, drift_m = 0, absorbed_end = 0;
  std::size_t n0 = 0;
  bool count_changed = false;
  const RunTotals tot =
      run_case_scene(scene, r.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
        if (f.frame == 0) {
          v0 = f.red.phase_volume;
          m0 = f.red.fluid_mass;
          n0 = s.size();
        }
        count_changed = count_changed || s.size() != n0;
        for (std::size_t k = 0; k < v0.size(); ++k)
          drift_v = std::max(drift_v, std::abs(f.red.phase_volume[k] - v0[k]) / v0[k]);
        drift_m = std::max(drift_m, std::abs(f.red.fluid_mass - m0) / m0);
        const int K = s.n_phases;
        for (std::size_t i = 0; i < s.size(); ++i)
          for (int k = 0; k < K; ++k) {
            const double S = s.saturation[i * K + k];
            if (is_fluid(s, i))
              worst_fluid = std::max({worst_fluid, -S, S - s.fraction[i * K + k]});
            else if (s.kind[i] == static_cast<std::uint8_t>(Kind::Solid))
              max_solid = std::max(max_solid, S);
          }
        absorbed_end = f.red.absorbed_volume;
      });
  const double rounding = roundoff_limit(opt.precision, 1e-12, double(tot.steps));
  r.bound("max_phase_volume_drift", drift_v, rounding);
  r.bound("max_fluid_mass_drift", drift_m, rounding);
  // S_f,k in [0, alpha_k] up to rounding
  r.bound("worst_fluid_saturation", worst_fluid, rounding);
  r.metrics["particle_count_changed"] = count_changed ? 1.0 : 0.0;
  r.limits["particle_count_changed"] = 0.5;
  r.bound_below("absorbed_volume", absorbed_end, 1e-6);  // it does absorb (a few particles)
  // Pore pressure stops absorption before the pores overfill (Eq. 12).
  r.bound("max_solid_saturation", max_solid, 1.0 + rounding);
  r.metrics["steps"] = static_cast<double>(tot.steps);
  r.metrics["spacing"] = dx;
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

// `impermeable`: permeability 0 absorbs nothing (S stays exactly 0); water and oil with the
// oil's permeability 0: water is absorbed, oil not at all.
CaseResult run_impermeable(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "impermeable";
  const double dx = 0.01, end = opt.quick ? 0.3 : 1.0;
  double max_s = 0;
  run_case_scene(
      soak_scene(dx, nullptr, nullptr, {{"porosity", 0.8}, {"permeability", 0.0}}, end, 0.0),
      "impermeable_single", opt, [&](const ParticleState& s, const FrameInfo&) {
        for (double S : s.saturation) max_s = std::max(max_s, S);
      });
  double oil = 0, water = 0;
  run_case_scene(soak_scene(dx, water_oil(), {{"water", 0.5}, {"oil", 0.5}},
                            {{"porosity", 0.8}, {"permeability", {{"water", 1e-9}}}}, end, 0.0),
                 "impermeable_oil", opt, [&](const ParticleState& s, const FrameInfo& f) {
                   for (std::size_t i = 0; i < s.size(); ++i)
                     oil = std::max(oil, s.saturation[i * 2 + 1]);
                   if (f.frame == f.frames_total - 1) water = absorbed(s, 0);
                 });
  // Exactly zero: any absorbed fraction at all fails.
  r.bound("max_saturation_impermeable", max_s, 1e-300);
  r.bound("max_oil_saturation", oil, 1e-300);
  r.bound_below("absorbed_water_volume", water, 1e-6);
  r.metrics["spacing"] = dx;
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

// `compression` (seed Fig. 13): while water soaks into the block, the mean compression
// max(gamma - 1, 0) of the fluid holding absorbed water (inside) and of the rest (outside)
// stays below 0.01 at every frame.
CaseResult run_compression(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "compression";
  const double dx = opt.quick ? 0.01 : 0.005;
  const json scene =
      soak_scene(dx, nullptr, nullptr,
                 {{"porosity", 0.8}, {"permeability", 1e-9}, {"capillary", 0.5}}, 1.0, 0.0);
  double inside = 0, outside = 0, absorbed_end = 0;
  r.details["series"] = json::array();
  run_case_scene(scene, r.name, opt, [&](const ParticleState&, const FrameInfo& f) {
    inside = std::max(inside, f.red.avg_compression_inside);
    outside = std::max(outside, f.red.avg_compression_outside);
    absorbed_end = f.red.absorbed_volume;
    r.details["series"].push_back({{"t", f.time},
                                   {"inside", f.red.avg_compression_inside},
                                   {"outside", f.red.avg_compression_outside},
                                   {"absorbed_volume", f.red.absorbed_volume}});
  });
  r.bound("compression_inside", inside, 0.01);
  r.bound("compression_outside", outside, 0.01);
  r.bound_below("absorbed_volume", absorbed_end, 1e-6);
  r.metrics["spacing"] = dx;
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

// `darcy`: a held porous column (porosity 0.9, k = 1e-9 m^2) filled with absorbed water
// drains under its own weight: a unit hydraulic gradient, so the Darcy flux through it must
// be q = (k / eta) rho g. Measured as phi times the mean downward velocity of the absorbed
// water in the middle third of the column, averaged over the second half of the run.
CaseResult run_darcy(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "darcy";
  const double dx = case_spacing(opt, 0.01, 0.005), k = 1e-9, eta = 1e-3, rho = 1000, phi = 0.9;
  const double w = 0.06, top = 0.3, bottom = 0.1;
  const json scene = {
      {"name", "darcy_column"},
      {"spacing", dx},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {w + 0.05, top + 0.05, w + 0.05}}}},
      {"time", {{"end", 0.4}, {"frame_dt", 0.02}}},
      {"fluids",
       {{{"name", "pore_water"},
         {"viscosity", eta},
         {"absorbed", true},
         {"shape",
          {{"type", "box"},
           {"min", {0.5 * dx, bottom + 0.5 * dx, 0.5 * dx}},
           {"max", {w - 0.5 * dx, top - 0.5 * dx, w - 0.5 * dx}}}}}}},
      {"solids",
       {{{"name", "column"},
         {"density", 500},
         {"young", 1e5},
         {"shape", {{"type", "box"}, {"min", {0, bottom, 0}}, {"max", {w, top, w}}}},
         {"handles",
          {{{"region", {{"type", "box"}, {"min", {-1, -1, -1}}, {"max", {1, 1, 1}}}},
            {"motion", {{"velocity", {0, 0, 0}}}}}}},
         {"porous", {{"porosity", phi}, {"permeability", k}, {"capillary", 0.0}}}}}},
  };
  const double lo = bottom + (top - bottom) / 3, hi = bottom + 2 * (top - bottom) / 3;
  double sum = 0;
  int frames = 0;
  run_case_scene(scene, r.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
    if (f.time < 0.2) return;
    double v = 0, n = 0;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (is_fluid(s, i) && s.x[i].y > lo && s.x[i].y < hi && s.saturation[i] > 0.99) {
        v -= s.v[i].y;
        n += 1;
      }
    if (n > 0) {
      sum += phi * v / n;
      ++frames;
    }
  });
  const double q = frames ? sum / frames : NAN, exact = k / eta * rho * 9.81;
  r.bound("flux_error", std::abs(q - exact) / exact, 0.10);
  r.metrics["darcy_flux"] = q;
  r.metrics["analytic_flux"] = exact;
  r.metrics["spacing"] = dx;
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

}  // namespace pec::validation
