#include "validation/plot.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/io/atomic_file.hpp"
#include "core/io/shell.hpp"

namespace pec::validation {

bool have_gnuplot() {
  static const bool found = have_program("gnuplot");
  return found;
}

namespace {

// gnuplot string literal: single-quoted, a quote doubled.
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::string script(const Figure& fig, const std::filesystem::path& png) {
  std::ostringstream g;
  g.precision(10);
  for (std::size_t c = 0; c < fig.curves.size(); ++c) {
    g << "$d" << c << " << EOD\n";
    for (const auto& [x, y] : fig.curves[c].xy)
      if (std::isfinite(x) && std::isfinite(y) && (!fig.logx || x > 0) && (!fig.logy || y > 0))
        g << x << " " << y << "\n";
    g << "EOD\n";
  }
  g << "set terminal pngcairo size 900,600 noenhanced\n"
    << "set output " << quoted(png.string()) << "\n"
    << "set title " << quoted(fig.title) << "\n"
    << "set xlabel " << quoted(fig.xlabel) << "\n"
    << "set ylabel " << quoted(fig.ylabel) << "\n"
    << "set grid\nset key below\n";
  if (fig.logx) g << "set logscale x\n";
  if (fig.logy) g << "set logscale y\nset format y \"%g\"\n";
  g << "plot ";
  for (std::size_t c = 0; c < fig.curves.size(); ++c)
    g << (c ? ", \\\n     " : "") << "$d" << c << " using 1:2 with " << fig.curves[c].style
      << " title " << quoted(fig.curves[c].title);
  g << "\n";
  return g.str();
}

// (x, y) of the array `series` of objects with numeric keys x and y.
std::vector<std::pair<double, double>> pairs(const nlohmann::json& series, const char* x,
                                             const char* y) {
  std::vector<std::pair<double, double>> out;
  if (!series.is_array()) return out;
  for (const auto& e : series)
    if (e.contains(x) && e.contains(y) && e[x].is_number() && e[y].is_number())
      out.push_back({e[x].get<double>(), e[y].get<double>()});
  return out;
}

}  // namespace

std::string draw(const Figure& fig, const std::filesystem::path& png) {
  std::filesystem::path gp = png;
  gp += ".gp";
  write_file_atomic(gp, script(fig, png));
  if (!have_gnuplot()) return "gnuplot not found (scripts/setup installs gnuplot-nox)";
  const std::string cmd = "gnuplot " + shell_quoted(gp.string()) + " 2>&1";
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "could not start gnuplot";
  std::string out;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  if (rc != 0 || !std::filesystem::exists(png)) return "gnuplot failed: " + out;
  return "";
}

std::vector<std::pair<std::string, Figure>> case_figures(const CaseResult& r) {
  std::vector<std::pair<std::string, Figure>> figs;
  const nlohmann::json& d = r.details;
  if (d.is_null()) return figs;
  if (r.name == "jurin" && d.contains("series")) {
    Figure f{"jurin: rise above the reservoir surface", "t [s]", "rise z [m]"};
    f.curves.push_back({"front (half plateau S_p)", "lines", pairs(d["series"], "t", "rise")});
    f.curves.push_back(
        {"volume-equivalent sharp front", "lines", pairs(d["series"], "t", "volume_rise")});
    f.curves.push_back(
        {"Green-Ampt, P_c = rho psi_c / 2", "lines", pairs(d["series"], "t", "green_ampt_rise")});
    if (d["series"].size() > 0 && d["series"][0].contains("continuum_rise"))
      f.curves.push_back({"the model's continuum (Richards, half point)", "lines",
                          pairs(d["series"], "t", "continuum_rise")});
    figs.push_back({"rise", f});
  }
  if (d.contains("final_profile")) {
    Figure p{r.name + ": saturation profile at the end", "height y [m]", "mean S_p"};
    p.curves.push_back(
        {"S_p per slab", "linespoints", pairs(d["final_profile"], "y", "saturation")});
    if (r.name == "jurin")
      p.curves.push_back({"model at rest, S_b - g (y - h) / psi_c", "lines",
                          pairs(d["final_profile"], "y", "model")});
    figs.push_back({"profile", p});
  }
  if (r.name == "imbibition_scene" && d.contains("series")) {
    Figure f{"imbibition: infiltration front above the water's surface", "t [s]", "rise [m]"};
    f.curves.push_back(
        {"front (half the base's S_p)", "linespoints", pairs(d["series"], "t", "front_rise")});
    figs.push_back({"front", f});
  }
  if (r.name == "washburn" && d.contains("runs"))
    for (const auto& [tag, run] : d["runs"].items()) {
      // L^2 against t: the Green-Ampt law is a line of slope 2 k (P_c + rho g h) / (eta phi),
      // drawn through the measured front at the start of the fitted second half.
      Figure f{"washburn " + tag + ": front squared", "t [s]", "L^2 [m^2]"};
      Curve measured{"front (half plateau S_p)", "linespoints", {}};
      for (const auto& [t, front] : pairs(run["series"], "t", "front"))
        measured.xy.push_back({t, front * front});
      f.curves.push_back(measured);
      const auto law = r.metrics.find("law_front_squared_rate_" + tag);
      if (law != r.metrics.end() && !measured.xy.empty()) {
        const double t_end = measured.xy.back().first;
        auto ref = measured.xy.begin();
        while (ref != measured.xy.end() && ref->first < 0.5 * t_end) ++ref;
        if (ref != measured.xy.end())
          f.curves.push_back({"Green-Ampt rate",
                              "lines",
                              {{ref->first, ref->second},
                               {t_end, ref->second + law->second * (t_end - ref->first)}}});
      }
      figs.push_back({"front_" + tag, f});
    }
  if (r.name == "hydrostatic" && d.contains("pressure_profile")) {
    Figure f{"hydrostatic: pressure by layer", "y [m]", "p [Pa]"};
    f.curves.push_back({"SPH mean per layer", "points", pairs(d["pressure_profile"], "y", "mean")});
    f.curves.push_back({"rho g (H - y)", "lines", pairs(d["pressure_profile"], "y", "analytic")});
    figs.push_back({"pressure", f});
  }
  if (r.name == "dam_break" && d.contains("front")) {
    Figure f{"dam_break: surge front", "T = t sqrt(2 g / a)", "Z = x / a"};
    f.curves.push_back({"pecsph", "linespoints", pairs(d["front"], "T", "Z_simulated")});
    f.curves.push_back({"Martin & Moyce 1952", "points", pairs(d["front"], "T", "Z_measured")});
    figs.push_back({"front", f});
  }
  if (r.name == "diffusion" && d.contains("profile")) {
    Figure f{"diffusion: volume fraction profile", "x [m]", "alpha"};
    f.curves.push_back({"SPH", "points", pairs(d["profile"], "x", "alpha")});
    f.curves.push_back({"erfc solution", "lines", pairs(d["profile"], "x", "analytic")});
    figs.push_back({"profile", f});
  }
  if (r.name == "wave_speed" && d.contains("series")) {
    Figure f{"wave_speed: tip extension of the hanging bar", "t [s]", "tip extension [m]"};
    Curve c{"tip", "lines", {}};
    const auto& t = d["series"]["t"];
    const auto& tip = d["series"]["tip_extension"];
    for (std::size_t i = 0; i < std::min(t.size(), tip.size()); ++i)
      c.xy.push_back({t[i].get<double>(), tip[i].get<double>()});
    f.curves.push_back(c);
    figs.push_back({"tip", f});
  }
  if (r.name == "compression_scene" && d.contains("series")) {
    Figure f{"compression: mean gamma - 1 of the fluid", "t [s]", "gamma - 1"};
    f.curves.push_back({"inside (absorbed)", "lines", pairs(d["series"], "t", "inside")});
    f.curves.push_back({"outside (free)", "lines", pairs(d["series"], "t", "outside")});
    figs.push_back({"compression", f});
  }
  if (r.name == "porous_block_scene" && d.contains("series")) {
    Figure f{"porous_block: volumetric swelling strain", "t [s]", "strain"};
    f.curves.push_back({"V / V0 - 1", "lines", pairs(d["series"], "t", "volumetric_strain")});
    figs.push_back({"strain", f});
  }
  if (r.name == "wring_scene" && d.contains("series")) {
    Figure f{"wring: absorbed volume", "t [s]", "absorbed volume [m^3]"};
    f.curves.push_back({"twisted", "linespoints", pairs(d["series"], "t", "absorbed_volume")});
    if (d.contains("series_still"))
      f.curves.push_back(
          {"held still", "linespoints", pairs(d["series_still"], "t", "absorbed_volume")});
    figs.push_back({"absorbed", f});
  }
  if (r.name == "compare_models") {
    const struct {
      const char *comparison, *key, *title, *ylabel;
      bool logy;
    } panels[] = {
        {"compression", "inside", "compression: mean gamma - 1 of the fluid holding absorbed fluid",
         "gamma - 1", false},
        {"compression", "outside", "compression: mean gamma - 1 of the free fluid", "gamma - 1",
         false},
        {"compression", "wall_s", "compression: wall time", "wall time [s]", false},
        {"injection", "ke", "injection: kinetic energy", "kinetic energy [J]", true},
        {"injection", "momentum", "injection: momentum", "|momentum| [kg m/s]", true},
        {"swelling", "volumetric_strain", "porous_block: volumetric strain", "V / V0 - 1", false},
        {"sponge", "volumetric_strain", "swell (sponge in water): volumetric strain", "V / V0 - 1",
         false},
        {"sponge", "base_to_top_width", "swell: base width over top width", "ratio", false},
        {"imbibition", "front_rise", "imbibition: front above the water's surface", "rise [m]",
         false},
    };
    for (const auto& pnl : panels) {
      if (!d.contains(pnl.comparison)) continue;
      Figure f{pnl.title, "t [s]", pnl.ylabel};
      f.logy = pnl.logy;
      for (const auto& [model, run] : d[pnl.comparison].items())
        f.curves.push_back({model, "lines", pairs(run["series"], "t", pnl.key)});
      figs.push_back({std::string(pnl.comparison) + "_" + pnl.key, f});
    }
  }
  if (d.contains("energy_history")) {
    Figure f{r.name + ": kinetic energy", "t [s]", "kinetic energy [J]"};
    f.logy = true;
    f.curves.push_back({"kinetic energy", "lines", pairs(d["energy_history"], "t", "ke")});
    figs.push_back({"energy", f});
  }
  return figs;
}

std::vector<std::string> draw_case_figures(const std::vector<CaseResult>& results,
                                           const std::filesystem::path& dir) {
  std::vector<std::string> failed;
  for (const CaseResult& r : results)
    for (const auto& [tag, fig] : case_figures(r)) {
      const std::string why = draw(fig, dir / (r.name + "_" + tag + ".png"));
      if (!why.empty()) failed.push_back(r.name + "_" + tag + ".png: " + why);
    }
  return failed;
}

}  // namespace pec::validation
