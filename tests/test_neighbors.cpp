// Neighbour search against brute force, order-insensitive (sorted lists), on random points
// and on points placed exactly on cell borders.

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "backend_cpu/cpu_backend.hpp"
#include "core/backend.hpp"

namespace {

using pec::Vec3d;

template <typename Real>
void check_against_brute_force(const std::vector<Vec3d>& pts, double h, const Vec3d& lo,
                               const Vec3d& hi) {
  pec::ParticleState s;
  for (const Vec3d& p : pts) s.push_back(p, Vec3d(), 1.0, 1e-6, pec::Kind::Fluid, 0);
  pec::SimParams params;
  params.spacing = h / 2;
  params.support_radius = h;
  params.domain_min = lo;
  params.domain_max = hi;
  params.fluids.push_back({1000.0, 0.0});
  pec::cpu::CpuBackend<Real> b;
  b.upload(s, params);
  for (int build = 0; build < 2; ++build) {  // the first build reorders the particles
    b.build_neighbors();
    pec::ParticleState out;
    b.download(out);
    const auto& off = b.neighbor_offsets();
    const auto& idx = b.neighbor_indices();
    const Real h2 = Real(h) * Real(h);
    std::size_t total = 0;
    for (std::size_t i = 0; i < out.size(); ++i) {
      std::vector<std::int64_t> got, want;
      for (auto a = off[i]; a < off[i + 1]; ++a) got.push_back(out.id[idx[a]]);
      const pec::Vec3<Real> xi(out.x[i]);
      for (std::size_t j = 0; j < out.size(); ++j) {
        const pec::Vec3<Real> d = xi - pec::Vec3<Real>(out.x[j]);
        if (j != i && pec::norm2(d) < h2) want.push_back(out.id[j]);
      }
      std::sort(got.begin(), got.end());
      std::sort(want.begin(), want.end());
      ASSERT_EQ(got, want) << "particle id " << out.id[i];
      total += got.size();
    }
    EXPECT_GT(total, 0u);
  }
}

TEST(NeighborSearch, RandomPointsMatchBruteForce) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3d> pts;
  for (int i = 0; i < 3000; ++i) pts.push_back(Vec3d(u(rng), u(rng) * 0.5, u(rng) * 0.3));
  check_against_brute_force<double>(pts, 0.05, Vec3d(0, 0, 0), Vec3d(1, 0.5, 0.3));
  check_against_brute_force<float>(pts, 0.05, Vec3d(0, 0, 0), Vec3d(1, 0.5, 0.3));
}

TEST(NeighborSearch, PointsOnCellBordersAndOutsideDomain) {
  // h = 0.1: points on the grid lines x, y, z = k h, at exactly h apart (not neighbours,
  // W(h) = 0) and just under h apart; and points outside the domain, clamped to border cells.
  std::vector<Vec3d> pts;
  for (int i = 0; i <= 6; ++i)
    for (int j = 0; j <= 4; ++j)
      for (int l = 0; l <= 3; ++l) {
        pts.push_back(Vec3d(0.1 * i, 0.1 * j, 0.1 * l));
        pts.push_back(Vec3d(0.1 * i + 0.0999, 0.1 * j, 0.1 * l));
      }
  pts.push_back(Vec3d(-0.05, 0.0, 0.0));
  pts.push_back(Vec3d(-0.3, -0.3, -0.3));
  pts.push_back(Vec3d(-0.33, -0.3, -0.3));
  pts.push_back(Vec3d(0.75, 0.45, 0.35));
  check_against_brute_force<double>(pts, 0.1, Vec3d(0, 0, 0), Vec3d(0.6, 0.4, 0.3));
}

}  // namespace
