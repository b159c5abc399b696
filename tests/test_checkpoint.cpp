// Checkpoints (issue 10): a run resumed from a checkpoint continues bit-identically on the
// CPU backend in double, and the reader turns every damaged file into a clear error.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "backend_cpu/cpu_backend.hpp"
#include "backend_cuda/device_query.hpp"
#include "core/backend.hpp"
#include "core/io/checkpoint.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"
#include "core/simulation.hpp"
#include "tests/cli_helpers.hpp"
#include "validation/compare.hpp"

namespace {

pec::Scene builtin(const std::string& name) {
  return pec::load_scene(nlohmann::json::parse(*pec::builtin_scene_text(name)), "builtin:" + name);
}

// The state after `steps` steps: straight, or resumed from the checkpoint taken at `split`
// (sent through the byte format, so the file round trip is part of what is compared), on
// the CPU in double or on the backend `make` builds.
using MakeBackend = std::function<std::unique_ptr<pec::Backend>()>;
pec::ParticleState run(
    const pec::Scene& scene, std::int64_t steps, std::int64_t split,
    const MakeBackend& make = [] { return std::make_unique<pec::cpu::CpuBackend<double>>(); }) {
  const pec::ParticleState initial = pec::build_particles(scene);
  std::string bytes;
  if (split > 0) {
    const auto b = make();
    pec::Simulation sim(scene, *b, initial);
    pec::RunOptions o;
    o.steps = split;
    o.checkpoint_every = split;
    sim.run(
        o, [](const pec::ParticleState&, const pec::FrameInfo&) {},
        [&](const pec::Checkpoint& c) { bytes = pec::serialize_checkpoint(c); });
  }
  const auto b = make();
  pec::Simulation sim(scene, *b, initial);
  if (split > 0) sim.resume(pec::parse_checkpoint(bytes, "test"));
  pec::RunOptions o;
  o.steps = steps;
  pec::ParticleState last;
  sim.run(o, [&](const pec::ParticleState& s, const pec::FrameInfo&) { last = s; });
  return last;
}

void expect_identical(const pec::ParticleState& a, const pec::ParticleState& b,
                      const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  const auto fa = a.fields(), fb = b.fields();
  ASSERT_EQ(fa.size(), fb.size()) << what;
  EXPECT_EQ(std::memcmp(a.x.data(), b.x.data(), a.size() * sizeof(pec::Vec3d)), 0) << what;
  for (std::size_t k = 0; k < fa.size(); ++k)
    EXPECT_EQ(std::memcmp(fa[k].data, fb[k].data, fa[k].bytes(a.size())), 0)
        << what << ": field " << fa[k].name << " differs";
  EXPECT_EQ(a.bonds.broken, b.bonds.broken) << what;
  EXPECT_EQ(a.bonds.plastic, b.bonds.plastic) << what;
}

TEST(Checkpoint, ResumeContinuesBitIdenticallyWithEmitterAndMixture) {
  const pec::Scene scene = builtin("syrup_pour");  // emitter layers, two phases
  expect_identical(run(scene, 60, 0), run(scene, 60, 25), "syrup_pour");
}

// A resumed run's totals are its own: the steps it took and the particles they moved (the
// emitters keep adding), so its rates are not inflated by the steps before the checkpoint.
TEST(Checkpoint, AResumedRunCountsItsOwnStepsAndParticleSteps) {
  const pec::Scene scene = builtin("syrup_pour");
  const pec::ParticleState initial = pec::build_particles(scene);
  auto totals = [&](std::int64_t steps, std::string* bytes, const std::string& from) {
    pec::cpu::CpuBackend<double> b;
    pec::Simulation sim(scene, b, initial);
    if (!from.empty()) sim.resume(pec::parse_checkpoint(from, "test"));
    pec::RunOptions o;
    o.steps = steps;
    o.checkpoint_every = bytes ? steps : 0;
    sim.run(
        o, [](const pec::ParticleState&, const pec::FrameInfo&) {},
        [&](const pec::Checkpoint& c) {
          if (bytes) *bytes = pec::serialize_checkpoint(c);
        });
    return sim.totals();
  };
  std::string bytes;
  const pec::RunTotals first = totals(25, &bytes, "");
  const pec::RunTotals whole = totals(60, nullptr, "");
  const pec::RunTotals rest = totals(60, nullptr, bytes);
  EXPECT_EQ(rest.steps, 60);
  EXPECT_EQ(rest.run_steps, 35);
  EXPECT_GT(whole.particle_steps, 60.0 * double(initial.size()));  // the emitter adds
  EXPECT_EQ(rest.particle_steps, whole.particle_steps - first.particle_steps);
  EXPECT_GT(first.run_sim_time, 0.0);
  EXPECT_EQ(first.run_sim_time, first.sim_time);  // from t = 0
  EXPECT_DOUBLE_EQ(rest.run_sim_time, whole.sim_time - first.sim_time);
}

// A checkpoint resumed with a scene edited since (same name, a wall body fewer) is a clear
// error naming the particle and the body, not an index past the scene's tables in a pass.
TEST(Checkpoint, ResumeWithAnEditedSceneIsAClearError) {
  const pec::Scene scene = builtin("dam_break");
  ASSERT_FALSE(scene.boundaries.empty());
  pec::Checkpoint c;
  c.scene = scene.name;
  c.state = pec::build_particles(scene);
  pec::Scene edited = scene;
  edited.boundaries.pop_back();
  const auto message = [&](const pec::Scene& sc, const pec::Checkpoint& cp) -> std::string {
    pec::cpu::CpuBackend<double> b;
    pec::Simulation sim(sc, b, pec::build_particles(sc));
    try {
      sim.resume(cp);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message(scene, c), "");
  const std::string m = message(edited, c);
  EXPECT_NE(m.find("boundaries, which has " + std::to_string(edited.boundaries.size())),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("edited"), std::string::npos) << m;
  c.state.kind[0] = 7;
  EXPECT_NE(message(scene, c).find("has kind 7"), std::string::npos);
}

// Any state a backend is handed, not only a resumed one: a body index outside the scene's
// tables is refused at upload, before a pass reads a table with it. On every backend built.
TEST(Checkpoint, UploadRefusesABodyIndexOutsideTheScene) {
  const pec::Scene scene = builtin("dam_break");
  const pec::SimParams params = pec::SimParams::from_scene(scene);
  pec::ParticleState s = pec::build_particles(scene);
  std::size_t wall = 0;
  while (s.kind[wall] != static_cast<std::uint8_t>(pec::Kind::Boundary)) ++wall;
  s.material[wall] = static_cast<std::int32_t>(scene.boundaries.size());
  std::vector<std::string> backends = {"cpu"};
  if (pec::cuda::built_with_cuda() && pec::cuda::device_count() > 0) backends.push_back("cuda");
  for (const std::string& name : backends) {
    auto b = pec::make_backend(name, pec::Precision::Double);
    try {
      b->upload(s, params, 0.0);
      ADD_FAILURE() << name << " took a wall of body " << s.material[wall];
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("belongs to body " + std::to_string(s.material[wall]) +
                                           " of the scene's boundaries"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(Checkpoint, ResumeContinuesBitIdenticallyWithPorousSolid) {
  const pec::Scene scene = builtin("sponge_soak");  // bonds, handles, saturation, swelling
  expect_identical(run(scene, 24, 0), run(scene, 24, 11), "sponge_soak");
}

// The bounded warm start keeps two totals (kappa, kappa_prior): both must travel.
TEST(Checkpoint, ResumeContinuesBitIdenticallyWithTheBoundedWarmStart) {
  for (const char* name : {"sponge_soak", "syrup_pour"}) {
    pec::Scene scene = builtin(name);
    scene.solver.warm_start_mode = pec::WarmStart::Bounded;
    scene.solver.warm_start_factor = 0.9;
    const pec::ParticleState straight = run(scene, 30, 0);
    expect_identical(straight, run(scene, 30, 13), name);
    double largest_prior = 0;
    for (std::size_t i = 0; i < straight.size(); ++i)
      largest_prior = std::max(largest_prior, straight.kappa_prior[i]);
    EXPECT_GT(largest_prior, 0.0) << name << ": the prior was never written";
  }
}

// The solver-limited step's factor is run state: a resume that dropped it would take the
// full CFL step where the straight run still took a shortened one.
TEST(Checkpoint, ResumeContinuesBitIdenticallyWithAShortenedStep) {
  pec::Scene scene = builtin("dam_break");
  scene.solver.max_iterations = 8;  // every solve takes all 8, more than half: it shrinks
  scene.solver.density_tolerance = 1e-9;
  const pec::ParticleState straight = run(scene, 12, 0);
  expect_identical(straight, run(scene, 12, 5), "dam_break, 8 iterations");
  scene.time.solver_limited = false;
  const pec::ParticleState unlimited = run(scene, 12, 0);
  EXPECT_NE(
      std::memcmp(straight.x.data(), unlimited.x.data(), straight.size() * sizeof(pec::Vec3d)), 0)
      << "the step was never shortened";
}

// The last step's iteration count travels too: resumed after a step that took the whole cap,
// the factor shrinks after the first step; after a short one, it does not.
TEST(Checkpoint, AResumedRunJudgesItsFirstStepWithTheStoredIterations) {
  pec::Scene scene = builtin("hydrostatic_tank");
  scene.time.frame_dt = 1.0;  // no step shortened to meet a frame time
  scene.time.end = 2.0;
  scene.solver.max_iterations = 1000;  // its own solves take far less than a quarter
  const pec::ParticleState initial = pec::build_particles(scene);
  pec::Checkpoint c;
  {
    pec::cpu::CpuBackend<double> b;
    pec::Simulation sim(scene, b, initial);
    pec::RunOptions o;
    o.steps = 3;
    o.checkpoint_every = 3;
    sim.run(
        o, [](const pec::ParticleState&, const pec::FrameInfo&) {},
        [&](const pec::Checkpoint& k) {
          c = pec::parse_checkpoint(pec::serialize_checkpoint(k), "t");
        });
  }
  auto second_step = [&](std::int64_t stored) {
    pec::Checkpoint k = c;
    k.solver_scale = 0.5;
    k.last_density_iterations = stored;
    pec::cpu::CpuBackend<double> b;
    pec::Simulation sim(scene, b, initial);
    sim.resume(k);
    pec::RunOptions o;
    o.steps = 5;
    double dt = 0;  // the last step's: the second after the resume
    sim.run(o, [&](const pec::ParticleState&, const pec::FrameInfo& f) { dt = f.dt; });
    return dt;
  };
  const double after_long = second_step(scene.solver.max_iterations), after_short = second_step(0);
  EXPECT_LT(after_long, 0.9 * after_short) << after_long << " vs " << after_short;
}

// The baseline porous models too: nothing they keep between passes (Ren's held mass, read by
// the pressure coupling before pore_pressure) outlives the state.
TEST(Checkpoint, ResumeContinuesBitIdenticallyWithBaselineModels) {
  for (const pec::PorousModel m : {pec::PorousModel::Ren2021, pec::PorousModel::Yan2016}) {
    pec::Scene scene = builtin("sponge_soak");
    scene.porous_model = m;
    expect_identical(run(scene, 24, 0), run(scene, 24, 11), pec::porous_model_name(m));
  }
}

// In float too: a checkpoint holds the float run's rest positions rounded, so nothing the
// upload derives may come from them (the bond weights are stored, not recomputed; a
// recomputation made the CUDA float resume drift by 1 % in velocity within 13 steps).
TEST(Checkpoint, FloatResumeContinuesBitIdenticallyWithPorousSolid) {
  const pec::Scene scene = builtin("sponge_soak");
  const MakeBackend make = [] { return std::make_unique<pec::cpu::CpuBackend<float>>(); };
  expect_identical(run(scene, 24, 0, make), run(scene, 24, 11, make), "sponge_soak float");
}

// The CUDA backend resumes too: its kernels gather in a fixed order and its sort is stable
// on (cell, id), so a resumed run sees the same particle order and sums; the bound allows
// float rounding should a reduction's order ever depend on the launch.
TEST(Checkpoint, CudaResumeContinuesWithinRounding) {
  if (pec::cuda::device_count() == 0) GTEST_SKIP() << pec::cuda::device_summary();
  const pec::Scene scene = builtin("sponge_soak");
  for (const auto prec : {pec::Precision::Double, pec::Precision::Float}) {
    const MakeBackend make = [prec] { return pec::make_backend("cuda", prec); };
    const pec::ParticleState a = run(scene, 24, 0, make), b = run(scene, 24, 11, make);
    const double bound = prec == pec::Precision::Double ? 1e-10 : 1e-4;
    for (const auto& d : pec::validation::compare_states("resume", a, b)) {
      EXPECT_LE(d.rel_l2, bound) << d.field
                                 << (prec == pec::Precision::Double ? " double" : " float");
      EXPECT_EQ(d.mismatches, 0) << d.field;
      if (d.max_abs > 0)
        std::printf("cuda resume %s: %s max_abs %.3g rel_l2 %.3g\n",
                    prec == pec::Precision::Double ? "double" : "float", d.field.c_str(), d.max_abs,
                    d.rel_l2);
    }
  }
}

TEST(Checkpoint, RoundTripKeepsEveryField) {
  pec::Checkpoint c;
  c.scene = "s";
  c.time = 0.25;
  c.step = 7;
  c.next_frame = 3;
  c.travel = {0.001, 0.002};
  c.next_id = 99;
  c.neighbor_builds = 5;
  c.solver_scale = 0.25;
  c.last_density_iterations = 37;
  c.state = pec::build_particles(builtin("sponge_soak"));
  const pec::Checkpoint d = pec::parse_checkpoint(pec::serialize_checkpoint(c), "test");
  EXPECT_EQ(d.scene, "s");
  EXPECT_EQ(d.time, 0.25);
  EXPECT_EQ(d.step, 7);
  EXPECT_EQ(d.next_frame, 3);
  EXPECT_EQ(d.travel, c.travel);
  EXPECT_EQ(d.next_id, 99);
  EXPECT_EQ(d.neighbor_builds, 5);
  EXPECT_EQ(d.solver_scale, 0.25);
  EXPECT_EQ(d.last_density_iterations, 37);
  expect_identical(c.state, d.state, "round trip");
  EXPECT_EQ(d.state.bonds.partner, c.state.bonds.partner);
  EXPECT_EQ(d.state.bonds.reverse, c.state.bonds.reverse);
  EXPECT_EQ(d.state.bonds.rest_length, c.state.bonds.rest_length);
  EXPECT_EQ(d.state.bonds.weighted_volume, c.state.bonds.weighted_volume);
  EXPECT_EQ(d.state.bonds.dilation_weight, c.state.bonds.dilation_weight);
  EXPECT_EQ(d.state.bonds.shear_weight, c.state.bonds.shear_weight);
  EXPECT_FALSE(c.state.bonds.dilation_weight.empty());
}

void expect_rejected(const std::string& bytes, const std::string& says) {
  try {
    pec::parse_checkpoint(bytes, "'f'");
    FAIL() << "accepted; expected: " << says;
  } catch (const pec::CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
  }
}

TEST(Checkpoint, DamagedFilesAreClearErrors) {
  pec::Checkpoint c;
  c.scene = "s";
  c.state = pec::build_particles(builtin("sponge_soak"));
  const std::string good = pec::serialize_checkpoint(c);
  expect_rejected("", "not a pecsph checkpoint");
  expect_rejected("PECCKPT", "not a pecsph checkpoint");
  expect_rejected(good.substr(0, good.size() / 2), "truncated");
  expect_rejected(good + "x", "truncated or extended");
  std::string flipped = good;
  flipped[flipped.size() / 2] ^= 0x10;
  expect_rejected(flipped, "checksum mismatch");
  std::string version = good;
  version[8] = 7;
  expect_rejected(version, "format version 7");
  // A consistent checksum over an inconsistent state (a forged or buggy writer): the
  // arrays' sizes are checked too.
  pec::Checkpoint bad = c;
  bad.state.mass.pop_back();
  expect_rejected(pec::serialize_checkpoint(bad), "mass has");
  bad = c;
  bad.state.bonds.partner[0] = 1 << 30;
  expect_rejected(pec::serialize_checkpoint(bad), "does not exist");
  for (double scale : {0.0, 1.0 / 128, 2.0, std::nan("")}) {
    bad = c;
    bad.solver_scale = scale;
    expect_rejected(pec::serialize_checkpoint(bad), "solver_scale outside [1/64, 1]");
  }
  for (std::int64_t it : {std::int64_t(-1), std::int64_t(1) << 31}) {
    bad = c;
    bad.last_density_iterations = it;
    expect_rejected(pec::serialize_checkpoint(bad), "last_density_iterations outside");
  }
}

TEST(Checkpoint, FilesAreWrittenAtomicallyAndReadBack) {
  const auto dir = std::filesystem::temp_directory_path() / "pec_checkpoint_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  pec::Checkpoint c;
  c.scene = "s";
  c.step = 3;
  c.state = pec::build_particles(builtin("syrup_pour"));
  pec::write_checkpoint(dir / "checkpoint.pec", c);
  EXPECT_FALSE(std::filesystem::exists(dir / "checkpoint.pec.tmp"));
  EXPECT_EQ(pec::read_checkpoint(dir / "checkpoint.pec").step, 3);
  EXPECT_THROW(pec::read_checkpoint(dir / "missing.pec"), pec::CheckpointError);
  std::filesystem::remove_all(dir);
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// stats.csv without its wall_s column (the only one that differs between runs).
std::string stats_without_wall(const std::filesystem::path& p) {
  std::istringstream in(slurp(p));
  std::string line, out;
  while (std::getline(in, line)) {
    std::vector<std::string> cols;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cols.push_back(c);
    for (std::size_t k = 0; k < cols.size(); ++k)
      if (k != 3) out += cols[k] + ",";
    out += "\n";
  }
  return out;
}

TEST(Checkpoint, CliResumeWritesTheSameFramesAndStatsAsOneRun) {
  namespace fs = std::filesystem;
  const fs::path dir = fresh_dir("pec_cli_resume");
  const std::string pec = tiny_run(dir, 0.2);
  ASSERT_EQ(sh(pec + "--out '" + (dir / "one").string() + "'"), 0);
  ASSERT_EQ(sh(pec + "--steps 17 --checkpoint-every 17 --out '" + (dir / "two").string() + "'"), 0);
  ASSERT_TRUE(fs::exists(dir / "two" / "checkpoint.pec"));
  ASSERT_EQ(sh(pec + "--resume '" + (dir / "two").string() + "'"), 0);
  std::size_t frames = 0;
  for (const auto& e : fs::directory_iterator(dir / "one" / "frames")) {
    const fs::path other = dir / "two" / "frames" / e.path().filename();
    ASSERT_TRUE(fs::exists(other)) << other;
    EXPECT_EQ(slurp(e.path()), slurp(other)) << e.path().filename();
    ++frames;
  }
  EXPECT_EQ(frames, 11u);
  EXPECT_EQ(stats_without_wall(dir / "one" / "stats.csv"),
            stats_without_wall(dir / "two" / "stats.csv"));
  // Another scene's checkpoint, or a damaged one, is refused with exit code 2.
  std::ofstream(dir / "bad.pec") << "not a checkpoint";
  EXPECT_EQ(sh(pec + "--resume '" + (dir / "bad.pec").string() + "'"), 2);
  fs::remove_all(dir);
}

// The guard stops a run whose particle passes the scene's speed limit: exit code 3, the pass
// and the particle named, every frame and the checkpoint on disk whole; the same scene with
// a sane limit resumes from that checkpoint and finishes.
TEST(Checkpoint, AGuardedStopKeepsTheLastGoodFrameAndCheckpoint) {
  namespace fs = std::filesystem;
  const fs::path dir = fresh_dir("pec_cli_guard");
  const fs::path out = dir / "run";
  const std::string strict = tiny_run(dir, 0.4, 0.5, "strict.json");
  EXPECT_EQ(
      sh_stderr(strict + "--checkpoint-every 5 --out '" + out.string() + "'", dir / "err.txt"), 3);
  const std::string err = slurp(dir / "err.txt");
  EXPECT_NE(err.find("pass '"), std::string::npos) << err;
  EXPECT_NE(err.find("particle id"), std::string::npos) << err;
  EXPECT_NE(err.find("speed"), std::string::npos) << err;
  EXPECT_NE(slurp(out / "summary.json").find("stopped after pass"), std::string::npos);
  std::size_t frames = 0;
  for (const auto& e : fs::directory_iterator(out / "frames")) {
    EXPECT_EQ(e.path().extension(), ".vtu") << e.path();
    const std::string f = slurp(e.path());
    EXPECT_NE(f.find("</VTKFile>"), std::string::npos) << e.path();
    ++frames;
  }
  EXPECT_GE(frames, 2u);  // the initial frame and at least one of the fall
  const pec::Checkpoint c = pec::read_checkpoint(out / "checkpoint.pec");
  EXPECT_GT(c.step, 0);
  const std::string sane = tiny_run(dir, 0.4, 100.0, "sane.json");
  EXPECT_EQ(sh(sane + "--resume '" + out.string() + "'"), 0);
  EXPECT_NE(slurp(out / "summary.json").find("\"completed\""), std::string::npos);
  fs::remove_all(dir);
}

// A block in a domain without walls falls out of it: past max_removed_fraction (0.5 by
// default) `pec run` stops with exit code 3 and says why, the frames so far on disk; with 1
// the same run completes (the fluid is removed, summary.json counts it).
TEST(Checkpoint, MostOfTheFluidLeavingTheDomainStopsTheRun) {
  namespace fs = std::filesystem;
  const fs::path dir = fresh_dir("pec_cli_removed");
  nlohmann::json scene = {
      {"name", "falls_out"},
      {"spacing", 0.01},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {0.1, 0.1, 0.1}}}},
      {"time", {{"end", 0.5}, {"frame_dt", 0.05}, {"dt_max", 0.005}}},
      {"fluids",
       {{{"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.04, 0.04, 0.04}}}}}}}};
  std::ofstream(dir / "out.json") << scene.dump();
  const std::string run = pec_binary() + " run '" + (dir / "out.json").string() + "' --quiet ";
  EXPECT_EQ(sh_stderr(run + "--out '" + (dir / "a").string() + "'", dir / "err.txt"), 3);
  const std::string err = slurp(dir / "err.txt");
  EXPECT_NE(err.find("have left the domain"), std::string::npos) << err;
  EXPECT_NE(err.find("max_removed_fraction = 0.5"), std::string::npos) << err;
  EXPECT_NE(slurp(dir / "a" / "summary.json").find("stopped: "), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "a" / "frames" / "frame_0000.vtu"));
  scene["max_removed_fraction"] = 1.0;
  std::ofstream(dir / "out.json") << scene.dump();
  EXPECT_EQ(sh(run + "--out '" + (dir / "b").string() + "'"), 0);
  const auto summary = nlohmann::json::parse(slurp(dir / "b" / "summary.json"));
  EXPECT_EQ(summary["status"], "completed");
  EXPECT_EQ(summary["particles"]["removed_at_end"], 64);  // the whole 4 x 4 x 4 block
  EXPECT_EQ(summary["particles"]["fluid"], 0);            // counts at the end, not the start
  fs::remove_all(dir);
}

// SIGKILL while a checkpoint is written every step: the checkpoint on disk is complete, and
// the resumed run clears the temporaries and finishes. SIGINT: a clean stop with exit code
// 130, a checkpoint and status "interrupted".
TEST(Checkpoint, KilledAndInterruptedRunsResume) {
  namespace fs = std::filesystem;
  const fs::path dir = fresh_dir("pec_cli_kill");
  const std::string pec = tiny_run(dir, 20.0);
  const fs::path out = dir / "run";
  for (const std::string sig : {"KILL", "INT"}) {
    fs::remove_all(out);
    const std::string cmd = "(" + pec + "--checkpoint-every 1 --out '" + out.string() +
                            "' > /dev/null 2>&1 & p=$!; sleep 1.5; kill -" + sig +
                            " $p; wait $p; exit $?) 2> /dev/null";
    const int st = std::system(cmd.c_str());
    const int code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    EXPECT_EQ(code, sig == "KILL" ? 128 + 9 : 130) << sig;
    if (sig == "INT")
      EXPECT_NE(slurp(out / "summary.json").find("\"interrupted\""), std::string::npos);
    ASSERT_TRUE(fs::exists(out / "checkpoint.pec")) << sig;
    const pec::Checkpoint c = pec::read_checkpoint(out / "checkpoint.pec");
    EXPECT_GT(c.step, 0) << sig;
    ASSERT_EQ(sh(pec + "--resume '" + out.string() + "' --steps " + std::to_string(c.step + 5)), 0)
        << sig;
    for (const fs::path& d : {out, out / "frames"})
      for (const auto& e : fs::directory_iterator(d))
        EXPECT_NE(e.path().extension(), ".tmp") << e.path();
  }
  fs::remove_all(dir);
}

// A disk that fills up (here a file-size limit) is an I/O error naming the file, exit code 3,
// never a crash; the frames written before it stay whole.
TEST(Checkpoint, AFullDiskIsAClearErrorAndLeavesWholeFiles) {
  namespace fs = std::filesystem;
  const fs::path dir = fresh_dir("pec_cli_full");
  const std::string pec = tiny_run(dir, 0.2);
  const fs::path out = dir / "run";
  const std::string cmd = "(ulimit -f 64; " + pec + "--checkpoint-every 5 --out '" + out.string() +
                          "') > /dev/null 2> '" + (dir / "err.txt").string() + "'";
  const int st = std::system(cmd.c_str());
  EXPECT_EQ(WIFEXITED(st) ? WEXITSTATUS(st) : -1, 3);
  const std::string err = slurp(dir / "err.txt");
  EXPECT_NE(err.find("File too large"), std::string::npos) << err;
  for (const auto& e : fs::directory_iterator(out / "frames")) {
    EXPECT_NE(e.path().extension(), ".tmp") << e.path();
    EXPECT_NE(slurp(e.path()).find("</VTKFile>"), std::string::npos) << e.path();
  }
  if (fs::exists(out / "checkpoint.pec"))
    EXPECT_NO_THROW(pec::read_checkpoint(out / "checkpoint.pec"));
  fs::remove_all(dir);
}

}  // namespace

// --resolution scales the spacing (1/8 the particles at 0.5), and a checkpoint written at
// one resolution is refused at another.
TEST(Checkpoint, ResolutionScalesTheSceneAndGuardsTheResume) {
  const pec::Scene full = pec::resolve_scene("dam_break");
  const pec::Scene half = pec::resolve_scene("dam_break", 0.5);
  EXPECT_DOUBLE_EQ(half.spacing, 2 * full.spacing);
  const std::size_t nf = pec::build_particles(full).count(pec::Kind::Fluid);
  const std::size_t nh = pec::build_particles(half).count(pec::Kind::Fluid);
  EXPECT_NEAR(static_cast<double>(nh) / static_cast<double>(nf), 0.125, 0.02);
  EXPECT_NE(half.name, full.name);
  EXPECT_THROW(pec::resolve_scene("dam_break", 0.0), pec::SceneError);
  EXPECT_THROW(pec::resolve_scene("dam_break", 17.0), pec::SceneError);

  namespace fs = std::filesystem;
  const fs::path dir = fresh_dir("pec_cli_resolution");
  const std::string pec = tiny_run(dir, 0.1);
  ASSERT_EQ(sh(pec + "--resolution 0.5 --steps 5 --checkpoint-every 5 --out '" +
               (dir / "a").string() + "'"),
            0);
  EXPECT_EQ(sh(pec + "--resume '" + (dir / "a").string() + "'"), 2);
  EXPECT_EQ(sh(pec + "--resolution 0.5 --resume '" + (dir / "a").string() + "'"), 0);
}
