#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/kernels.hpp"
#include "core/physics/viscosity.hpp"

using pec::CubicSpline;
using pec::Vec3d;

// Partition of unity: sum_j V_j W_ij = 1 on a lattice of spacing dx with h = 2 dx.
TEST(CubicSpline, LatticeSumIsOne) {
  const double dx = 0.01;
  const CubicSpline<double> k(2 * dx);
  double sum = 0;
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j)
      for (int l = -3; l <= 3; ++l)
        sum += dx * dx * dx * k.W(dx * std::sqrt(double(i * i + j * j + l * l)));
  EXPECT_NEAR(sum, 1.0, 1e-3);
}

TEST(CubicSpline, HandComputedValues) {
  const double h = 1.0;
  const CubicSpline<double> k(h);
  const double sigma = 8.0 / M_PI;
  EXPECT_DOUBLE_EQ(k.W(0.0), sigma);
  // q = 0.5: 6 q^3 - 6 q^2 + 1 = 0.25 and 2 (1 - q)^3 = 0.25 (continuous).
  EXPECT_NEAR(k.W(0.5), 0.25 * sigma, 1e-14);
  EXPECT_NEAR(k.W(0.75), 2 * 0.25 * 0.25 * 0.25 * sigma, 1e-14);
  // dW/dq at q = 0.75: -6 (1 - q)^2 sigma; gradient along +x at x = 0.75.
  const Vec3d g = k.gradW(Vec3d(0.75, 0, 0));
  EXPECT_NEAR(g.x, -6 * 0.0625 * sigma, 1e-13);
  EXPECT_EQ(g.y, 0.0);
}

TEST(CubicSpline, ZeroOutsideSupport) {
  const CubicSpline<double> k(0.04);
  EXPECT_EQ(k.W(0.04), 0.0);
  EXPECT_EQ(k.W(0.05), 0.0);
  const Vec3d g = k.gradW(Vec3d(0.04, 0, 0));
  EXPECT_EQ(g.x, 0.0);
  EXPECT_EQ(k.gradW(Vec3d(0.03, 0.03, 0.0)).x, 0.0);
}

TEST(CubicSpline, GradientAntisymmetricAndMatchesFiniteDifference) {
  const CubicSpline<double> k(0.1);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.07, 0.07);
  for (int n = 0; n < 200; ++n) {
    const Vec3d r(u(rng), u(rng), u(rng));
    const Vec3d a = k.gradW(r), b = k.gradW(-r);
    EXPECT_DOUBLE_EQ(a.x, -b.x);
    EXPECT_DOUBLE_EQ(a.y, -b.y);
    EXPECT_DOUBLE_EQ(a.z, -b.z);
    const double e = 1e-7;
    for (int c = 0; c < 3; ++c) {
      Vec3d p = r, m = r;
      p[c] += e;
      m[c] -= e;
      EXPECT_NEAR(a[c], (k.W(norm(p)) - k.W(norm(m))) / (2 * e),
                  1e-5 * std::abs(k.sigma / k.h) + 1e-6);
    }
  }
}

TEST(CubicSpline, FloatAgreesWithDouble) {
  const CubicSpline<double> kd(0.04);
  const CubicSpline<float> kf(0.04f);
  for (double r = 0; r < 0.045; r += 0.001) EXPECT_NEAR(kf.W(float(r)), kd.W(r), 1e-4 * kd.W(0));
}

// Explicit viscosity on a splash: two fluid particles alone, a spacing apart (h = 2 dx), read
// gamma = V0 (W(0) + W(dx)) = 0.398 from their truncated kernels. At the step bound
// dt = 0.0625 (h / 2)^2 rho / mu (choose_time_step) the pair's relative velocity u changes by
// 2 dt c / m with c the pair's rate; by hand 2 dt c / m = 0.3125 h^2 V_i V_j / V0 * dx |W'(dx)|
// / (dx^2 + 0.01 h^2) = 0.287 V_i V_j / V0^2: 0.287 at the rest volumes V0, 0.287 / 0.398^2 =
// 1.81 at V = V0 / gamma, where u would reverse (-0.81 u; a sparser splash, gamma ~ 0.3,
// grows). viscous_limit brings it to u' = 0, the pair at its mean velocity.
TEST(Viscosity, AnIsolatedPairDecaysWithoutOvershootAtTheStepBound) {
  const double dx = 0.01, h = 2 * dx, rho = 1000, mu = 100, V0 = dx * dx * dx, m = rho * V0;
  const pec::CubicSpline<double> k(h);
  const double gamma = V0 * (k.W(0) + k.W(dx));
  EXPECT_NEAR(gamma, 0.398, 1e-3);
  const double dt = 0.0625 * 0.25 * h * h * rho / mu;
  const pec::Vec3d x_ij(dx, 0, 0), u(1, 0, 0), gw = k.gradW(x_ij);
  const double rest = pec::viscous_pair_rate(mu, V0, V0, x_ij, gw, h);
  auto after = [&](double vol, bool limited) {  // u' / u after one step
    const pec::Vec3d f = pec::viscous_pair_force(mu, vol, vol, x_ij, u, gw, h);
    const double c = pec::viscous_pair_rate(mu, vol, vol, x_ij, gw, h);
    EXPECT_NEAR(-f.x, c * u.x, 1e-12 * c);  // F = -c (u . e) e
    const double share = limited ? pec::viscous_limit(c, rest, m, dt) : 1.0;
    return 1 + 2 * share * f.x * dt / m;
  };
  EXPECT_NEAR(2 * dt * rest / m, 0.287, 1e-3);
  EXPECT_NEAR(after(V0, true), 1 - 0.287, 1e-3);  // nothing to limit
  EXPECT_NEAR(after(V0 / gamma, false), 1 - 0.287 / (gamma * gamma), 1e-3);
  EXPECT_NEAR(after(V0 / gamma, true), 0.0, 1e-12);
  // The backends' accumulator: the same pair, the same limited change; a zero viscosity adds
  // nothing (an inviscid fluid beside a viscous wall).
  pec::ViscousSum<double> sum;
  sum.add(mu, V0 / gamma, V0 / gamma, V0, V0, x_ij, u, gw, h);
  sum.add(0.0, V0 / gamma, V0 / gamma, V0, V0, x_ij, u, gw, h);
  EXPECT_NEAR(1 + 2 * sum.acceleration(m, dt).x * dt, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(sum.rest_rate, rest);
}

// In the bulk the step bound is what keeps explicit viscosity stable (the lattice's fastest
// mode at dt lambda = 0.89, TimeStep.TheViscousBoundHoldsTheLatticesFastestViscousMode), and
// the limiter must leave it alone: a particle of a rest lattice (h = 2 dx, its 26 neighbours
// within h) has dt sum_j c_ij / m = 1.34 at the bound, over the lone pair's 1/2 (a limiter
// judged by that alone cut the bulk viscosity), but its rate is its rest rate (gamma = 1
// within 3e-5): it keeps its whole change, and at any step only a rate's excess over the
// rest rate would count.
TEST(Viscosity, TheLimiterLeavesALatticeAtRestWhole) {
  const double dx = 0.01, h = 2 * dx, rho = 1000, mu = 100, V0 = dx * dx * dx, m = rho * V0;
  const pec::CubicSpline<double> k(h);
  double gamma = 0;
  std::vector<pec::Vec3d> nb;
  for (int a = -2; a <= 2; ++a)
    for (int b = -2; b <= 2; ++b)
      for (int c = -2; c <= 2; ++c) {
        const pec::Vec3d x(a * dx, b * dx, c * dx);
        if (norm(x) >= h) continue;
        gamma += V0 * k.W(norm(x));
        if (a || b || c) nb.push_back(-1.0 * x);  // x_ij = x_i - x_j with x_i at 0
      }
  EXPECT_NEAR(gamma, 1.0, 1e-2);
  const double dt = 0.0625 * 0.25 * h * h * rho / mu;
  double rate = 0, rest = 0;
  for (const pec::Vec3d& x : nb) {
    rate += pec::viscous_pair_rate(mu, V0 / gamma, V0 / gamma, x, k.gradW(x), h);
    rest += pec::viscous_pair_rate(mu, V0, V0, x, k.gradW(x), h);
  }
  EXPECT_NEAR(dt * rest / m, 1.34, 0.01);
  EXPECT_NEAR(pec::viscous_limit(rate, rest, m, dt), 1.0, 0.03);
  EXPECT_DOUBLE_EQ(pec::viscous_limit(rest, rest, m, dt), 1.0);
  EXPECT_DOUBLE_EQ(pec::viscous_limit(rest, rest, m, 4 * dt), 1.0);
  EXPECT_DOUBLE_EQ(pec::viscous_limit(2 * rest, rest, m, dt), 0.5);  // the excess only
}
