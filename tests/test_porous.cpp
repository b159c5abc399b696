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
#include "core/simulation.hpp"
#include "tests/cpu_passes.hpp"
#include "tests/scene_errors.hpp"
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
  EXPECT_DOUBLE_EQ(pec::kozeny_carman(1.0, 1.0), 1.0);
  // Eq. (13), (14)
  const double eps_s[2] = {0.5, 1.0}, eps_e[2] = {0.1, 0.3}, S[2] = {0.4, 0.2};
  EXPECT_DOUBLE_EQ(pec::softening_factor(eps_s, S, 2, 0.01), 1 - 0.2 - 0.2);
  const double full[2] = {0.0, 1.0};
  EXPECT_DOUBLE_EQ(pec::softening_factor(eps_s, full, 2, 0.01), 0.01);
  EXPECT_DOUBLE_EQ(pec::swelling_dilation(eps_e, S, 2), 0.04 + 0.06);
  // Eq. (13) carried over steps: the lower of the two unless softening recovers
  EXPECT_DOUBLE_EQ(pec::wetted_stiffness(0.3, 0.6, false), 0.3);
  EXPECT_DOUBLE_EQ(pec::wetted_stiffness(0.6, 0.3, false), 0.3);
  EXPECT_DOUBLE_EQ(pec::wetted_stiffness(0.3, 0.6, true), 0.6);
}

// The capillary source of Eq. (8) on a fluid particle f is minus the gradient in x_f of the
// pore energy E = -rho psi_c sum_p phi_p V_p (S_p - S_p^2 / 2), S_p = S_p^0 + S_f V_f W_pf /
// phi_p (pec::capillary_pressure): checked against central differences of E, so that the
// model's capillary pressure is the energy that wetting releases, rho psi_c / 2.
TEST(PorousLaws, CapillarySourceIsTheGradientOfThePoreEnergy) {
  const double h = 0.02, rho = 1000, psi = 1.7, sf = 0.7, vf = 1e-6;
  const pec::CubicSpline<double> kern(h);
  pec::PorousTable<double> m{};
  m.capillary = psi;
  m.permeability[0] = 1e-9;
  struct Pore {
    Vec3d x;
    double vol, phi, s0;
  };
  const std::vector<Pore> pores = {{{0.004, 0.001, -0.002}, 1.1e-6, 0.5, 0.2},
                                   {{-0.006, 0.003, 0.001}, 0.9e-6, 0.6, 0.55},
                                   {{0.002, -0.009, 0.004}, 1.0e-6, 0.4, 0.0},
                                   {{-0.001, 0.005, 0.011}, 1.2e-6, 0.7, 0.9},
                                   {{0.013, 0.002, -0.006}, 0.8e-6, 0.5, 0.35},
                                   {{0.021, 0.004, 0.0}, 1.0e-6, 0.5, 0.3}};  // beyond h
  auto saturation = [&](const Pore& p, const Vec3d& xf) {
    return p.s0 + sf * vf * kern.W(norm(xf - p.x)) / p.phi;
  };
  auto energy = [&](const Vec3d& xf) {
    double e = 0;
    for (const Pore& p : pores) {
      const double s = saturation(p, xf);
      e -= rho * psi * p.phi * p.vol * (s - 0.5 * s * s);
    }
    return e;
  };
  const Vec3d xf(0.001, 0.002, 0.0005);
  const double alpha = 1, mu = 1e-3, dt = 1e-4;
  Vec3d v;
  pec::PhaseView<double> f = pec::phase_view(1, &alpha, &rho, &mu, rho, mu, &v, &v);
  Vec3d cap[pec::kMaxPhases];
  double drag[pec::kMaxPhases] = {0, 0, 0, 0}, weight = 0;
  for (const Pore& p : pores) {
    const double s = saturation(p, xf);
    const Vec3d r = xf - p.x;
    pec::pore_coupling_gather(m, f, &s, p.vol, p.phi, 1.0, 0.0, kern.W(norm(r)), kern.gradW(r), cap,
                              drag, weight);
  }
  // The momentum the source gives f in one step, over dt: the force on f.
  const pec::PoreCoupling<double> pc = pec::pore_coupling_finish(f, &sf, vf, dt, cap, drag, weight);
  const Vec3d force = (1 / dt) * pc.capillary_momentum;
  const double eps = 1e-7;
  const Vec3d axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int a = 0; a < 3; ++a) {
    const double fd = -(energy(xf + eps * axes[a]) - energy(xf - eps * axes[a])) / (2 * eps);
    const double fa = a == 0 ? force.x : a == 1 ? force.y : force.z;
    EXPECT_NEAR(fa, fd, 1e-6 * norm(force)) << "axis " << a;
  }
  EXPECT_GT(norm(force), 0.0);
}

TEST(PorousLaws, OverfullPoresKeepSaturationsAtOneAndTheFillAsPressure) {
  double under[2] = {0.3, 0.5};
  EXPECT_DOUBLE_EQ(pec::saturation_from_fill(under, 2), 0.8);
  EXPECT_DOUBLE_EQ(under[0], 0.3);  // within the pores: unchanged
  EXPECT_DOUBLE_EQ(under[1], 0.5);
  double over[2] = {0.9, 0.3};
  const double fill = pec::saturation_from_fill(over, 2);
  EXPECT_DOUBLE_EQ(fill, 1.2);               // Eq. (12) sees the whole fill ...
  EXPECT_DOUBLE_EQ(over[0] + over[1], 1.0);  // ... the saturations sum to one,
  EXPECT_DOUBLE_EQ(over[0] / over[1], 3.0);  // in the phases' proportion
  EXPECT_GT(pec::pore_pressure(1000.0, fill, 0.0, 0.0, 0.0), 1000.0);  // and press out
}

TEST(PorousLaws, SwollenRestStateCarriesNoForce) {
  // A uniform stretch s has theta = 3 s on any bond set (Eq. 14) and zero deviatoric
  // extension: with theta_pec = 3 s the force state vanishes, without it it pulls back.
  const double x = 0.01, s = 0.02, e = x * s, theta = 3 * s;
  const double m = 1e-9, a = 3 / m;  // a full sphere's weights: D = 0
  const double dry = pec::pd_force_state(1e5, 4e4, m, a, 1.0, 0.0, theta, 0.025, x, e, 0.0, 0.0);
  EXPECT_GT(dry, 0.0);
  EXPECT_LT(std::abs(pec::pd_force_state(1e5, 4e4, m, a, 1.0, 0.0, theta, 0.025, x, e, 0.0, theta)),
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

using pec::test::expect_scene_error;

// The time-step advice of `pec check` (fastest_pore_drag): lambda = psi_st + eta phi_0 /
// (rho k) over the phases a body lets in, by hand.
TEST(PorousScene, FastestPoreDragRateByHand) {
  json j = porous_scene();  // water 1000 kg/m^3 at the default 1e-3 Pa s, k 1e-9, phi 0.6
  pec::PoreDrag d = pec::fastest_pore_drag(pec::load_scene(j, "test"));
  EXPECT_NEAR(d.rate, 0.02 + 1e-3 * 0.6 / (1000 * 1e-9), 1e-9);
  EXPECT_EQ(d.solid, 0u);
  // oil let in too, slower through the pores: its rate is the fastest
  j["phases"][1]["viscosity"] = 0.05;
  j["solids"][0]["porous"]["permeability"] = {{"water", 1e-9}, {"oil", 1e-10}};
  d = pec::fastest_pore_drag(pec::load_scene(j, "test"));
  EXPECT_NEAR(d.rate, 0.02 + 0.05 * 0.6 / (800 * 1e-10), 1e-6);
  // impermeable to both: nothing to advise
  j["solids"][0]["porous"]["permeability"] = 0.0;
  EXPECT_EQ(pec::fastest_pore_drag(pec::load_scene(j, "test")).rate, 0.0);
}

// XSPH's size as a viscosity (xsph_viscosity, reported by `pec check`): the lattice's second
// moment sum_j V_j W_ij r_ij^2 = 0.2245 h^2 at h = 2 dx, so eps 0.05 at 1 cm and 1 ms is
// 7.48e-4 m^2/s against water's 1e-6; it doubles at half the step; the smallest mu / rho of
// the scene's phases is the fluid's.
TEST(PorousScene, XsphViscosityByHand) {
  EXPECT_NEAR(pec::xsph_second_moment(0.01, 0.02) / (0.02 * 0.02), 0.2245, 1e-4);
  json j = porous_scene();
  j["spacing"] = 0.01;
  j["solver"]["xsph"] = 0.05;
  const pec::Scene s = pec::load_scene(j, "test");
  const pec::XsphViscosity v = pec::xsph_viscosity(s, 1e-3);
  EXPECT_NEAR(v.nu / (0.05 * 0.2245 * 0.02 * 0.02 / 6e-3), 1.0, 1e-3);
  EXPECT_NEAR(pec::xsph_viscosity(s, 5e-4).nu, 2 * v.nu, 1e-12);
  // The least viscous phase, not the first: water made 20 times thicker leaves oil's.
  j["phases"][0]["viscosity"] = 0.02;
  const pec::Scene thick = pec::load_scene(j, "test");
  EXPECT_EQ(pec::xsph_viscosity(thick, 1e-3).fluid, thick.phases[1].name);
  EXPECT_NEAR(pec::xsph_viscosity(thick, 1e-3).fluid_nu,
              thick.phases[1].viscosity / thick.phases[1].density, 1e-15);
  // One phase: the fluid bodies, the thinnest of them.
  json one = porous_scene();
  one.erase("phases");
  one.erase("solids");
  const json box_a = {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.04, 0.04, 0.04}}};
  const json box_b = {{"type", "box"}, {"min", {0.08, 0, 0}}, {"max", {0.12, 0.04, 0.04}}};
  one["fluids"] = {{{"name", "syrup"}, {"viscosity", 5.0}, {"shape", box_a}},
                   {{"name", "water"}, {"shape", box_b}}};
  const pec::XsphViscosity w = pec::xsph_viscosity(pec::load_scene(one, "test"), 1e-3);
  EXPECT_EQ(w.fluid, "water");
  EXPECT_NEAR(w.fluid_nu, 1e-6, 1e-18);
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
  j["fluids"][0]["absorbed"] = true;
  j["solids"][0].erase("porous");
  expect_scene_error(j, "fluids[0].absorbed", "needs a porous solid");
  j = porous_scene();
  j["solids"][0]["porous"]["permeability"] = "high";
  expect_scene_error(j, "solids[0].porous.permeability", "got a string");
  j = porous_scene();
  j["solids"][0]["porous"]["softening_recovers"] = 1;
  expect_scene_error(j, "solids[0].porous.softening_recovers", "expected true or false");
}

// The state after one pore_pressure (Eq. 23, 12) and pec_material (Eq. 13, 14, 16) on the CPU.
pec::ParticleState after_pore_passes(const pec::ParticleState& s, const pec::Scene& scene) {
  return cpu_after(s, pec::SimParams::from_scene(scene), [](auto& b) {
    b.pore_pressure();
    b.pec_material();
  });
}

// pore_pressure gathers the absorbed fluid around a porous particle (Eq. 23 as read in
// docs/physics.md) and sets p^D (Eq. 12); pec_material then softens and swells.
TEST(PorousPasses, SaturationGatherAndPorePressureByHand) {
  const pec::Scene scene = pec::load_scene(porous_scene(), "test");
  pec::ParticleState s = pec::build_particles(scene);
  // Absorbed water in every fluid particle: S_f = 0.5.
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Fluid)) s.saturation[2 * i] = 0.5;
  const pec::ParticleState out = after_pore_passes(s, scene);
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
    // Eq. (12) with dilation 0 at rest and the swelling theta_pec = 0.2 * 0.25 the upload
    // derived from the oil the pores hold (pore_pressure runs before pec_material updates it)
    EXPECT_NEAR(out.pore_pressure[p], 1000.0 * (water + 0.25) + 0.2 * 0.25 * 2e4, 1e-9);
    checked += water > 0;
  }
  EXPECT_GT(checked, 0);  // some porous particles see the pool
}

// Eq. (13) carried from step to step: wetting lowers the stiffness a porous particle keeps;
// drained, it stays soft, unless its material's softening recovers (then Eq. 13 reads the
// present saturation again).
TEST(PorousPasses, DrainedPoresKeepTheirSofteningUnlessItRecovers) {
  for (const bool recovers : {false, true}) {
    SCOPED_TRACE(recovers ? "softening_recovers" : "softening kept");
    json j = porous_scene();  // softening 0.5 for both phases, the pores 25 % oil
    j["solids"][0]["porous"]["softening_recovers"] = recovers;
    const pec::Scene scene = pec::load_scene(j, "test");
    // The pool's water absorbed to S_f, then pore_pressure (Eq. 23) and pec_material.
    auto soak = [&](pec::ParticleState st, double sf) {
      for (std::size_t i = 0; i < st.size(); ++i)
        if (st.kind[i] == static_cast<std::uint8_t>(pec::Kind::Fluid)) st.saturation[2 * i] = sf;
      return after_pore_passes(st, scene);
    };
    const pec::ParticleState wet = soak(pec::build_particles(scene), 1.0);
    const pec::ParticleState drained = soak(wet, 0.0);
    std::vector<std::size_t> at(drained.size());
    for (std::size_t i = 0; i < drained.size(); ++i) at[drained.id[i]] = i;
    int softened = 0;
    for (std::size_t p = 0; p < wet.size(); ++p) {
      if (wet.kind[p] != static_cast<std::uint8_t>(pec::Kind::Solid)) continue;
      const std::size_t d = at[wet.id[p]];
      EXPECT_NEAR(wet.stiffness[p], 1 - 0.5 * (wet.saturation[2 * p] + 0.25), 1e-12);
      EXPECT_DOUBLE_EQ(drained.saturation[2 * d], 0.0);
      EXPECT_NEAR(drained.stiffness[d], recovers ? 1 - 0.5 * 0.25 : wet.stiffness[p], 1e-12);
      softened += wet.stiffness[p] < 0.875 - 1e-3;
    }
    EXPECT_GT(softened, 0);  // the particles beside the pool took up its water
  }
}

// A hand-edited state: a stiffness outside (0, 1], or other than 1 where there are no pores
// (the solid's forces read it on every solid particle), or missing, is refused at upload; so
// is a porosity outside [0, 1] or on a particle that is not solid.
TEST(PorousPasses, UploadRefusesAStiffnessThatCannotBe) {
  const pec::Scene scene = pec::load_scene(porous_scene(), "test");
  const pec::ParticleState good = pec::build_particles(scene);
  std::size_t fluid = 0, porous = 0;
  for (std::size_t i = 0; i < good.size(); ++i) {
    if (good.kind[i] == static_cast<std::uint8_t>(pec::Kind::Fluid)) fluid = i;
    if (good.porosity[i] > 0) porous = i;
  }
  ASSERT_GT(good.porosity[porous], 0.0);
  auto refused = [&](const pec::ParticleState& s, const std::string& what) {
    pec::cpu::CpuBackend<double> b;
    try {
      b.upload(s, pec::SimParams::from_scene(scene));
      ADD_FAILURE() << "accepted: " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  pec::ParticleState s = good;
  s.stiffness[fluid] = 0.5;
  refused(s, "expected 1 without pores");
  s = good;
  s.stiffness[porous] = 1.5;
  refused(s, "expected a value in (0, 1]");
  s.stiffness[porous] = 0;
  refused(s, "expected a value in (0, 1]");
  s = good;
  s.stiffness.pop_back();
  refused(s, "stiffness has");
  s = good;
  s.porosity[fluid] = 0.5;
  refused(s, "expected 0 (only solid particles have pores)");
  s = good;
  s.porosity[porous] = 1.5;
  refused(s, "has porosity 1.5");
  s.porosity[porous] = -0.1;
  refused(s, "expected a value in [0, 1]");
  s = good;
  s.stiffness[porous] = 0.3;  // softened earlier: kept
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  pec::ParticleState out;
  b.download(out);
  for (std::size_t i = 0; i < out.size(); ++i)
    if (out.id[i] == s.id[porous]) EXPECT_DOUBLE_EQ(out.stiffness[i], 0.3);
}

TEST(PorousLaws, AbsorptionRateByHand) {
  // (k / eta) kappa V_p F (p0 - p^D) w: drawing in, w = R_f + S_p; pressing out, w = S_f.
  // The fluid's pressure p_f does not change drawing in (even under pressure)...
  for (const double pf : {0.0, 300.0})
    EXPECT_DOUBLE_EQ(pec::absorption_rate(1e-6, 2.0, 1e-6, 3e4, 1000.0, 400.0, 0.7, 0.2, 0.3, pf),
                     1e-6 * 2.0 * 1e-6 * 3e4 * 600.0 * 0.9);
  EXPECT_DOUBLE_EQ(pec::absorption_rate(1e-6, 2.0, 1e-6, 3e4, 1000.0, 1500.0, 0.7, 0.2, 0.3, 0.0),
                   1e-6 * 2.0 * 1e-6 * 3e4 * -500.0 * 0.3);
  // ...and pressing out works against it: (p0 + p_f - p^D) S_f while negative, else nothing;
  // a negative p_f (none from the solve, which clamps) counts as 0.
  EXPECT_DOUBLE_EQ(pec::absorption_rate(1e-6, 2.0, 1e-6, 3e4, 1000.0, 1500.0, 0.7, 0.2, 0.3, 200.0),
                   1e-6 * 2.0 * 1e-6 * 3e4 * -300.0 * 0.3);
  EXPECT_EQ(pec::absorption_rate(1e-6, 2.0, 1e-6, 3e4, 1000.0, 1500.0, 0.7, 0.2, 0.3, 500.0), 0.0);
  EXPECT_EQ(pec::absorption_rate(1e-6, 2.0, 1e-6, 3e4, 1000.0, 1500.0, 0.7, 0.2, 0.3, 900.0), 0.0);
  EXPECT_DOUBLE_EQ(
      pec::absorption_rate(1e-6, 2.0, 1e-6, 3e4, 1000.0, 1500.0, 0.7, 0.2, 0.3, -100.0),
      1e-6 * 2.0 * 1e-6 * 3e4 * -500.0 * 0.3);
  // A NaN on either side stays a NaN, for the guard after the pass to find.
  const double nan = std::nan("");
  EXPECT_TRUE(
      std::isnan(pec::absorption_rate(1e-6, 2.0, 1e-6, 3e4, 1000.0, nan, 0.7, 0.2, 0.3, 0.0)));
  EXPECT_TRUE(
      std::isnan(pec::absorption_rate(1e-6, 2.0, 1e-6, 3e4, 1000.0, 1500.0, 0.7, 0.2, 0.3, nan)));
  // Brookshaw's weight is positive and scales as 1 / h^2 per unit volume
  const pec::CubicSpline<double> k(0.02);
  const Vec3d r(0.01, 0.0, 0.0);
  EXPECT_GT(pec::laplacian_weight(r, k.gradW(r), 0.02), 0.0);
}

// A free porous block in zero gravity holding absorbed fluid that moves through it: the
// capillary source and the two-sided implicit pore drag of darcy_momentum conserve the total
// momentum (fluid + solid) to rounding, and a long step brings the fluid to the solid's
// velocity without overshoot.
TEST(PorousPasses, DarcyMomentumConservesMomentum) {
  json j = porous_scene();
  j.erase("phases");
  j["fluids"][0].erase("phase");
  j["solids"][0]["porous"] = {{"porosity", 0.6}, {"permeability", 1e-9}, {"capillary", 0.5}};
  // fluid inside the block's volume (overlap removal keeps every other one out)
  j["fluids"][0]["shape"] = {
      {"type", "box"}, {"min", {0.01, 0.01, 0.01}}, {"max", {0.05, 0.05, 0.05}}};
  const pec::Scene scene = pec::load_scene(j, "test");
  pec::ParticleState s = pec::build_particles(scene);
  // put fluid particles between the solid ones, absorbed, moving
  std::size_t nf = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Solid) && nf < 20) {
      const Vec3d x = s.x[i] + Vec3d(0.005, 0.005, 0.005);
      s.push_back(x, Vec3d(0.3, -0.1, 0.2), 1000 * 1e-6, 1e-6, pec::Kind::Fluid, 0);
      s.saturation.back() = 0.8;
      ++nf;
    }
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  b.build_neighbors();
  b.compute_density();
  b.pore_pressure();
  auto momentum = [&](const pec::ParticleState& st) {
    Vec3d p;
    double scale = 0;
    for (std::size_t i = 0; i < st.size(); ++i) {
      if (st.kind[i] == static_cast<std::uint8_t>(pec::Kind::Boundary)) continue;
      p += st.mass[i] * st.v[i];
      scale += st.mass[i] * norm(st.v[i]);
    }
    return std::make_pair(p, scale);
  };
  pec::ParticleState before;
  b.download(before);
  const auto [p0, scale] = momentum(before);
  b.darcy_momentum(1e-3);
  pec::ParticleState after;
  b.download(after);
  const auto [p1, unused] = momentum(after);
  EXPECT_LT(norm(p1 - p0), 1e-13 * scale);
  double solid_speed = 0;
  for (std::size_t i = 0; i < after.size(); ++i)
    if (after.kind[i] == static_cast<std::uint8_t>(pec::Kind::Solid))
      solid_speed = std::max(solid_speed, norm(after.v[i]));
  EXPECT_GT(solid_speed, 0.0);  // the solid took the reaction
  // A long step: the drag is implicit on both sides, nothing overshoots the fastest input.
  b.darcy_momentum(10.0);
  b.download(after);
  for (std::size_t i = 0; i < after.size(); ++i) EXPECT_LT(norm(after.v[i]), 0.4);
}

// update_saturation: a rate that would convert more than max_saturation_change in one step
// is scaled down to it, and S stays within [0, alpha].
TEST(PorousPasses, SaturationLimiterAndBounds) {
  json j = porous_scene();
  j.erase("phases");
  j["fluids"][0].erase("phase");
  j["solids"][0]["porous"] = {
      {"porosity", 0.6}, {"permeability", 1e-6}, {"max_saturation_change", 0.05}};
  const pec::Scene scene = pec::load_scene(j, "test");
  const pec::ParticleState s = pec::build_particles(scene);
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  b.build_neighbors();
  b.compute_density();
  b.pore_pressure();
  b.darcy_flux(1e-3);
  b.update_saturation(1e-3);
  pec::ParticleState out;
  b.download(out);
  double largest = 0;
  for (std::size_t i = 0; i < out.size(); ++i)
    if (out.kind[i] == static_cast<std::uint8_t>(pec::Kind::Fluid)) {
      largest = std::max(largest, out.saturation[i]);
      EXPECT_GE(out.saturation[i], 0.0);
    }
  EXPECT_NEAR(largest, 0.05, 1e-12);  // k = 1e-6 m^2 asks for far more in 1 ms
  for (int step = 0; step < 100; ++step) {
    b.pore_pressure();
    b.darcy_flux(1e-3);
    b.update_saturation(1e-3);
  }
  b.download(out);
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_LE(out.saturation[i], 1.0);
}

TEST(PorousLaws, ReleaseOfUnheldPhases) {
  // Bit k of `held`: some porous neighbour lets phase k in. An unheld phase is released by
  // at most `limit` per step; a dry one, a held one, or a step of dt = 0 keep their rates.
  double rate[3] = {2.0, 0.0, 0.0};
  const double sat[3] = {0.5, 0.2, 0.0};
  pec::release_unheld(rate, sat, 0b001u, 3, 1e-3, 0.1);
  EXPECT_DOUBLE_EQ(rate[0], 2.0);
  EXPECT_DOUBLE_EQ(rate[1], -0.1 / 1e-3);
  EXPECT_DOUBLE_EQ(rate[2], 0.0);
  const double little[3] = {0.0, 0.05, 0.0};
  pec::release_unheld(rate, little, 0b001u, 3, 1e-3, 0.1);
  EXPECT_DOUBLE_EQ(rate[1], -0.05 / 1e-3);  // all that is left, in one step
  double still[1] = {7.0};
  pec::release_unheld(still, sat, 0u, 1, 0.0, 0.1);
  EXPECT_DOUBLE_EQ(still[0], 7.0);

  // The mask of one pair: phases the medium lets through, none outside the support.
  pec::PorousTable<double> m{};
  m.p0 = 1000;
  m.permeability[0] = 1e-9;  // water in, oil (phase 1) not
  const double frac[2] = {0.5, 0.5}, rho[2] = {1000, 800}, mu[2] = {1e-3, 1e-2};
  pec::Vec3d v, pv[2];
  const pec::PhaseView<double> f = pec::phase_view(2, frac, rho, mu, 900.0, 0.0, &v, pv);
  const double sf[2] = {0.1, 0.0}, sp[2] = {0.2, 0.0};
  double r[2] = {0, 0};
  EXPECT_EQ(pec::add_pair_absorption(m, f, sf, sp, 1e-6, 3e4, 1.0, 500.0, 0.0, r), 0b01u);
  EXPECT_GT(r[0], 0.0);
  EXPECT_EQ(r[1], 0.0);
  EXPECT_EQ(pec::add_pair_absorption(m, f, sf, sp, 1e-6, 0.0, 1.0, 500.0, 0.0, r), 0u);
}

// Absorbed fluid with no porous particle within its support is outside every pore: it
// returns to the free fluid at max_saturation_change per step; fluid beside the sponge is
// still governed by the Darcy flux (here it absorbs more).
// Pressing out works against the free fluid's pressure (absorption_rate): in an over-full
// sponge (each absorbed particle brings a spacing^3 of water to pores of 0.6 of it, so
// p^D = p_0 / 0.6), absorbed fluid at zero pressure is pressed out, and the same fluid
// carrying more pressure than the pores' excess (2000 Pa against ~667) is not.
TEST(PorousPasses, PressingOutStopsWhereTheFreeFluidCarriesThePoresPressure) {
  json j = porous_scene();
  j.erase("phases");
  j["solids"][0]["porous"] = {{"porosity", 0.6}, {"permeability", 1e-9}};
  j["fluids"][0] = {
      {"name", "held"},
      {"absorbed", true},
      {"shape", {{"type", "box"}, {"min", {0.005, 0.005, 0.005}}, {"max", {0.035, 0.035, 0.035}}}}};
  const pec::Scene scene = pec::load_scene(j, "test");
  pec::ParticleState s = pec::build_particles(scene);
  std::vector<std::size_t> fluid;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Fluid)) {
      s.pressure[i] = fluid.size() % 2 ? 2000.0 : 0.0;
      fluid.push_back(i);
    }
  ASSERT_GT(fluid.size(), 8u);
  for (const std::size_t f : fluid) ASSERT_DOUBLE_EQ(s.saturation[f], 1.0);
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  b.build_neighbors();
  b.pore_pressure();
  b.darcy_flux(1e-3);
  b.update_saturation(1e-3);
  pec::ParticleState out;
  b.download(out);
  std::vector<std::size_t> at(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) at[out.id[i]] = i;
  double pore_p = 0;
  std::size_t porous = 0;
  for (std::size_t i = 0; i < out.size(); ++i)
    if (out.kind[i] == static_cast<std::uint8_t>(pec::Kind::Solid) && out.pore_pressure[i] > 0) {
      pore_p = std::max(pore_p, out.pore_pressure[i]);
      ++porous;
    }
  ASSERT_GT(porous, 0u);
  EXPECT_GT(pore_p, 1000.0);  // over-full: the pores press out
  EXPECT_LT(pore_p, 3000.0);  // but less than the pressed fluid's 2000 Pa beyond p_0
  int pressed_out = 0;
  for (const std::size_t f : fluid) {
    const std::size_t k = at[s.id[f]];
    if (s.pressure[f] > 0)
      EXPECT_DOUBLE_EQ(out.saturation[k], 1.0) << "id " << s.id[f];
    else
      pressed_out += out.saturation[k] < 1.0;
  }
  EXPECT_GT(pressed_out, 0);
}

TEST(PorousPasses, AbsorbedFluidOutsideThePoresIsReleased) {
  json j = porous_scene();
  j.erase("phases");
  j["fluids"][0].erase("phase");
  j["solids"][0]["porous"] = {
      {"porosity", 0.6}, {"permeability", 1e-9}, {"max_saturation_change", 0.1}};
  // Off the sponge's lattice, so that no pool particle sits exactly at the support radius.
  j["fluids"][0]["shape"]["min"][0] = 0.043;
  const pec::Scene scene = pec::load_scene(j, "test");
  pec::ParticleState s = pec::build_particles(scene);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Fluid)) s.saturation[i] = 0.5;
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  const auto step = [&](int n) {
    for (int i = 0; i < n; ++i) {
      b.build_neighbors();
      b.pore_pressure();
      b.darcy_flux(1e-3);
      b.update_saturation(1e-3);
    }
    pec::ParticleState out;
    b.download(out);
    return out;
  };
  const double h = 0.02;  // the support radius, 2 spacings
  const auto held = [&](const pec::ParticleState& out, std::size_t f) {
    for (std::size_t p = 0; p < out.size(); ++p)
      if (out.kind[p] == static_cast<std::uint8_t>(pec::Kind::Solid) &&
          norm2(out.x[p] - out.x[f]) < h * h)
        return true;
    return false;
  };
  pec::ParticleState out = step(1);
  int released = 0, kept = 0;
  for (std::size_t f = 0; f < out.size(); ++f) {
    if (out.kind[f] != static_cast<std::uint8_t>(pec::Kind::Fluid)) continue;
    if (held(out, f)) {
      EXPECT_GT(out.saturation[f], 0.5);
      ++kept;
    } else {
      EXPECT_NEAR(out.saturation[f], 0.4, 1e-12);
      ++released;
    }
  }
  EXPECT_GT(released, 0);
  EXPECT_GT(kept, 0);
  out = step(4);
  for (std::size_t f = 0; f < out.size(); ++f)
    if (out.kind[f] == static_cast<std::uint8_t>(pec::Kind::Fluid) && !held(out, f))
      EXPECT_NEAR(out.saturation[f], 0.0, 1e-12);
}

// A pool beside a held porous column on the floor of a narrow tank, at the default time
// step: the compression rate the solves iterate on must count porous neighbours as gamma
// does (it once did not, and this blew up within 0.3 s at dt above 0.5 ms).
TEST(PorousPasses, PoolFeedingAColumnStaysStable) {
  const json j = {
      {"name", "feed"},
      {"spacing", 0.01},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {0.65, 0.3, 0.1}}}},
      {"time", {{"end", 0.5}, {"frame_dt", 0.1}}},
      {"fluids",
       {{{"name", "pool"},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.15, 0.15, 0.05}}}}}}},
      {"solids",
       {{{"name", "column"},
         {"density", 500},
         {"young", 1e5},
         {"shape", {{"type", "box"}, {"min", {0.15, 0, 0}}, {"max", {0.6, 0.03, 0.05}}}},
         {"handles",
          {{{"region", {{"type", "box"}, {"min", {-1, -1, -1}}, {"max", {1, 1, 1}}}},
            {"motion", {{"velocity", {0, 0, 0}}}}}}},
         {"porous", {{"porosity", 0.8}, {"permeability", 1e-9}, {"capillary", 0.0}}}}}},
      {"boundaries",
       {{{"name", "tank"},
         {"layers", 2},
         {"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {0.6, 0.25, 0.05}}}}}}},
  };
  const pec::Scene scene = pec::load_scene(j, "test");
  const pec::ParticleState initial = pec::build_particles(scene);
  auto backend = pec::make_backend("cpu", pec::Precision::Double);
  pec::Simulation sim(scene, *backend, initial);
  double absorbed = 0, fastest = 0;
  EXPECT_NO_THROW(sim.run({}, [&](const pec::ParticleState&, const pec::FrameInfo& f) {
    absorbed = f.red.absorbed_volume;
    fastest = std::max(fastest, f.red.max_speed);
  }));
  EXPECT_GT(absorbed, 1e-5);  // it does soak in
  EXPECT_LT(fastest, 3.0);    // a 15 cm column of water falls at most ~1.7 m/s
}

// The model's capillary pressure P_c = rho psi_c / 2 (pec::capillary_pressure) in the two
// laws it sets: Green-Ampt's rate at two capillary intensities (`washburn`) and Jurin's
// height with the retention slope -g / psi_c (`jurin`, whose early history still trails
// Green-Ampt: docs/validation.md).
TEST(PorousCases, CapillaryLawsFollowTheModelsCapillaryPressure) {
  pec::validation::CaseOptions opt;
  opt.quick = true;
  const pec::validation::CaseResult w = pec::validation::run_washburn(opt);
  EXPECT_TRUE(w.passed) << w.note;
  EXPECT_LT(w.metrics.at("prefactor_error_psi1"), 0.15);
  EXPECT_LT(w.metrics.at("prefactor_error_psi2.5"), 0.15);
  const pec::validation::CaseResult j = pec::validation::run_jurin(opt);
  EXPECT_LT(j.metrics.at("height_error"), 0.05);
  EXPECT_LT(j.metrics.at("retention_slope_error"), 0.10);
}

// Darcy drainage of a held saturated column is set by Eq. (8)'s implicit pore drag alone:
// the flux matches (k / eta) rho g at a step and at a quarter of it (XSPH toward the matrix
// takes only the fluid's free part; with all of it the flux fell 1.5 % at the first step and
// 5.3 % at the second: a drag per step, docs/physics.md).
TEST(PorousCases, DarcyDrainageDoesNotDependOnTheTimeStep) {
  pec::validation::CaseOptions opt;
  opt.quick = true;
  for (const double dt : {0.02 / 7, 0.02 / 28}) {  // whole steps to a frame (0.02 s)
    opt.dt = dt;
    const pec::validation::CaseResult r = pec::validation::run_darcy(opt);
    EXPECT_LT(r.metrics.at("flux_error"), 1e-3) << "dt " << dt;
  }
}

TEST(PorousCases, MeetTheirLimitsAtCiSize) {
  pec::validation::CaseOptions opt;
  opt.quick = true;
  for (auto run :
       {pec::validation::run_swelling, pec::validation::run_softening,
        pec::validation::run_absorption_conservation, pec::validation::run_impermeable}) {
    const pec::validation::CaseResult r = run(opt);
    EXPECT_TRUE(r.passed) << r.name << ": " << r.note;
    for (const auto& [key, lim] : r.limits)
      EXPECT_LT(r.metrics.at(key), lim) << r.name << " " << key;
  }
}

}  // namespace
