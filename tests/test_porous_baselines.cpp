// The baseline porous models (issue 11; docs/physics.md, "Baseline porous models"): their
// scene keys, pointwise laws against hand-computed values, and the passes on hand-built
// states (Ren 2021's content sharing and Biot pressure, Yan 2016's Fick flux, the momentum
// each coupling conserves or not, Ren's pressure solve share).

#include <gtest/gtest.h>

#include <cmath>

#include "backend_cpu/cpu_backend.hpp"
#include "core/kernels.hpp"
#include "core/physics/porous_baselines.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"
#include "tests/cpu_passes.hpp"
#include "tests/scene_errors.hpp"

namespace {

using nlohmann::json;
using pec::Vec3d;

constexpr auto kFluid = static_cast<std::uint8_t>(pec::Kind::Fluid);
constexpr auto kSolid = static_cast<std::uint8_t>(pec::Kind::Solid);

// A water pool beside a free (unheld) sponge, one phase, spacing 1 cm, h = 2 cm.
json baseline_scene(const char* model) {
  return {
      {"spacing", 0.01},
      {"porous_model", model},
      {"gravity", {0, 0, 0}},
      {"domain", {{"min", {-0.1, -0.1, -0.1}}, {"max", {0.2, 0.2, 0.2}}}},
      {"time", {{"end", 0.01}, {"frame_dt", 0.01}}},
      {"fluids",
       {{{"name", "pool"},
         {"viscosity", 0.001},
         {"shape", {{"type", "box"}, {"min", {0.04, 0, 0}}, {"max", {0.08, 0.04, 0.04}}}}}}},
      {"solids",
       {{{"name", "sponge"},
         {"density", 500},
         {"young", 1e4},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.04, 0.04, 0.04}}}},
         {"porous",
          {{"porosity", 0.6},
           {"permeability", 1e-9},
           {"capillary", 0.5},
           {"ren2021", {{"biot_modulus", 2e4}, {"biot_coefficient", 0.5}}}}}}}},
  };
}

// The state with absorbed fluid S_f = sat in every fluid particle and random-ish velocities
// (so that the momentum checks see something move).
pec::ParticleState wet_state(const pec::Scene& scene, double sat) {
  pec::ParticleState s = pec::build_particles(scene);
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.v[i] = Vec3d(0.01 * std::sin(1.3 * i), 0.02 * std::cos(0.7 * i), 0.005 * std::sin(0.3 * i));
    if (s.kind[i] == kFluid) s.saturation[i] = sat;
  }
  return s;
}

TEST(BaselineScene, ModelKeyAndParameters) {
  const pec::Scene ren = pec::load_scene(baseline_scene("ren2021"), "test");
  EXPECT_EQ(ren.porous_model, pec::PorousModel::Ren2021);
  const pec::Ren2021Params& r = ren.solids[0].porous.ren2021;
  EXPECT_DOUBLE_EQ(r.biot_modulus, 2e4);
  EXPECT_DOUBLE_EQ(r.biot_coefficient, 0.5);
  EXPECT_DOUBLE_EQ(r.adhesion, 0.5);  // defaults to the material's capillary
  EXPECT_DOUBLE_EQ(r.solid_pressure_factor, 0.9);
  json j = baseline_scene("pec");
  j.erase("porous_model");
  EXPECT_EQ(pec::load_scene(j, "test").porous_model, pec::PorousModel::Pec);
  EXPECT_EQ(pec::load_scene(baseline_scene("yan2016"), "test").porous_model,
            pec::PorousModel::Yan2016);
  EXPECT_STREQ(pec::porous_model_name(pec::PorousModel::Ren2021), "ren2021");

  pec::test::expect_scene_error(baseline_scene("ren"), "porous_model",
                                "allowed: \"pec\", \"ren2021\", \"yan2016\"");
  j = baseline_scene("ren2021");
  j["solids"][0]["porous"]["ren2021"]["biot_coefficient"] = 1.5;
  pec::test::expect_scene_error(j, "solids[0].porous.ren2021.biot_coefficient", "[0, 1]");
  j = baseline_scene("ren2021");
  j["solids"][0]["porous"]["ren2021"]["biot_modulus"] = 0;
  pec::test::expect_scene_error(j, "solids[0].porous.ren2021.biot_modulus", "(0, inf)");
  j = baseline_scene("ren2021");
  j["solids"][0]["porous"]["ren2021"]["modulus"] = 1;
  pec::test::expect_scene_error(j, "solids[0].porous.ren2021.modulus", "allowed here");
  j = baseline_scene("yan2016");
  j["solids"][0]["porous"]["yan2016"] = {{"diffusivity", -1}};
  pec::test::expect_scene_error(j, "solids[0].porous.yan2016.diffusivity", "[0, inf)");
}

TEST(BaselineLaws, HandComputedValues) {
  // Biot: M (zeta - alpha_B theta); the fluid side phi_0 M
  EXPECT_DOUBLE_EQ(pec::ren_pore_pressure(2e4, 0.5, 0.3, 0.1), 2e4 * (0.3 - 0.05));
  EXPECT_DOUBLE_EQ(pec::ren_fluid_pressure(2e4, 0.6), 1.2e4);
  // content share: S V_f W / (T_f V_p)
  EXPECT_DOUBLE_EQ(pec::ren_content_share(0.5, 2e-6, 3.0, 6.0, 1e-6), 0.5 * 2.0 * 0.5);
  EXPECT_DOUBLE_EQ(pec::ren_content_share(0.5, 2e-6, 3.0, 0.0, 1e-6), 0.0);
  // two neighbours: q = sum mob (R + zeta) (Pf - p) V gradW, g = sum V gradW, rate = q . g
  pec::Vec3<double> q, g;
  pec::ren_flux_gather(2.0, 0.8, 0.1, 100.0, 40.0, 1e-6, pec::Vec3<double>(1e6, 0, 0), q, g);
  pec::ren_flux_gather(2.0, 0.8, 0.3, 100.0, 90.0, 1e-6, pec::Vec3<double>(0, 2e6, 0), q, g);
  EXPECT_NEAR(q.x, 2.0 * 0.9 * 60.0, 1e-9);
  EXPECT_NEAR(q.y, 2.0 * 1.1 * 10.0 * 2.0, 1e-9);
  EXPECT_NEAR(pec::ren_absorption_rate(q, g), 108.0 * 1.0 + 44.0 * 2.0, 1e-9);
  // -b alpha_B p I as a dilation: b alpha_B p / K
  EXPECT_DOUBLE_EQ(pec::ren_swelling_dilation(1.0, 0.5, 1e3, 1e5), 0.005);
  EXPECT_DOUBLE_EQ(pec::ren_swelling_dilation(0.0, 0.5, 1e3, 1e5), 0.0);
  // Yan: D given, or k rho psi_c / (eta phi_0); none for an impermeable phase
  EXPECT_DOUBLE_EQ(pec::yan_diffusivity(3e-5, 1e-9, 1000.0, 0.5, 1e-3, 0.6), 3e-5);
  EXPECT_NEAR(pec::yan_diffusivity(0.0, 1e-9, 1000.0, 0.5, 1e-3, 0.5), 1e-3, 1e-15);
  EXPECT_DOUBLE_EQ(pec::yan_diffusivity(3e-5, 0.0, 1000.0, 0.5, 1e-3, 0.6), 0.0);
  EXPECT_NEAR(pec::yan_absorption_rate(1e-4, 1e-6, 2e4, 0.9, 0.4), 1e-4 * 1e-6 * 2e4 * 0.5, 1e-21);
  EXPECT_LT(pec::yan_absorption_rate(1e-4, 1e-6, 2e4, 0.2, 0.4), 0.0);  // wetter pores give back
  const pec::Vec3<double> u = pec::yan_drift(1e-4, pec::Vec3<double>(0, 10.0, 0), 0.5, 0.02);
  EXPECT_DOUBLE_EQ(u.y, -2e-3);  // down the saturation gradient
  // at a dry front: capped at D / h
  EXPECT_DOUBLE_EQ(pec::yan_drift(1e-4, pec::Vec3<double>(0, 10.0, 0), 0.0, 0.02).y, -5e-3);
  EXPECT_DOUBLE_EQ(pec::yan_drift(1e-4, pec::Vec3<double>(), 0.5, 0.02).y, 0.0);
}

// Ren 2021: the solid holds exactly the absorbed volume (each fluid particle's share sums to
// one over its porous neighbours), and its pore pressure is Biot's at rest (theta = 0).
TEST(BaselinePasses, RenContentIsTheAbsorbedVolumeAndBiotPressure) {
  const pec::Scene scene = pec::load_scene(baseline_scene("ren2021"), "test");
  const pec::ParticleState out = cpu_after(wet_state(scene, 0.5), pec::SimParams::from_scene(scene),
                                           [](auto& b) { b.pore_pressure(); });
  const pec::CubicSpline<double> k(0.02);
  double held = 0, absorbed = 0;
  std::size_t touching = 0;
  for (std::size_t f = 0; f < out.size(); ++f) {
    if (out.kind[f] != kFluid) continue;
    double t = 0;
    for (std::size_t p = 0; p < out.size(); ++p)
      if (out.kind[p] == kSolid) t += k.W(norm(out.x[f] - out.x[p]));
    if (t > 0) absorbed += 0.5 * out.rest_volume[f], ++touching;
  }
  for (std::size_t p = 0; p < out.size(); ++p) {
    if (out.kind[p] != kSolid) continue;
    const double zeta = 0.6 * out.saturation[p];  // saturation = zeta / phi_0
    held += zeta * out.rest_volume[p];
    EXPECT_NEAR(out.pore_pressure[p], 2e4 * (zeta - 0.5 * out.dilation[p]), 1e-9);
  }
  EXPECT_GT(touching, 0u);
  EXPECT_NEAR(held, absorbed, 1e-14 * absorbed);
}

// Yan 2016: darcy_flux + update_saturation move S_f by dt sum_p D V_p F_fp (R_f - S_p), D =
// k rho psi_c / (eta phi_0) = 1e-9 * 1000 * 0.5 / (1e-3 * 0.6).
TEST(BaselinePasses, YanFickFluxByHand) {
  const pec::Scene scene = pec::load_scene(baseline_scene("yan2016"), "test");
  const pec::ParticleState s = wet_state(scene, 0.2);
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  b.build_neighbors();
  b.pore_pressure();
  pec::ParticleState mid;
  b.download(mid);  // the pores' saturations the flux reads
  const double dt = 1e-4;
  b.darcy_flux(dt);
  b.update_saturation(dt);
  pec::ParticleState out;
  b.download(out);
  const pec::CubicSpline<double> k(0.02);
  const double d = 1e-9 * 1000 * 0.5 / (1e-3 * 0.6);
  std::size_t checked = 0;
  for (std::size_t f = 0; f < mid.size(); ++f) {
    if (mid.kind[f] != kFluid) continue;
    double rate = 0;
    for (std::size_t p = 0; p < mid.size(); ++p) {
      if (mid.kind[p] != kSolid) continue;
      const pec::Vec3<double> r = mid.x[f] - mid.x[p];
      if (norm(r) >= 0.02) continue;
      rate += d * mid.rest_volume[p] * pec::laplacian_weight(r, k.gradW(r), 0.02) *
              (0.8 - mid.saturation[p]);
    }
    std::size_t g = 0;
    while (out.id[g] != mid.id[f]) ++g;
    const double expected = rate != 0 ? 0.2 + dt * rate : 0.2 - std::min(0.2, 0.1);  // release
    EXPECT_NEAR(out.saturation[g], expected, 1e-12) << "fluid id " << mid.id[f];
    checked += rate != 0;
  }
  EXPECT_GT(checked, 10u);
}

// Yan's coupling gives the solid what the absorbed fluid gains (momentum conserved to
// rounding); Ren's acts on the fluid alone, as the authors' does (the solid is unchanged).
TEST(BaselinePasses, MomentumOfEachCoupling) {
  for (const char* model : {"yan2016", "ren2021"}) {
    const pec::Scene scene = pec::load_scene(baseline_scene(model), "test");
    const pec::ParticleState s = wet_state(scene, 0.6);
    pec::cpu::CpuBackend<double> b;
    b.upload(s, pec::SimParams::from_scene(scene));
    b.build_neighbors();
    b.pore_pressure();
    pec::ParticleState before;
    b.download(before);
    b.darcy_momentum(1e-3);
    pec::ParticleState after;
    b.download(after);
    Vec3d p0, p1;
    double scale = 0, solid_change = 0;
    for (std::size_t i = 0; i < after.size(); ++i) {
      p0 += before.mass[i] * before.v[i];
      p1 += after.mass[i] * after.v[i];
      scale += before.mass[i] * norm(before.v[i]);
      if (after.kind[i] == kSolid)
        solid_change = std::max(solid_change, norm(after.v[i] - before.v[i]));
    }
    if (std::string(model) == "yan2016") {
      EXPECT_GT(solid_change, 1e-6);
      EXPECT_LT(norm(p1 - p0), 1e-13 * scale);
    } else {
      EXPECT_EQ(solid_change, 0.0);
      EXPECT_GT(norm(p1 - p0), 1e-6 * scale);  // what the one-sided coupling does not conserve
    }
  }
}

// Ren 2021's pressure solve: absorbed volume takes no part. A fully absorbed particle has no
// DFSPH factor; the reported compression counts it as the PEC solve does.
TEST(BaselinePasses, RenSolveIgnoresAbsorbedVolume) {
  const pec::Scene scene = pec::load_scene(baseline_scene("ren2021"), "test");
  const pec::ParticleState s = wet_state(scene, 1.0);
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  b.build_neighbors();
  b.compute_density();
  pec::ParticleState out;
  b.download(out);
  const pec::CubicSpline<double> k(0.02);
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out.kind[i] != kFluid) continue;
    EXPECT_EQ(out.factor[i], 0.0);
    double walls = 0;  // the sponge at its solid_pressure_factor 0.9; no free fluid at all
    for (std::size_t p = 0; p < out.size(); ++p)
      if (out.kind[p] == kSolid) walls += 0.9 * out.rest_volume[p] * k.W(norm(out.x[i] - out.x[p]));
    EXPECT_NEAR(out.density[i], walls, 1e-12);
  }
}

// Partly absorbed: each fluid particle counts its free share r = 0.6 of its own volume and of
// its fluid neighbours', the sponge 0.9 of its; the reductions count the compression as the
// PEC solve does (all the fluid, the sponge by its matrix weight (1 - phi) + phi r).
TEST(BaselinePasses, RenSolveCountsFreeSharesAndReportsPhysicalCompression) {
  const pec::Scene scene = pec::load_scene(baseline_scene("ren2021"), "test");
  const pec::ParticleState s = wet_state(scene, 0.4);
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  b.build_neighbors();
  b.compute_density();
  const pec::Reductions red = b.reduce();
  pec::ParticleState out;
  b.download(out);
  const pec::CubicSpline<double> k(0.02);
  double max_physical = -1;
  std::size_t near_sponge = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out.kind[i] != kFluid) continue;
    double ren = 0, physical = 0;
    bool sponge = false;
    for (std::size_t j = 0; j < out.size(); ++j) {
      const double r = norm(out.x[i] - out.x[j]);
      if (r >= 0.02) continue;
      const double vw = out.rest_volume[j] * k.W(r);
      const bool solid = out.kind[j] == kSolid;
      sponge |= solid;
      ren += (solid ? 0.9 : 0.6) * vw;
      physical += (solid ? 0.4 + 0.6 * 0.6 : 1.0) * vw;
    }
    EXPECT_NEAR(out.density[i], ren, 1e-12);
    EXPECT_GT(out.factor[i], 0.0);
    max_physical = std::max(max_physical, physical - 1);
    near_sponge += sponge;
  }
  EXPECT_GT(near_sponge, 0u);
  EXPECT_NEAR(red.max_density_error, max_physical, 1e-12);
}

}  // namespace

namespace {

// The baselines run on the CPU only: the CUDA backend says so at upload (skipped without a
// device).
TEST(CudaBaselines, CudaBackendRefusesABaselineModel) {
  std::unique_ptr<pec::Backend> cuda;
  try {
    cuda = pec::make_backend("cuda", pec::Precision::Double);
  } catch (const std::invalid_argument& e) {
    GTEST_SKIP() << e.what();
  }
  const pec::Scene scene = pec::load_scene(baseline_scene("ren2021"), "test");
  try {
    cuda->upload(pec::build_particles(scene), pec::SimParams::from_scene(scene));
    ADD_FAILURE() << "the CUDA backend accepted porous_model ren2021";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("CPU backend only"), std::string::npos) << e.what();
  }
}

}  // namespace
