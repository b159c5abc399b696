// Multiphase mixture cases (issue 4; docs/physics.md, "Mixture"): every phase's volume is
// conserved, the fractions stay in [0, 1] and sum to 1, a heavy phase settles, and fraction
// diffusion follows the erf solution.

#include <algorithm>
#include <chrono>
#include <cmath>

#include "validation/cases/cases.hpp"

namespace pec::validation {

namespace {

using nlohmann::json;

bool is_fluid(const ParticleState& s, std::size_t i) {
  return s.kind[i] == static_cast<std::uint8_t>(Kind::Fluid);
}

json box(const Vec3d& lo, const Vec3d& hi) {
  return {{"type", "box"}, {"min", {lo.x, lo.y, lo.z}}, {"max", {hi.x, hi.y, hi.z}}};
}

json tank(const Vec3d& lo, const Vec3d& hi) {
  return {{"name", "tank"},
          {"layers", 2},
          {"shape",
           {{"type", "box_container"}, {"min", {lo.x, lo.y, lo.z}}, {"max", {hi.x, hi.y, hi.z}}}}};
}

json two_phases(double rho_light, double rho_heavy) {
  return json::array({{{"name", "light"}, {"density", rho_light}, {"color", {0.2, 0.4, 1.0}}},
                      {{"name", "heavy"}, {"density", rho_heavy}, {"color", {0.9, 0.3, 0.1}}}});
}

// Sum alpha = 1 and 0 <= alpha <= 1: the worst violation over the fluid particles.
double worst_alpha_of(const ParticleState& s) {
  double worst = 0;
  const int k = s.n_phases;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!is_fluid(s, i)) continue;
    double sum = 0;
    for (int c = 0; c < k; ++c) {
      const double a = s.fraction[i * k + c];
      worst = std::max({worst, -a, a - 1.0});
      sum += a;
    }
    worst = std::max(worst, std::abs(sum - 1.0));
  }
  return worst;
}

// Drift of each phase's volume, fluid mass and particle count against frame 0.
struct ConservationTracker {
  std::vector<double> v0;
  double m0 = 0;
  std::size_t n0 = 0;
  double max_volume_drift = 0, max_mass_drift = 0, worst_alpha = 0;
  bool count_changed = false;
  void frame(const ParticleState& s, const FrameInfo& f) {
    if (f.frame == 0) {
      v0 = f.red.phase_volume;
      m0 = f.red.fluid_mass;
      n0 = f.red.n_fluid;
    }
    for (std::size_t k = 0; k < v0.size(); ++k)
      max_volume_drift =
          std::max(max_volume_drift, std::abs(f.red.phase_volume[k] - v0[k]) / v0[k]);
    max_mass_drift = std::max(max_mass_drift, std::abs(f.red.fluid_mass - m0) / m0);
    count_changed = count_changed || f.red.n_fluid != n0;
    worst_alpha = std::max(worst_alpha, worst_alpha_of(s));
  }
};

}  // namespace

// `phase_conservation`: a light and a heavy column side by side in a tank collapse into
// each other with drift and diffusion on, 500 fixed steps; phase volumes and the mass must
// not drift beyond rounding.
CaseResult run_phase_conservation(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "phase_conservation";
  const double dx = opt.quick ? 0.01 : 0.005, w = 0.1, hgt = 0.1, d = 0.05;
  const json scene = {
      {"name", r.name},
      {"spacing", dx},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {w + 0.05, 0.2, d + 0.05}}}},
      {"time", {{"end", 0.5}, {"frame_dt", 0.01}, {"dt", 0.001}}},
      {"phases", two_phases(1000, 1500)},
      {"mixture", {{"drift", 1.0}, {"diffusion", 1e-4}, {"relaxation_time", 0.02}}},
      {"fluids",
       {{{"name", "left"}, {"phase", "light"}, {"shape", box({0, 0, 0}, {w / 2, hgt, d})}},
        {{"name", "right"},
         {"fractions", {{"light", 0.3}, {"heavy", 0.7}}},
         {"shape", box({w / 2, 0, 0}, {w, hgt / 2, d})}}}},
      {"boundaries", {tank({0, 0, 0}, {w, 0.15, d})}},
  };
  ConservationTracker c;
  const RunTotals tot = run_case_scene(
      scene, r.name, opt, [&](const ParticleState& s, const FrameInfo& f) { c.frame(s, f); });
  const double rounding = roundoff_limit(opt.precision, 1e-12, double(tot.steps));
  r.bound("max_phase_volume_drift", c.max_volume_drift, rounding);
  r.bound("max_fluid_mass_drift", c.max_mass_drift, rounding);
  r.bound("worst_alpha", c.worst_alpha, rounding);
  r.metrics["particle_count_changed"] = c.count_changed ? 1.0 : 0.0;
  r.limits["particle_count_changed"] = 0.5;
  r.metrics["steps"] = static_cast<double>(tot.steps);
  r.metrics["spacing"] = dx;
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

// `phase_bounds`: a 1000:1 mixture (water and air densities) half and half, collapsing as a
// dam break with full drift, at the CFL limit: the fractions must stay in [0, 1] and sum to 1.
CaseResult run_phase_bounds(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "phase_bounds";
  const double dx = opt.quick ? 0.01 : 0.005, w = 0.2, d = 0.05;
  const json scene = {
      {"name", r.name},
      {"spacing", dx},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {w + 0.05, 0.25, d + 0.05}}}},
      {"time", {{"end", opt.quick ? 0.3 : 0.6}, {"frame_dt", 0.01}, {"cfl", 1.0}}},
      {"phases", two_phases(1, 1000)},
      {"mixture", {{"drift", 1.0}}},
      {"fluids",
       {{{"name", "column"},
         {"fractions", {{"light", 0.5}, {"heavy", 0.5}}},
         {"shape", box({0, 0, 0}, {w / 4, 0.1, d})}}}},
      {"boundaries", {tank({0, 0, 0}, {w, 0.2, d})}},
  };
  ConservationTracker c;
  const RunTotals tot = run_case_scene(
      scene, r.name, opt, [&](const ParticleState& s, const FrameInfo& f) { c.frame(s, f); });
  const double rounding = roundoff_limit(opt.precision, 1e-12, double(tot.steps));
  r.bound("worst_alpha", c.worst_alpha, rounding);
  r.bound("max_phase_volume_drift", c.max_volume_drift, rounding);
  r.metrics["steps"] = static_cast<double>(tot.steps);
  r.metrics["spacing"] = dx;
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

// `separation`: phases of density 1000 and 3000 mixed half and half in a tank separate: the
// heavy phase's centre of mass falls and ends in the lower half of the fluid.
CaseResult run_separation(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "separation";
  const double dx = opt.quick ? 0.01 : 0.005, w = 0.06, hgt = 0.12, d = 0.06;
  const json scene = {
      {"name", r.name},
      {"spacing", dx},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {w + 0.05, 0.25, d + 0.05}}}},
      {"time", {{"end", opt.quick ? 1.5 : 3.0}, {"frame_dt", 0.05}}},
      {"phases", two_phases(1000, 3000)},
      {"mixture", {{"drift", 1.0}, {"relaxation_time", 0.02}}},
      {"fluids",
       {{{"name", "mixed"},
         {"fractions", {{"light", 0.5}, {"heavy", 0.5}}},
         {"shape", box({0, 0, 0}, {w, hgt, d})}}}},
      {"boundaries", {tank({0, 0, 0}, {w, 0.2, d})}},
  };
  double com0 = NAN, com = NAN, fluid_top = NAN;
  r.details["heavy_com"] = json::array();
  run_case_scene(scene, r.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
    double vy = 0, v = 0, top = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (!is_fluid(s, i)) continue;
      const double a = s.fraction[i * 2 + 1] * s.rest_volume[i];
      vy += a * s.x[i].y;
      v += a;
      top += s.rest_volume[i];
    }
    com = vy / v;
    fluid_top = top / (w * d);  // the level of the fluid at rest
    if (f.frame == 0) com0 = com;
    r.details["heavy_com"].push_back({{"t", f.time}, {"y", com}});
  });
  r.bound_below("heavy_com_drop", com0 - com, 1e-9);
  // The heavy half, settled, has its centre at a quarter of the level; mixed, at a half.
  r.bound("heavy_com_height_fraction", com / fluid_top, 0.5);
  r.metrics["spacing"] = dx;
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

// `diffusion`: drift off, diffusion D on: a step of phase A (x < 0) against B (x > 0) in a
// long channel spreads as alpha_A = erfc(x / (2 sqrt(D t))) / 2.
CaseResult run_diffusion(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "diffusion";
  const double dx = opt.quick ? 0.01 : 0.005, half = 0.2, w = 0.1;
  const double D = 1.25e-3, T = 0.5;
  const json scene = {
      {"name", r.name},
      {"spacing", dx},
      {"gravity", {0, 0, 0}},
      {"domain",
       {{"min", {-half - 0.05, -0.05, -0.05}}, {"max", {half + 0.05, w + 0.05, w + 0.05}}}},
      {"time", {{"end", T}, {"frame_dt", 0.05}}},
      {"phases", two_phases(1000, 1000)},
      {"mixture", {{"drift", 0.0}, {"diffusion", D}}},
      {"fluids",
       {{{"name", "a"}, {"phase", "light"}, {"shape", box({-half, 0, 0}, {0, w, w})}},
        {{"name", "b"}, {"phase", "heavy"}, {"shape", box({0, 0, 0}, {half, w, w})}}}},
      {"boundaries",
       {{{"name", "channel"},
         {"layers", 2},
         {"shape",
          {{"type", "box_container"},
           {"min", {-half, 0, 0}},
           {"max", {half, w, w}},
           {"open_top", false}}}}}},
  };
  const double h = 2 * dx;
  double error = NAN;
  run_case_scene(scene, r.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
    if (f.frame != f.frames_total - 1) return;
    // Bins of one spacing along x, over the particles at least h from the side walls.
    const int bins = static_cast<int>(std::round(2 * half / dx));
    std::vector<double> sum(bins, 0.0), count(bins, 0.0);
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (!is_fluid(s, i)) continue;
      const Vec3d& x = s.x[i];
      if (x.y < h || x.y > w - h || x.z < h || x.z > w - h) continue;
      const int b = std::clamp(static_cast<int>(std::floor((x.x + half) / dx)), 0, bins - 1);
      sum[b] += s.fraction[i * 2];
      count[b] += 1;
    }
    const double ell = 2 * std::sqrt(D * f.time);
    error = 0;
    r.details["profile"] = json::array();
    for (int b = 0; b < bins; ++b) {
      if (count[b] == 0) continue;
      const double xc = -half + (b + 0.5) * dx;
      const double analytic = 0.5 * std::erfc(xc / ell);
      const double got = sum[b] / count[b];
      error = std::max(error, std::abs(got - analytic));
      r.details["profile"].push_back({{"x", xc}, {"alpha", got}, {"analytic", analytic}});
    }
  });
  r.bound("profile_error", error, 0.10);
  r.metrics["diffusion_length"] = 2 * std::sqrt(D * T);
  r.metrics["spacing"] = dx;
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

}  // namespace pec::validation
