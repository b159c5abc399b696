// `capillary_rise` (seed Fig. 17, Sec. 4.3): the built-in capillary_rise scene, a rigid block
// standing in water with three square tubes through it whose cavities are sampled by
// microscale pore particles. Each tube's water must rise above the outside level, by what
// the model's law says (below); how much higher the thinnest tube's stands (Eq. 19: fewer
// pore neighbours, higher capillary porosity) is reported.
//
// The model's column at rest (docs/physics.md, "Microscale pores"): the capillary source
// holds the absorbed water where the suction grows with height as hydrostatics asks,
// P_c(S_p(z)) = P_c(S_b) + rho g z above the outside level (S_b: the plateau below it, ~1),
// so at half the plateau at
//   z_half = 2 zeta sqrt(phi / k) (J(S_b / 2) - J(S_b)) / (rho g),
// with phi the tube's Eq. (19) porosity. The rise is where the tube's slab-mean S_p falls
// through half its plateau, above the outside level; the level follows from the water the
// tubes took. Bounded: every tube's water stands above the outside level (Fig. 17), and
// each rise is within 15 % of its z_half (`washburn`'s tolerance on the law the model
// implies). Reported: the thinnest tube's rise against the widest's.

#include <algorithm>
#include <cmath>
#include <map>

#include "core/physics/porous.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"
#include "validation/cases/cases.hpp"

namespace pec::validation {

namespace {

struct Tube {
  double x0, x1, z0, z1;                                              // its cavity's footprint
  double rise = NAN, porosity = NAN, plateau = NAN, predicted = NAN;  // porosity: Eq. (19)'s
  nlohmann::json profile = nlohmann::json::array();
};

// Slab means (one spacing thick, along y) of S_p and y over the pore particles in the
// tube; the rise is where S_p first falls through half its plateau (the largest slab mean
// below the level, the inlet slab left out) above the level (linear between slab centres).
void measure(const ParticleState& s, double dx, double level, Tube& t) {
  std::map<long, std::array<double, 3>> slabs;  // sum S_p, sum y, count
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.kind[i] != static_cast<std::uint8_t>(Kind::Solid) || !(s.porosity[i] > 0)) continue;
    const Vec3d& x = s.x[i];
    if (x.x < t.x0 || x.x > t.x1 || x.z < t.z0 || x.z > t.z1) continue;
    auto& e = slabs[static_cast<long>(std::floor(x.y / dx))];
    for (int k = 0; k < s.n_phases; ++k) e[0] += s.saturation[i * s.n_phases + k];
    e[1] += s.x[i].y;
    e[2] += 1;
  }
  t.profile = nlohmann::json::array();
  std::vector<std::pair<double, double>> prof;
  for (const auto& [b, e] : slabs) {
    const double y = e[1] / e[2], sat = e[0] / e[2];
    prof.push_back({y, sat});
    t.profile.push_back({{"y", y}, {"saturation", sat}});
  }
  t.plateau = 0;
  for (std::size_t a = 1; a < prof.size() && prof[a].first < level; ++a)
    t.plateau = std::max(t.plateau, prof[a].second);
  const double half = 0.5 * t.plateau;
  t.rise = 0;
  for (std::size_t a = 1; a < prof.size() && t.plateau > 0; ++a) {
    const auto [y1, s1] = prof[a];
    const auto [y0, s0] = prof[a - 1];
    if (y1 <= level || s1 >= half) {
      t.rise = std::max(0.0, y1 - level);
      continue;
    }
    const double y_half = s0 > half ? y0 + (s0 - half) / (s0 - s1) * (y1 - y0) : y0;
    t.rise = std::max(0.0, y_half - level);
    break;
  }
}

// Eq. (19)'s porosity of the tube's middle pore particle (shepard: pore_shepard_sums).
double tube_porosity(const ParticleState& s, const std::vector<double>& shepard, const Tube& t,
                     double micro_phi) {
  std::vector<std::size_t> in;
  Vec3d mid;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!std::isnan(shepard[i]) && s.x[i].x > t.x0 && s.x[i].x < t.x1 && s.x[i].z > t.z0 &&
        s.x[i].z < t.z1) {
      in.push_back(i);
      mid += s.x[i];
    }
  if (in.empty()) return NAN;
  mid = (1.0 / static_cast<double>(in.size())) * mid;
  std::size_t c = in[0];
  for (const std::size_t i : in)
    if (norm(s.x[i] - mid) < norm(s.x[c] - mid)) c = i;
  return microscale_porosity(micro_phi, shepard[c]);
}

}  // namespace

CaseResult run_capillary_rise(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "capillary_rise";
  const double dx = case_spacing(opt, 0.005, 0.0025), end = opt.quick ? 2.0 : 3.0;
  const nlohmann::json j = builtin_case_scene("capillary_rise", dx, end, end / 40);
  const nlohmann::json& pores = j["solids"][0];
  const double rho = j["fluids"][0]["density"].get<double>(), g = 9.81;
  const double k = pores["porous"]["permeability"].get<double>();
  const double zeta = pores["porous"]["microscale"]["surface_tension"].get<double>();
  std::vector<Tube> tubes;
  for (const auto& part : pores["shape"]["parts"])
    tubes.push_back({part["min"][0].get<double>(), part["max"][0].get<double>(),
                     part["min"][2].get<double>(), part["max"][2].get<double>()});
  // The pool's free surface: the tank's footprint less the block's.
  const nlohmann::json& tank = j["boundaries"][0]["shape"];
  double bx0 = 1e30, bx1 = -1e30, bz0 = 1e30, bz1 = -1e30;
  for (const auto& part : j["boundaries"][1]["shape"]["parts"]) {
    bx0 = std::min(bx0, part["min"][0].get<double>());
    bx1 = std::max(bx1, part["max"][0].get<double>());
    bz0 = std::min(bz0, part["min"][2].get<double>());
    bz1 = std::max(bz1, part["max"][2].get<double>());
  }
  const double pool_area = (tank["max"][0].get<double>() - tank["min"][0].get<double>()) *
                               (tank["max"][2].get<double>() - tank["min"][2].get<double>()) -
                           (bx1 - bx0) * (bz1 - bz0);
  const double level0 = j["fluids"][0]["shape"]["max"][1].get<double>();
  const double leverett = 2 * zeta / std::sqrt(k);
  const Scene scene = load_scene(j, "validation:" + r.name);
  const double micro_phi = pores["porous"]["microscale"]["coefficient"].get<double>() *
                           pores["porous"]["porosity"].get<double>();
  double level = level0;
  nlohmann::json series = nlohmann::json::array();
  run_case_scene(j, r.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
    if (f.frame == 0) {
      const std::vector<double> shepard = pore_shepard_sums(s, scene, 0);
      for (Tube& t : tubes) t.porosity = tube_porosity(s, shepard, t, micro_phi);
    }
    level = level0 - f.red.absorbed_volume / pool_area;
    nlohmann::json row = {
        {"t", f.time}, {"level", level}, {"absorbed_volume", f.red.absorbed_volume}};
    for (std::size_t a = 0; a < tubes.size(); ++a) {
      measure(s, dx, level, tubes[a]);
      row["rise_" + std::to_string(a)] = tubes[a].rise;
    }
    series.push_back(row);
  });
  double lowest = INFINITY, worst = 0;
  r.details["tubes"] = nlohmann::json::array();
  for (std::size_t a = 0; a < tubes.size(); ++a) {
    Tube& t = tubes[a];
    // The continuum column at rest (P_c(S_p(z)) = rho g z): half full at z_half, dry above
    // z_top (docs/physics.md, "Microscale pores").
    const double held = leverett_pressure(leverett, t.porosity, t.plateau);
    t.predicted = (leverett_pressure(leverett, t.porosity, 0.5 * t.plateau) - held) / (rho * g);
    const double top = (leverett_pressure(leverett, t.porosity, 0.0) - held) / (rho * g);
    lowest = std::min(lowest, t.rise);
    const double e = std::abs(t.rise / t.predicted - 1);
    worst = std::isfinite(e) ? std::max(worst, e) : INFINITY;
    const std::string n = std::to_string(a);
    r.metrics["rise_" + n] = t.rise;
    r.metrics["rise_" + n + "_to_predicted"] = t.rise / t.predicted;
    r.metrics["capillary_porosity_" + n] = t.porosity;
    r.details["tubes"].push_back({{"width", t.x1 - t.x0},
                                  {"rise", t.rise},
                                  {"plateau_saturation", t.plateau},
                                  {"predicted_half_rise", t.predicted},
                                  {"predicted_top", top},
                                  {"capillary_porosity", t.porosity},
                                  {"final_profile", t.profile}});
  }
  r.bound_below("lowest_rise", lowest, dx);
  r.bound("rise_error", worst, 0.15);
  r.metrics["thin_to_wide_rise"] = tubes.front().rise / tubes.back().rise;
  r.metrics["final_level"] = level;
  r.metrics["spacing"] = dx;
  r.details["series"] = series;
  r.note =
      "tubes 10, 15, 25 mm wide (rise_0..2), k = 1e-8 m^2, zeta = 0.0728 N/m, c = 0.4; "
      "rise: where the tube's S_p falls through half its plateau S_b, above the outside "
      "level; predicted: 2 zeta sqrt(phi_p / k) (J(S_b / 2) - J(S_b)) / (rho g), phi_p of Eq. (19)";
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

}  // namespace pec::validation
