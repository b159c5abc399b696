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

// The Z-order codes the CUDA search sorts by: one code per cell, each code back to its
// cell, unequal axes included, and every aligned 2 x 2 x 2 block of cells a run of eight
// consecutive codes (what keeps a neighbourhood in few cache lines).
TEST(NeighborSearch, CurveCodesNumberEveryCellOnceAndKeepBlocksTogether) {
  const pec::GridIndex g =
      pec::GridIndex::make(pec::Vec3d(0, 0, 0), pec::Vec3d(6.5, 2.5, 1.25), 0.25);
  ASSERT_EQ(g.dims[0], 26);
  ASSERT_EQ(g.dims[1], 10);
  ASSERT_EQ(g.dims[2], 5);
  EXPECT_EQ(g.curve_bits(), 5 + 4 + 3);
  std::vector<std::uint64_t> codes;
  for (int z = 0; z < g.dims[2]; ++z)
    for (int y = 0; y < g.dims[1]; ++y)
      for (int x = 0; x < g.dims[0]; ++x) {
        const std::uint64_t c = g.curve_code(x, y, z);
        EXPECT_LT(c, std::uint64_t(1) << g.curve_bits());
        EXPECT_EQ(g.cell_of_curve_code(c), g.linear(x, y, z));
        codes.push_back(c);
      }
  std::sort(codes.begin(), codes.end());
  EXPECT_EQ(std::adjacent_find(codes.begin(), codes.end()), codes.end());
  EXPECT_EQ(g.curve_code(0, 0, 0), 0u);
  EXPECT_EQ(g.curve_code(1, 0, 0), 1u);
  EXPECT_EQ(g.curve_code(0, 1, 0), 2u);
  EXPECT_EQ(g.curve_code(0, 0, 1), 4u);
  for (int z = 0; z + 1 < g.dims[2]; z += 2)
    for (int y = 0; y + 1 < g.dims[1]; y += 2)
      for (int x = 0; x + 1 < g.dims[0]; x += 2) {
        const std::uint64_t base = g.curve_code(x, y, z);
        EXPECT_EQ(base % 8, 0u);
        for (int k = 1; k < 8; ++k)
          EXPECT_EQ(g.curve_code(x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1)), base + k);
      }
  // Past an axis's bits the others interleave alone: z has 3 bits and y 4, so x's fifth bit
  // (x = 16) comes right after y's fourth, at bit 11.
  EXPECT_EQ(g.curve_code(16, 0, 0), std::uint64_t(1) << 11);
  // An axis one cell long takes no bit.
  const pec::GridIndex flat =
      pec::GridIndex::make(pec::Vec3d(0, 0, 0), pec::Vec3d(1.0, 0.25, 0.5), 0.25);
  ASSERT_EQ(flat.dims[1], 1);
  EXPECT_EQ(flat.curve_bits(), 2 + 0 + 1);
  for (int z = 0; z < flat.dims[2]; ++z)
    for (int x = 0; x < flat.dims[0]; ++x)
      EXPECT_EQ(flat.cell_of_curve_code(flat.curve_code(x, 0, z)), flat.linear(x, 0, z));
  EXPECT_EQ(flat.curve_code(1, 0, 1), 3u);
}
