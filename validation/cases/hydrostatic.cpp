// `hydrostatic`: a tank of water at rest for 2 s simulated. At rest the DFSPH pressure must
// carry the weight of the column: p(y) = rho g (H - y), the density stays at rest density and
// the fluid stays still.

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "validation/cases/cases.hpp"

namespace pec::validation {

namespace {
nlohmann::json hydrostatic_scene(double dx) {
  const double w = 0.1, depth = 0.2;
  return {
      {"name", "hydrostatic"},
      {"spacing", dx},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {w + 0.05, depth + 0.15, w + 0.05}}}},
      {"time", {{"end", 2.0}, {"frame_dt", 0.1}, {"dt_max", 0.004}}},
      {"fluids",
       {{{"name", "water"},
         {"density", 1000.0},
         {"viscosity", 1e-3},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {w, depth, w}}}}}}},
      {"boundaries",
       {{{"name", "tank"},
         {"layers", 2},
         {"shape",
          {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {w, depth + 0.1, w}}}}}}},
  };
}
}  // namespace

CaseResult run_hydrostatic(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "hydrostatic";
  const double dx = case_spacing(opt, 0.01, 0.005);
  const double w = 0.1, rho = 1000.0, g = 9.81;
  const double h = 2 * dx;

  double density_error = NAN, pressure_error = NAN, max_speed = NAN, height = NAN, p_bottom = NAN;
  run_case_scene(
      hydrostatic_scene(dx), r.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
        if (f.frame != f.frames_total - 1) return;
        density_error = f.red.avg_compression;
        max_speed = f.red.max_speed;
        // Free-surface height from the fluid volume, then a least-squares line p(y) through the
        // particles at least h from every wall and 2h below the surface (where the SPH sums are
        // complete), extrapolated to the floor y = 0.
        double volume = 0;
        for (std::size_t i = 0; i < s.size(); ++i)
          if (s.kind[i] == static_cast<std::uint8_t>(Kind::Fluid)) volume += s.rest_volume[i];
        height = volume / (w * w);
        Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
        Eigen::Vector2d b = Eigen::Vector2d::Zero();
        for (std::size_t i = 0; i < s.size(); ++i) {
          if (s.kind[i] != static_cast<std::uint8_t>(Kind::Fluid)) continue;
          const Vec3d& x = s.x[i];
          if (x.x < h || x.x > w - h || x.z < h || x.z > w - h || x.y < h || x.y > height - 2 * h)
            continue;
          const Eigen::Vector2d row(1.0, x.y);
          A += row * row.transpose();
          b += row * s.pressure[i];
        }
        const Eigen::Vector2d c = A.ldlt().solve(b);
        // The profile by layer (mean and spread of p inside, against rho g (H - y)).
        const int layers = static_cast<int>(std::ceil(height / dx));
        std::vector<double> sum(layers, 0.0), sum2(layers, 0.0), count(layers, 0.0);
        for (std::size_t i = 0; i < s.size(); ++i) {
          if (s.kind[i] != static_cast<std::uint8_t>(Kind::Fluid)) continue;
          const Vec3d& x = s.x[i];
          if (x.x < h || x.x > w - h || x.z < h || x.z > w - h) continue;
          const int k = std::clamp(static_cast<int>(x.y / dx), 0, layers - 1);
          sum[k] += s.pressure[i];
          sum2[k] += s.pressure[i] * s.pressure[i];
          count[k] += 1;
        }
        r.details["pressure_profile"] = nlohmann::json::array();
        for (int k = 0; k < layers; ++k) {
          if (count[k] == 0) continue;
          const double mean = sum[k] / count[k];
          const double y = (k + 0.5) * dx;
          r.details["pressure_profile"].push_back(
              {{"y", y},
               {"mean", mean},
               {"std", std::sqrt(std::max(0.0, sum2[k] / count[k] - mean * mean))},
               {"analytic", rho * g * (height - y)}});
        }
        p_bottom = c[0];
        pressure_error = std::abs(p_bottom - rho * g * height) / (rho * g * height);
      });
  r.bound("avg_density_error", density_error, 1e-3);
  r.bound("bottom_pressure_error", pressure_error, 0.05);
  r.bound("max_speed", max_speed, 0.02);
  r.metrics["fluid_height"] = height;
  r.metrics["bottom_pressure"] = p_bottom;
  r.metrics["spacing"] = dx;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.decide();
  return r;
}

}  // namespace pec::validation
