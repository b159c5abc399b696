// The fitted peridynamic constants (core/physics/peridynamics_fit.hpp): a truncated bond set
// reads homogeneous strains right, within its bounds, and the backend's bond forces are the
// gradient of the energy they were derived from.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "backend_cpu/cpu_backend.hpp"
#include "core/physics/peridynamics.hpp"
#include "core/physics/peridynamics_fit.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"

namespace {

using pec::Vec3d;
using BondSet = std::vector<std::pair<Vec3d, double>>;
constexpr double kDelta = 2.5;  // horizon in spacings; unit spacing and volume below

// The lattice bonds of a particle whose neighbourhood `keep` allows (the solver's horizon).
template <typename Keep>
BondSet lattice_bonds(Keep keep) {
  BondSet b;
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j)
      for (int k = -3; k <= 3; ++k) {
        const Vec3d v(i, j, k);
        if ((i || j || k) && dot(v, v) <= kDelta * kDelta * (1 + 1e-6) && keep(v))
          b.emplace_back(v, 1.0);
      }
  return b;
}

double strain_of(const double (&eps)[3][3], const Vec3d& n) {
  double e = 0;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) e += n[a] * eps[a][c] * n[c];
  return e;
}

// theta = sum_q a_q omega x e V for the small homogeneous strain eps.
double dilation_of(const pec::PdParticleFit& f, const BondSet& b, const double (&eps)[3][3]) {
  double theta = 0;
  for (const auto& [xi, vol] : b) {
    const double x = norm(xi);
    theta += pec::pd_bond_weight(f.dilation.data(), xi) *
             pec::pd_dilation_term(kDelta, x, x * strain_of(eps, xi / x), vol);
  }
  return theta;
}

TEST(PdFit, FullSphereKeepsTheTextbookConstants) {
  const BondSet b = lattice_bonds([](const Vec3d&) { return true; });
  ASSERT_EQ(b.size(), 80u);
  const pec::PdParticleFit f = pec::pd_fit_particle(kDelta, b, pec::kPdMaxStiffening);
  for (int c = 0; c < 6; ++c) {
    EXPECT_NEAR(f.dilation[c] * f.m / 3, c < 3 ? 1.0 : 0.0, 1e-12);
    EXPECT_NEAR(f.shear[c], c < 3 ? 1.0 : 0.0, 1e-12);
  }
}

// On a face the textbook 3 / m misreads uniaxial stress along the face by 22 % (the
// in-plane bonds, counted whole, outweigh the missing out-of-plane ones); the fitted A reads
// every homogeneous strain exactly.
TEST(PdFit, FaceReadsEveryHomogeneousStrainsDilation) {
  const BondSet face = lattice_bonds([](const Vec3d& v) { return v.y >= 0; });
  const pec::PdParticleFit f = pec::pd_fit_particle(kDelta, face, pec::kPdMaxStiffening);
  const double nu = 0.25, uniaxial[3][3] = {{1e-3, 0, 0}, {0, -nu * 1e-3, 0}, {0, 0, -nu * 1e-3}};
  EXPECT_NEAR(dilation_of(f, face, uniaxial), 0.5e-3, 1e-15);
  pec::PdParticleFit lps = f;
  lps.dilation = {3 / f.m, 3 / f.m, 3 / f.m, 0, 0, 0};
  EXPECT_GT(dilation_of(lps, face, uniaxial), 1.2 * 0.5e-3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1e-3, 1e-3);
  for (int t = 0; t < 5; ++t) {
    double eps[3][3];
    for (int a = 0; a < 3; ++a)
      for (int c = a; c < 3; ++c) eps[a][c] = eps[c][a] = u(rng);
    EXPECT_NEAR(dilation_of(f, face, eps), eps[0][0] + eps[1][1] + eps[2][2], 1e-15);
  }
}

// Where an exact fit would stiffen a particle beyond the bound (an edge, a corner, a plate
// two layers thick), the fit is blended toward the textbook constants until it holds.
TEST(PdFit, EdgesCornersAndPlatesStayWithinTheStiffeningBound) {
  const double bound = pec::kPdMaxStiffening;
  const std::vector<BondSet> sets = {
      lattice_bonds([](const Vec3d& v) { return v.y >= 0 && v.z >= 0; }),
      lattice_bonds([](const Vec3d& v) { return v.x >= 0 && v.y >= 0 && v.z >= 0; }),
      lattice_bonds([](const Vec3d& v) { return v.y >= 0 && v.y <= 1; })};
  for (const BondSet& b : sets) {
    const pec::PdParticleFit f = pec::pd_fit_particle(kDelta, b, bound);
    double fitted = 0, textbook = 0, c_min = 1e9, c_max = -1e9;
    for (const auto& [xi, vol] : b) {
      const double x = norm(xi), w = pec::pd_influence(kDelta, x);
      fitted += std::pow(pec::pd_bond_weight(f.dilation.data(), xi) * w * x, 2) * vol;
      textbook += std::pow(3 / f.m * w * x, 2) * vol;
      const double c = pec::pd_bond_weight(f.shear.data(), xi);
      c_min = std::min(c_min, c);
      c_max = std::max(c_max, c);
    }
    EXPECT_LE(fitted, bound * textbook * (1 + 1e-9));
    // c_q within [c / bound, c bound] of the scalar c = 2 m / (3 S) that makes the five
    // deviatoric modes' mean energy exact with this A (S: their summed omega (e^d)^2 V)
    const double r2 = 1 / std::sqrt(2.0), r6 = 1 / std::sqrt(6.0);
    const double modes[5][3][3] = {{{0, r2, 0}, {r2, 0, 0}, {0, 0, 0}},
                                   {{0, 0, 0}, {0, 0, r2}, {0, r2, 0}},
                                   {{0, 0, r2}, {0, 0, 0}, {r2, 0, 0}},
                                   {{r2, 0, 0}, {0, -r2, 0}, {0, 0, 0}},
                                   {{r6, 0, 0}, {0, r6, 0}, {0, 0, -2 * r6}}};
    double S = 0;
    for (const auto& E : modes) {
      const double theta = dilation_of(f, b, E);
      for (const auto& [xi, vol] : b) {
        const double x = norm(xi), ed = x * strain_of(E, xi / x) - theta * x / 3;
        S += pec::pd_influence(kDelta, x) * ed * ed * vol;
      }
    }
    const double c = 2 * f.m / (3 * S);
    EXPECT_GE(c_min, c / bound * (1 - 1e-9));
    EXPECT_LE(c_max, c * bound * (1 + 1e-9));
  }
}

// The CPU backend's bond forces on a small block with random displacements equal minus the
// gradient of the energy sum_p V_p (K theta_p^2 / 2 + (15 mu / 2 m_p) sum_q c_q omega
// (e^d)^2 V_q), central differences: the moment term D of the force state is what makes
// them so where a_q is not the full sphere's.
TEST(PdFit, BondForcesAreTheEnergyGradient) {
  const double dx = 0.01, n = 4;
  nlohmann::json j = {
      {"spacing", dx},
      {"gravity", {0, 0, 0}},
      {"domain", {{"min", {-1, -1, -1}}, {"max", {1, 1, 1}}}},
      {"time", {{"end", 0.01}, {"frame_dt", 0.01}}},
      {"solids",
       {{{"young", 1e5},
         {"poisson", 0.25},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {n * dx, n * dx, n * dx}}}}}}}};
  const pec::Scene sc = pec::load_scene(j, "test");
  pec::ParticleState s = pec::build_particles(sc);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1e-4, 1e-4);
  for (std::size_t i = 0; i < s.size(); ++i) s.displace(i, Vec3d(u(rng), u(rng), u(rng)));
  const double K = pec::bulk_modulus(1e5, 0.25), mu = pec::shear_modulus(1e5, 0.25);
  const pec::Bonds& b = s.bonds;
  const auto energy = [&](const std::vector<Vec3d>& disp) {
    double E = 0;
    for (std::size_t p = 0; p < s.size(); ++p) {
      const std::size_t id = static_cast<std::size_t>(s.id[p]);
      double theta = 0;
      std::vector<double> ext;
      for (std::uint64_t e = b.offset[id]; e < b.offset[id + 1]; ++e) {
        const std::size_t q = static_cast<std::size_t>(b.partner[e]);  // ids are positions here
        const Vec3d xi = s.x_rest[q] - s.x_rest[p];
        const double x = b.rest_length[e];
        ext.push_back(pec::pd_bond_geometry(xi, disp[q] - disp[p], x).e);
        theta += b.dilation_weight[e] *
                 pec::pd_dilation_term(kDelta * dx, x, ext.back(), s.rest_volume[q]);
      }
      double W = K * theta * theta / 2;
      std::size_t k = 0;
      for (std::uint64_t e = b.offset[id]; e < b.offset[id + 1]; ++e, ++k) {
        const std::size_t q = static_cast<std::size_t>(b.partner[e]);
        const double x = b.rest_length[e], ed = ext[k] - theta * x / 3;
        W += 15 * mu / (2 * b.weighted_volume[id]) * b.shear_weight[e] *
             pec::pd_influence(kDelta * dx, x) * ed * ed * s.rest_volume[q];
      }
      E += W * s.rest_volume[p];
    }
    return E;
  };
  for (std::size_t i = 0; i < s.size(); ++i) ASSERT_EQ(s.id[i], static_cast<std::int64_t>(i));
  pec::cpu::CpuBackend<double> be;
  be.upload(s, pec::SimParams::from_scene(sc));
  const double h = 1e-10;
  be.solid_forces(0.0, h);  // one substep from rest: v = h F / m
  pec::ParticleState out;
  be.download(out);
  double worst = 0, scale = 0;
  for (std::size_t i = 0; i < s.size(); i += 7) {
    for (int a = 0; a < 3; ++a) {
      std::vector<Vec3d> plus = s.displacement, minus = s.displacement;
      const double d = 1e-9;
      plus[i][a] += d;
      minus[i][a] -= d;
      const double grad = (energy(plus) - energy(minus)) / (2 * d);
      const double force = s.mass[i] * out.v[i][a] / h;
      worst = std::max(worst, std::abs(force + grad));
      scale = std::max(scale, std::abs(grad));
    }
  }
  EXPECT_GT(scale, 0.0);
  EXPECT_LT(worst, 1e-5 * scale);
}

}  // namespace
