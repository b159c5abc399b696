// The multiphase mixture (issue 4): its formulas against hand-computed values, the passes'
// conservation of phase volume and momentum, the Sec. 5.2 correction, scene keys and
// emitters. The validation cases (phase_conservation, ...) run in tests below at CI size.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "backend_cpu/cpu_backend.hpp"
#include "backend_cuda/device_query.hpp"
#include "core/kernels.hpp"
#include "core/physics/mixture.hpp"
#include "core/pipeline.hpp"
#include "core/scene/emitter.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"
#include "core/simulation.hpp"
#include "tests/scene_errors.hpp"
#include "validation/cases/cases.hpp"

namespace {

using nlohmann::json;
using pec::Vec3d;

TEST(MixtureFormulas, HandComputedValues) {
  const double a[2] = {0.25, 0.75}, rho[2] = {1000, 3000};
  // rho_m = 0.25 * 1000 + 0.75 * 3000
  EXPECT_DOUBLE_EQ(pec::mixture_density(a, rho, 2), 2500.0);
  // beta = (1 - d) / rho_m + d (0.25 / 1000 + 0.75 / 3000), d = 0.5
  const double beta = pec::pressure_mobility(a, rho, 2, 0.5);
  EXPECT_NEAR(beta, 0.5 / 2500 + 0.5 * (0.25e-3 + 0.25e-3), 1e-18);
  // f_k = (1 - d) + d rho_m / rho_k; sum alpha rho f = rho_m; sum alpha s = 1
  const double f0 = pec::phase_pressure_factor(2500.0, 1000.0, 0.5);
  const double f1 = pec::phase_pressure_factor(2500.0, 3000.0, 0.5);
  EXPECT_DOUBLE_EQ(f0, 0.5 + 1.25);
  EXPECT_NEAR(a[0] * rho[0] * f0 + a[1] * rho[1] * f1, 2500.0, 1e-9);
  const double s0 = pec::phase_pressure_share(2500.0, beta, 1000.0, 0.5);
  const double s1 = pec::phase_pressure_share(2500.0, beta, 3000.0, 0.5);
  EXPECT_NEAR(a[0] * s0 + a[1] * s1, 1.0, 1e-14);
  // No drift: every phase takes the mixture's acceleration and the solve sees rho_m.
  EXPECT_DOUBLE_EQ(pec::phase_pressure_share(2500.0, 1 / 2500.0, 1000.0, 0.0), 1.0);
  EXPECT_NEAR(1.0 / pec::pressure_mobility(a, rho, 2, 0.0), 2500.0, 1e-9);
}

TEST(MixtureFormulas, PairFluxesAreAntisymmetricInVolume) {
  const Vec3d xi(0.001, 0.002, -0.003), xj(0.011, -0.004, 0.002);
  const pec::CubicSpline<double> k(0.02);
  const double vi = 1e-6, vj = 2e-6, dt = 1e-3;
  const Vec3d fi(0.1, -0.2, 0.05), fj(-0.3, 0.1, 0.2);
  const double dij = pec::drift_fraction_change(dt, vj, fi, fj, k.gradW(xi - xj));
  const double dji = pec::drift_fraction_change(dt, vi, fj, fi, k.gradW(xj - xi));
  EXPECT_NE(dij, 0.0);
  EXPECT_DOUBLE_EQ(vi * dij, -vj * dji);
  const double D = 1e-3;
  const double gij =
      pec::diffusion_fraction_change(dt, D, vj, 0.7, 0.2, xi - xj, k.gradW(xi - xj), 0.02);
  const double gji =
      pec::diffusion_fraction_change(dt, D, vi, 0.2, 0.7, xj - xi, k.gradW(xj - xi), 0.02);
  EXPECT_LT(gij, 0.0);  // the richer particle loses
  EXPECT_DOUBLE_EQ(vi * gij, -vj * gji);
}

// A pair's changes over three phases: the dominant phase (the most volume in the pair) closes
// the sum, so the changes sum to zero as the additions round, each phase keeps the pair's
// antisymmetry in V alpha, and the closing phase's change is its own formula's (exact
// arithmetic; here in double to rounding). The mixtures' velocities are the volume averages.
TEST(MixtureFormulas, ThePairsDominantPhaseClosesTheSum) {
  const Vec3d xi(0.001, 0.002, -0.003), xj(0.011, -0.004, 0.002);
  const pec::CubicSpline<double> kern(0.02);
  const double Vi = 1e-6, Vj = 2e-6, dt = 1e-3, D = 1e-4, h = 0.02;
  // Phase 1 has the pair's largest sum (1.05), though j's own largest fraction is phase 0's.
  const double ai[3] = {0.1, 0.7, 0.2}, aj[3] = {0.45, 0.35, 0.2};
  const Vec3d ui[3] = {{0.4, -0.1, 0.2}, {0.1, 0.05, -0.3}, {-0.2, 0.3, 0.1}};
  const Vec3d uj[3] = {{-0.1, 0.2, 0.0}, {0.3, -0.2, 0.1}, {0.05, 0.1, -0.4}};
  Vec3d vi, vj;
  for (int k = 0; k < 3; ++k) vi += ai[k] * ui[k], vj += aj[k] * uj[k];
  double dij[3], dji[3];
  pec::pair_fraction_changes(dt, D, true, Vj, ai, ui, vi, aj, uj, vj, xi - xj, kern.gradW(xi - xj),
                             h, 3, dij);
  pec::pair_fraction_changes(dt, D, true, Vi, aj, uj, vj, ai, ui, vi, xj - xi, kern.gradW(xj - xi),
                             h, 3, dji);
  EXPECT_EQ(dij[1], -(dij[0] + dij[2]));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(Vi * dij[k], -Vj * dji[k], 1e-18) << k;
  const double own =
      pec::drift_fraction_change(dt, Vj, ai[1] * (ui[1] - vi), aj[1] * (uj[1] - vj),
                                 kern.gradW(xi - xj)) +
      pec::diffusion_fraction_change(dt, D, Vj, ai[1], aj[1], xi - xj, kern.gradW(xi - xj), h);
  EXPECT_NEAR(dij[1], own, 1e-12 * std::abs(own));
  EXPECT_NE(own, 0.0);
}

TEST(MixtureFormulas, DragKeepsMomentumAndRelaxesLightPhasesFaster) {
  const double a[2] = {0.5, 0.5}, rho[2] = {1000, 3000};
  Vec3d vk[2] = {Vec3d(1, 0, 0), Vec3d(-1, 0.5, 0)};
  const double p0x = a[0] * rho[0] * vk[0].x + a[1] * rho[1] * vk[1].x;
  const double p0y = a[0] * rho[0] * vk[0].y + a[1] * rho[1] * vk[1].y;
  const Vec3d u0 = vk[0] - vk[1];
  const Vec3d v = pec::interphase_drag(a, rho, vk, 2, 2000.0, 1e-3, 0.02);
  EXPECT_NEAR(a[0] * rho[0] * vk[0].x + a[1] * rho[1] * vk[1].x, p0x, 1e-12);
  EXPECT_NEAR(a[0] * rho[0] * vk[0].y + a[1] * rho[1] * vk[1].y, p0y, 1e-12);
  const Vec3d vm = a[0] * vk[0] + a[1] * vk[1];
  EXPECT_NEAR(norm(v - vm), 0.0, 1e-14);  // returns the new mixture velocity
  EXPECT_LT(norm(vk[0] - vk[1]), norm(u0));
  // A long step takes the phases to one velocity: the momentum-weighted one.
  Vec3d wk[2] = {Vec3d(1, 0, 0), Vec3d(-1, 0, 0)};
  pec::interphase_drag(a, rho, wk, 2, 2000.0, 1e6, 0.02);
  EXPECT_NEAR(wk[0].x, (500.0 - 1500.0) / 2000.0, 1e-6);
  EXPECT_NEAR(wk[1].x, wk[0].x, 1e-6);
}

json mixing_scene(double drift, double diffusion) {
  return {
      {"name", "mix"},
      {"spacing", 0.01},
      {"gravity", {0, 0, 0}},
      {"domain", {{"min", {-0.1, -0.1, -0.1}}, {"max", {0.2, 0.2, 0.2}}}},
      {"time", {{"end", 0.1}, {"frame_dt", 0.05}, {"dt", 1e-3}}},
      {"phases",
       {{{"name", "water"}, {"density", 1000}},
        {{"name", "oil"}, {"density", 800}, {"viscosity", 0.01}}}},
      {"mixture", {{"drift", drift}, {"diffusion", diffusion}}},
      {"fluids",
       {{{"name", "blob"},
         {"fractions", {{"water", 0.6}, {"oil", 0.4}}},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.06, 0.06, 0.06}}}}}}},
  };
}

// Total momentum of the phases, sum_i sum_k alpha_ik rho_k V_i v_ik.
Vec3d phase_momentum(const pec::ParticleState& s, const std::vector<double>& rho) {
  Vec3d p;
  const int K = s.n_phases;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int k = 0; k < K; ++k)
      p += s.fraction[i * K + k] * rho[k] * s.rest_volume[i] * s.phase_velocity[i * K + k];
  return p;
}

// A free blob in zero gravity with random phase velocities and random fractions: every pass
// of the mixture step conserves each phase's volume and the total momentum to rounding.
TEST(MixturePasses, FreeBlobConservesPhaseVolumeAndMomentum) {
  const pec::Scene scene = pec::load_scene(mixing_scene(1.0, 1e-4), "test");
  pec::ParticleState s = pec::build_particles(scene);
  ASSERT_EQ(s.n_phases, 2);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1), a(0, 1);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double w = a(rng);
    s.fraction[2 * i] = w;
    s.fraction[2 * i + 1] = 1 - w;
    s.mass[i] = (w * 1000 + (1 - w) * 800) * s.rest_volume[i];
    for (int k = 0; k < 2; ++k) s.phase_velocity[2 * i + k] = 0.05 * Vec3d(u(rng), u(rng), u(rng));
    s.v[i] = w * s.phase_velocity[2 * i] + (1 - w) * s.phase_velocity[2 * i + 1];
  }
  const std::vector<double> rho = {1000, 800};
  const Vec3d p0 = phase_momentum(s, rho);
  double scale = 0;
  for (std::size_t i = 0; i < s.size(); ++i) scale += s.mass[i] * norm(s.v[i]);
  std::vector<double> vol0(2, 0.0);
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int k = 0; k < 2; ++k) vol0[k] += s.rest_volume[i] * s.fraction[2 * i + k];

  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  pec::Pipeline pipe(b, scene, pec::first_free_id(s));
  const auto names = pipe.pass_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "phase_transport"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "density_phase_split"), names.end());
  for (int step = 0; step < 20; ++step) pipe.step(step * 1e-3, 1e-3);
  pec::ParticleState out;
  b.download(out);
  const Vec3d p1 = phase_momentum(out, rho);
  EXPECT_LT(norm(p1 - p0), 1e-12 * scale) << "momentum drift " << norm(p1 - p0);
  for (int k = 0; k < 2; ++k) {
    double vol = 0;
    for (std::size_t i = 0; i < out.size(); ++i)
      vol += out.rest_volume[i] * out.fraction[2 * i + k];
    EXPECT_NEAR(vol, vol0[k], 1e-13 * vol0[k]);
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_GE(out.fraction[2 * i], 0.0);
    EXPECT_GE(out.fraction[2 * i + 1], 0.0);
    EXPECT_NEAR(out.fraction[2 * i] + out.fraction[2 * i + 1], 1.0, 1e-13);
    // the mass follows the fractions, the mixture velocity is the volume average
    const double rho_m = out.fraction[2 * i] * 1000 + out.fraction[2 * i + 1] * 800;
    EXPECT_NEAR(out.mass[i], rho_m * out.rest_volume[i], 1e-15 * out.mass[i]);
    const Vec3d vm = out.fraction[2 * i] * out.phase_velocity[2 * i] +
                     out.fraction[2 * i + 1] * out.phase_velocity[2 * i + 1];
    EXPECT_LT(norm(vm - out.v[i]), 1e-12);
  }
}

// Sec. 5.2: a particle whose outflow would take a fraction below zero is flagged and keeps
// its fractions; the transport of the others still conserves volume.
TEST(MixturePasses, CorrectionFlagsParticlesThatWouldGoNegative) {
  const pec::Scene scene = pec::load_scene(mixing_scene(1.0, 0.0), "test");
  pec::ParticleState s = pec::build_particles(scene);
  // Oil only in one particle, with a drift so strong that it would leave in one step.
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.fraction[2 * i] = 1, s.fraction[2 * i + 1] = 0;
    s.phase_velocity[2 * i] = s.phase_velocity[2 * i + 1] = s.v[i] = Vec3d();
  }
  const std::size_t c = s.size() / 2;
  s.fraction[2 * c] = 0.5, s.fraction[2 * c + 1] = 0.5;
  s.phase_velocity[2 * c + 1] = Vec3d(50, 0, 0);
  s.phase_velocity[2 * c] = Vec3d(-50, 0, 0);
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  b.build_neighbors();
  b.compute_density();
  b.phase_transport(1e-3);
  pec::ParticleState out;
  b.download(out);
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out.id[i] != static_cast<std::int64_t>(c)) continue;
    EXPECT_DOUBLE_EQ(out.fraction[2 * i + 1], 0.5);  // flagged: no transport
    // its drift went back to the mass-averaged velocity: momentum kept
    EXPECT_NEAR(out.phase_velocity[2 * i].x, (0.5 * 1000 * -50 + 0.5 * 800 * 50) / 900.0, 1e-9);
    EXPECT_NEAR(out.phase_velocity[2 * i + 1].x, out.phase_velocity[2 * i].x, 1e-12);
  }
  double oil = 0;
  for (std::size_t i = 0; i < out.size(); ++i) oil += out.fraction[2 * i + 1];
  EXPECT_NEAR(oil, 0.5, 1e-15);
}

TEST(MixturePasses, OnePhaseSceneRunsNoMixturePass) {
  json j = mixing_scene(1.0, 0.0);
  j.erase("phases");
  j.erase("mixture");
  j["fluids"][0].erase("fractions");
  const pec::Scene scene = pec::load_scene(j, "test");
  pec::cpu::CpuBackend<double> b;
  pec::Pipeline pipe(b, scene);
  for (const std::string& n : pipe.pass_names()) EXPECT_EQ(n.find("phase"), std::string::npos) << n;
  // A single entry in "phases" is one phase too.
  json one = mixing_scene(1.0, 0.0);
  one["phases"] = {{{"name", "water"}, {"density", 1000}}};
  one["fluids"][0]["fractions"] = {{"water", 1.0}};
  const pec::Scene s1 = pec::load_scene(one, "test");
  EXPECT_EQ(s1.phase_count(), 1);
  EXPECT_DOUBLE_EQ(s1.fluids[0].density, 1000.0);
  const pec::ParticleState p1 = pec::build_particles(s1);
  EXPECT_TRUE(p1.fraction.empty());
}

using pec::test::expect_scene_error;

TEST(MixtureScene, BadKeysNameThePathAndTheRule) {
  json j = mixing_scene(1.0, 0.0);
  j["fluids"][0]["fractions"] = {{"water", 0.6}, {"oil", 0.3}};
  expect_scene_error(j, "fluids[0].fractions", "must sum to 1");
  j["fluids"][0]["fractions"] = {{"water", 0.6}, {"tar", 0.4}};
  expect_scene_error(j, "fluids[0].fractions.tar", "no phase named 'tar' (phases: water, oil)");
  j["fluids"][0]["fractions"] = {{"water", 1.5}, {"oil", 0.0}};
  expect_scene_error(j, "fluids[0].fractions.water", "[0, 1]");
  j = mixing_scene(1.0, 0.0);
  j["fluids"][0]["density"] = 1000;
  expect_scene_error(j, "fluids[0].density", "set by the phases");
  j = mixing_scene(1.0, 0.0);
  j["fluids"][0].erase("fractions");
  expect_scene_error(j, "fluids[0].fractions", "exactly one of");
  j = mixing_scene(1.0, 0.0);
  j["mixture"]["drift"] = 1.5;
  expect_scene_error(j, "mixture.drift", "[0, 1]");
  j = mixing_scene(1.0, 0.0);
  j["mixture"]["relaxation_time"] = 0;
  expect_scene_error(j, "mixture.relaxation_time", "(0, inf)");
  j = mixing_scene(1.0, 0.0);
  j["mixture"]["speed"] = 0;
  expect_scene_error(j, "mixture.speed", "allowed here");
  j = mixing_scene(1.0, 0.0);
  j["phases"][1]["density"] = -800;
  expect_scene_error(j, "phases[1].density", "(0, inf)");
  j["phases"][1]["density"] = 800;
  j["phases"][1]["name"] = "water";
  expect_scene_error(j, "phases[1].name", "names two phases");
  j = mixing_scene(1.0, 0.0);
  for (int k = 0; k < 4; ++k)
    j["phases"].push_back({{"name", "p" + std::to_string(k)}, {"density", 1}});
  expect_scene_error(j, "phases", "needs 1 to 4 phases, got 6");
  j = mixing_scene(1.0, 0.0);
  j.erase("phases");
  expect_scene_error(j, "mixture", "needs \"phases\"");
  j.erase("mixture");
  expect_scene_error(j, "fluids[0].fractions", "needs top-level \"phases\"");
}

json emitter_scene() {
  json j = mixing_scene(1.0, 0.0);
  j["fluids"] = json::array();
  j["gravity"] = {0, -9.81, 0};
  j["emitters"] = {{{"name", "nozzle"},
                    {"center", {0.05, 0.15, 0.05}},
                    {"direction", {0, -2, 0}},
                    {"radius", 0.02},
                    {"speed", 1.0},
                    {"start", 0.0},
                    {"end", 0.05},
                    {"fractions", {{"water", 0.25}, {"oil", 0.75}}}}};
  return j;
}

TEST(Emitter, LayersOnADiscAtTheSpacing) {
  const pec::Scene scene = pec::load_scene(emitter_scene(), "test");
  ASSERT_EQ(scene.emitters.size(), 1u);
  EXPECT_NEAR(scene.emitters[0].direction.y, -1.0, 1e-15);  // normalised
  EXPECT_DOUBLE_EQ(scene.emitters[0].density, 0.25 * 1000 + 0.75 * 800);
  pec::EmitterState e(scene, 100);
  // 1 m/s for 0.025 s = 2.5 spacings: two layers, 0.5 spacing left over.
  const pec::ParticleState a = e.emit(0.0, 0.025);
  // disc of radius 2 spacings: lattice points with i^2 + j^2 <= 4: 13
  EXPECT_EQ(a.size(), 2u * 13u);
  EXPECT_EQ(a.id.front(), 100);
  EXPECT_EQ(a.id.back(), 125);
  EXPECT_NEAR(e.travel()[0], 0.005, 1e-12);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.kind[i], static_cast<std::uint8_t>(pec::Kind::Fluid));
    EXPECT_EQ(a.material[i], 0);  // no fluid bodies: the emitter's material is the first
    EXPECT_NEAR(a.v[i].y, -1.0, 1e-15);
    EXPECT_DOUBLE_EQ(a.fraction[2 * i + 1], 0.75);
    // the first layer has travelled one spacing further along -y than the second
    EXPECT_NEAR(a.x[i].y, a.x[0].y + (i / 13 == 0 ? 0.0 : 0.01), 1e-12);
  }
  // After its end it stops: 0.05 s total = 5 spacings.
  const pec::ParticleState b = e.emit(0.025, 0.5);
  EXPECT_EQ(b.size(), 3u * 13u);
  EXPECT_EQ(e.emit(0.525, 0.1).size(), 0u);
}

TEST(Emitter, RunAddsParticlesThatConserveWhatTheyBring) {
  const pec::Scene scene = pec::load_scene(emitter_scene(), "test");
  const pec::ParticleState initial = pec::build_particles(scene);
  EXPECT_EQ(initial.count(pec::Kind::Fluid), 0u);
  auto backend = pec::make_backend("cpu", pec::Precision::Double);
  pec::Simulation sim(scene, *backend, initial);
  std::size_t last = 0;
  double oil = 0;
  sim.run({}, [&](const pec::ParticleState& s, const pec::FrameInfo& f) {
    last = f.red.n_fluid;
    if (!f.red.phase_volume.empty()) oil = f.red.phase_volume[1];
    std::vector<std::int64_t> ids = s.id;
    std::sort(ids.begin(), ids.end());
    EXPECT_EQ(std::adjacent_find(ids.begin(), ids.end()), ids.end()) << "duplicate ids";
  });
  EXPECT_EQ(last, 5u * 13u);
  EXPECT_NEAR(oil, 0.75 * 5 * 13 * 1e-6, 1e-15);
}

// Particle-steps per second counts the particles each step moved: a scene that emitters grow
// is not timed at its initial (here empty) size.
TEST(Emitter, RunTotalsCountTheParticlesEveryStepMoved) {
  json j = emitter_scene();
  j["time"] = {{"end", 0.08}, {"frame_dt", 0.005}, {"dt", 0.005}};  // a frame after every step
  const pec::Scene scene = pec::load_scene(j, "test");
  const pec::ParticleState initial = pec::build_particles(scene);
  auto backend = pec::make_backend("cpu", pec::Precision::Double);
  pec::Simulation sim(scene, *backend, initial);
  double moved = 0;
  sim.run({}, [&](const pec::ParticleState& s, const pec::FrameInfo& f) {
    if (f.frame > 0) moved += double(s.size());
  });
  const pec::RunTotals& tot = sim.totals();
  ASSERT_EQ(tot.steps, 16);
  EXPECT_GT(moved, double(initial.size()) * 16 + 5 * 13);  // the emitted layers are in it
  EXPECT_EQ(tot.particle_steps, moved);
}

TEST(Emitter, BackendRefusesIdsThatAreNotNew) {
  json j = emitter_scene();
  j["fluids"] = mixing_scene(1.0, 0.0)["fluids"];
  const pec::Scene scene = pec::load_scene(j, "test");
  pec::ParticleState s = pec::build_particles(scene);
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(scene));
  pec::EmitterState e(scene, 0);  // ids from 0: the blob has them already
  const pec::ParticleState layer = e.emit(0.0, 0.02);
  ASSERT_GT(layer.size(), 0u);
  EXPECT_THROW(b.add_particles(layer), std::invalid_argument);
}

// An added particle of a body the scene does not have, or a layer whose arrays are not all
// its size, is refused as at upload (ParticleState::check_bodies, check_layer_sizes): the
// material indexes the backend's tables, and a short array would be read past its end.
TEST(Emitter, BackendRefusesALayerOfABodyTheSceneLacksOrOutOfStep) {
  json j = emitter_scene();
  j["fluids"] = mixing_scene(1.0, 0.0)["fluids"];
  const pec::Scene scene = pec::load_scene(j, "test");
  const pec::ParticleState s = pec::build_particles(scene);
  pec::EmitterState e(scene, s.size());
  const pec::ParticleState layer = e.emit(0.0, 0.02);
  ASSERT_GT(layer.size(), 0u);
  auto refused = [&](const pec::ParticleState& bad, const std::string& what) {
    pec::cpu::CpuBackend<double> b;
    b.upload(s, pec::SimParams::from_scene(scene));
    try {
      b.add_particles(bad);
      ADD_FAILURE() << what << ": accepted";
    } catch (const std::invalid_argument& err) {
      EXPECT_NE(std::string(err.what()).find(what), std::string::npos) << err.what();
    }
  };
  pec::ParticleState foreign = layer;
  foreign.material[0] = 99;
  refused(foreign, "belongs to body 99");
  pec::ParticleState short_one = layer;
  short_one.mass.pop_back();
  refused(short_one, "not all sized for its");
  pec::cpu::CpuBackend<double> b;  // the layer as emitted is taken
  b.upload(s, pec::SimParams::from_scene(scene));
  EXPECT_NO_THROW(b.add_particles(layer));
}

// The same refusal on the CUDA backend (skipped without a device).
TEST(Emitter, CudaRefusesALayerOfABodyTheSceneLacks) {
  if (!(pec::cuda::built_with_cuda() && pec::cuda::device_count() > 0))
    GTEST_SKIP() << pec::cuda::device_summary();
  json j = emitter_scene();
  j["fluids"] = mixing_scene(1.0, 0.0)["fluids"];
  const pec::Scene scene = pec::load_scene(j, "test");
  const pec::ParticleState s = pec::build_particles(scene);
  pec::EmitterState e(scene, s.size());
  pec::ParticleState layer = e.emit(0.0, 0.02);
  ASSERT_GT(layer.size(), 0u);
  layer.material[0] = 99;
  auto b = pec::make_backend("cuda", pec::Precision::Double);
  b->upload(s, pec::SimParams::from_scene(scene));
  try {
    b->add_particles(layer);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& err) {
    EXPECT_NE(std::string(err.what()).find("belongs to body 99"), std::string::npos) << err.what();
  }
}

// A slot with a particle closer than 0.9 spacings stays empty (core/physics/emitter_slots.hpp):
// one fluid particle 0.3 spacings from the layer's centre slot blocks that slot and its +x
// neighbour (0.7 spacings), not the others (1.04 spacings and more); a removed particle
// blocks nothing. The ids stay consecutive and the count of blocked slots adds up.
TEST(Emitter, LeavesTheSlotsThatAParticleFillsEmpty) {
  json j = emitter_scene();  // a wall body, so that a Boundary particle has a material
  j["boundaries"] = {
      {{"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {0.1, 0.1, 0.1}}}}}};
  const pec::Scene scene = pec::load_scene(j, "test");
  const double dx = scene.spacing;
  // 1.5 spacings in the first step: one layer half a spacing below the nozzle's centre
  const Vec3d centre = scene.emitters[0].center + 0.5 * dx * scene.emitters[0].direction;
  for (const auto kind : {pec::Kind::Fluid, pec::Kind::Boundary, pec::Kind::Removed}) {
    pec::ParticleState s;
    s.n_phases = scene.phase_count();
    s.push_back(centre + Vec3d(0.3 * dx, 0, 0), Vec3d(), 1e-3, 1e-6, kind, 0);
    s.id[0] = 0;
    s.fraction = {0.25, 0.75};
    s.phase_velocity.assign(2, Vec3d());
    pec::cpu::CpuBackend<double> b;
    b.upload(s, pec::SimParams::from_scene(scene));
    pec::EmitterState e(scene, 1);
    const pec::ParticleState layer =
        e.emit(0.0, 0.015,
               [&](const std::vector<Vec3d>& p, const std::vector<Vec3d>& v, double horizon,
                   double clearance) {
                 EXPECT_DOUBLE_EQ(clearance, 0.9 * dx);
                 EXPECT_DOUBLE_EQ(horizon, 0.015);
                 EXPECT_EQ(v.size(), p.size());
                 for (const Vec3d& u : v) EXPECT_DOUBLE_EQ(norm(u - Vec3d(0, -1, 0)), 0.0);
                 return b.occupied(p, v, horizon, clearance);
               });
    EXPECT_TRUE(b.occupied({}, {}, 0.015, 0.9 * dx).empty());
    const std::size_t blocked = kind == pec::Kind::Removed ? 0 : 2;
    ASSERT_EQ(layer.size(), 13u - blocked);
    EXPECT_EQ(e.blocked_slots(), static_cast<std::int64_t>(blocked));
    EXPECT_EQ(layer.id.back(), static_cast<std::int64_t>(layer.size()));
    for (std::size_t i = 0; i < layer.size() && blocked > 0; ++i)
      EXPECT_GE(norm(layer.x[i] - s.x[0]), 0.9 * dx - 1e-12) << i;
  }
}

// A slot counts as filled when a particle comes closer than the clearance within the step,
// both moving at their present velocities: fluid 1.5 spacings below the layer rising at
// 1 m/s meets the layer (leaving downward at 1 m/s) within the 15 ms step and blocks the
// slot it crosses, not those a spacing beside its path; the same particle falling faster
// than the layer, or rising 1.5 spacings beside the disc's edge, blocks nothing; falling at
// 0.5 m/s the layer closes 0.75 spacings on it within the step (0.75 left: blocked), at
// 0.8 m/s only 0.3 (1.2 left: free; the path's closest point is its end, not beyond).
TEST(Emitter, LeavesTheSlotsThatAParticleWillFillWithinTheStepEmpty) {
  const pec::Scene scene = pec::load_scene(emitter_scene(), "test");
  const double dx = scene.spacing, dt = 0.015;
  const Vec3d centre = scene.emitters[0].center + 0.5 * dx * scene.emitters[0].direction;
  struct Case {
    Vec3d x, v;
    std::size_t blocked;
  };
  for (const Case& c : {Case{centre - Vec3d(0, 1.5 * dx, 0), Vec3d(0, 1, 0), 1},
                        Case{centre - Vec3d(0, 1.5 * dx, 0), Vec3d(0, -2, 0), 0},
                        Case{centre - Vec3d(0, 1.5 * dx, 0), Vec3d(0, -0.5, 0), 1},
                        Case{centre - Vec3d(0, 1.5 * dx, 0), Vec3d(0, -0.8, 0), 0},
                        Case{centre + Vec3d(3.5 * dx, -1.5 * dx, 0), Vec3d(0, 1, 0), 0}}) {
    pec::ParticleState s;
    s.n_phases = scene.phase_count();
    s.push_back(c.x, c.v, 1e-3, 1e-6, pec::Kind::Fluid, 0);
    s.id[0] = 0;
    s.fraction = {0.25, 0.75};
    s.phase_velocity.assign(2, c.v);
    for (const pec::Precision p : {pec::Precision::Double, pec::Precision::Float}) {
      auto b = pec::make_backend("cpu", p);
      b->upload(s, pec::SimParams::from_scene(scene));
      pec::EmitterState e(scene, 1);
      const pec::ParticleState layer =
          e.emit(0.0, dt,
                 [&](const std::vector<Vec3d>& q, const std::vector<Vec3d>& v, double horizon,
                     double clearance) { return b->occupied(q, v, horizon, clearance); });
      EXPECT_EQ(e.blocked_slots(), static_cast<std::int64_t>(c.blocked))
          << c.v.y << " " << pec::precision_name(p);
      EXPECT_EQ(layer.size(), 13u - c.blocked);
      for (std::size_t i = 0; i < layer.size() && c.blocked > 0; ++i)
        EXPECT_GT(norm(layer.x[i] - centre), 0.5 * dx) << i;  // the centre slot is the one
    }
  }
}

// Two nozzles open at once in the same place do not fill each other's slots: the second
// emitter's layer is left out where the first one's already is.
TEST(Emitter, TwoNozzlesInOnePlaceDoNotOverlap) {
  json j = emitter_scene();
  j["emitters"].push_back(j["emitters"][0]);
  j["emitters"][1]["name"] = "second";
  const pec::Scene scene = pec::load_scene(j, "test");
  pec::EmitterState e(scene, 0);
  const pec::ParticleState layer = e.emit(0.0, 0.015);
  EXPECT_EQ(layer.size(), 13u);
  EXPECT_EQ(e.blocked_slots(), 13);
}

TEST(Emitter, BadEmitterKeys) {
  json j = emitter_scene();
  j["emitters"][0]["radius"] = 0.001;
  expect_scene_error(j, "emitters[0].radius", "[0.005, inf), got 0.001");
  j = emitter_scene();
  j["emitters"][0]["center"] = {5, 0, 0};
  expect_scene_error(j, "emitters[0].center", "inside the domain");
  j = emitter_scene();
  j["emitters"][0]["end"] = -1;
  expect_scene_error(j, "emitters[0].end", "[0, inf), got -1");
  j = emitter_scene();
  j["emitters"][0]["direction"] = {0, 0, 0};
  expect_scene_error(j, "emitters[0].direction", "non-zero");
}

TEST(MixtureCases, MeetTheirLimitsAtCiSize) {
  pec::validation::CaseOptions opt;
  opt.quick = true;
  for (auto run : {pec::validation::run_phase_conservation, pec::validation::run_phase_bounds,
                   pec::validation::run_separation, pec::validation::run_diffusion}) {
    const pec::validation::CaseResult r = run(opt);
    EXPECT_TRUE(r.passed) << r.name << ": " << r.note;
    for (const auto& [k, lim] : r.limits) EXPECT_LT(r.metrics.at(k), lim) << r.name << " " << k;
  }
}

}  // namespace
