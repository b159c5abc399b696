#pragma once
// Green-Ampt capillary rise against gravity from rest (`jurin`, `imbibition_scene`):
//   phi dz/dt = (k / eta) (P_c - rho g z) / z,  z_eq = P_c / (rho g),
// integrated: a t = -zeta - ln(1 - zeta), zeta = z / z_eq, a = k rho g / (eta phi z_eq).
// P_c is the model's capillary pressure, pec::capillary_pressure (rho psi_c / 2).

#include <algorithm>
#include <cmath>

#include "core/physics/porous.hpp"

namespace pec::validation {

// Jurin's height P_c / (rho g) of the model's capillary pressure for intensity psi_c.
inline double jurin_height(double rho, double psi_c, double g) {
  return capillary_pressure(rho, psi_c) / (rho * g);
}

// z(t), by inverting a t = -zeta - ln(1 - zeta) with Newton.
inline double green_ampt_rise(double t, double a, double z_eq) {
  const double target = a * t;
  if (target <= 0) return 0;
  // Small times: zeta^2 / 2 ~ a t; large: zeta ~ 1 - exp(-1 - a t).
  double zeta = target < 1 ? std::sqrt(2 * target) : 1 - std::exp(-1 - target);
  zeta = std::min(zeta, 1 - 1e-15);
  for (int it = 0; it < 60; ++it) {
    const double f = -zeta - std::log1p(-zeta) - target;
    const double df = zeta / (1 - zeta);
    const double next = std::clamp(zeta - f / df, 0.5 * zeta, 0.5 * (zeta + 1));
    if (std::abs(next - zeta) < 1e-14) break;
    zeta = next;
  }
  return zeta * z_eq;
}

// The rate a of the rise for porosity phi, permeability k [m^2], viscosity eta [Pa s],
// density rho and gravity g, towards z_eq.
inline double green_ampt_rate(double phi, double k, double eta, double rho, double g, double z_eq) {
  return k * rho * g / (eta * phi * z_eq);
}

}  // namespace pec::validation
