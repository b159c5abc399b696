// Validation of the peridynamic solid: the moduli it reproduces (elastic_bar, wave_speed),
// what it conserves (solid_momentum) and when it breaks (fracture). No fluid in these scenes.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <vector>

#include "validation/cases/cases.hpp"
#include "validation/cases/pieces.hpp"

namespace pec::validation {

namespace {

bool is_solid(const ParticleState& s, std::size_t i) {
  return s.kind[i] == static_cast<std::uint8_t>(Kind::Solid);
}

// A bar of square section w x w and length L along y, hanging from a handle that holds its
// top two layers still, in gravity; E = 1e5 Pa, nu = 0.25, rho = 1000 kg/m^3.
constexpr double kBarL = 0.2, kBarW = 0.04, kBarE = 1e5, kBarNu = 0.25, kBarRho = 1000;

nlohmann::json hanging_bar_scene(double dx, double t_end, double frame_dt,
                                 const nlohmann::json& porous = nullptr) {
  nlohmann::json j = {
      {"name", "hanging_bar"},
      {"spacing", dx},
      {"domain", {{"min", {-0.1, -0.1, -0.1}}, {"max", {0.14, 0.3, 0.14}}}},
      {"time", {{"end", t_end}, {"frame_dt", frame_dt}, {"dt_max", frame_dt}}},
      {"solids",
       {{{"name", "bar"},
         {"density", kBarRho},
         {"young", kBarE},
         {"poisson", kBarNu},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {kBarW, kBarL, kBarW}}}},
         {"handles",
          {{{"region",
             {{"type", "box"}, {"min", {-1, kBarL - 2 * dx, -1}}, {"max", {1, kBarL + 1, 1}}}},
            {"motion", {{"velocity", {0, 0, 0}}}}}}}}}},
  };
  if (!porous.is_null()) j["solids"][0]["porous"] = porous;
  return j;
}

struct BarRun {
  double free_length = 0;
  std::vector<double> t, tip;  // downward displacement of the bottom layer [m]
  // Gauge: the layers nearest 0.2 and 0.6 of the free length above the tip, away from the
  // clamp (which holds the section's lateral contraction) and from the free end.
  double gauge_lo = 0, gauge_hi = 0;
  std::vector<double> gauge;    // stretch of the gauge section, u(lo) - u(hi) [m]
  std::vector<double> lateral;  // mean lateral strain of the gauge layers [-]
  double wall_s = 0;
};

// Release from rest: the tip oscillates about the static extension (the time mean of an
// undamped step response is its static value) with the fixed-free period 4 L / c.
// `porous` makes the bar a porous solid (its stiffness `stiffness` times the dry one, for the
// run's length).
BarRun run_hanging_bar(double dx, const CaseOptions& opt, const std::string& name,
                       const nlohmann::json& porous = nullptr, double stiffness = 1.0) {
  const auto t0 = std::chrono::steady_clock::now();
  BarRun r;
  r.free_length = kBarL - 2 * dx;
  const double c = std::sqrt(stiffness * kBarE / kBarRho);
  const double period = 4 * r.free_length / c;
  const double frame_dt = period / 80;
  const double t_end = 6 * period;
  // Layer centres sit at (k + 1/2) dx.
  auto layer_at = [&](double y) { return (std::floor(y / dx) + 0.5) * dx; };
  r.gauge_lo = layer_at(0.2 * r.free_length);
  r.gauge_hi = layer_at(0.6 * r.free_length);
  run_case_scene(hanging_bar_scene(dx, t_end, frame_dt, porous), name, opt,
                 [&](const ParticleState& s, const FrameInfo& f) {
                   double sum[3] = {0, 0, 0};
                   int n[3] = {0, 0, 0};
                   const double at[3] = {0.5 * dx, r.gauge_lo, r.gauge_hi};
                   for (std::size_t i = 0; i < s.size(); ++i) {
                     if (!is_solid(s, i)) continue;
                     for (int k = 0; k < 3; ++k)
                       if (std::abs(s.x_rest[i].y - at[k]) < 0.25 * dx) {
                         sum[k] += s.x_rest[i].y - s.x[i].y;
                         ++n[k];
                       }
                   }
                   r.t.push_back(f.time);
                   r.tip.push_back(n[0] ? sum[0] / n[0] : NAN);
                   r.gauge.push_back(n[1] && n[2] ? sum[1] / n[1] - sum[2] / n[2] : NAN);
                   // Lateral strain: each gauge particle's section-plane offset from the bar's
                   // axis, projected on its rest offset, relative to it (the section centre
                   // does not move sideways: the load and the clamp are symmetric).
                   const double c = 0.5 * kBarW;
                   double lat = 0;
                   int nl = 0;
                   for (std::size_t i = 0; i < s.size(); ++i) {
                     if (!is_solid(s, i)) continue;
                     const Vec3d& x0 = s.x_rest[i];
                     if (x0.y < r.gauge_lo - 0.25 * dx || x0.y > r.gauge_hi + 0.25 * dx) continue;
                     const double ox = x0.x - c, oz = x0.z - c, r2 = ox * ox + oz * oz;
                     if (r2 < 0.25 * dx * dx) continue;
                     lat += ((s.x[i].x - c) * ox + (s.x[i].z - c) * oz) / r2 - 1.0;
                     ++nl;
                   }
                   r.lateral.push_back(nl ? lat / nl : NAN);
                 });
  r.wall_s = seconds_since(t0);
  return r;
}

// The period of the fundamental mode from the upward crossings of the tip's mean (linear
// interpolation between frames), and the time mean of `signal` over those whole periods.
void analyse(const BarRun& r, const std::vector<double>& signal, double& mean, double& period) {
  const std::size_t n = r.tip.size();
  const double tip_mean = std::accumulate(r.tip.begin(), r.tip.end(), 0.0) / static_cast<double>(n);
  std::vector<double> up;
  for (std::size_t k = 1; k < n; ++k)
    if (r.tip[k - 1] < tip_mean && r.tip[k] >= tip_mean)
      up.push_back(r.t[k - 1] +
                   (tip_mean - r.tip[k - 1]) / (r.tip[k] - r.tip[k - 1]) * (r.t[k] - r.t[k - 1]));
  period = up.size() >= 2 ? (up.back() - up.front()) / static_cast<double>(up.size() - 1) : NAN;
  mean = NAN;
  if (up.size() < 2) return;
  double s = 0, w = 0;
  for (std::size_t k = 1; k < n; ++k)
    if (r.t[k] > up.front() && r.t[k] <= up.back()) {
      const double dt = r.t[k] - r.t[k - 1];
      s += 0.5 * (signal[k] + signal[k - 1]) * dt;
      w += dt;
    }
  mean = s / w;
}

nlohmann::json series(const BarRun& r) {
  return {{"t", r.t},
          {"tip_extension", r.tip},
          {"gauge_extension", r.gauge},
          {"free_length", r.free_length}};
}

}  // namespace

CaseResult run_elastic_bar(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult res;
  res.name = "elastic_bar";
  const std::vector<double> spacings =
      opt.quick ? std::vector<double>{0.01, 0.005} : std::vector<double>{0.01, 0.005, 0.0025};
  std::vector<double> errors, nus;
  for (const double dx : spacings) {
    const BarRun r = run_hanging_bar(dx, opt, "elastic_bar_" + std::to_string(errors.size()));
    double mean = NAN, period = NAN, tip = NAN, lateral = NAN;
    analyse(r, r.gauge, mean, period);
    analyse(r, r.tip, tip, period);
    analyse(r, r.lateral, lateral, period);
    // Poisson's ratio from the measured strains of the same layers (the axial strain is
    // linear in height, so the gauge's mean axial strain is its stretch over its length).
    const double axial = mean / (r.gauge_hi - r.gauge_lo);
    const double nu = -lateral / axial;
    nus.push_back(nu);
    // Under its own weight the stress at height s above the tip is rho g s: the gauge
    // section stretches by rho g (s_hi^2 - s_lo^2) / (2 E).
    const double exact =
        kBarRho * 9.81 * (r.gauge_hi * r.gauge_hi - r.gauge_lo * r.gauge_lo) / (2 * kBarE);
    const double tip_exact = kBarRho * 9.81 * r.free_length * r.free_length / (2 * kBarE);
    errors.push_back(std::abs(mean - exact) / exact);
    res.details["runs"].push_back({{"spacing", dx},
                                   {"gauge_extension", mean},
                                   {"analytic", exact},
                                   {"error", errors.back()},
                                   {"tip_extension", tip},
                                   {"poisson", nu},
                                   {"tip_analytic", tip_exact},
                                   {"series", series(r)}});
  }
  res.bound("extension_error", errors.back(), 0.10);
  res.metrics["extension_error_coarse"] = errors.front();
  res.metrics["poisson"] = nus.back();
  res.bound("poisson_error", std::abs(nus.back() - kBarNu) / kBarNu, 0.10);
  // A finer lattice must not be worse (ratio < 1 means convergence).
  res.bound("refinement_ratio", errors.back() / errors.front(), 1.0);
  res.note =
      "E = 1e5 Pa, nu = 0.25, L = 0.2 m, section 0.04 m, gauge 0.2-0.6 of the free "
      "length above the tip; the finest spacing is bounded";
  res.wall_s = seconds_since(t0);
  res.decide();
  return res;
}

CaseResult run_wave_speed(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult res;
  res.name = "wave_speed";
  const double dx = case_spacing(opt, 0.005, 0.0025);
  const BarRun r = run_hanging_bar(dx, opt, "wave_speed");
  double mean = NAN, period = NAN;
  analyse(r, r.tip, mean, period);
  const double c = 4 * r.free_length / period;
  const double exact = std::sqrt(kBarE / kBarRho);
  res.bound("wave_speed_error", std::abs(c - exact) / exact, 0.10);
  res.metrics["wave_speed"] = c;
  res.metrics["analytic_wave_speed"] = exact;
  res.metrics["period"] = period;
  res.metrics["spacing"] = dx;
  res.details["series"] = series(r);
  res.wall_s = seconds_since(t0);
  res.decide();
  return res;
}

// `softening`: the hanging bar dry and saturated with softening eps^s = 0.75 (Eq. 13: a and b
// scale by 1 - 0.75 = 0.25): its fundamental period must grow as 1 / sqrt(0.25), i.e. the
// stiffness measured from the period, (T_dry / T_wet)^2, must be 0.25.
CaseResult run_softening(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult res;
  res.name = "softening";
  const double dx = opt.quick ? 0.005 : 0.0025, eps = 0.75;
  const nlohmann::json wet = {{"porosity", 0.5}, {"softening", eps}, {"initial_saturation", 1.0}};
  const BarRun dry = run_hanging_bar(dx, opt, "softening_dry");
  const BarRun soaked = run_hanging_bar(dx, opt, "softening_wet", wet, 1 - eps);
  double mean = NAN, t_dry = NAN, t_wet = NAN;
  analyse(dry, dry.tip, mean, t_dry);
  analyse(soaked, soaked.tip, mean, t_wet);
  const double ratio = (t_dry / t_wet) * (t_dry / t_wet), expected = 1 - eps;
  res.bound("stiffness_ratio_error", std::abs(ratio - expected) / expected, 0.10);
  res.metrics["stiffness_ratio"] = ratio;
  res.metrics["expected_stiffness_ratio"] = expected;
  res.metrics["period_dry"] = t_dry;
  res.metrics["period_wet"] = t_wet;
  res.metrics["spacing"] = dx;
  res.wall_s = seconds_since(t0);
  res.decide();
  return res;
}

// `swelling`: a free porous block (zero gravity), saturated from the start with swelling
// eps^e = 0.1, must settle at the volumetric strain theta^PEC = 0.1 (Eq. 14). The strain is
// measured from the block's extent on each axis, (prod_a L_a / L0_a) - 1; the linear
// dilation of Eq. (14) makes the stress-free stretch theta/3 per axis, so the exact strain
// is (1 + 0.1/3)^3 - 1 = 0.103, within 3.4 % of theta^PEC.
CaseResult run_swelling(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult res;
  res.name = "swelling";
  const double dx = opt.quick ? 0.01 : 0.005, theta = 0.1, w = 0.08;
  const double c = std::sqrt(1e5 / 1000.0);
  const nlohmann::json scene = {
      {"name", "swelling_block"},
      {"spacing", dx},
      {"gravity", {0, 0, 0}},
      {"domain", {{"min", {-0.1, -0.1, -0.1}}, {"max", {0.2, 0.2, 0.2}}}},
      {"time", {{"end", 40 * w / c}, {"frame_dt", w / c}}},
      {"solids",
       {{{"name", "sponge"},
         {"density", 1000},
         {"young", 1e5},
         {"poisson", 0.25},
         {"damping", 0.5},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {w, w, w}}}},
         {"porous", {{"porosity", 0.8}, {"swelling", theta}, {"initial_saturation", 1.0}}}}}},
  };
  Vec3d ext0;
  double strain = NAN, last_change = NAN, previous = 0;
  run_case_scene(scene, res.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
    Vec3d lo(1e30, 1e30, 1e30), hi(-1e30, -1e30, -1e30);
    for (std::size_t i = 0; i < s.size(); ++i)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], s.x[i][a]);
        hi[a] = std::max(hi[a], s.x[i][a]);
      }
    const Vec3d ext = hi - lo;
    if (f.frame == 0) ext0 = ext;
    strain = ext.x / ext0.x * (ext.y / ext0.y) * (ext.z / ext0.z) - 1.0;
    last_change = std::abs(strain - previous);
    previous = strain;
  });
  res.bound("strain_error", std::abs(strain - theta) / theta, 0.15);
  res.bound("settling", last_change / theta, 0.01);  // at rest by the end
  res.metrics["volumetric_strain"] = strain;
  res.metrics["theta_pec"] = theta;
  res.metrics["spacing"] = dx;
  res.wall_s = seconds_since(t0);
  res.decide();
  return res;
}

CaseResult run_solid_momentum(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult res;
  res.name = "solid_momentum";
  const double dx = 0.01, omega = 2.0;
  const Vec3d c(0.05, 0.05, 0.05);
  nlohmann::json scene = {
      {"name", "spinning_block"},
      {"spacing", dx},
      {"gravity", {0, 0, 0}},
      {"domain", {{"min", {-0.5, -0.5, -0.5}}, {"max", {0.6, 0.6, 0.6}}}},
      {"time", {{"end", 1.0}, {"frame_dt", 1e-3}, {"dt", 1e-3}}},
      {"solids",
       {{{"name", "block"},
         {"density", 1000},
         {"young", 1e5},
         {"poisson", 0.3},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.1, 0.06, 0.08}}}}}}},
  };
  // Spin about an axis off every symmetry axis, plus a drift, so nothing cancels by symmetry.
  const Vec3d axis = Vec3d(1, 2, 3) / std::sqrt(14.0);
  const Vec3d drift(0.05, -0.02, 0.01);
  Vec3d p0, L0;
  double p_scale = 0, max_p_drift = 0, max_L_drift = 0;
  int frames = 0;
  Vec3d prev_p;
  auto momenta = [&](const ParticleState& s, Vec3d& p, Vec3d& L, Vec3d& com) {
    double m = 0;
    p = L = com = Vec3d();
    for (std::size_t i = 0; i < s.size(); ++i) {
      p += s.mass[i] * s.v[i];
      com += s.mass[i] * s.x[i];
      m += s.mass[i];
    }
    com = com / m;
    for (std::size_t i = 0; i < s.size(); ++i) L += s.mass[i] * cross(s.x[i] - com, s.v[i]);
  };
  CaseOptions o = opt;
  run_case_scene(
      scene, res.name, o,
      [&](const ParticleState& s, const FrameInfo& f) {
        Vec3d p, L, com;
        momenta(s, p, L, com);
        if (f.frame == 0) {
          p0 = prev_p = p;
          L0 = L;
          double ke = 0;
          for (std::size_t i = 0; i < s.size(); ++i) ke += s.mass[i] * norm(s.v[i]);
          p_scale = ke;  // sum m |v|: the momentum scale round-off acts on
        } else {
          max_p_drift = std::max(max_p_drift, norm(p - prev_p) / p_scale);
          max_L_drift = std::max(max_L_drift, norm(L - L0) / norm(L0));
          prev_p = p;
        }
        ++frames;
      },
      [&](ParticleState& s) {
        for (std::size_t i = 0; i < s.size(); ++i) s.v[i] = drift + omega * cross(axis, s.x[i] - c);
      });
  res.bound("linear_momentum_drift_per_step", max_p_drift,
            roundoff_limit(opt.precision, 1e-10, 1));  // a per-step drift: no walk
  res.bound("angular_momentum_drift", max_L_drift, 0.01);
  res.metrics["steps"] = frames - 1;
  res.note = "1000 steps of 1 ms, spin 2 rad/s about (1,2,3)/sqrt(14), E = 1e5 Pa";
  res.wall_s = seconds_since(t0);
  res.decide();
  return res;
}

namespace {

// Connected pieces of the solid over its intact bonds (union-find on ids).

// A bar of length L along x, its end layers held by two handles that move apart at speed u
// each for time T: the mean strain reaches 2 u T / L.
nlohmann::json pulled_bar_scene(double dx, double strain, double critical) {
  const double L = 0.2, w = 0.04, pull_time = 0.2;
  const double u = strain * (L - 4 * dx) / (2 * pull_time);
  auto handle = [&](double x0, double x1, double vx) {
    return nlohmann::json{
        {"region", {{"type", "box"}, {"min", {x0, -1, -1}}, {"max", {x1, 1, 1}}}},
        {"motion", {{"velocity", {vx, 0, 0}}, {"start", 0.0}, {"end", pull_time}}}};
  };
  return {
      {"name", "pulled_bar"},
      {"spacing", dx},
      {"gravity", {0, 0, 0}},
      {"domain", {{"min", {-0.3, -0.2, -0.2}}, {"max", {0.5, 0.25, 0.25}}}},
      {"time", {{"end", pull_time + 0.1}, {"frame_dt", 0.05}, {"dt_max", 2e-3}}},
      {"solids",
       {{{"name", "bar"},
         {"density", 1000},
         {"young", 1e5},
         {"poisson", 0.25},
         {"critical_stretch", critical},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {L, w, w}}}},
         {"handles", {handle(-1, 2 * dx, -u), handle(L - 2 * dx, 1, u)}}}}},
  };
}

}  // namespace

CaseResult run_fracture(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult res;
  res.name = "fracture";
  const double dx = opt.quick ? 0.01 : 0.005, critical = 0.05;
  int pieces_below = 0, pieces_above = 0;
  double broken_below = 0;
  run_case_scene(pulled_bar_scene(dx, 0.5 * critical, critical), "fracture_below", opt,
                 [&](const ParticleState& s, const FrameInfo& f) {
                   if (f.frame != f.frames_total - 1) return;
                   pieces_below = count_pieces(s);
                   broken_below = static_cast<double>(
                       std::count(s.bonds.broken.begin(), s.bonds.broken.end(), 1));
                 });
  run_case_scene(pulled_bar_scene(dx, 2.0 * critical, critical), "fracture_above", opt,
                 [&](const ParticleState& s, const FrameInfo& f) {
                   if (f.frame == f.frames_total - 1) pieces_above = count_pieces(s);
                 });
  res.bound("broken_bonds_below", broken_below, 0.5);
  res.bound("pieces_below", pieces_below, 1.5);
  res.bound_below("pieces", pieces_above, 2);
  res.note = "critical stretch 0.05; pulled to a mean strain of 0.025 (below) and 0.1 (above)";
  res.wall_s = seconds_since(t0);
  res.decide();
  return res;
}

CaseResult run_cantilever(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult res;
  res.name = "cantilever";
  // A beam of length L, height H and width H along x, its first two layers held, bending
  // under its own weight: the time mean of the tip deflection over whole periods of the
  // first mode against Euler-Bernoulli's 3 rho g L^4 / (2 E H^2) (uniform load, small
  // deflection: 5 % of L at full size, 1 % at the CI size). Both sizes put 8 particles across H: at
  // 4 the horizon (2.5 spacings) spans 0.6 H and the non-local bending stiffness is 20 % short
  // (docs/physics.md, "Solid"); the CI size is a shorter beam (L / H = 6, shear deformation 3 %).
  const double dx = 0.005, L = opt.quick ? 0.24 : 0.4, H = 0.04, E = 1e7, rho = 1000;
  const double free = L - 2 * dx;
  const double omega1 = 3.516 * std::sqrt(E * H * H / (12 * rho)) / (free * free);
  const double period = 2 * kPi / omega1;
  nlohmann::json scene = {
      {"name", "cantilever"},
      {"spacing", dx},
      {"domain", {{"min", {-0.1, -0.2, -0.1}}, {"max", {0.5, 0.1, 0.1}}}},
      {"time", {{"end", 4 * period}, {"frame_dt", period / 60}, {"dt_max", period / 60}}},
      {"solids",
       {{{"name", "beam"},
         {"density", rho},
         {"young", E},
         {"poisson", 0.25},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {L, H, H}}}},
         {"handles",
          {{{"region", {{"type", "box"}, {"min", {-1, -1, -1}}, {"max", {2 * dx, 1, 1}}}},
            {"motion", {{"velocity", {0, 0, 0}}}}}}}}}},
  };
  BarRun r;
  r.free_length = free;
  run_case_scene(scene, res.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (is_solid(s, i) && s.x_rest[i].x > L - dx) {
        sum += s.x_rest[i].y - s.x[i].y;
        ++n;
      }
    r.t.push_back(f.time);
    r.tip.push_back(n ? sum / n : NAN);
  });
  double mean = NAN, measured_period = NAN;
  analyse(r, r.tip, mean, measured_period);
  const double exact = 3 * rho * 9.81 * std::pow(free, 4) / (2 * E * H * H);
  res.bound("deflection_error", std::abs(mean - exact) / exact, 0.15);
  res.metrics["deflection"] = mean;
  res.metrics["analytic_deflection"] = exact;
  res.metrics["period"] = measured_period;
  res.metrics["analytic_period"] = period;
  res.metrics["spacing"] = dx;
  res.details["series"] = series(r);
  res.note = std::string("L = ") + (opt.quick ? "0.24" : "0.4") +
             " m, H = 0.04 m (8 across), E = 1e7 Pa, nu = 0.25, clamped over two layers";
  res.wall_s = seconds_since(t0);
  res.decide();
  return res;
}

CaseResult run_floating(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult res;
  res.name = "floating";
  // A block of density 500 in water (1000), released with 30 % of its height submerged; at
  // rest it must float half in (Archimedes). Time mean over the last second.
  const double dx = opt.quick ? 0.02 : 0.01;
  const double W = 0.6, Z = 0.36, depth = 0.3, side = 0.16;
  const double t_end = opt.quick ? 3.0 : 4.0, mean_from = t_end - 1.0;
  const double x0 = 0.5 * (W - side), z0 = 0.5 * (Z - side), bottom = depth - 0.3 * side;
  nlohmann::json scene = {
      {"name", "floating"},
      {"spacing", dx},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {W + 0.05, 0.7, Z + 0.05}}}},
      {"time", {{"end", t_end}, {"frame_dt", 0.02}, {"dt_max", 0.004}}},
      {"fluids",
       {{{"name", "water"},
         {"density", 1000.0},
         {"viscosity", 1e-3},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {W, depth, Z}}}}}}},
      {"boundaries",
       {{{"name", "tank"},
         {"layers", 2},
         {"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {W, 0.6, Z}}}}}}},
      {"solids",
       {{{"name", "block"},
         {"density", 500.0},
         {"young", 1e6},
         {"poisson", 0.3},
         {"shape",
          {{"type", "box"},
           {"min", {x0, bottom, z0}},
           {"max", {x0 + side, bottom + side, z0 + side}}}}}}},
  };
  double sum = 0;
  int n = 0;
  nlohmann::json hist = nlohmann::json::array();
  run_case_scene(scene, res.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
    // Water level: the mean top of the fluid columns within 0.1 m of the tank's x ends, far
    // from the block; block: its lowest and highest particle.
    double lo = 1e30, hi = -1e30, level_sum = 0;
    int level_n = 0;
    std::vector<double> top(64, -1e30);
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Vec3d& x = s.x[i];
      if (is_solid(s, i)) {
        lo = std::min(lo, x.y);
        hi = std::max(hi, x.y);
      } else if (s.kind[i] == static_cast<std::uint8_t>(Kind::Fluid) &&
                 (x.x < 0.1 || x.x > W - 0.1)) {
        const int col = std::clamp(static_cast<int>(x.z / Z * 63.0), 0, 63);
        top[col] = std::max(top[col], x.y);
      }
    }
    for (const double t : top)
      if (t > -1e29) {
        level_sum += t;
        ++level_n;
      }
    const double level = level_sum / level_n + 0.5 * dx;
    const double height = hi - lo + dx;
    const double fraction = (level - (lo - 0.5 * dx)) / height;
    hist.push_back({{"t", f.time}, {"submerged_fraction", fraction}});
    if (f.time >= mean_from - 1e-9) {
      sum += fraction;
      ++n;
    }
  });
  const double fraction = n ? sum / n : NAN;
  res.bound("submerged_fraction_error", std::abs(fraction - 0.5) / 0.5, 0.10);
  res.metrics["submerged_fraction"] = fraction;
  res.details["history"] = hist;
  res.note =
      "block 0.16 m, rho 500, E = 1e6 Pa, released 30 % submerged; two-way pressure coupling";
  res.wall_s = seconds_since(t0);
  res.decide();
  return res;
}

}  // namespace pec::validation
