// The parts of the foundation's validation cases that meet their limits, kept as regression
// tests at the CI size. The full cases (every metric) run with `ctest -L validation`.

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "validation/cases/cases.hpp"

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
  EXPECT_EQ(bad.metrics.at("non_finite"), 1.0);
  EXPECT_NE(bad.note.find("stopped: pass '"), std::string::npos) << bad.note;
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
