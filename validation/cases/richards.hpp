#pragma once
// The model's own continuum for a column drawing fluid against gravity (docs/physics.md,
// "Moving fronts"): each absorbed particle moves against the pore drag at
//   v = -m (psi_c dS/dz + g),   m = rho k / (eta phi),
// so phi dS/dt + d(phi S v)/dz = 0: a Richards equation with the linear retention of Eq. (8)'s
// capillary source and relative permeability S, degenerate at S = 0 (a front of finite
// speed). Green-Ampt is its sharp-front approximation; `jurin` compares both with the
// particles, so that what the model implies and what the particles resolve are told apart.
// Finite volumes on [0, height] with S = inlet at z = 0 (the reservoir's surface, the pores
// below it full as Green-Ampt assumes) and no flux at the top; explicit steps, the
// diffusive term central, the gravity term upwind (it carries the cell above down).

#include <algorithm>
#include <cmath>
#include <vector>

namespace pec::validation {

class RichardsColumn {
 public:
  RichardsColumn(double mobility, double psi_c, double g, double inlet, double height, int cells)
      : m_(mobility),
        psi_(psi_c),
        g_(g),
        inlet_(inlet),
        dz_(height / cells),
        s_(cells, 0.0),
        flux_(cells + 1, 0.0) {
    // The diffusivity m psi_c S is largest at the inlet: dt = 0.2 dz^2 / D is 0.4 of the
    // interior cells' explicit bound dz^2 / (2 D) and 0.6 of the inlet cell's dz^2 / (3 D)
    // (its face value half a cell away); the gravity term's CFL number is kept at 0.5 apart
    // (at z_eq / 50 cells it is 0.002 of the diffusive one's).
    dt_ = 0.2 * dz_ * dz_ / (m_ * psi_ * std::max(inlet_, 1e-12));
    if (g_ > 0) dt_ = std::min(dt_, 0.5 * dz_ / (m_ * g_));
  }

  // Steps until the time reaches t (no step past it).
  void advance(double t) {
    const std::size_t n = s_.size();
    while (time_ < t) {
      const double dt = std::min(dt_, t - time_);
      for (std::size_t i = 0; i < n; ++i) {
        const double below = i == 0 ? inlet_ : s_[i - 1], here = s_[i];
        const double d = i == 0 ? 0.5 * dz_ : dz_;  // the inlet value sits on the face
        flux_[i] = -m_ * (0.5 * (below + here) * psi_ * (here - below) / d + g_ * here);
      }
      flux_[n] = 0;
      for (std::size_t i = 0; i < n; ++i)
        s_[i] = std::max(0.0, s_[i] - dt * (flux_[i + 1] - flux_[i]) / dz_);
      time_ += dt;
    }
  }

  // Where S first falls below half the inlet value, interpolated between cell centres (the
  // front `jurin` reads off the particles); 0 while the first cell is below it.
  double half_point() const {
    const double half = 0.5 * inlet_;
    for (std::size_t i = 0; i + 1 < s_.size(); ++i)
      if (s_[i] >= half && s_[i + 1] < half)
        return (i + 0.5) * dz_ + (s_[i] - half) / (s_[i] - s_[i + 1]) * dz_;
    return 0;
  }

  double time() const { return time_; }
  const std::vector<double>& saturation() const { return s_; }
  double spacing() const { return dz_; }

 private:
  double m_, psi_, g_, inlet_, dz_, dt_ = 0, time_ = 0;
  std::vector<double> s_, flux_;
};

}  // namespace pec::validation
