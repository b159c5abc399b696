// `washburn` (issue 5): capillary imbibition into a horizontal porous column fed from a
// reservoir. The column (porosity phi, permeability k, held still) lies on the floor of a
// channel under a wall block; the reservoir at its inlet holds water to a level h above the
// column's axis. Green-Ampt, with the model's capillary pressure P_c = rho psi_c / 2
// (pec::capillary_pressure; docs/physics.md, "Capillary imbibition"):
//   phi L dL/dt = (k / eta) (P_c + rho g h) / L,  so  d(L^2)/dt = 2 k (P_c + rho g h) / (eta phi)
// and L ~ t^(1/2). The front L is where the column's saturation S_p falls to half its value
// behind the front; the reservoir level h(t) follows from the absorbed volume.

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/physics/porous.hpp"
#include "validation/cases/cases.hpp"
#include "validation/cases/fit.hpp"
#include "validation/cases/saturation_front.hpp"

namespace pec::validation {

namespace {

struct FrontSample {
  double t, front, head;
};

struct ImbibitionRun {
  double exponent = NAN, rate = NAN, law = NAN, head = NAN;
};

// One run with capillary intensity psi_c; the front series goes into `series`.
ImbibitionRun imbibition(const CaseOptions& opt, double psi_c, nlohmann::json& series) {
  const double dx = case_spacing(opt, 0.005, 0.0025), end = opt.quick ? 2.0 : 4.0;
  const double x0 = 0.06, length = 0.32, c = 0.02, w = c, level = 0.08;
  const double phi = 0.5, k = 1e-9, eta = 1e-3, rho = 1000, g = 9.81;
  nlohmann::json scene = {
      {"name", "washburn"},
      {"spacing", dx},
      {"gravity", {0, -g, 0}},
      {"domain", {{"min", {-0.02, -0.02, -0.02}}, {"max", {length + 0.02, 0.17, w + 0.02}}}},
      // dt <= 0.5 ms: the pore drag's rate lambda = eta phi / (rho k) is 500 /s here, and at
      // lambda dt = 0.5 (1 ms) the front ran 8-14 % ahead of the law, at 0.25 within 2 %
      // (docs/validation.md, "washburn").
      {"time", {{"end", end}, {"frame_dt", end / 40}, {"dt_max", 0.0005}}},
      {"fluids",
       {{{"name", "water"},
         {"density", rho},
         {"viscosity", eta},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {x0, level, w}}}}}}},
      {"solids",
       {{{"name", "column"},
         {"density", 500},
         {"young", 1e5},
         {"shape", {{"type", "box"}, {"min", {x0, 0, 0}}, {"max", {length, c, w}}}},
         {"handles",
          {{{"region", {{"type", "box"}, {"min", {-1, -1, -1}}, {"max", {1, 1, 1}}}},
            {"motion", {{"velocity", {0, 0, 0}}}}}}},
         {"porous", {{"porosity", phi}, {"permeability", k}, {"capillary", psi_c}}}}}},
      {"boundaries",
       {{{"name", "channel"},
         {"layers", 2},
         {"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {length, 0.15, w}}}}},
        {{"name", "lid"},
         {"shape", {{"type", "box"}, {"min", {x0, c, 0}}, {"max", {length, 0.15, w}}}}}}},
  };
  std::vector<FrontSample> samples;
  series = nlohmann::json::array();
  run_case_scene(scene, "washburn", opt, [&](const ParticleState& s, const FrameInfo& f) {
    const SaturationFront sf = saturation_front(s, 0, x0, dx, 5);
    const double front = sf.front, plateau = sf.plateau;
    // The reservoir's level above the column's axis, from what it has lost to the column.
    const double head = level - f.red.absorbed_volume / (x0 * w) - 0.5 * c;
    if (f.time > 0) samples.push_back({f.time, front, head});
    series.push_back({{"t", f.time},
                      {"front", front},
                      {"plateau_saturation", plateau},
                      {"head", head},
                      {"absorbed_volume", f.red.absorbed_volume}});
  });
  // Exponent over the second half of the run, where the start-up has passed; the rate of
  // L^2 over the same window against the law with the mean head there.
  std::vector<double> lt, lf, t, f2;
  ImbibitionRun out;
  double head = 0;
  for (const FrontSample& sm : samples) {
    if (sm.t < 0.5 * end || !(sm.front > 0)) continue;
    lt.push_back(std::log(sm.t));
    lf.push_back(std::log(sm.front));
    t.push_back(sm.t);
    f2.push_back(sm.front * sm.front);
    head += sm.head;
  }
  if (t.size() < 3) return out;  // the front did not advance
  out.head = head / static_cast<double>(t.size());
  out.exponent = fit_slope(lt, lf);
  out.rate = fit_slope(t, f2);
  out.law = 2 * k * (capillary_pressure(rho, psi_c) + rho * g * out.head) / (eta * phi);
  return out;
}

}  // namespace

// Two capillary strengths, so that the rate must follow P_c and not only match it once.
CaseResult run_washburn(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "washburn";
  double worst_n = 0, worst_p = 0, exponent = 0.5;
  r.details["runs"] = nlohmann::json::object();
  for (const double psi : {1.0, 2.5}) {
    nlohmann::json series;
    const ImbibitionRun run = imbibition(opt, psi, series);
    const std::string tag = psi == 1.0 ? "psi1" : "psi2.5";
    const double dn = std::abs(run.exponent - 0.5), dp = std::abs(run.rate - run.law) / run.law;
    if (!(dn <= worst_n)) {
      worst_n = dn;
      exponent = run.exponent;
    }
    if (!(dp <= worst_p)) worst_p = dp;
    r.metrics["exponent_" + tag] = run.exponent;
    r.metrics["prefactor_error_" + tag] = dp;
    r.metrics["front_squared_rate_" + tag] = run.rate;
    r.metrics["law_front_squared_rate_" + tag] = run.law;
    r.metrics["mean_head_" + tag] = run.head;
    r.details["runs"][tag] = {{"psi_c", psi}, {"series", series}};
  }
  r.metrics["exponent"] = exponent;  // the one farthest from 1/2
  r.bound("exponent_deviation", worst_n, 0.05);
  r.bound("prefactor_error", worst_p, 0.15);
  r.metrics["spacing"] = case_spacing(opt, 0.005, 0.0025);
  r.note =
      "phi = 0.5, k = 1e-9 m^2, psi_c = 1 and 2.5 m^2/s^2 (P_c = rho psi_c / 2 = 500, 1250 Pa), "
      "reservoir 8 cm deep";
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.decide();
  return r;
}

}  // namespace pec::validation
