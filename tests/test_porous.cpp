// The porous solid (issue 5): its pointwise laws against hand-computed values, the porous
// scene keys, and the passes pore_pressure and pec_material on hand-built states.

#include <gtest/gtest.h>

#include <cmath>

#include "backend_cpu/cpu_backend.hpp"
#include "core/kernels.hpp"
#include "core/physics/peridynamics.hpp"
#include "core/physics/porous.hpp"
#include "core/pipeline.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"
#include "validation/cases/cases.hpp"

namespace {

using nlohmann::json;
using pec::Vec3d;

TEST(PorousLaws, HandComputedValues) {
  // Eq. (12): p0 sum S - (theta - theta_pec) M
  EXPECT_DOUBLE_EQ(pec::pore_pressure(1000.0, 0.6, -0.01, 0.02, 5e4), 600.0 + 0.03 * 5e4);
  // Eq. (16): phi0 exp(r' (p - p0)), capped at 1, floored at 1e-6 phi0
  EXPECT_DOUBLE_EQ(pec::porosity(0.5, 0.0, 123.0, 1000.0), 0.5);
  EXPECT_NEAR(pec::porosity(0.5, 1e-3, 1500.0, 1000.0), 0.5 * std::exp(0.5), 1e-15);
  EXPECT_DOUBLE_EQ(pec::porosity(0.5, 1e-2, 1500.0, 1000.0), 1.0);
  EXPECT_DOUBLE_EQ(pec::porosity(0.5, 1.0, -1e6, 1000.0), 0.5e-6);
  // Eq. (15): 1 at phi0; phi = 0.6, phi0 = 0.5: 0.216 * 0.25 / (0.125 * 0.16) = 2.7
  EXPECT_DOUBLE_EQ(pec::kozeny_carman(0.5, 0.5), 1.0);
  EXPECT_NEAR(pec::kozeny_carman(0.6, 0.5), 2.7, 1e-12);
  EXPECT_TRUE(std::isfinite(pec::kozeny_carman(1.0, 0.5)));
  // Eq. (13), (14)
  const double eps_s[2] = {0.5, 1.0}, eps_e[2] = {0.1, 0.3}, S[2] = {0.4, 0.2};
  EXPECT_DOUBLE_EQ(pec::softening_factor(eps_s, S, 2, 0.01), 1 - 0.2 - 0.2);
  const double full[2] = {0.0, 1.0};
  EXPECT_DOUBLE_EQ(pec::softening_factor(eps_s, full, 2, 0.01), 0.01);
  EXPECT_DOUBLE_EQ(pec::swelling_dilation(eps_e, S, 2), 0.04 + 0.06);
}

TEST(PorousLaws, SwollenRestStateCarriesNoForce) {
  // A uniform stretch s has theta = 3 s on any bond set (Eq. 14) and zero deviatoric
  // extension: with theta_pec = 3 s the force state vanishes, without it it pulls back.
  const double x = 0.01, s = 0.02, y = x * (1 + s), theta = 3 * s;
  const double dry = pec::pd_force_state(1e5, 4e4, 1e-9, 1.0, theta, 0.025, x, y, 0.0, 0.0);
  EXPECT_GT(dry, 0.0);
  EXPECT_LT(std::abs(pec::pd_force_state(1e5, 4e4, 1e-9, 1.0, theta, 0.025, x, y, 0.0, theta)),
            1e-12 * dry);
}

json porous_scene() {
  return {
      {"name", "porous"},
      {"spacing", 0.01},
      {"gravity", {0, 0, 0}},
      {"domain", {{"min", {-0.1, -0.1, -0.1}}, {"max", {0.2, 0.2, 0.2}}}},
      {"time", {{"end", 0.01}, {"frame_dt", 0.01}}},
      {"phases", {{{"name", "water"}, {"density", 1000}}, {{"name", "oil"}, {"density", 800}}}},
      {"fluids",
       {{{"name", "pool"},
         {"phase", "water"},
         {"shape", {{"type", "box"}, {"min", {0.04, 0, 0}}, {"max", {0.08, 0.04, 0.04}}}}}}},
      {"solids",
       {{{"name", "sponge"},
         {"density", 500},
         {"young", 1e4},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.04, 0.04, 0.04}}}},
         {"porous",
          {{"porosity", 0.6},
           {"permeability", {{"water", 1e-9}}},
           {"softening", 0.5},
           {"swelling", {{"oil", 0.2}}},
           {"initial_saturation", {{"oil", 0.25}}},
           {"pore_compressibility", 2e4}}}}}},
  };
}

void expect_scene_error(const json& j, const std::string& path, const std::string& text) {
  try {
    pec::load_scene(j, "test");
    ADD_FAILURE() << "accepted a scene that should fail at " << path;
  } catch (const pec::SceneError& e) {
    EXPECT_EQ(e.path, path) << e.what();
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(PorousScene, KeysAndPerPhaseValues) {
  const pec::Scene s = pec::load_scene(porous_scene(), "test");
  ASSERT_TRUE(s.has_porous());
  const pec::PorousMaterial& m = s.solids[0].porous;
  EXPECT_DOUBLE_EQ(m.porosity, 0.6);
  EXPECT_EQ(m.permeability, (std::vector<double>{1e-9, 0.0}));  // unnamed phases: 0
  EXPECT_EQ(m.softening, (std::vector<double>{0.5, 0.5}));      // a number: every phase
  EXPECT_EQ(m.swelling, (std::vector<double>{0.0, 0.2}));
  EXPECT_DOUBLE_EQ(m.pore_pressure, 1000.0);  // the paper's defaults
  EXPECT_DOUBLE_EQ(m.capillary, 0.02);
  EXPECT_DOUBLE_EQ(m.pore_drag, 0.02);
  const pec::ParticleState p = pec::build_particles(s);
  ASSERT_TRUE(p.porous);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const bool solid = p.kind[i] == static_cast<std::uint8_t>(pec::Kind::Solid);
    EXPECT_DOUBLE_EQ(p.porosity[i], solid ? 0.6 : 0.0);
    EXPECT_DOUBLE_EQ(p.saturation[2 * i + 1], solid ? 0.25 : 0.0);
    EXPECT_DOUBLE_EQ(p.saturation[2 * i], 0.0);
  }
  pec::cpu::CpuBackend<double> b;
  pec::Pipeline pipe(b, s);
  const auto names = pipe.pass_names();
  const auto at = [&](const char* n) { return std::find(names.begin(), names.end(), n); };
  ASSERT_NE(at("pore_pressure"), names.end());
  EXPECT_LT(at("pore_pressure"), at("pec_material"));
  EXPECT_LT(at("pec_material"), at("solid_forces"));
}

TEST(PorousScene, BadKeysNameThePathAndTheRange) {
  json j = porous_scene();
  j["solids"][0]["porous"]["porosity"] = 0;
  expect_scene_error(j, "solids[0].porous.porosity", "(0, 1], got 0");
  j["solids"][0]["porous"]["porosity"] = 1.2;
  expect_scene_error(j, "solids[0].porous.porosity", "(0, 1], got 1.2");
  j = porous_scene();
  j["solids"][0]["porous"].erase("porosity");
  expect_scene_error(j, "solids[0].porous.porosity", "required");
  j = porous_scene();
  j["solids"][0]["porous"]["permeability"] = {{"water", -1}};
  expect_scene_error(j, "solids[0].porous.permeability.water", "[0, inf)");
  j["solids"][0]["porous"]["permeability"] = {{"tar", 1}};
  expect_scene_error(j, "solids[0].porous.permeability.tar", "no phase named 'tar'");
  j = porous_scene();
  j["solids"][0]["porous"]["softening"] = 1.5;
  expect_scene_error(j, "solids[0].porous.softening", "[0, 1]");
  j = porous_scene();
  j["solids"][0]["porous"]["initial_saturation"] = {{"water", 0.7}, {"oil", 0.6}};
  expect_scene_error(j, "solids[0].porous.initial_saturation", "at most 1");
  j = porous_scene();
  j["solids"][0]["porous"]["permeabilty"] = 1;
  expect_scene_error(j, "solids[0].porous.permeabilty", "allowed here");
  j = porous_scene();
  j["solids"][0]["porous"]["permeability"] = "high";
  expect_scene_error(j, "solids[0].porous.permeability", "got a string");
}

// pore_pressure gathers the absorbed fluid around a porous particle (Eq. 23 as read in
// docs/physics.md) and sets p^D (Eq. 12); pec_material then softens and swells.
TEST(PorousPasses, SaturationGatherAndPorePressureByHand) {
  const pec::Scene scene = pec::load_scene(porous_scene(), "test");
  pec::ParticleState s = pec::build_particles(scene);
  // Absorbed water in every fluid particle: S_f = 0.5.
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Fluid)) s.saturation[2 * i] = 0.5;
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  b.build_neighbors();
  b.pore_pressure();
  b.pec_material();
  pec::ParticleState out;
  b.download(out);
  const pec::CubicSpline<double> k(0.02);
  int checked = 0;
  for (std::size_t p = 0; p < out.size(); ++p) {
    if (out.kind[p] != static_cast<std::uint8_t>(pec::Kind::Solid)) continue;
    double water = 0;
    for (std::size_t f = 0; f < out.size(); ++f)
      if (out.kind[f] == static_cast<std::uint8_t>(pec::Kind::Fluid) &&
          norm2(out.x[f] - out.x[p]) < 0.02 * 0.02)
        water += 0.5 * out.rest_volume[f] * k.W(norm(out.x[f] - out.x[p])) / 0.6;
    EXPECT_NEAR(out.saturation[2 * p], water, 1e-12);
    EXPECT_DOUBLE_EQ(out.saturation[2 * p + 1], 0.25);
    // dilation 0 at rest, theta_pec = 0.2 * 0.25 before pec_material ran: p^D uses the last
    // step's swelling (0 here)
    EXPECT_NEAR(out.pore_pressure[p], 1000.0 * (water + 0.25), 1e-9);
    checked += water > 0;
  }
  EXPECT_GT(checked, 0);  // some porous particles see the pool
}

TEST(PorousCases, MeetTheirLimitsAtCiSize) {
  pec::validation::CaseOptions opt;
  opt.quick = true;
  for (auto run : {pec::validation::run_swelling, pec::validation::run_softening}) {
    const pec::validation::CaseResult r = run(opt);
    EXPECT_TRUE(r.passed) << r.name << ": " << r.note;
    for (const auto& [key, lim] : r.limits)
      EXPECT_LT(r.metrics.at(key), lim) << r.name << " " << key;
  }
}

}  // namespace
