#pragma once
// The analytic validation cases, and what they share: build a scene from JSON, run it on
// the chosen backend, hand every frame to the case.

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "core/simulation.hpp"
#include "validation/report.hpp"

namespace pec::validation {

CaseResult run_hydrostatic(const CaseOptions& opt);
CaseResult run_dam_break(const CaseOptions& opt);
// CUDA against the CPU reference (needs a device; not part of `all`).
CaseResult run_cross(const CaseOptions& opt);
// The relative L2 error the cross comparison allows: 1e-10 in double, 1e-4 in float.
double cross_limit(Precision p);

// The bound of a conservation metric that only rounding moves, in the run's precision:
// the case's double bound, or 16 unit roundoffs (2^-53 double, 2^-24 float) per step as a
// random walk over `steps` steps when that is larger (in float it always is; in double
// not below 3e5 steps for a 1e-12 bound; the cases run 1000 to ~1700). Exact zeros (a
// permeability mask) keep their bound in every precision (docs/validation.md).
double roundoff_limit(Precision p, double double_bound, double steps);

// Wall seconds since t0 (each case's wall_s).
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The spacing a case runs at: the override (the convergence study's, or pec validate --spacing
// for the cases marked takes_spacing), else its quick or full one.
inline double case_spacing(const CaseOptions& opt, double quick, double full) {
  return opt.spacing > 0 ? opt.spacing : opt.quick ? quick : full;
}

// A spacing as a case's note writes it (4 significant digits: 0.001416, not 0.001).
inline std::string spacing_text(double dx) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", dx);
  return buf;
}

// The built-in scene `name` as JSON, for a case to run: at spacing dx and ending at `end`
// with a frame every frame_dt (each left as the scene has it when <= 0).
nlohmann::json builtin_case_scene(const std::string& name, double dx, double end, double frame_dt);

// Loads the scene (through the same validation as a scene file), samples it, runs it and
// calls on_frame for every frame (with opt.dt > 0 as the scene's fixed time step; opt.on_run
// told of the run at its end); writes NAME/stats.csv under opt.out_dir when it is set.
RunTotals run_case_scene(const nlohmann::json& scene_json, const std::string& name,
                         const CaseOptions& opt, const Simulation::FrameCallback& on_frame,
                         const std::function<void(ParticleState&)>& prepare = {});

// Peridynamic solid cases (validation/cases/solid.cpp).
CaseResult run_elastic_bar(const CaseOptions& opt);
CaseResult run_wave_speed(const CaseOptions& opt);
CaseResult run_solid_momentum(const CaseOptions& opt);
CaseResult run_fracture(const CaseOptions& opt);
CaseResult run_floating(const CaseOptions& opt);
CaseResult run_cantilever(const CaseOptions& opt);
// Porous solid cases that need no fluid (validation/cases/solid.cpp).
CaseResult run_softening(const CaseOptions& opt);
CaseResult run_swelling(const CaseOptions& opt);
// Porous cases with fluid (validation/cases/porous.cpp).
CaseResult run_absorption_conservation(const CaseOptions& opt);
CaseResult run_impermeable(const CaseOptions& opt);
CaseResult run_darcy(const CaseOptions& opt);
CaseResult run_compression(const CaseOptions& opt);
CaseResult run_washburn(const CaseOptions& opt);
CaseResult run_jurin(const CaseOptions& opt);
CaseResult run_injection_energy(const CaseOptions& opt);
CaseResult run_duck(const CaseOptions& opt);
// The microscale model (validation/cases/capillary_rise.cpp).
CaseResult run_capillary_rise(const CaseOptions& opt);

// The seed paper's experiments as built-in scenes (validation/cases/scenes.cpp).
CaseResult run_duck_scene(const CaseOptions& opt);
CaseResult run_swell_scene(const CaseOptions& opt);
CaseResult run_cracker_scene(const CaseOptions& opt);
CaseResult run_cookie_scene(const CaseOptions& opt);
CaseResult run_imbibition_scene(const CaseOptions& opt);
CaseResult run_wring_scene(const CaseOptions& opt);
CaseResult run_plug_scene(const CaseOptions& opt);
CaseResult run_bunny_scene(const CaseOptions& opt);
CaseResult run_porous_block_scene(const CaseOptions& opt);
CaseResult run_compression_scene(const CaseOptions& opt);
// validation/cases/filter_scene.cpp
CaseResult run_phase_absorb_scene(const CaseOptions& opt);
// The porous models side by side (validation/cases/compare_models.cpp).
CaseResult run_compare_models(const CaseOptions& opt);

// The stability suite, one case per probe, named stability_* (validation/cases/stability.cpp;
// `pec validate stability` runs them all).
std::vector<CaseInfo> stability_cases();

// Multiphase mixture cases (validation/cases/mixture.cpp).
CaseResult run_phase_conservation(const CaseOptions& opt);
CaseResult run_phase_bounds(const CaseOptions& opt);
CaseResult run_separation(const CaseOptions& opt);
CaseResult run_diffusion(const CaseOptions& opt);

}  // namespace pec::validation
