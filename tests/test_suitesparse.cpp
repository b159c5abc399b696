// SuiteSparse is found and links: CHOLMOD through Eigen solves a 1D Poisson system exactly.

#include <gtest/gtest.h>

#include <Eigen/CholmodSupport>
#include <Eigen/Sparse>

TEST(SuiteSparse, CholmodSolvesPoisson1D) {
  const int n = 50;
  Eigen::SparseMatrix<double> A(n, n);
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) {
    t.emplace_back(i, i, 2.0);
    if (i > 0) t.emplace_back(i, i - 1, -1.0);
    if (i + 1 < n) t.emplace_back(i, i + 1, -1.0);
  }
  A.setFromTriplets(t.begin(), t.end());
  // -u'' = 1 on a grid of unit spacing, u = 0 beyond both ends: u_i = (i + 1)(n - i) / 2.
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(n);
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>> solver(A);
  ASSERT_EQ(solver.info(), Eigen::Success);
  const Eigen::VectorXd u = solver.solve(b);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(u[i], 0.5 * (i + 1) * (n - i), 1e-9);
}
