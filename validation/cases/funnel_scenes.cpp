// The seed paper's funnel experiments as cases: `plug_scene` (Fig. 8) and `bunny_scene`
// (Fig. 9). Both pour fluid from taps onto porous bodies resting in funnel throats; what
// they share: the funnel's cone, which tap fluid went over the rim instead of through the
// throat, and fluid that left the sink.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "validation/cases/cases.hpp"
#include "validation/cases/escaped.hpp"
#include "validation/cases/solid_heights.hpp"

namespace pec::validation {

namespace {

bool is_fluid(const ParticleState& s, std::size_t i) {
  return s.kind[i] == static_cast<std::uint8_t>(Kind::Fluid);
}

// A `funnel` boundary shape with a vertical axis: the throat at `bottom`, the rim `height`
// above it.
struct Funnel {
  Vec3d bottom;
  double height = 0, r_bottom = 0, r_top = 0;

  explicit Funnel(const nlohmann::json& shape)
      : bottom(shape["center"][0].get<double>(), shape["center"][1].get<double>(),
               shape["center"][2].get<double>()),
        height(shape["height"].get<double>()),
        r_bottom(shape["radius_bottom"].get<double>()),
        r_top(shape["radius_top"].get<double>()) {}

  double throat() const { return bottom.y; }
  // Between throat and rim height, more than `margin` outside the cone's wall.
  bool outside(const Vec3d& x, double margin) const {
    const double up = x.y - bottom.y;
    if (up < 0 || up > height) return false;
    const double radius = r_bottom + (r_top - r_bottom) * up / height;
    return std::hypot(x.x - bottom.x, x.z - bottom.z) > radius + margin;
  }
};

// Fluid of one tap (material `tap`) through one funnel: particles seen outside the cone
// (they went over the rim) never count as drained through the throat. Call frame() on
// every frame (frames close enough that a particle falling past the cone is seen there).
struct TapThroughFunnel {
  const Funnel& funnel;
  std::int32_t tap;
  double dx;
  std::set<std::int64_t> overflowed;

  void frame(const ParticleState& s) {
    for (std::size_t i = 0; i < s.size(); ++i)
      if (is_fluid(s, i) && s.material[i] == tap && funnel.outside(s.x[i], dx))
        overflowed.insert(s.id[i]);
  }
  // The tap's volume below the throat that did not go over the rim, over all it poured
  // (fluid that left the domain counts as poured, never as drained through).
  double drained_fraction(const ParticleState& s) const {
    double all = 0, through = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const bool removed = s.kind[i] == static_cast<std::uint8_t>(Kind::Removed);
      if (!(is_fluid(s, i) || removed) || s.material[i] != tap) continue;
      all += s.rest_volume[i];
      if (!removed && s.x[i].y < funnel.throat() && !overflowed.count(s.id[i]))
        through += s.rest_volume[i];
    }
    return all > 0 ? through / all : NAN;
  }
};

}  // namespace

// `plug_scene`: the softening plug (solid 1) must end wholly below its funnel's throat, the
// stiff one (solid 0) must stay in its funnel, and part of the left tap's water must pass
// the stiff plug's throat without going over the funnel's rim (it drains through the plug).
CaseResult run_plug_scene(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "plug_scene";
  const double dx = case_spacing(opt, 0.008, 0.005);
  const nlohmann::json j = builtin_case_scene("plug", dx, 0.0, 0.04);
  const Funnel stiff_funnel(j["boundaries"][0]["shape"]), soft_funnel(j["boundaries"][1]["shape"]);
  TapThroughFunnel left{stiff_funnel, 0, dx, {}};  // the left tap, emitter 0 (no fluid bodies)
  HeightRange stiff, soft;
  double drained = NAN, escaped = NAN;
  run_case_scene(j, r.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
    left.frame(s);
    if (f.frame != f.frames_total - 1) return;
    stiff = solid_heights(s, 0);
    soft = solid_heights(s, 1);
    drained = left.drained_fraction(s);
    escaped = escaped_from(j["boundaries"][2]["shape"], s, dx);
  });
  // Heights in spacings: the softening plug's top below its throat; the stiff plug's centre
  // above its throat (it rests in the cone).
  r.bound_below("soft_plug_top_below_throat", (soft_funnel.throat() - soft.hi) / dx, 0.0);
  r.bound_below("stiff_plug_center_above_throat", (stiff.mean - stiff_funnel.throat()) / dx, 1.0);
  r.bound_below("drained_through_stiff_plug", drained, 0.1);
  r.metrics["left_tap_over_the_rim"] = static_cast<double>(left.overflowed.size());
  r.bound("escaped_fluid_particles", escaped, 0.5);
  r.metrics["soft_plug_center"] = soft.mean;
  r.metrics["stiff_plug_center"] = stiff.mean;
  r.metrics["spacing"] = dx;
  r.note = "built-in plug at spacing " + spacing_text(dx) +
           " m: two sponge plugs (softening 0 and 1) in funnel throats under 1 s of tap water";
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

// `bunny_scene`: while only blue fluid (which its pores do not take) has poured, the bunny
// must stay in the funnel, take none of it and let it drain past; after the red fluid
// (absorbed, softening) it must end below the throat, and a control bunny that the red does
// not soften (softening 0) must stay: the pass is the softening's doing, not the red's
// weight.
CaseResult run_bunny_scene(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "bunny_scene";
  const double dx = case_spacing(opt, 0.008, 0.005);
  const nlohmann::json j = builtin_case_scene("bunny", dx, 0.0, 0.04);
  const Funnel funnel(j["boundaries"][0]["shape"]);
  const double red_start = j["emitters"][1]["start"].get<double>();
  struct Run {
    double dry_center = NAN, blue_drained = NAN, blue_held = 0, escaped = NAN;
    HeightRange end;
  };
  const auto run = [&](const nlohmann::json& scene, const std::string& tag) {
    Run out;
    TapThroughFunnel blue{funnel, 0, dx, {}};  // emitter 0: blue
    run_case_scene(scene, r.name + tag, opt, [&](const ParticleState& s, const FrameInfo& f) {
      blue.frame(s);
      const int K = s.n_phases;
      for (std::size_t i = 0; i < s.size(); ++i)
        if (s.kind[i] == static_cast<std::uint8_t>(Kind::Solid))
          out.blue_held = std::max(out.blue_held, s.saturation[i * K]);
      if (f.time <= red_start + 1e-9) {  // only blue has poured so far
        out.dry_center = solid_heights(s, -1).mean;
        out.blue_drained = blue.drained_fraction(s);
      }
      if (f.frame != f.frames_total - 1) return;
      out.end = solid_heights(s, -1);
      out.escaped = escaped_from(scene["boundaries"][1]["shape"], s, dx);
    });
    return out;
  };
  const Run soft = run(j, "");
  nlohmann::json stiff_json = j;
  stiff_json["solids"][0]["porous"]["softening"] = {{"red", 0.0}};
  const Run stiff = run(stiff_json, "_unsoftened");
  const double throat = funnel.throat();
  r.bound_below("dry_center_above_throat", (soft.dry_center - throat) / dx, 1.0);  // spacings
  r.bound_below("blue_drained_before_red", soft.blue_drained, 0.25);
  // The medium is impermeable to blue (k = 0): a regression check of the per-phase mask.
  r.bound("blue_saturation_max", soft.blue_held, 1e-12);
  r.bound_below("wet_top_below_throat", (throat - soft.end.hi) / dx, 0.0);
  r.bound_below("unsoftened_center_above_throat", (stiff.end.mean - throat) / dx, 1.0);
  r.bound("escaped_fluid_particles", soft.escaped + stiff.escaped, 0.5);
  r.metrics["spacing"] = dx;
  r.note = "built-in bunny at spacing " + spacing_text(dx) +
           " m: blue (k = 0) pours 0.6 s, then red (k = 1e-9 m^2, softening 1) from t = 1 s; "
           "the control's red does not soften it";
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

}  // namespace pec::validation
