// `dam_break`: a water column of width a and height 2a collapses along a floor. The surge
// front Z = x/a against T = t sqrt(2 g / a) is compared with the measurements of
// Martin & Moyce (1952, Phil. Trans. R. Soc. A 244, Part IV, n^2 = 2), for T <= 2.5.

#include <chrono>
#include <cmath>
#include <vector>

#include "validation/cases/cases.hpp"

namespace pec::validation {

namespace {

// Martin & Moyce (1952), column of height 2a, as (T, Z).
const double kMartinMoyce[][2] = {
    {0.41, 1.11}, {0.84, 1.22}, {1.19, 1.44}, {1.43, 1.67}, {1.63, 1.89}, {1.83, 2.11},
    {1.98, 2.33}, {2.20, 2.56}, {2.32, 2.78}, {2.51, 3.00}, {2.65, 3.22}, {2.83, 3.44},
};

nlohmann::json dam_break_scene(double a, double dx, double depth, double t_end, double frame_dt) {
  return {
      {"name", "dam_break_validation"},
      {"spacing", dx},
      {"domain",
       {{"min", {-0.05, -0.05, -0.05}}, {"max", {5 * a + 0.05, 3 * a + 0.05, depth + 0.05}}}},
      {"time", {{"end", t_end}, {"frame_dt", frame_dt}, {"dt_max", 0.002}}},
      {"fluids",
       {{{"name", "water"},
         {"density", 1000.0},
         {"viscosity", 1e-3},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {a, 2 * a, depth}}}}}}},
      {"boundaries",
       {{{"name", "tank"},
         {"layers", 2},
         {"shape",
          {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {5 * a, 3 * a, depth}}}}}}},
  };
}

}  // namespace

CaseResult run_dam_break(const CaseOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "dam_break";
  const double a = 0.1, g = 9.81;
  const int per_a = opt.quick ? 20 : 40;
  const double dx = a / per_a;
  const double depth = (opt.quick ? 6 : 8) * dx;
  const double t_scale = std::sqrt(2 * g / a);  // T = t * t_scale
  const double T_end = 2.55;
  const int frames = 51;
  const double t_end = T_end / t_scale;

  std::vector<double> T, Z;
  run_case_scene(dam_break_scene(a, dx, depth, t_end, t_end / (frames - 1)), r.name, opt,
                 [&](const ParticleState& s, const FrameInfo& f) {
                   // The front: the leading fluid particle's centre plus half a spacing, so
                   // the column at rest gives Z = 1.
                   double front = 0;
                   for (std::size_t i = 0; i < s.size(); ++i)
                     if (s.kind[i] == static_cast<std::uint8_t>(Kind::Fluid))
                       front = std::max(front, s.x[i].x + 0.5 * dx);
                   T.push_back(f.time * t_scale);
                   Z.push_back(front / a);
                 });

  double worst = 0;
  nlohmann::json series = nlohmann::json::array();
  for (const auto& m : kMartinMoyce) {
    if (T.size() < 2) break;
    if (m[0] > 2.5) break;
    std::size_t k = 1;
    while (k + 1 < T.size() && T[k] < m[0]) ++k;
    const double u = (m[0] - T[k - 1]) / (T[k] - T[k - 1]);
    const double z = Z[k - 1] + u * (Z[k] - Z[k - 1]);
    const double err = std::abs(z - m[1]) / m[1];
    worst = std::max(worst, err);
    series.push_back(
        {{"T", m[0]}, {"Z_measured", m[1]}, {"Z_simulated", z}, {"relative_error", err}});
  }
  r.details = {{"front", series}};
  r.bound("front_error", T.size() > 2 ? worst : NAN, 0.10);
  r.metrics["spacing"] = dx;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.decide();
  return r;
}

}  // namespace pec::validation
