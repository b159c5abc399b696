// The parts of the foundation's validation cases that meet their limits, kept as regression
// tests at the CI size. The full cases (every metric) run with `ctest -L validation`.

#include <gtest/gtest.h>

#include "validation/cases/cases.hpp"

TEST(HydrostaticCase, PressureAndDensityMeetTheirLimits) {
  pec::validation::CaseOptions opt;
  opt.quick = true;
  const pec::validation::CaseResult r = pec::validation::run_hydrostatic(opt);
  EXPECT_LT(r.metrics.at("avg_density_error"), r.limits.at("avg_density_error"));
  EXPECT_LT(r.metrics.at("bottom_pressure_error"), r.limits.at("bottom_pressure_error"));
  EXPECT_NEAR(r.metrics.at("fluid_height"), 0.2, 1e-12);  // no fluid lost or gained
}
