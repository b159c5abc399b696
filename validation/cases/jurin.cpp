// `jurin` (issue 7): capillary rise against gravity. A held vertical porous column (porosity
// phi, permeability k) stands on the floor of a wide thin tank whose water reaches a height h
// up its side. Green-Ampt for the rise z = L - h of the front above the reservoir's surface,
// with the model's capillary pressure P_c = rho psi_c / 2 (pec::capillary_pressure;
// docs/physics.md, "Capillary imbibition"):
//   phi dz/dt = (k / eta) (P_c - rho g z) / z,   z_eq = P_c / (rho g) = psi_c / (2 g)
// (Jurin's height). Integrated: a t = -zeta - ln(1 - zeta), zeta = z / z_eq,
// a = k rho g / (eta phi z_eq). The front is where the column's saturation S_p falls to half
// its value in the submerged part; h(t) follows from the free water left in the tank.
// Green-Ampt's front is sharp, the model's is not: the model's own continuum (RichardsColumn,
// the same P_c) is run beside it, so that the report tells what the model implies from what
// the particles resolve (`continuum_history_error`, `history_error_vs_continuum`).

#include <algorithm>
#include <cmath>

#include "validation/cases/cases.hpp"
#include "validation/cases/fit.hpp"
#include "validation/cases/green_ampt.hpp"
#include "validation/cases/richards.hpp"
#include "validation/cases/saturation_front.hpp"

namespace pec::validation {

CaseResult run_jurin(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "jurin";
  const double dx = case_spacing(opt, 0.005, 0.0025);
  const double phi = 0.5, k = 1e-8, eta = 1e-3, rho = 1000, g = 9.81, psi_c = 0.981;
  const double z_eq = jurin_height(rho, psi_c, g), a = green_ampt_rate(phi, k, eta, rho, g, z_eq);
  // The column: c x c, 0.2 m tall in a tank 0.3 m wide, c deep; water 3 cm deep.
  const double c = 0.02, width = 0.3, height = 0.2, level = 0.03, end = opt.quick ? 2.5 : 3.0;
  const double cx0 = 0.5 * (width - c), cx1 = 0.5 * (width + c);
  const nlohmann::json water_box_left = {
      {"type", "box"}, {"min", {0, 0, 0}}, {"max", {cx0, level, c}}};
  const nlohmann::json water_box_right = {
      {"type", "box"}, {"min", {cx1, 0, 0}}, {"max", {width, level, c}}};
  const nlohmann::json scene = {
      {"name", "jurin"},
      {"spacing", dx},
      {"gravity", {0, -g, 0}},
      {"domain",
       {{"min", {-0.02, -0.02, -0.02}}, {"max", {width + 0.02, height + 0.04, c + 0.02}}}},
      {"time", {{"end", end}, {"frame_dt", end / 50}, {"dt_max", 0.002}}},
      {"fluids",
       {{{"name", "water"},
         {"density", rho},
         {"viscosity", eta},
         {"shape", {{"type", "union"}, {"parts", {water_box_left, water_box_right}}}}}}},
      {"solids",
       {{{"name", "column"},
         {"density", 500},
         {"young", 1e5},
         {"shape", {{"type", "box"}, {"min", {cx0, 0, 0}}, {"max", {cx1, height, c}}}},
         {"handles",
          {{{"region", {{"type", "box"}, {"min", {-1, -1, -1}}, {"max", {1, 1, 1}}}},
            {"motion", {{"velocity", {0, 0, 0}}}}}}},
         {"porous", {{"porosity", phi}, {"permeability", k}, {"capillary", psi_c}}}}}},
      {"boundaries",
       {{{"name", "tank"},
         {"layers", 2},
         {"shape",
          {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {width, height + 0.02, c}}}}}}},
  };
  const double reservoir_area = (width - c) * c;
  double water_volume = -1;
  nlohmann::json series = nlohmann::json::array();
  double worst_history = 0, rise = NAN, head = NAN, volume_rise = NAN, slope = NAN;
  // The continuum column: mobility rho k / (eta phi), inlet full, 3 z_eq tall, z_eq / 50 cells.
  RichardsColumn continuum(rho * k / (eta * phi), psi_c, g, 1.0, 3 * z_eq, 150);
  double worst_continuum = 0, worst_vs_continuum = 0;
  run_case_scene(scene, r.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
    if (water_volume < 0) {
      water_volume = 0;
      for (std::size_t i = 0; i < s.size(); ++i)
        if (s.kind[i] == static_cast<std::uint8_t>(Kind::Fluid)) water_volume += s.rest_volume[i];
    }
    head = (water_volume - f.red.absorbed_volume) / reservoir_area;
    const std::size_t submerged = static_cast<std::size_t>(std::max(1.0, head / dx - 1));
    const SaturationFront sf = saturation_front(s, 1, 0.0, dx, submerged);
    rise = sf.front - head;
    // The rise a sharp front holding the absorbed water would have (the pores below the
    // surface full).
    volume_rise = f.red.absorbed_volume / (phi * c * c) - head;
    const double law = green_ampt_rise(f.time, a, z_eq);
    if (f.frame == f.frames_total - 1) {
      r.details["final_profile"] = nlohmann::json::array();
      // The model's column at rest (pec::capillary_pressure): S_p = S_b - g (y - h) / psi_c
      // above the surface, fitted where S_p lies between 15 % and 85 % of the plateau S_b.
      std::vector<double> ys, ss;
      for (const auto& [y, sat] : sf.profile) {
        r.details["final_profile"].push_back(
            {{"y", y},
             {"saturation", sat},
             {"model", std::max(0.0, sf.plateau - g * std::max(0.0, y - head) / psi_c)}});
        if (y > head + dx && sat > 0.15 * sf.plateau && sat < 0.85 * sf.plateau) {
          ys.push_back(y);
          ss.push_back(sat);
        }
      }
      if (ys.size() >= 3) slope = fit_slope(ys, ss);
    }
    // The history is compared once the front has left the submerged part (t >= 5 % of the
    // run): before that the front is inside the tank's water, not rising against gravity.
    continuum.advance(f.time);
    const double model = continuum.half_point();
    if (f.time >= 0.05 * end) {
      worst_history = std::max(worst_history, std::abs(rise - law) / z_eq);
      worst_continuum = std::max(worst_continuum, std::abs(model - law) / z_eq);
      worst_vs_continuum = std::max(worst_vs_continuum, std::abs(rise - model) / z_eq);
    }
    series.push_back({{"t", f.time},
                      {"rise", rise},
                      {"volume_rise", volume_rise},
                      {"green_ampt_rise", law},
                      {"continuum_rise", model},
                      {"head", head},
                      {"plateau_saturation", sf.plateau},
                      {"absorbed_volume", f.red.absorbed_volume}});
  });
  r.bound("height_error", std::abs(rise - z_eq) / z_eq, 0.05);
  r.bound("history_error", worst_history, 0.10);
  // The retention law the model implies: dS_p/dz = -g / psi_c in the wetted column.
  r.bound("retention_slope_error", std::abs(-slope * psi_c / g - 1), 0.10);
  // Reported, not bounded: Green-Ampt against the model's continuum, and the particles
  // against that continuum (the discretisation's share of history_error).
  r.metrics["continuum_history_error"] = worst_continuum;
  r.metrics["history_error_vs_continuum"] = worst_vs_continuum;
  r.metrics["retention_slope"] = slope;
  r.metrics["rise"] = rise;
  r.metrics["jurin_height"] = z_eq;
  r.metrics["volume_rise"] = volume_rise;
  r.metrics["final_head"] = head;
  r.metrics["green_ampt_rise_at_end"] = green_ampt_rise(end, a, z_eq);
  r.metrics["spacing"] = dx;
  r.details["series"] = series;
  r.note =
      "phi = 0.5, k = 1e-8 m^2, psi_c = 0.981 m^2/s^2 (P_c = rho psi_c / 2 = 490.5 Pa, Jurin "
      "height 0.05 m), history_error: the largest |z - z_GreenAmpt| / z_eq from 5 % of the run on; "
      "retention_slope_error: dS_p/dz at the end against -g / psi_c";
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

}  // namespace pec::validation
