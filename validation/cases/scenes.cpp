// The seed paper's experiments as built-in scenes check their phenomenon (issue 8): each
// case runs the built-in scene (at the CI size when --quick) and measures what the figure
// shows.

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/scene/scene_loader.hpp"
#include "validation/cases/cases.hpp"

namespace pec::validation {

namespace {

// The mean height of the solid particles [m].
double solid_height(const ParticleState& s) {
  double y = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(Kind::Solid)) {
      y += s.x[i].y;
      ++n;
    }
  return n ? y / static_cast<double>(n) : NAN;
}

struct DuckTrack {
  double start = NAN, end = NAN, lowest = INFINITY;
};

DuckTrack track_duck(const CaseOptions& opt, double permeability, double end) {
  nlohmann::json j = nlohmann::json::parse(*builtin_scene_text("duck"));
  if (opt.quick) j["spacing"] = 0.01;
  j["time"]["end"] = end;
  j["time"]["frame_dt"] = end / 20;
  j["solids"][0]["porous"]["permeability"] = permeability;
  DuckTrack t;
  run_case_scene(j, permeability > 0 ? "duck_scene_wet" : "duck_scene_dry", opt,
                 [&](const ParticleState& s, const FrameInfo& f) {
                   const double y = solid_height(s);
                   if (f.frame == 0) t.start = y;
                   t.lowest = std::min(t.lowest, y);
                   if (f.frame == f.frames_total - 1) t.end = y;
                 });
  return t;
}

}  // namespace

// `duck_scene` (seed Fig. 12): the built-in duck. Impermeable, it floats: its centre ends
// within 1.5 cm of where it settles at first (it was set on the water, not at its draught);
// permeable, it drinks and sinks: its centre ends at least 3 cm below the dry duck's.
CaseResult run_duck_scene(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "duck_scene";
  const double end = opt.quick ? 2.0 : 4.0;
  const DuckTrack dry = track_duck(opt, 0.0, end), wet = track_duck(opt, 1e-9, end);
  r.bound("dry_end_drop", dry.start - dry.end, 0.015);
  r.bound_below("wet_sink_below_dry", dry.end - wet.end, 0.03);
  r.metrics["dry_start_height"] = dry.start;
  r.metrics["dry_end_height"] = dry.end;
  r.metrics["wet_end_height"] = wet.end;
  r.metrics["wet_lowest_height"] = wet.lowest;
  r.note = "built-in duck, " + std::string(opt.quick ? "spacing 1 cm, 2 s" : "8 mm, 4 s") +
           "; k = 0 and 1e-9 m^2";
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

}  // namespace pec::validation
