// The cross-backend comparison: the harness itself on the CPU (runs everywhere), then the
// CUDA backend against the CPU reference pass by pass (skips without a GPU).

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>

#include "backend_cpu/cpu_backend.hpp"
#include "backend_cuda/device_query.hpp"
#include "core/pipeline.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"
#include "core/simulation.hpp"
#include "validation/cases/cases.hpp"
#include "validation/compare.hpp"
#include "validation/cross_states.hpp"

namespace {

using pec::Precision;
using pec::Vec3d;
using pec::validation::CrossOptions;
using pec::validation::CrossResult;
using pec::validation::FieldDiff;

bool have_gpu() { return pec::cuda::built_with_cuda() && pec::cuda::device_count() > 0; }

// The cross state of seed 2 with the z velocity of its last fluid particle (index k) NaN,
// uploaded to a CUDA backend in double.
struct NanVelocity {
  pec::validation::CrossState cross;
  std::size_t k;
  std::unique_ptr<pec::Backend> cuda;
};
NanVelocity plant_nan_velocity() {
  NanVelocity p{pec::validation::random_cross_state(2), 0, nullptr};
  pec::ParticleState& s = p.cross.state;
  p.k = s.size() - 1;
  while (s.kind[p.k] != static_cast<std::uint8_t>(pec::Kind::Fluid)) --p.k;
  s.v[p.k].z = NAN;
  p.cuda = pec::make_backend("cuda", Precision::Double);
  p.cuda->upload(s, pec::SimParams::from_scene(p.cross.scene));
  return p;
}

// Every (pass, field) within the limit, integer fields identical; returns the worst rel_l2.
double expect_within(const std::vector<FieldDiff>& diffs, double limit, const std::string& what) {
  double worst = 0;
  for (const FieldDiff& d : pec::validation::worst_per_field(diffs)) {
    EXPECT_LE(d.rel_l2, limit) << what << ": " << d.pass << "." << d.field << " max_abs "
                               << d.max_abs;
    EXPECT_EQ(d.mismatches, 0) << what << ": " << d.pass << "." << d.field;
    worst = std::max(worst, d.rel_l2);
  }
  return worst;
}

// update_saturation applies the rates darcy_flux computed; right after an upload, before any
// darcy_flux, there are none and it changes nothing (the CUDA backend used to size its rate
// array in darcy_flux only: update_saturation alone, as pec_bench times it, read outside it).
TEST(CrossCompare, UpdateSaturationBeforeAnyDarcyFluxChangesNothing) {
  const auto c = pec::validation::random_porous_state(1, true);
  std::vector<std::string> names = {"cpu"};
  if (have_gpu()) names.push_back("cuda");
  for (const std::string& name : names)
    for (const Precision p : {Precision::Double, Precision::Float}) {
      const auto b = pec::make_backend(name, p);
      b->upload(c.state, pec::SimParams::from_scene(c.scene));
      b->build_neighbors();  // may reorder the particles: the state before is read after it
      pec::ParticleState before, after;
      b->download(before);
      b->update_saturation(1e-3);
      b->synchronize();
      b->download(after);
      ASSERT_EQ(after.saturation.size(), before.saturation.size());
      for (std::size_t i = 0; i < after.saturation.size(); ++i)
        ASSERT_EQ(after.saturation[i], before.saturation[i]) << name << " entry " << i;
    }
}

// The rates darcy_flux leaves for update_saturation belong to particles, not to slots: a
// neighbour build that reorders the particles between the two passes changes nothing.
TEST(CrossCompare, AReorderBetweenDarcyFluxAndUpdateSaturationChangesNothing) {
  const auto c = pec::validation::random_porous_state(1, true);
  std::vector<std::string> names = {"cpu"};
  if (have_gpu()) names.push_back("cuda");
  for (const std::string& name : names)
    for (const Precision p : {Precision::Double, Precision::Float}) {
      pec::ParticleState result[2], moved;
      for (int reorder = 0; reorder < 2; ++reorder) {
        const auto b = pec::make_backend(name, p);
        if (auto* cpu = dynamic_cast<pec::cpu::CpuBackend<double>*>(b.get()))
          cpu->set_reorder_interval(1);
        if (auto* cpu = dynamic_cast<pec::cpu::CpuBackend<float>*>(b.get()))
          cpu->set_reorder_interval(1);
        b->upload(c.state, pec::SimParams::from_scene(c.scene));
        b->build_neighbors();
        b->pore_pressure();
        b->darcy_flux(1e-3);
        b->integrate(0.5, 0.5);  // moves the particles across cells
        if (reorder) {
          b->download(moved);
          b->build_neighbors();
        }
        b->update_saturation(1e-3);
        b->synchronize();
        b->download(result[reorder]);
      }
      ASSERT_NE(moved.id, result[1].id) << name << ": the build did not reorder";
      for (const FieldDiff& d : pec::validation::compare_states("p", result[0], result[1]))
        if (d.field == "saturation") EXPECT_EQ(d.max_abs, 0.0) << name;
      for (const FieldDiff& d : pec::validation::compare_states("p", c.state, result[0]))
        if (d.field == "saturation") EXPECT_GT(d.max_abs, 0.0) << name << ": nothing absorbed";
    }
}

TEST(CompareStates, MatchesParticlesByIdAndMeasuresTheDifference) {
  pec::ParticleState a;
  for (int i = 0; i < 4; ++i)
    a.push_back(pec::Vec3d(i, 0, 0), pec::Vec3d(1, 0, 0), 1.0, 1.0, pec::Kind::Fluid, 0);
  pec::ParticleState b = a;
  for (auto* f : {&b.x, &b.x_rest}) std::swap((*f)[0], (*f)[3]);  // the same particles,
  std::swap(b.id[0], b.id[3]);                                    // another order
  for (const FieldDiff& d : pec::validation::compare_states("p", a, b)) {
    EXPECT_EQ(d.max_abs, 0.0) << d.field;
    EXPECT_EQ(d.mismatches, 0) << d.field;
  }
  b.v[1].y = 3.0;  // |dv| = 3 on one particle of four with |v| = 1
  b.neighbor_count[2] = 7;
  for (const FieldDiff& d : pec::validation::compare_states("p", a, b)) {
    if (d.field == "velocity") {
      EXPECT_DOUBLE_EQ(d.max_abs, 3.0);
      EXPECT_DOUBLE_EQ(d.rel_l2, 3.0 / 2.0);
    }
    if (d.field == "neighbor_count") EXPECT_EQ(d.mismatches, 1);
  }
  b.id[1] = 99;
  EXPECT_THROW(pec::validation::compare_states("p", a, b), std::runtime_error);
}

// Two CPU backends that reorder at different builds sum neighbours in different orders:
// the harness must see only rounding, which makes it fit to judge the CUDA backend.
CrossResult cpu_against_itself(const pec::validation::CrossState& c) {
  pec::cpu::CpuBackend<double> ref, test;
  test.set_reorder_interval(1);
  ref.set_reorder_interval(0);
  CrossOptions o;
  o.rounds = 2;
  o.steps = 3;
  return pec::validation::cross_compare(ref, test, c.scene, c.state, o);
}

TEST(CrossCompare, CpuAgainstItselfWithAnotherParticleOrderAgreesToRounding) {
  const CrossResult r = cpu_against_itself(pec::validation::random_cross_state(3));
  EXPECT_EQ(r.passes.size(), 2 * 6 * 18u);  // position and the 17 fields besides id
  expect_within(r.passes, 1e-12, "cpu/cpu");
  ASSERT_EQ(r.growth.size(), 3u);
  EXPECT_LE(r.growth.back().v_rel_l2, 1e-12);
}

TEST(CrossCompare, MixtureCpuAgainstItselfWithAnotherParticleOrder) {
  const CrossResult r = cpu_against_itself(pec::validation::random_mixture_state(3));
  bool saw_transport = false, saw_fraction = false;
  for (const FieldDiff& d : r.passes) {
    saw_transport = saw_transport || d.pass == "phase_transport";
    saw_fraction = saw_fraction || d.field == "fraction";
  }
  EXPECT_TRUE(saw_transport);
  EXPECT_TRUE(saw_fraction);
  expect_within(r.passes, 1e-12, "cpu/cpu mixture");
  EXPECT_LE(r.growth.back().v_rel_l2, 1e-12);
}

TEST(CrossCompare, PorousCpuAgainstItselfWithAnotherParticleOrder) {
  for (const bool mixture : {false, true}) {
    const auto c = pec::validation::random_porous_state(3, mixture);
    const CrossResult r = cpu_against_itself(c);
    bool saw[5] = {false, false, false, false, false};
    for (const FieldDiff& d : r.passes) {
      saw[0] = saw[0] || d.pass == "solid_forces";
      saw[1] = saw[1] || d.pass == "darcy_momentum";
      saw[2] = saw[2] || d.field == "saturation";
      saw[3] = saw[3] || d.field == "pore_pressure";
      saw[4] = saw[4] || d.field == "damage";
    }
    for (const bool b : saw) EXPECT_TRUE(b) << c.name;
    expect_within(r.passes, 1e-12, "cpu/cpu " + c.name);
    EXPECT_LE(r.growth.back().v_rel_l2, 1e-12) << c.name;
  }
}

TEST(CrossCompare, PorousStateHasItsEdgeCases) {
  const auto c = pec::validation::random_porous_state(1, true);
  const pec::ParticleState& s = c.state;
  std::size_t broken = 0, dry = 0, full = 0, soaked_near = 0, handled = 0;
  for (std::size_t e = 0; e < s.bonds.size(); ++e) broken += s.bonds.broken[e];
  for (std::size_t i = 0; i < s.size(); ++i) {
    handled += s.handle[i] >= 0;
    if (s.kind[i] != static_cast<std::uint8_t>(pec::Kind::Fluid)) continue;
    const double held = s.saturation[2 * i] + s.saturation[2 * i + 1];
    dry += held == 0.0;
    full += held == 1.0;
    soaked_near += s.x[i].x > 0.18 && held > 0.0;  // within reach of the porous block
  }
  EXPECT_GT(broken, 0u);
  EXPECT_GT(dry, 0u);
  EXPECT_GT(full, 0u);
  EXPECT_GT(soaked_near, 0u);
  EXPECT_GT(handled, 0u);
  EXPECT_EQ(c.scene.solids.size(), 2u);
  EXPECT_TRUE(c.scene.solids[0].porous.active);
}

TEST(CrossCompare, RandomStateHasItsEdgeCases) {
  const auto c = pec::validation::random_cross_state(1);
  const pec::Vec3d hi = c.scene.domain_max;
  bool outside = false;
  for (const auto& x : c.state.x) outside = outside || x.x > hi.x;
  EXPECT_TRUE(outside);
  EXPECT_EQ(c.scene.boundaries.size(), 2u);
  EXPECT_TRUE(c.scene.boundaries[1].motion.active);
  EXPECT_EQ(c.scene.fluids.size(), 2u);
}

class CudaCross : public ::testing::TestWithParam<Precision> {};

TEST_P(CudaCross, EveryPassMatchesTheCpuOnThePlantedRandomState) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  const Precision p = GetParam();
  for (const int variant : {0, 1, 2, 3, 4}) {
    auto c = variant == 2   ? pec::validation::random_mixture_state(1)
             : variant >= 3 ? pec::validation::random_porous_state(1, variant == 4)
                            : pec::validation::random_cross_state(1, variant == 1);
    auto ref = pec::make_backend("cpu", p);
    auto test = pec::make_backend("cuda", p);
    CrossOptions o;
    o.rounds = 3;
    const CrossResult r = pec::validation::cross_compare(*ref, *test, c.scene, c.state, o);
    const double worst = expect_within(r.passes, pec::validation::cross_limit(p), c.name);
    std::printf("%s, %s: worst rel_l2 over every pass and field %.3e\n", c.name.c_str(),
                pec::precision_name(p), worst);
  }
}

TEST_P(CudaCross, FirstStepsOfEveryBuiltinSceneMatchTheCpu) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  const Precision p = GetParam();
  for (const auto& c : pec::validation::builtin_cross_states()) {
    auto ref = pec::make_backend("cpu", p);
    auto test = pec::make_backend("cuda", p);
    // Every pass of the first three steps, each from the reference's input; then five whole
    // steps run independently. In double they stay within the limit; in float the
    // difference grows by ~3x per step (the clamped density residual gamma* - 1 ~ 1e-4 is
    // computed from gamma ~ 1 at float resolution), so there it is reported, not bounded.
    CrossOptions o;
    o.rounds = 3;
    o.steps = 5;
    const CrossResult r = pec::validation::cross_compare(*ref, *test, c.scene, c.state, o);
    expect_within(r.passes, pec::validation::cross_limit(p), c.name);
    ASSERT_EQ(r.growth.size(), 5u);
    for (const auto& g : r.growth) {
      if (p == Precision::Double) {
        EXPECT_LE(g.x_rel_l2, 1e-10) << c.name << " step " << g.step;
        EXPECT_LE(g.v_rel_l2, 1e-10) << c.name << " step " << g.step;
      }
      std::printf("%s, %s, step %d: x rel_l2 %.2e, v rel_l2 %.2e\n", c.name.c_str(),
                  pec::precision_name(p), g.step, g.x_rel_l2, g.v_rel_l2);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Precisions, CudaCross,
                         ::testing::Values(Precision::Double, Precision::Float),
                         [](const auto& info) { return pec::precision_name(info.param); });

TEST(CudaBackend, ReductionsMatchTheCpu) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  auto c = pec::validation::random_cross_state(2);
  const auto params = pec::SimParams::from_scene(c.scene);
  auto ref = pec::make_backend("cpu", Precision::Double);
  auto test = pec::make_backend("cuda", Precision::Double);
  for (auto* b : {ref.get(), test.get()}) {
    b->upload(c.state, params, 0.5);
    b->build_neighbors();
    b->compute_density();
  }
  const pec::Reductions a = ref->reduce(), b = test->reduce();
  EXPECT_EQ(a.n_fluid, b.n_fluid);
  EXPECT_NEAR(a.fluid_mass, b.fluid_mass, 1e-12 * a.fluid_mass);
  EXPECT_NEAR(a.kinetic_energy, b.kinetic_energy, 1e-12 * a.kinetic_energy);
  EXPECT_NEAR(a.momentum.x, b.momentum.x, 1e-12);
  EXPECT_DOUBLE_EQ(a.max_speed, b.max_speed);
  EXPECT_DOUBLE_EQ(a.max_wall_speed, b.max_wall_speed);
  EXPECT_GT(b.max_wall_speed, 0.1);  // the paddle moves at t = 0.5
  EXPECT_NEAR(a.max_density_error, b.max_density_error, 1e-12);
  EXPECT_NEAR(a.avg_compression, b.avg_compression, 1e-12);
}

// The same at the size of a production scene, where the reduction's first stage has
// hundreds of blocks: the 2026-12-13 device soak reported a CUDA fluid mass of 61 % (108,800
// particles) and 13 % (627,552) of the CPU's for the same state, with the fluid count right.
TEST(CudaBackend, ReductionsMatchTheCpuOnALargeState) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  auto j = nlohmann::json::parse(*pec::builtin_scene_text("dam_break"));
  // 0.3 x the spacing: more particles than the 1024 x 256 threads of the first stage, so
  // threads of both stages combine several elements.
  j["spacing"] = 0.3 * j["spacing"].get<double>();
  const pec::Scene scene = pec::load_scene(j, "test");
  const pec::ParticleState state = pec::build_particles(scene);
  ASSERT_GT(state.size(), 1024u * 256u);
  const auto params = pec::SimParams::from_scene(scene);
  for (const auto prec : {Precision::Double, Precision::Float}) {
    auto ref = pec::make_backend("cpu", prec);
    auto test = pec::make_backend("cuda", prec);
    for (auto* b : {ref.get(), test.get()}) {
      b->upload(state, params);
      b->build_neighbors();
      b->compute_density();
    }
    const pec::Reductions a = ref->reduce(), b = test->reduce();
    const double tol = prec == Precision::Double ? 1e-12 : 1e-6;
    EXPECT_EQ(a.n_fluid, b.n_fluid);
    EXPECT_NEAR(a.fluid_mass, b.fluid_mass, tol * a.fluid_mass);
    EXPECT_NEAR(a.kinetic_energy, b.kinetic_energy, 1e-6 * a.kinetic_energy + 1e-300);
    EXPECT_NEAR(a.avg_compression, b.avg_compression, 1e-5);
  }
  // The guard scans every particle: a NaN planted in the first or the last fluid particle is
  // found (a grid-stride loop that kept only each thread's last element would miss the
  // first).
  std::size_t first = 0, last = state.size() - 1;
  while (state.kind[first] != static_cast<std::uint8_t>(pec::Kind::Fluid)) ++first;
  while (state.kind[last] != static_cast<std::uint8_t>(pec::Kind::Fluid)) --last;
  for (const std::size_t k : {first, last}) {
    pec::ParticleState s = state;
    s.v[k].x = NAN;
    auto test = pec::make_backend("cuda", Precision::Float);
    test->upload(s, params);
    const pec::NonFinite bad = test->find_non_finite();
    EXPECT_EQ(bad.index, static_cast<std::int64_t>(k));
    EXPECT_EQ(bad.field, "velocity");
  }
}

TEST(CudaBackend, NonFiniteGuardNamesTheFirstBadParticleAndField) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  auto c = pec::validation::random_cross_state(2);
  auto test = pec::make_backend("cuda", Precision::Float);
  test->upload(c.state, pec::SimParams::from_scene(c.scene));
  EXPECT_LT(test->find_non_finite().index, 0);
  pec::ParticleState s = c.state;
  std::size_t k = 0;
  while (s.kind[k] != static_cast<std::uint8_t>(pec::Kind::Fluid)) ++k;
  s.v[k].y = NAN;
  s.kappa[k + 5] = INFINITY;
  test->upload(s, pec::SimParams::from_scene(c.scene));
  const pec::NonFinite bad = test->find_non_finite();
  ASSERT_EQ(bad.index, static_cast<std::int64_t>(k));
  EXPECT_EQ(bad.field, "velocity");
  s.v[k].y = 200.0;  // above the scene's max_speed of 100 m/s
  test->upload(s, pec::SimParams::from_scene(c.scene));
  EXPECT_EQ(test->find_non_finite().field, "speed above max_speed");
}

TEST(CudaBackend, PipelineStopsNamingThePassOnTheDevice) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  auto c = pec::validation::random_cross_state(2);
  pec::ParticleState s = c.state;
  std::size_t k = 0;
  while (s.kind[k] != static_cast<std::uint8_t>(pec::Kind::Fluid)) ++k;
  s.rest_volume[k] = NAN;  // density becomes NaN in compute_density
  auto test = pec::make_backend("cuda", Precision::Double);
  test->upload(s, pec::SimParams::from_scene(c.scene));
  pec::Pipeline pipe(*test, c.scene);
  try {
    pipe.step(0.0, 1e-3);
    FAIL() << "no NonFiniteError";
  } catch (const pec::NonFiniteError& e) {
    EXPECT_EQ(e.pass, "compute_density") << e.what();
    EXPECT_EQ(e.particle_id, s.id[k]) << e.what();
  }
}

// The device's checks are read at the step's end: the check after the first pass names it
// and the planted particle.
TEST(CudaBackend, PipelineNamesTheFirstPassAndItsParticle) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  const NanVelocity planted = plant_nan_velocity();
  const pec::ParticleState& s = planted.cross.state;
  const std::size_t k = planted.k;
  pec::Backend* test = planted.cuda.get();
  pec::Pipeline pipe(*test, planted.cross.scene);
  ASSERT_EQ(pipe.pass_names().front(), "build_neighbors");
  try {
    pipe.step(0.0, 1e-3);
    FAIL() << "no NonFiniteError";
  } catch (const pec::NonFiniteError& e) {
    EXPECT_EQ(e.pass, "build_neighbors") << e.what();
    EXPECT_EQ(e.particle_id, s.id[k]) << e.what();
    EXPECT_NE(std::string(e.what()).find("velocity"), std::string::npos) << e.what();
  }
}

// A check that runs before a reorder is read after it (the check after `emit`, then
// build_neighbors): it names the particle by id, not by a position that has moved.
TEST(CudaBackend, StepChecksNameTheParticleByIdAcrossAReorder) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  const NanVelocity planted = plant_nan_velocity();
  const pec::ParticleState& s = planted.cross.state;
  const std::size_t k = planted.k;
  pec::Backend* test = planted.cuda.get();
  test->begin_step(2);
  test->end_pass(0, true);
  test->build_neighbors();
  test->end_pass(1, false);
  const pec::StepMarks m = test->end_step();
  pec::ParticleState after;
  test->download(after);
  ASSERT_NE(after.id[k], s.id[k]) << "the reorder left the particle where it was";
  EXPECT_EQ(m.bad_pass, 0);
  EXPECT_EQ(m.bad.index, -1);
  EXPECT_EQ(m.bad.id, s.id[k]);
  EXPECT_EQ(m.bad.field, "velocity");
  ASSERT_EQ(m.seconds.size(), 2u);
}

// Pass times on the device come from events (no wait after each pass): every pass is timed
// once a step, and together they fit inside the steps' wall time.
TEST(CudaBackend, PipelineTimesEveryPassOnTheDevice) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  auto j = nlohmann::json::parse(*pec::builtin_scene_text("hydrostatic_tank"));
  j["spacing"] = 0.04;
  const pec::Scene scene = pec::load_scene(j, "test");
  auto test = pec::make_backend("cuda", Precision::Double);
  test->upload(pec::build_particles(scene), pec::SimParams::from_scene(scene));
  pec::Pipeline pipe(*test, scene);
  const auto t0 = std::chrono::steady_clock::now();
  for (int n = 0; n < 3; ++n) pipe.step(n * 1e-3, 1e-3);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double sum = 0;
  for (const pec::PassTimer& t : pipe.timers()) {
    EXPECT_EQ(t.calls, 3) << t.name;
    EXPECT_GT(t.total_s, 0.0) << t.name;
    sum += t.total_s;
  }
  EXPECT_LE(sum, wall);
}

// The one-launch reduction's arrival counter is back at zero after every launch, whatever
// the type reduced last: the same state reduces to the same bits again and again.
TEST(CudaBackend, ReductionsRepeatBitForBit) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  auto c = pec::validation::random_cross_state(2);
  auto test = pec::make_backend("cuda", Precision::Double);
  test->upload(c.state, pec::SimParams::from_scene(c.scene));
  test->build_neighbors();
  test->compute_density();
  const pec::Reductions first = test->reduce();
  for (int n = 0; n < 20; ++n) {
    EXPECT_LT(test->find_non_finite().index, 0);
    const pec::Reductions again = test->reduce();
    EXPECT_EQ(again.fluid_mass, first.fluid_mass);
    EXPECT_EQ(again.kinetic_energy, first.kinetic_energy);
    EXPECT_EQ(again.avg_compression, first.avg_compression);
    EXPECT_EQ(again.n_fluid, first.n_fluid);
  }
}

// Fluid that leaves the domain is removed on the device as on the CPU (Kind::Removed, at
// rest where it left), frame by frame while the block falls out (tests/test_dfsph.cpp has
// the CPU's own test).
TEST(CudaBackend, FluidThatLeavesTheDomainIsRemovedAsOnTheCpu) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  const pec::Scene scene = pec::load_scene(nlohmann::json::parse(R"({
    "spacing": 0.01,
    "gravity": [0, -9.81, 0],
    "domain": {"min": [-0.05, -0.05, -0.05], "max": [0.1, 0.1, 0.1]},
    "time": {"end": 0.3, "frame_dt": 0.02, "dt": 0.002},
    "fluids": [{"shape": {"type": "box", "min": [0, 0, 0], "max": [0.04, 0.04, 0.04]}}]
  })"),
                                           "test");
  const auto frames = [&](const char* name) {
    const auto b = pec::make_backend(name, pec::Precision::Double);
    pec::Simulation sim(scene, *b, pec::build_particles(scene));
    std::vector<pec::ParticleState> out;
    sim.run({}, [&](const pec::ParticleState& s, const pec::FrameInfo&) { out.push_back(s); });
    return out;
  };
  const std::vector<pec::ParticleState> cpu = frames("cpu"), gpu = frames("cuda");
  ASSERT_EQ(cpu.size(), gpu.size());
  std::size_t partly = 0;  // frames with fluid both in and out of the domain
  for (std::size_t k = 0; k < cpu.size(); ++k) {
    const pec::ParticleState &c = cpu[k], &g = gpu[k];
    ASSERT_EQ(c.size(), g.size());
    std::vector<std::size_t> at(c.size());
    for (std::size_t i = 0; i < g.size(); ++i) at[g.id[i]] = i;
    for (std::size_t i = 0; i < c.size(); ++i) {
      const std::size_t j = at[c.id[i]];
      EXPECT_EQ(g.kind[j], c.kind[i]) << "frame " << k << " id " << c.id[i];
      EXPECT_LT(norm(g.x[j] - c.x[i]), 1e-10) << "frame " << k;
      EXPECT_LT(norm(g.v[j] - c.v[i]), 1e-9) << "frame " << k;
    }
    const std::size_t gone = c.count(pec::Kind::Removed);
    partly += gone > 0 && gone < c.size();
  }
  EXPECT_GT(partly, 0u);
  EXPECT_EQ(cpu.back().count(pec::Kind::Removed), cpu.back().size());
}

// Emitted layers join the state on the device (DeviceArray::append): over 60 steps of a jet
// falling into a tank, a layer about every 5 steps (arrays regrow, warm starts and lists are
// kept), the same particles as on the CPU at the same places, frame by frame, until before
// the jet lands (where the solver's chaotic growth of rounding would take over). Three
// states: single phase in a tank; two phases over a porous block (the mixture and porous
// arrays grow, the solid list and bond partners are rebuilt); an emitter alone (the state
// starts empty: the first layer's ids start at 0).
TEST(CudaBackend, EmittedLayersJoinTheStateAsOnTheCpu) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  const nlohmann::json base = nlohmann::json::parse(R"({
    "spacing": 0.01,
    "gravity": [0, -9.81, 0],
    "domain": {"min": [-0.05, -0.05, -0.05], "max": [0.15, 0.45, 0.15]},
    "time": {"end": 0.12, "frame_dt": 0.02, "dt": 0.002},
    "emitters": [{"center": [0.05, 0.2, 0.05], "radius": 0.02, "speed": 1.0, "end": 0.1}],
    "boundaries": [{"shape": {"type": "box_container", "min": [0, 0, 0], "max": [0.1, 0.4, 0.1]}}]
  })");
  nlohmann::json mixed = base;
  mixed["phases"] = {{{"name", "water"}, {"density", 1000.0}, {"viscosity", 1e-3}},
                     {{"name", "oil"}, {"density", 800.0}, {"viscosity", 0.05}}};
  mixed["emitters"][0]["center"] = {0.05, 0.3, 0.05};
  mixed["emitters"][0]["fractions"] = {{"water", 0.5}, {"oil", 0.5}};
  mixed["solids"] = {
      {{"name", "block"},
       {"density", 600.0},
       {"young", 1e5},
       {"shape", {{"type", "box"}, {"min", {0.02, 0.0, 0.02}}, {"max", {0.08, 0.03, 0.08}}}},
       {"porous", {{"porosity", 0.5}, {"permeability", 1e-9}}}}};
  nlohmann::json alone = base;
  alone.erase("boundaries");
  const auto frames = [](const pec::Scene& scene, const char* name) {
    const auto b = pec::make_backend(name, pec::Precision::Double);
    pec::Simulation sim(scene, *b, pec::build_particles(scene));
    std::vector<pec::ParticleState> out;
    sim.run({}, [&](const pec::ParticleState& s, const pec::FrameInfo&) { out.push_back(s); });
    return out;
  };
  for (const auto& [what, j] :
       {std::pair{"tank", base}, std::pair{"mixture over a porous block", mixed},
        std::pair{"emitter alone", alone}}) {
    const pec::Scene scene = pec::load_scene(j, "test");
    const std::vector<pec::ParticleState> cpu = frames(scene, "cpu"), gpu = frames(scene, "cuda");
    ASSERT_EQ(cpu.size(), gpu.size()) << what;
    for (std::size_t k = 0; k < cpu.size(); ++k) {
      const pec::ParticleState &c = cpu[k], &g = gpu[k];
      ASSERT_EQ(c.size(), g.size()) << what << ", frame " << k;
      std::map<std::int64_t, std::size_t> at;
      for (std::size_t i = 0; i < g.size(); ++i) at[g.id[i]] = i;
      for (std::size_t i = 0; i < c.size(); ++i) {
        ASSERT_EQ(at.count(c.id[i]), 1u) << what << ", frame " << k << " id " << c.id[i];
        const std::size_t j = at[c.id[i]];
        EXPECT_EQ(g.kind[j], c.kind[i]) << what << ", frame " << k << " id " << c.id[i];
        EXPECT_LT(norm(g.x[j] - c.x[i]), 1e-9) << what << ", frame " << k << " id " << c.id[i];
        EXPECT_LT(norm(g.v[j] - c.v[i]), 1e-8) << what << ", frame " << k << " id " << c.id[i];
        EXPECT_NEAR(g.pressure[j], c.pressure[i], 1e-6 * (1 + std::abs(c.pressure[i])))
            << what << ", frame " << k << " id " << c.id[i];
        for (std::size_t q = 0; q < c.fraction.size() / c.size(); ++q)
          EXPECT_NEAR(g.fraction[j * c.n_phases + q], c.fraction[i * c.n_phases + q], 1e-10)
              << what << ", frame " << k << " id " << c.id[i];
      }
    }
    // 0.1 s at 1 m/s: 10 spacings, 10 layers of 13 (2 spacings' radius)
    EXPECT_EQ(cpu.back().count(pec::Kind::Fluid), 10u * 13u) << what;
  }
}

// Backend::occupied (the emitters' slot test) gives the CPU's flags on the device in the same
// precision: slots half a clearance from a particle and slots on a particle's path relative
// to them (each must be filled), slots within a few rounding steps of the clearance (where a
// contracted sum of squares would decide otherwise on the device), moving or not, random
// ones, and none for the particles marked removed.
TEST(CudaBackend, OccupiedSlotsMatchTheCpu) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  auto c = pec::validation::random_cross_state(3);
  for (std::size_t i = 3; i < c.state.size(); i += 5)
    c.state.kind[i] = static_cast<std::uint8_t>(pec::Kind::Removed);
  const auto params = pec::SimParams::from_scene(c.scene);
  const double clearance = 0.9 * c.scene.spacing, horizon = 2e-3;
  std::vector<Vec3d> points, slot_v;
  std::vector<std::size_t> planted;  // slots that a kept particle fills
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto velocity = [&] { return Vec3d(u(rng) - 0.5, u(rng) - 1.5, u(rng) - 0.5); };
  for (std::size_t i = 0; i < c.state.size(); i += 7) {
    const bool kept = c.state.kind[i] != static_cast<std::uint8_t>(pec::Kind::Removed);
    if (kept) planted.push_back(points.size());
    points.push_back(c.state.x[i] + Vec3d(0.5 * clearance, 0, 0));
    slot_v.push_back(velocity());
    for (const double e : {-4e-7, -1e-7, 0.0, 1e-7, 4e-7}) {
      points.push_back(c.state.x[i] + (clearance * (1 + e)) * Vec3d(0.6, 0.8, 0.0));
      slot_v.push_back(i % 2 ? Vec3d() : velocity());
    }
    // On the particle's path relative to the slot, halfway through the horizon, and within a
    // few roundings of the clearance from that path's midpoint, normal to it (where the
    // closest point is inside the step and contracted products would decide otherwise).
    if (kept) planted.push_back(points.size());
    const Vec3d vs = velocity(), w = c.state.v[i] - vs;
    const Vec3d mid = c.state.x[i] + (0.5 * horizon) * w;
    points.push_back(mid);
    slot_v.push_back(vs);
    const Vec3d a = std::abs(w.x) < 0.9 * norm(w) ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
    const Vec3d normal = cross(w, a) / norm(cross(w, a));
    for (const double e : {-4e-7, -1e-7, 0.0, 1e-7, 4e-7}) {
      points.push_back(mid + (clearance * (1 + e)) * normal);
      slot_v.push_back(vs);
    }
    points.push_back(c.state.x[i] + Vec3d(0, 0.5 * clearance, 0));  // moving with the particle
    slot_v.push_back(c.state.v[i]);
    if (kept) planted.push_back(points.size() - 1);
  }
  const Vec3d lo = c.scene.domain_min, hi = c.scene.domain_max;
  for (int k = 0; k < 500; ++k) {
    points.push_back(lo +
                     Vec3d(u(rng) * (hi.x - lo.x), u(rng) * (hi.y - lo.y), u(rng) * (hi.z - lo.z)));
    slot_v.push_back(velocity());
  }
  points.push_back(hi + Vec3d(1, 1, 1));  // nothing there
  slot_v.push_back(Vec3d());
  for (const Precision p : {Precision::Double, Precision::Float}) {
    auto ref = pec::make_backend("cpu", p);
    ref->upload(c.state, params, 0.0);
    const std::vector<std::uint8_t> want = ref->occupied(points, slot_v, horizon, clearance);
    for (const std::size_t s : planted) EXPECT_EQ(want[s], 1) << pec::precision_name(p) << " " << s;
    EXPECT_EQ(want.back(), 0);
    auto test = pec::make_backend("cuda", p);
    test->upload(c.state, params, 0.0);
    test->build_neighbors();  // reorders the particles: the flags must not depend on it
    EXPECT_EQ(test->occupied(points, slot_v, horizon, clearance), want) << pec::precision_name(p);
    EXPECT_TRUE(test->occupied({}, {}, horizon, clearance).empty());
  }
}

TEST(CudaBackend, RunsEveryBuiltinSceneEndToEnd) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  const char* env = std::getenv("PEC_BINARY");
  const std::string bin = env ? env : PEC_BINARY;
  for (const auto& c : pec::validation::builtin_cross_states()) {
    const auto out = std::filesystem::temp_directory_path() / ("pec_cuda_run_" + c.name);
    std::filesystem::remove_all(out);
    const std::string cmd = bin + " run " + c.name +
                            " --backend cuda --precision float --frames 3 --out " + out.string() +
                            " --quiet > /dev/null 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    EXPECT_TRUE(std::filesystem::exists(out / "summary.json")) << c.name;
    EXPECT_TRUE(std::filesystem::exists(out / "stats.csv")) << c.name;
    std::ifstream f(out / "summary.json");
    const std::string text((std::istreambuf_iterator<char>(f)), {});
    EXPECT_NE(text.find("\"cuda\""), std::string::npos) << text.substr(0, 400);
    std::filesystem::remove_all(out);
  }
}

// Device memory running out is an error naming the pass and the array, in the library and
// as exit code 3 from the CLI, never a crash. The card is filled first (DeviceMemoryHold), so
// this holds on a card of any size.
TEST(CudaBackend, OutOfMemoryIsAClearError) {
  if (!have_gpu()) GTEST_SKIP() << pec::cuda::device_summary();
  const pec::Scene scene = pec::load_scene(
      nlohmann::json::parse(*pec::builtin_scene_text("sponge_soak")), "builtin:sponge_soak");
  const pec::ParticleState state = pec::build_particles(scene);
  {
    const auto backend = pec::make_backend("cuda", pec::Precision::Double);
    const pec::cuda::DeviceMemoryHold hold(std::size_t(2) << 20);
    ASSERT_GT(hold.held(), 0u);
    try {
      backend->upload(state, pec::SimParams::from_scene(scene));
      FAIL() << "upload into a full card did not fail";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("CUDA out of memory in pass 'upload'"),
                std::string::npos)
          << e.what();
    }
  }
  // The CLI in another process, with room for its context and not for 4M particles.
  const auto dir = std::filesystem::temp_directory_path() / "pec_cuda_oom";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  nlohmann::json big = {
      {"name", "big"},
      {"spacing", 0.004},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {0.7, 0.7, 0.7}}}},
      {"time", {{"end", 0.01}}},
      {"fluids",
       {{{"name", "water"},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.64, 0.64, 0.64}}}}}}}};
  std::ofstream(dir / "big.json") << big.dump();
  const pec::cuda::DeviceMemoryHold hold(std::size_t(1) << 30);
  const char* env = std::getenv("PEC_BINARY");
  const std::string cmd = std::string(env ? env : PEC_BINARY) + " run '" +
                          (dir / "big.json").string() +
                          "' --backend cuda --steps 1 --quiet --out '" + (dir / "out").string() +
                          "' > /dev/null 2> '" + (dir / "err.txt").string() + "'";
  const int st = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(st)) << cmd;
  EXPECT_EQ(WEXITSTATUS(st), 3) << cmd;
  std::ifstream f(dir / "err.txt");
  const std::string err((std::istreambuf_iterator<char>(f)), {});
  EXPECT_NE(err.find("CUDA out of memory in pass"), std::string::npos) << err;
  std::filesystem::remove_all(dir);
}

}  // namespace
