// `phase_absorb_scene` (seed Fig. 15): four phases pour together over three tilted porous
// filter layers, layer L permeable to phase L alone (red, yellow, green), and blue, which
// no layer takes, must reach the floor. The paper's layers differ by their phases'
// permeabilities (Table 2: k = 0, 5, 10); ours are 1e-8 m^2 for the layer's phase, 0 for
// the others.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "core/scene/scene_loader.hpp"
#include "core/scene/shapes.hpp"
#include "validation/cases/cases.hpp"
#include "validation/cases/escaped.hpp"

namespace pec::validation {

namespace {

// Where each phase's volume is at a frame, as fractions of what has poured of it: absorbed
// within a support radius of layer L (held[L][k]) and free below every layer (floor[k]).
struct PhaseBudget {
  std::vector<std::vector<double>> held;
  std::vector<double> floor, absorbed;
};

PhaseBudget phase_budget(const ParticleState& s, const std::vector<Shape>& layers, double reach) {
  const int K = s.n_phases;
  const std::size_t L = layers.size();
  PhaseBudget b{std::vector<std::vector<double>>(L, std::vector<double>(K, 0.0)),
                std::vector<double>(K, 0.0), std::vector<double>(K, 0.0)};
  std::vector<double> poured(K, 0.0);
  double lowest = INFINITY;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(Kind::Solid)) lowest = std::min(lowest, s.x[i].y);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const bool removed = s.kind[i] == static_cast<std::uint8_t>(Kind::Removed);
    if (!removed && s.kind[i] != static_cast<std::uint8_t>(Kind::Fluid)) continue;
    std::size_t near = L;  // the first layer within reach (they lie 6 cm apart)
    for (std::size_t l = 0; l < L && !removed && near == L; ++l)
      if (signed_distance(layers[l], s.x[i]) < reach) near = l;
    for (int k = 0; k < K; ++k) {
      const double v = s.rest_volume[i], alpha = s.fraction[i * K + k];
      poured[k] += alpha * v;
      if (removed) continue;
      const double absorbed = s.porous ? s.saturation[i * K + k] * v : 0.0;
      b.absorbed[k] += absorbed;
      if (near < L) b.held[near][k] += absorbed;
      if (s.x[i].y < lowest) b.floor[k] += alpha * v - absorbed;
    }
  }
  for (int k = 0; k < K; ++k) {
    if (!(poured[k] > 0)) continue;
    for (auto& h : b.held) h[k] /= poured[k];
    b.floor[k] /= poured[k];
    b.absorbed[k] /= poured[k];
  }
  return b;
}

}  // namespace

// At the end each filtered phase must be held by its own layer (>= 0.8 of it), none by
// another (the per-phase permeability mask), hardly any of it free on the floor (< 0.05),
// and blue, absorbed nowhere, mostly on the floor (>= 0.8).
CaseResult run_phase_absorb_scene(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "phase_absorb_scene";
  const double dx = case_spacing(opt, 0.008, 0.005);
  const nlohmann::json j = builtin_case_scene("phase_absorb", dx, 0.0, 0.1);
  const Scene scene = load_scene(j, "validation:" + r.name);
  std::vector<Shape> layers;
  for (const auto& body : scene.solids) layers.push_back(body.shape);
  const int blue = static_cast<int>(layers.size());  // phases: red, yellow, green, blue
  PhaseBudget end;
  double escaped = NAN;
  r.details["series"] = nlohmann::json::array();
  run_case_scene(j, r.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
    const PhaseBudget b = phase_budget(s, layers, scene.support_radius());
    nlohmann::json row = {{"t", f.time}, {"blue_on_floor", b.floor[blue]}};
    for (int l = 0; l < blue; ++l) row[scene.phases[l].name + "_held"] = b.held[l][l];
    r.details["series"].push_back(row);
    if (f.frame != f.frames_total - 1) return;
    end = b;
    escaped = escaped_from(j["boundaries"][0]["shape"], s, dx);
  });
  if (end.held.empty()) {  // the run ended before its last frame: a failure, not a pass
    r.bound_below("last_frame_written", 0.0, 1.0);
    r.note = "the run wrote no last frame";
    r.wall_s = seconds_since(t0);
    r.decide();
    return r;
  }
  double wrong_layer = 0, passed = 0;
  for (int l = 0; l < blue; ++l) {
    r.bound_below(scene.phases[l].name + "_held_by_its_layer", end.held[l][l], 0.8);
    passed = std::max(passed, end.floor[l]);
    for (int k = 0; k <= blue; ++k)
      if (k != l) wrong_layer = std::max(wrong_layer, end.held[l][k]);
  }
  r.bound("held_by_another_layer", wrong_layer, 1e-12);
  r.bound("filtered_phase_on_floor", passed, 0.05);
  r.bound_below("blue_on_floor", end.floor[blue], 0.8);
  r.bound("blue_absorbed", end.absorbed[blue], 1e-12);
  r.bound("escaped_fluid_particles", escaped, 0.5);
  r.metrics["spacing"] = dx;
  r.note = "built-in phase_absorb at spacing " + spacing_text(dx) +
           " m: red, yellow, green and blue pour together for 0.6 s over three layers tilted "
           "25 degrees, each permeable (1e-8 m^2) to one phase";
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

}  // namespace pec::validation
