// The parts of the foundation's validation cases that meet their limits, kept as regression
// tests at the CI size. The full cases (every metric) run with `ctest -L validation`.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/cli_helpers.hpp"
#include "validation/cases/cases.hpp"
#include "validation/cases/escaped.hpp"
#include "validation/cases/green_ampt.hpp"
#include "validation/cases/richards.hpp"
#include "validation/cases/saturation_front.hpp"
#include "validation/convergence.hpp"
#include "validation/plot.hpp"

TEST(HydrostaticCase, PressureAndDensityMeetTheirLimits) {
  pec::validation::CaseOptions opt;
  opt.quick = true;
  const pec::validation::CaseResult r = pec::validation::run_hydrostatic(opt);
  EXPECT_LT(r.metrics.at("avg_density_error"), r.limits.at("avg_density_error"));
  EXPECT_LT(r.metrics.at("bottom_pressure_error"), r.limits.at("bottom_pressure_error"));
  EXPECT_NEAR(r.metrics.at("fluid_height"), 0.2, 1e-12);  // no fluid lost or gained
}

// The stability suite's harness: a probe that survives reports every health metric within
// its limit, one that blows up (4 x the CFL step) is caught as non-finite with the pass
// named, not as a crash.
TEST(StabilitySuite, SeesASurvivorAndABlowUp) {
  pec::validation::CaseOptions opt;
  opt.quick = true;
  auto find = [](const std::string& name) {
    for (const auto& c : pec::validation::stability_cases())
      if (c.name == name) return c;
    throw std::runtime_error("no case " + name);
  };
  const pec::validation::CaseResult ok = find("stability_impact_20").run(opt);
  EXPECT_TRUE(ok.passed) << ok.note;
  EXPECT_EQ(ok.metrics.at("non_finite"), 0.0);
  EXPECT_EQ(ok.metrics.at("escaped_particles"), 0.0);
  EXPECT_GT(ok.metrics.at("frames"), 20.0);
  const pec::validation::CaseResult bad = find("stability_dt_4x").run(opt);
  EXPECT_FALSE(bad.passed);
  // It blows up: the fluid flies out of the tank (and out of the domain, where it is
  // removed) or the guard stops it on a non-finite value, naming the pass.
  const bool stopped = bad.metrics.at("non_finite") == 1.0;
  EXPECT_TRUE(stopped || bad.metrics.at("escaped_particles") > 100.0) << bad.note;
  if (stopped) EXPECT_NE(bad.note.find("stopped: pass '"), std::string::npos) << bad.note;
}

// The suite's peak compression is the step's: at the CFL step alone (time.max_compression 0)
// an impermeable block meeting the collapsing column leaves single fluid particles 13-18 %
// compressed (over the probe's 5 %), and the default time.max_compression 0.01 (the step
// shrinking while the largest compression exceeds 1 %) brings it under 5 %
// (docs/validation.md, "Stability suite").
TEST(StabilitySuite, TheCompressionLimitedStepBoundsThePeakCompression) {
  pec::validation::CaseOptions opt;
  opt.quick = true;
  opt.threads = 1;
  const std::vector<pec::validation::CaseInfo> suite = pec::validation::stability_cases();
  const pec::validation::CaseInfo* probe = nullptr;
  for (const auto& c : suite)
    if (c.name == "stability_permeability_0") probe = &c;
  ASSERT_NE(probe, nullptr);
  opt.time = {{"max_compression", 0}};
  const pec::validation::CaseResult cfl = probe->run(opt);
  EXPECT_GT(cfl.metrics.at("max_density_error"), 0.05);
  opt.time = nlohmann::json();  // the scene's default
  const pec::validation::CaseResult limited = probe->run(opt);
  EXPECT_TRUE(limited.passed) << limited.note;
  EXPECT_LT(limited.metrics.at("max_density_error"), 0.05);
}

// Under the defaults every probe of the stability suite whose step is the adaptive one passes
// every limit (the compression-limited step and the viscous splash limiter; docs/validation.md,
// "Stability suite"); the three fixed-step probes are the measured limits of a fixed dt.
TEST(StabilitySuite, EveryAdaptiveStepProbePassesUnderTheDefaults) {
  pec::validation::CaseOptions opt;
  opt.quick = true;
  opt.threads = 1;
  int run = 0;
  for (const auto& c : pec::validation::stability_cases()) {
    if (c.name.rfind("stability_dt_", 0) == 0) continue;
    const pec::validation::CaseResult r = c.run(opt);
    EXPECT_TRUE(r.passed) << c.name << ": " << r.note;
    ++run;
  }
  EXPECT_EQ(run, 11);
}

// A case that records metrics but bounds none has checked nothing: it fails, and says why.
TEST(Report, ACaseWithoutBoundsFails) {
  pec::validation::CaseResult r;
  r.metrics["error"] = 0.0;
  r.decide();
  EXPECT_FALSE(r.passed);
  EXPECT_NE(r.note.find("no bounds"), std::string::npos) << r.note;
  r.bound("error", 0.0, 0.1);
  r.decide();
  EXPECT_TRUE(r.passed);
}

TEST(Report, MarkdownTableMarksTheFailingMetric) {
  pec::validation::CaseResult good, bad;
  good.name = "alpha";
  good.bound("error", 0.01, 0.1);
  good.note = "a note | with a bar";
  good.decide();
  bad.name = "beta";
  bad.bound("error", 0.5, 0.1);
  bad.bound_below("reach", 2.0, 1.0);
  bad.decide();
  const std::string md = pec::validation::report_markdown({good, bad}, {});
  EXPECT_NE(md.find("1 of 2 cases pass"), std::string::npos) << md;
  EXPECT_NE(md.find("| `alpha` | pass |"), std::string::npos) << md;
  EXPECT_NE(md.find("| `beta` | **fail** |"), std::string::npos) << md;
  EXPECT_NE(md.find("**`error` 0.5 < 0.1**"), std::string::npos) << md;
  EXPECT_NE(md.find("`reach` 2 >= 1"), std::string::npos) << md;
  EXPECT_NE(md.find("- `alpha`: a note   with a bar"), std::string::npos) << md;  // no table break
}

// Rounding bounds: the issue's double bounds stand for the cases' step counts; float gets
// 16 roundoffs (2^-24) per step as a random walk, which a float run's measured drifts
// (docs/validation.md: 1.4e-8 to 3.4e-6) stay well below and a lost particle in 1e4 (1e-4) does
// not.
TEST(PrecisionLimits, RoundoffLimitKeepsDoubleBoundsAndWalksInFloat) {
  using pec::Precision;
  using pec::validation::roundoff_limit;
  EXPECT_EQ(roundoff_limit(Precision::Double, 1e-12, 1000), 1e-12);
  EXPECT_EQ(roundoff_limit(Precision::Double, 1e-10, 1), 1e-10);
  EXPECT_GT(roundoff_limit(Precision::Double, 1e-12, 1e6), 1e-12);  // the walk wins at last
  const double u = std::ldexp(1.0, -24);
  EXPECT_DOUBLE_EQ(roundoff_limit(Precision::Float, 1e-12, 400), 16 * u * 20);
  EXPECT_DOUBLE_EQ(roundoff_limit(Precision::Float, 1e-10, 1), 16 * u);
  EXPECT_DOUBLE_EQ(roundoff_limit(Precision::Float, 1e-12, 0), 16 * u);  // at least one step
  EXPECT_LT(roundoff_limit(Precision::Float, 1e-12, 1000), 1e-4);
}

TEST(Convergence, ObservedOrderIsTheLogLogSlope) {
  using pec::validation::observed_order;
  const std::vector<double> dx = {0.04, 0.02, 0.01, 0.005};
  std::vector<double> second, first;
  for (const double h : dx) {
    second.push_back(3.0 * h * h);
    first.push_back(0.7 * h);
  }
  EXPECT_NEAR(observed_order(dx, second), 2.0, 1e-12);
  EXPECT_NEAR(observed_order(dx, first), 1.0, 1e-12);
  // A run without a finite positive error is left out of the fit, not counted as zero.
  second[1] = NAN;
  second[2] = 0.0;
  EXPECT_NEAR(observed_order(dx, second), 2.0, 1e-12);
  EXPECT_TRUE(std::isnan(observed_order({0.01}, {0.1})));
  EXPECT_TRUE(std::isnan(observed_order({0.01, 0.01}, {0.1, 0.2})));  // no spread in x
}

// The full ladder runs both precisions of every backend there is, or the one --precision
// names (so that one precision's ladder fits a device call); quick runs the chosen pair.
TEST(Convergence, TheFullLadderRunsThePrecisionNamedOrBoth) {
  using pec::Precision;
  pec::validation::CaseOptions o;
  auto names = [](const std::vector<pec::validation::StudyCombo>& c) {
    std::string s;
    for (const auto& x : c)
      s += x.backend + (x.precision == Precision::Float ? "/float " : "/double ");
    return s;
  };
  EXPECT_EQ(names(pec::validation::study_combos(o, false)), "cpu/double cpu/float ");
  EXPECT_EQ(names(pec::validation::study_combos(o, true)),
            "cpu/double cpu/float cuda/double cuda/float ");
  o.backend = "cuda";
  EXPECT_EQ(names(pec::validation::study_combos(o, true)), "cuda/double cuda/float ");
  o.one_precision = true;
  o.precision = Precision::Float;
  EXPECT_EQ(names(pec::validation::study_combos(o, true)), "cuda/float ");
  o.backend = "cpu";
  EXPECT_EQ(names(pec::validation::study_combos(o, true)), "cpu/float cuda/float ");
  o.quick = true;
  EXPECT_EQ(names(pec::validation::study_combos(o, true)), "cpu/float ");
}

// The breaking scenes' wall check: a particle past a side wall below the rim, or under the
// floor, got through; one whose flight from its last frame inside, or back from its first
// frame outside, clears the rim went over.
TEST(SolidEscapes, ThroughAWallOrOverTheRim) {
  const nlohmann::json box = {{"min", {0, 0, 0}}, {"max", {1, 0.5, 1}}};
  pec::ParticleState s;
  auto put = [&](std::int64_t id, pec::Vec3d x, pec::Vec3d v) {
    s.x.push_back(x);
    s.v.push_back(v);
    s.id.push_back(id);
    s.kind.push_back(static_cast<std::uint8_t>(pec::Kind::Solid));
  };
  put(0, {0.9, 0.4, 0.5}, {2, 3, 0});     // thrown up and out: clears the rim at x = 1
  put(1, {0.9, 0.1, 0.5}, {20, 0, 0});    // straight through the side wall
  put(2, {0.5, 0.02, 0.5}, {0, -20, 0});  // through the floor
  put(3, {0.5, 0.2, 0.5}, {0, 0, 0});     // stays
  put(4, {0.9, 0.1, 0.5}, {0, 0, 0});     // at rest by the wall, then thrown over the rim
  pec::validation::SolidEscapes e;
  e.update(box, s, 0.01);
  EXPECT_TRUE(e.through.empty());
  s.x = {{1.1, 0.45, 0.5}, {1.1, 0.1, 0.5}, {0.5, -0.05, 0.5}, {0.5, 0.2, 0.5}, {1.3, 0.9, 0.5}};
  s.v[4] = {12, 13, 0};  // back along its flight it crossed x = 1 at y = 0.57, above the rim
  e.update(box, s, 0.01);
  EXPECT_EQ(e.over_rim, (std::set<std::int64_t>{0, 4}));
  EXPECT_EQ(e.through, (std::set<std::int64_t>{1, 2}));
  // Counted once and kept: later frames do not move a particle between the two.
  s.x[1] = {1.5, 0.9, 0.5};
  e.update(box, s, 0.01);
  EXPECT_EQ(e.through, (std::set<std::int64_t>{1, 2}));
  EXPECT_EQ(e.over_rim.size(), 2u);
  EXPECT_EQ(e.where.size(), 2u);
}

// --study runs a subset of the study (a CUDA ladder longer than one device call runs in
// parts); its rows and orders are those cases' only.
TEST(Convergence, TheStudyOptionRunsOnlyTheCasesItNames) {
  pec::validation::CaseOptions o;
  o.quick = true;
  o.study = {"darcy"};
  const pec::validation::CaseResult r = pec::validation::run_convergence(o);
  ASSERT_TRUE(r.details.contains("rows"));
  ASSERT_EQ(r.details["rows"].size(), 4u);  // quick: 2 spacings, then 2 steps
  for (const auto& row : r.details["rows"]) EXPECT_EQ(row["case"], "darcy");
  EXPECT_TRUE(r.passed) << r.note;
  for (const auto& [k, v] : r.metrics)
    if (k != "runs_without_error") EXPECT_NE(k.find("darcy"), std::string::npos) << k;
  EXPECT_NE(r.note.find("--study darcy"), std::string::npos) << r.note;
  EXPECT_EQ(pec::validation::report_json({r}, o)["study"], nlohmann::json::array({"darcy"}));
  EXPECT_TRUE(pec::validation::is_study_case("jurin"));
  EXPECT_FALSE(pec::validation::is_study_case("dam_break"));
}

TEST(Convergence, CsvHoldsTheIssueColumns) {
  pec::validation::ConvergenceRow r;
  r.name = "darcy";
  r.backend = "cpu";
  r.precision = "double";
  r.dt_mode = "cfl";
  r.spacing = 0.01;
  r.across = 20;
  r.dt = 2e-3;
  r.particles = 1234;
  r.steps = 200;
  r.wall_s = 1.5;
  r.error = 0.02;
  const std::string csv = pec::validation::convergence_csv({r});
  EXPECT_EQ(csv,
            "case,backend,precision,spacing,particles_across,dt,dt_mode,particles,steps,wall_s,"
            "error\ndarcy,cpu,double,0.01,20,0.002,cfl,1234,200,1.5,0.02\n");
}

// The plot is a gnuplot script with its data inlined, beside the PNG gnuplot draws from it
// (scripts/setup installs gnuplot; without it the script is still written and the reason
// returned).
TEST(Plot, DrawWritesTheScriptAndThePng) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("pec_plot_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  pec::validation::Figure f("a title", "t [s]", "it's y");
  f.logy = true;
  f.curves.push_back({"measured", "linespoints", {{0.0, 1.0}, {1.0, 0.5}, {2.0, -1.0}}});
  f.curves.push_back({"law", "lines", {{0.0, 1.0}, {2.0, 0.25}}});
  const std::string why = pec::validation::draw(f, dir / "fig.png");
  std::ifstream in(dir / "fig.png.gp");
  const std::string gp((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(gp.find("$d0 << EOD\n0 1\n1 0.5\nEOD"), std::string::npos) << gp;  // y <= 0 dropped
  EXPECT_NE(gp.find("'it''s y'"), std::string::npos) << gp;
  EXPECT_NE(gp.find("set logscale y"), std::string::npos);
  if (pec::validation::have_gnuplot()) {
    EXPECT_EQ(why, "");
    std::ifstream png(dir / "fig.png", std::ios::binary);
    char magic[4] = {};
    png.read(magic, 4);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  } else {
    EXPECT_NE(why.find("gnuplot"), std::string::npos);
  }
  fs::remove_all(dir);
}

// Lattice layers at origin + (k + 1/2) dx land one per slab, each at its own centre.
TEST(SaturationFront, OneLayerPerSlabAndTheFrontBetweenThem) {
  pec::ParticleState s;
  s.porous = true;
  s.resize(80);
  const double dx = 0.0025, origin = 0.03;
  for (int k = 0; k < 80; ++k) {
    s.kind[k] = static_cast<std::uint8_t>(pec::Kind::Solid);
    s.x[k] = pec::Vec3d(0, origin + (k + 0.5) * dx, 0);
    s.saturation[k] = k < 40 ? 1.0 : 0.0;
  }
  const pec::validation::SaturationFront f = pec::validation::saturation_front(s, 1, origin, dx, 3);
  ASSERT_EQ(f.profile.size(), 80u);
  for (int k = 0; k < 80; ++k) EXPECT_NEAR(f.profile[k].first, (k + 0.5) * dx, 1e-12);
  EXPECT_EQ(f.plateau, 1.0);
  EXPECT_NEAR(f.front, 40 * dx, 1e-12);  // halfway between the last wet and first dry layer
}

// The model's continuum column (jurin's reference) against two closed forms: without gravity
// the similarity solution of dS/dt = D d(S dS/dz)/dz with S = 1 at the inlet (D = m psi_c),
// whose half point moves as 0.925 sqrt(D t) (docs/physics.md, "Moving fronts"); with gravity
// the rest state, the retention line S = 1 - g z / psi_c, half full at z_eq = psi_c / (2 g).
TEST(RichardsColumn, FollowsTheSimilaritySolutionAndSettlesOnTheRetentionLine) {
  const double m = 0.02, psi_c = 0.981, g = 9.81, z_eq = psi_c / (2 * g);
  pec::validation::RichardsColumn flat(m, psi_c, 0.0, 1.0, 0.2, 400);
  for (const double t : {0.1, 0.4}) {
    flat.advance(t);
    EXPECT_NEAR(flat.half_point() / std::sqrt(m * psi_c * t), 0.925, 0.01) << t;
  }
  pec::validation::RichardsColumn column(m, psi_c, g, 1.0, 3 * z_eq, 150);
  column.advance(4.0);
  EXPECT_NEAR(column.half_point() / z_eq, 1.0, 0.02);
  const auto& s = column.saturation();
  const std::size_t cell = 25;  // its centre at 25.5 dz = 0.51 z_eq
  EXPECT_NEAR(s[cell], 1 - g * (cell + 0.5) * column.spacing() / psi_c, 0.005);
  // Green-Ampt (P_c = rho psi_c / 2) is its sharp-front approximation: from 5 % of jurin's run
  // the half point trails it by 4.3 % of z_eq at most, sampled every 25 ms (4.2 % at jurin's
  // 50 ms frames; bounded here at 6 %).
  pec::validation::RichardsColumn rise(m, psi_c, g, 1.0, 3 * z_eq, 150);
  const double a = m * g / z_eq;
  double worst = 0;
  for (double t = 0.125; t <= 2.5; t += 0.025) {
    rise.advance(t);
    worst =
        std::max(worst, std::abs(rise.half_point() - pec::validation::green_ampt_rise(t, a, z_eq)));
  }
  EXPECT_LT(worst / z_eq, 0.06);
  EXPECT_GT(worst / z_eq, 0.02);  // the diffuse front is not the sharp one
}

// --time merges into every case's "time" like --solver into "solver": its keys are the
// scene loader's to check before any case runs, it must be an object, and the report
// records it.
TEST(ValidateCommand, TimeKeysReachTheCasesAndTheReport) {
  const auto dir = fresh_dir("pec_validate_time");
  const std::string darcy = pec_binary() + " validate darcy --quick --out '";
  const ShellResult a = sh_result(darcy + (dir / "a").string() + "' --time '[1]'", dir / "err");
  EXPECT_EQ(a.code, 2);
  EXPECT_NE(a.err.find("--time must be a JSON object of time keys"), std::string::npos) << a.err;
  const ShellResult b =
      sh_result(darcy + (dir / "b").string() + "' --time '{\"max_compression\": 2}'", dir / "err");
  EXPECT_EQ(b.code, 2);
  EXPECT_NE(b.err.find("time.max_compression"), std::string::npos) << b.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "b" / "report.json"));
  EXPECT_EQ(sh(darcy + (dir / "c").string() + "' --time '{\"max_compression\": 0.01}'"), 0);
  nlohmann::json report;
  std::ifstream(dir / "c" / "report.json") >> report;
  EXPECT_DOUBLE_EQ(report.at("time_overrides").at("max_compression").get<double>(), 0.01);
}

// `pec validate` rewrites its report after every case: a run stopped part way (here the
// 14-case stability suite, killed after 20 s) leaves a valid report of the cases it finished,
// marked incomplete; a finished run's report is marked complete.
TEST(ValidateCommand, AStoppedRunKeepsTheReportOfItsFinishedCases) {
  const auto dir = fresh_dir("pec_validate_partial");
  sh("timeout -s KILL 20 " + pec_binary() + " validate stability --quick --threads 1 --out '" +
     (dir / "s").string() + "' > /dev/null 2>&1");
  nlohmann::json report;
  if (!std::filesystem::exists(dir / "s" / "report.json"))
    GTEST_SKIP() << "no stability case finished within 20 s here";
  std::ifstream(dir / "s" / "report.json") >> report;
  const std::size_t planned = report.at("cases_planned").get<std::size_t>();
  const std::size_t done = report.at("cases").size();
  EXPECT_EQ(planned, 14u);
  EXPECT_GE(done, 1u);
  if (report.at("complete").get<bool>()) {
    EXPECT_EQ(done, planned);  // a fast machine finished the suite
  } else {
    EXPECT_LT(done, planned);
    EXPECT_FALSE(report.at("passed").get<bool>());  // a partial report never passes
    std::ifstream md(dir / "s" / "report.md");
    const std::string text((std::istreambuf_iterator<char>(md)), {});
    EXPECT_EQ(text.rfind("**Incomplete: ", 0), 0u) << text.substr(0, 80);
  }
  for (const auto& c : report.at("cases")) EXPECT_TRUE(c.contains("passed")) << c.dump();

  const int rc = sh(pec_binary() + " validate darcy --quick --out '" + (dir / "d").string() +
                    "' > /dev/null 2>&1");
  EXPECT_TRUE(rc == 0 || rc == 1) << rc;  // 1: the case over a limit, not this test's subject
  std::ifstream(dir / "d" / "report.json") >> report;
  EXPECT_TRUE(report.at("complete").get<bool>());
  EXPECT_EQ(report.at("cases_planned").get<std::size_t>(), 1u);
}

// `pec validate --spacing`: a case that takes a spacing runs at it (the report and the case's
// own metric say so); one whose geometry fixes its own is refused, naming the option.
TEST(ValidateCommand, SpacingReachesTheCasesThatTakeOne) {
  const auto dir = fresh_dir("pec_validate_spacing");
  const int rc = sh(pec_binary() + " validate hydrostatic --spacing 0.02 --out '" +
                    (dir / "h").string() + "'");
  EXPECT_TRUE(rc == 0 || rc == 1) << rc;  // 1: a metric over its limit at this coarse size
  nlohmann::json report;
  std::ifstream(dir / "h" / "report.json") >> report;
  EXPECT_DOUBLE_EQ(report.at("spacing").get<double>(), 0.02);
  ASSERT_TRUE(report.at("cases").at(0).at("metrics").contains("spacing")) << report.dump();
  EXPECT_DOUBLE_EQ(report.at("cases").at(0).at("metrics").at("spacing").get<double>(), 0.02);
  // 10 layers of 2 cm hold the case's 0.2 m of water: the geometry stays, the lattice changes.
  EXPECT_NEAR(report.at("cases").at(0).at("metrics").at("fluid_height").get<double>(), 0.2, 1e-12);

  const ShellResult r = sh_result(
      pec_binary() + " validate dam_break --spacing 0.02 --out '" + (dir / "d").string() + "'",
      dir / "err");
  EXPECT_EQ(r.code, 2);
  const std::string& text = r.err;
  EXPECT_NE(text.find("--spacing applies only to"), std::string::npos) << text;
  EXPECT_NE(text.find("not to dam_break"), std::string::npos) << text;
  EXPECT_NE(text.find("plug_scene"), std::string::npos) << text;  // the cases that take one
  EXPECT_FALSE(std::filesystem::exists(dir / "d" / "report.json"));
}
