// The microscale pore model (seed Sec. 4.3, issue 5): Leverett's J and Eq. (19)-(20) against
// hand-computed values, the scene keys, the pore_pressure pass on a hand-built pore
// structure (a one-particle tube beside a wide cavity), and the capillary_rise case.

#include <gtest/gtest.h>

#include <cmath>

#include "backend_cpu/cpu_backend.hpp"
#include "core/physics/material_tables.hpp"
#include "core/physics/porous.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"
#include "tests/cpu_passes.hpp"
#include "tests/scene_errors.hpp"
#include "validation/cases/cases.hpp"

namespace {

using nlohmann::json;
using pec::test::expect_scene_error;
using Vec3 = pec::Vec3d;

constexpr double kPi = 3.14159265358979323846;

TEST(MicroscaleLaws, HandComputedValues) {
  // Udell's J: 1.417 d - 2.120 d^2 + 1.263 d^3, d = 1 - S.
  EXPECT_NEAR(pec::leverett_j(0.0), 1.417 - 2.120 + 1.263, 1e-15);
  EXPECT_NEAR(pec::leverett_j(0.5), 0.7085 - 0.53 + 0.157875, 1e-15);
  EXPECT_EQ(pec::leverett_j(1.0), 0.0);
  EXPECT_NEAR(pec::leverett_j(1.1), -0.1417, 1e-15);  // tangent continuation past full
  EXPECT_EQ(pec::leverett_j(-0.2), pec::leverett_j(0.0));
  // J falls monotonically from dry to over-full (the suction that draws fluid in).
  for (double s = 0; s < 1.2; s += 0.01) EXPECT_GT(pec::leverett_j(s), pec::leverett_j(s + 0.01));
  // Eq. (20): 2 zeta sqrt(phi / k) J(S).
  const double zeta = 0.0728, k = 1e-8, phi = 0.64;
  EXPECT_NEAR(pec::leverett_pressure(2 * zeta / std::sqrt(k), phi, 0.5),
              2 * zeta * std::sqrt(phi / k) * 0.336375, 1e-9);
  // Eq. (19): c phi_0 / shepard, at most 1.
  EXPECT_DOUBLE_EQ(pec::microscale_porosity(0.4, 1.0), 0.4);
  EXPECT_DOUBLE_EQ(pec::microscale_porosity(0.4, 0.5), 0.8);
  EXPECT_DOUBLE_EQ(pec::microscale_porosity(0.4, 0.2), 1.0);
  // Eq. (12): the REV's p_0 fill, or p_0 - P_c(fill) (dilation 0.01 above a swelling 0.004).
  pec::PorousMaterial m;
  m.active = true;
  m.porosity = 1;
  m.permeability = {k};
  m.softening = m.swelling = m.initial_saturation = {0};
  m.pore_pressure = 1000;
  m.pore_compressibility = 2e4;
  pec::PorousTable<double> rev = pec::porous_table<double>(m);
  EXPECT_NEAR(pec::pec_pore_pressure(rev, 0.5, 0.3, 0.01, 0.004), 300 - 0.006 * 2e4, 1e-9);
  m.microscale.active = true;
  m.microscale.coefficient = 0.4;
  m.microscale.surface_tension = zeta;
  const pec::PorousTable<double> micro = pec::porous_table<double>(m);
  EXPECT_DOUBLE_EQ(micro.micro_phi, 0.4);
  EXPECT_NEAR(micro.leverett, 2 * zeta / 1e-4, 1e-9);
  EXPECT_NEAR(pec::pec_pore_pressure(micro, 0.5, 0.5, 0.01, 0.004),
              1000 - 2 * zeta * std::sqrt(0.8 / k) * 0.336375 - 0.006 * 2e4, 1e-9);
  // Eq. (23)'s divisor: the REV's porosity, the cavity's kernel share phi_0 shepard.
  EXPECT_DOUBLE_EQ(pec::pore_fraction(rev, 0.7, 0.5), 0.7);
  EXPECT_DOUBLE_EQ(pec::pore_fraction(micro, 0.7, 0.5), 0.35);
}

// Eq. (8) per pair: a microscale pore pulls absorbed fluid along the gradient of its
// suction (p_0 - p^D) / rho, the REV one along psi_c (1 - S_p); the drag is the same law.
TEST(MicroscaleLaws, CapillaryPotentialIsThePoreSuction) {
  pec::PorousMaterial m;
  m.active = true;
  m.porosity = 1;
  m.permeability = {1e-8};
  m.softening = m.swelling = m.initial_saturation = {0};
  m.capillary = 0.5;
  const pec::PorousTable<double> rev = pec::porous_table<double>(m);
  m.microscale.active = true;
  const pec::PorousTable<double> micro = pec::porous_table<double>(m);
  double alpha = 1, rho = 1000, mu = 1e-3;
  Vec3 v;
  pec::PhaseView<double> f = pec::phase_view(1, &alpha, &rho, &mu, rho, mu, &v, &v);
  const double sat_p = 0.3, vol = 1e-6, pore_p = 1000 - 420;  // suction 420 Pa
  const Vec3 gw{0.5, -2.0, 1.0};
  for (const pec::PorousTable<double>* t : {&rev, &micro}) {
    Vec3 cap[pec::kMaxPhases];
    double drag[pec::kMaxPhases] = {0, 0, 0, 0}, weight = 0;
    pec::pore_coupling_gather(*t, f, &sat_p, vol, 1.0, 1.0, pore_p, 0.25, gw, cap, drag, weight);
    const double potential = t->microscale ? 420.0 / 1000 : 0.5 * (1 - 0.3);
    EXPECT_NEAR(cap[0].x, potential * vol * gw.x, 1e-18);
    EXPECT_NEAR(cap[0].y, potential * vol * gw.y, 1e-18);
    EXPECT_NEAR(cap[0].z, potential * vol * gw.z, 1e-18);
    EXPECT_DOUBLE_EQ(weight, 0.25);
    EXPECT_DOUBLE_EQ(drag[0], 0.25 * pec::pore_drag_rate(0.02, mu, 1.0, rho, 1e-8, 1.0));
  }
}

// Pore particles (no fluid yet): a line of them (a tube one spacing wide) and a 5 x 5 x 5
// cavity, apart. Dry (S = 0), so p^D = p_0 - 2 zeta sqrt(phi / k) J(0) with Eq. (19)'s phi.
json micro_scene() {
  const json line = {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.01, 0.1, 0.01}}};
  const json cube = {{"type", "box"}, {"min", {0.05, 0, 0}}, {"max", {0.1, 0.05, 0.05}}};
  return {
      {"name", "micro"},
      {"spacing", 0.01},
      {"gravity", {0, 0, 0}},
      {"domain", {{"min", {-0.1, -0.1, -0.1}}, {"max", {0.2, 0.2, 0.2}}}},
      {"time", {{"end", 0.01}, {"frame_dt", 0.01}}},
      {"fluids",
       {{{"name", "water"},
         {"shape", {{"type", "box"}, {"min", {0.15, 0, 0}}, {"max", {0.17, 0.02, 0.02}}}}}}},
      {"solids",
       {{{"name", "pores"},
         {"shape", {{"type", "union"}, {"parts", {line, cube}}}},
         {"porous",
          {{"porosity", 1},
           {"permeability", 1e-8},
           {"microscale", {{"coefficient", 0.4}, {"surface_tension", 0.0728}}}}}}}},
  };
}

TEST(MicroscaleScene, KeysAndRanges) {
  const pec::Scene s = pec::load_scene(micro_scene(), "test");
  EXPECT_TRUE(s.solids[0].porous.microscale.active);
  EXPECT_DOUBLE_EQ(s.solids[0].porous.microscale.coefficient, 0.4);
  json j = micro_scene();
  j["solids"][0]["porous"]["microscale"]["coefficient"] = 0;
  expect_scene_error(j, "solids[0].porous.microscale.coefficient", "(0, 1], got 0");
  j = micro_scene();
  j["solids"][0]["porous"]["microscale"]["surface_tension"] = -1;
  expect_scene_error(j, "solids[0].porous.microscale.surface_tension", "(0, inf)");
  j = micro_scene();
  j["solids"][0]["porous"]["microscale"]["radius"] = 1;
  expect_scene_error(j, "solids[0].porous.microscale.radius", "allowed here");
  j = micro_scene();
  j["solids"][0]["porous"]["porosity_change"] = 1e-4;
  expect_scene_error(j, "solids[0].porous.porosity_change", "must be 0 with \"microscale\"");
  j = micro_scene();
  j["solids"][0]["porous"]["permeability"] = 0;
  expect_scene_error(j, "solids[0].porous.permeability", "must be > 0");
  j = micro_scene();
  j["solids"][0]["porous"]["capillary"] = 1;
  expect_scene_error(j, "solids[0].porous.capillary", "not used with \"microscale\"");
  j = micro_scene();
  j["porous_model"] = "ren2021";
  expect_scene_error(j, "solids[0].porous.microscale", "\"pec\" only");
}

TEST(MicroscalePasses, PorePressureFromEquations19And20ByHand) {
  const pec::Scene scene = pec::load_scene(micro_scene(), "test");
  const pec::ParticleState out =
      cpu_after(pec::build_particles(scene), pec::SimParams::from_scene(scene), [](auto& b) {
        b.pore_pressure();
        b.pec_material();
      });
  // Cubic spline, support 2 dx: V W(0) = 1 / pi, V W(dx) = 1 / (4 pi), V W(sqrt 2 dx) =
  // (2 - sqrt 2)^3 / (4 pi), V W(sqrt 3 dx) = (2 - sqrt 3)^3 / (4 pi).
  const double w0 = 1 / kPi, w1 = 0.25 / kPi, w2 = std::pow(2 - std::sqrt(2.0), 3) * 0.25 / kPi,
               w3 = std::pow(2 - std::sqrt(3.0), 3) * 0.25 / kPi;
  const double line = w0 + 2 * w1;                     // inside the line: two neighbours
  const double bulk = w0 + 6 * w1 + 12 * w2 + 8 * w3;  // the cube's centre: a full shell
  const double pc0 = 2 * 0.0728 / 1e-4 * 0.56;         // 2 zeta / sqrt(k) J(0)
  int in_line = 0, in_bulk = 0;
  for (std::size_t p = 0; p < out.size(); ++p) {
    if (out.kind[p] != static_cast<std::uint8_t>(pec::Kind::Solid)) continue;
    EXPECT_DOUBLE_EQ(out.porosity[p], 1.0);  // the pore volume stays phi_0
    EXPECT_EQ(out.saturation[p], 0.0);
    const Vec3 x = out.x[p];
    if (x.x < 0.01 && x.y > 0.01 && x.y < 0.09) {
      EXPECT_NEAR(out.pore_pressure[p], 1000 - pc0 * std::sqrt(std::min(1.0, 0.4 / line)), 1e-9);
      ++in_line;
    }
    if (std::abs(x.x - 0.075) < 1e-9 && std::abs(x.y - 0.025) < 1e-9 &&
        std::abs(x.z - 0.025) < 1e-9) {
      EXPECT_NEAR(bulk, 1.0, 1e-3);  // the lattice's Shepard sum
      EXPECT_NEAR(out.pore_pressure[p], 1000 - pc0 * std::sqrt(0.4 / bulk), 1e-9);
      ++in_bulk;
    }
  }
  EXPECT_EQ(in_line, 8);
  EXPECT_EQ(in_bulk, 1);
}

// Absorbed water filling the one-particle tube (one fluid particle per spacing, half a
// spacing off the pore sites along the tube: its kernel sum at a pore site, 2 (W(dx/2) +
// W(3dx/2)) V = 1.5 / pi, equals the pores' own, 1 / pi + 2 W(dx) V): the saturation is the
// fraction of the cavity's kernel share it fills, 1 however thin the cavity (the REV divisor
// phi alone would read 0.477 here), and a full pore has no suction, p^D = p_0 (J(1) = 0).
TEST(MicroscalePasses, AFullThinCavityReadsSaturationOne) {
  const pec::Scene scene = pec::load_scene(micro_scene(), "test");
  pec::ParticleState s = pec::build_particles(scene);
  for (int k = 0; k < 10; ++k) {  // the pool's material, absorbed whole
    s.push_back(Vec3{0.005, 0.01 * (k + 1), 0.005}, Vec3{}, 1000 * 1e-6, 1e-6, pec::Kind::Fluid, 0);
    s.saturation[s.size() - 1] = 1;
  }
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  b.build_neighbors();
  b.pore_pressure();
  pec::ParticleState out;
  b.download(out);
  int checked = 0;
  for (std::size_t p = 0; p < out.size(); ++p) {
    if (out.kind[p] != static_cast<std::uint8_t>(pec::Kind::Solid) || out.x[p].x > 0.01) continue;
    if (out.x[p].y < 0.02 || out.x[p].y > 0.09) continue;  // all four fluid neighbours there
    EXPECT_NEAR(out.saturation[p], 1.0, 1e-12);
    EXPECT_NEAR(out.pore_pressure[p], 1000.0, 1e-9);
    ++checked;
  }
  EXPECT_EQ(checked, 7);
}

// `pec check`'s summary of the sampling: the line's ten particles are flagged (shepard 0.477
// inside it, 0.398 at its ends: phi_p capped at 1), the cube's corners are not (0.606).
TEST(MicroscaleScene, SamplingSummaryFlagsOneParticleCavities) {
  const pec::Scene scene = pec::load_scene(micro_scene(), "test");
  const pec::ParticleState s = pec::build_particles(scene);
  const pec::MicroscaleSampling ms = pec::microscale_sampling(s, scene, 0);
  EXPECT_EQ(ms.particles, 10u + 125u);
  EXPECT_EQ(ms.in_lines, 10u);
  EXPECT_DOUBLE_EQ(ms.max_porosity, 1.0);
  EXPECT_NEAR(ms.min_porosity, 0.4, 1e-4);
}

TEST(MicroscaleCases, CapillaryRiseAboveTheOutsideLevelAtCiSize) {
  pec::validation::CaseOptions opt;
  opt.quick = true;
  const pec::validation::CaseResult r = pec::validation::run_capillary_rise(opt);
  EXPECT_TRUE(r.passed) << r.note;
  for (const auto& [key, lim] : r.limits) EXPECT_TRUE(r.metrics.count(key)) << key;
  EXPECT_GT(r.metrics.at("lowest_rise"), r.metrics.at("spacing"));
}

}  // namespace
