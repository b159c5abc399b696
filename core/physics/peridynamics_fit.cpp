#include "core/physics/peridynamics_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "core/physics/peridynamics.hpp"

namespace pec {

namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;

// n^T T n = features(n) . T for T stored as xx, yy, zz, xy, xz, yz.
Vector6 features(const Vec3d& n) {
  Vector6 f;
  f << n.x * n.x, n.y * n.y, n.z * n.z, 2 * n.x * n.y, 2 * n.x * n.z, 2 * n.y * n.z;
  return f;
}

SymTensor to_tensor(const Vector6& v) { return {v[0], v[1], v[2], v[3], v[4], v[5]}; }
Vector6 isotropic(double s) {
  Vector6 v;
  v << s, s, s, 0, 0, 0;
  return v;
}

// n^T E n for the five orthonormal traceless strains (E : E = 1).
std::array<double, 5> deviatoric_modes(const Vec3d& n) {
  const double r2 = std::sqrt(2.0), r6 = 1 / std::sqrt(6.0);
  return {r2 * n.x * n.y, r2 * n.y * n.z, r2 * n.x * n.z, (n.x * n.x - n.y * n.y) / r2,
          r6 * (n.x * n.x + n.y * n.y - 2 * n.z * n.z)};
}

struct Bond {
  double x, volume, omega;
  Vec3d n;
  Vector6 f;
};

// The largest s in [0, 1] with g(s) <= limit, g convex and g(0) <= limit.
template <typename G>
double largest_feasible(G g, double limit) {
  if (g(1.0) <= limit) return 1.0;
  double lo = 0, hi = 1;
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) <= limit ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

PdParticleFit pd_fit_particle(double delta, const std::vector<std::pair<Vec3d, double>>& bonds,
                              double max_stiffening) {
  PdParticleFit fit;
  std::vector<Bond> b;
  for (const auto& [xi, vol] : bonds) {
    const double x = norm(xi);
    if (!(x > 0)) continue;
    const Vec3d n = xi / x;
    b.push_back({x, vol, pd_influence(delta, x), n, features(n)});
    fit.m += b.back().omega * x * x * vol;
  }
  const Vector6 lps = isotropic(fit.m > 0 ? 3 / fit.m : 0.0);
  fit.dilation = to_tensor(lps);
  fit.shear = to_tensor(isotropic(1.0));
  if (b.empty() || !(fit.m > 0)) return fit;

  // A: sum_q a_q omega x^2 V n n^T = I, a_q = f(n) . A (Eq. 14 exact for every strain).
  Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
  for (const Bond& q : b) {
    const double w = q.omega * q.x * q.x * q.volume;
    Vector6 row;
    row << q.n.x * q.n.x, q.n.y * q.n.y, q.n.z * q.n.z, q.n.x * q.n.y, q.n.x * q.n.z, q.n.y * q.n.z;
    M += w * row * q.f.transpose();
  }
  Vector6 A = lps;
  const Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>> svd(M);
  const auto& sv = svd.singularValues();
  if (b.size() >= 6 && sv(5) > 1e-8 * sv(0)) {
    Vector6 rhs;
    rhs << 1, 1, 1, 0, 0, 0;
    const Vector6 exact = Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>>(M).solve(rhs);
    if (exact.allFinite()) {
      const auto stiffness = [&](double s) {
        const Vector6 t = lps + s * (exact - lps);
        double sum = 0;
        for (const Bond& q : b) sum += std::pow(q.f.dot(t) * q.omega * q.x, 2) * q.volume;
        return sum;
      };
      A = lps + largest_feasible(stiffness, max_stiffening * stiffness(0.0)) * (exact - lps);
    }
  }
  fit.dilation = to_tensor(A);

  // The deviatoric extension of each mode with this A: e^d = x (n^T E n) - theta x / 3.
  std::array<double, 5> theta{};
  for (const Bond& q : b) {
    const auto mode = deviatoric_modes(q.n);
    for (int k = 0; k < 5; ++k) theta[k] += q.f.dot(A) * q.omega * q.x * q.x * mode[k] * q.volume;
  }
  std::vector<std::array<double, 5>> ed(b.size());
  double S = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const auto mode = deviatoric_modes(b[i].n);
    for (int k = 0; k < 5; ++k) {
      ed[i][k] = b[i].x * (mode[k] - theta[k] / 3);
      S += b[i].omega * ed[i][k] * ed[i][k] * b[i].volume;
    }
  }
  if (!(S > 0)) return fit;
  const double c = 2 * fit.m / (3 * S);  // the five modes' mean energy exact (as before)
  fit.shear = to_tensor(isotropic(c));

  // C: (15 / 2m) sum_q c_q omega e^d_k e^d_l V = delta_kl (15 equations, least squares).
  Eigen::Matrix<double, 15, 6> J = Eigen::Matrix<double, 15, 6>::Zero();
  Eigen::Matrix<double, 15, 1> target = Eigen::Matrix<double, 15, 1>::Zero();
  Eigen::Matrix<double, 1, 6> trace_row = Eigen::Matrix<double, 1, 6>::Zero();
  int row = 0;
  for (int k = 0; k < 5; ++k)
    for (int l = k; l < 5; ++l, ++row) {
      for (std::size_t i = 0; i < b.size(); ++i)
        J.row(row) += (15 / (2 * fit.m)) * b[i].omega * ed[i][k] * ed[i][l] * b[i].volume *
                      b[i].f.transpose();
      if (k == l) {
        target(row) = 1;
        trace_row += J.row(row);
      }
    }
  const Eigen::JacobiSVD<Eigen::Matrix<double, 15, 6>> ls(
      J, Eigen::ComputeThinU | Eigen::ComputeThinV);
  if (b.size() < 6 || !(ls.singularValues()(5) > 1e-8 * ls.singularValues()(0))) return fit;
  Vector6 C = ls.solve(target);
  const double trace = trace_row.dot(C);  // the five modes' summed energy, 5 when exact
  if (!C.allFinite() || !(trace > 0)) return fit;
  C *= 5 / trace;
  // Bounded: every bond's weight within [c / max, c max] of the scalar's.
  double s = 1;
  for (const Bond& q : b) {
    const double cq = q.f.dot(C);
    if (cq > c * max_stiffening) s = std::min(s, (c * max_stiffening - c) / (cq - c));
    if (cq < c / max_stiffening) s = std::min(s, (c - c / max_stiffening) / (c - cq));
  }
  fit.shear = to_tensor(isotropic(c) + std::max(s, 0.0) * (C - isotropic(c)));
  return fit;
}

}  // namespace pec
