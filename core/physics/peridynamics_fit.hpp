#pragma once
// The per-particle constants of the peridynamic solid, fitted once to each particle's own
// bond set at rest (core/physics/peridynamics.hpp uses them; docs/physics.md, "Solid",
// derives them). A truncated bond set (a surface, an edge, a corner) misreads a strain
// with the constants of a full sphere; these make it read every homogeneous strain right.

#include <array>
#include <utility>
#include <vector>

#include "core/math.hpp"

namespace pec {

// A symmetric tensor's components xx, yy, zz, xy, xz, yz.
using SymTensor = std::array<double, 6>;

struct PdParticleFit {
  double m = 0;        // weighted volume sum_q omega x^2 V_q
  SymTensor dilation;  // A: the bond's dilation weight is n^T A n (3 / m I for a full sphere)
  SymTensor shear;     // C: the bond's shear weight is n^T C n (I for a full sphere)
};

// Fits A so that theta_p = sum_q (n^T A n) omega x e V_q equals tr(eps) for every
// homogeneous small strain eps, and C so that the deviatoric energy (15 mu / 2 m) sum_q
// (n^T C n) omega (e^d)^2 V_q is mu eps_d : eps_d for every deviatoric strain (least
// squares over the 15 products of the five modes, then scaled so their mean is exact).
// Bounded: A is blended toward 3 / m I until the bond set's dilatational stiffness, sum_q
// (a_q omega x)^2 V_q, is at most `max_stiffening` times the full-sphere constant's, and C
// toward c I (c the scalar that makes the five modes' mean exact) until every weight lies
// in [1 / max_stiffening, max_stiffening] c; a set too poor to fit (fewer than 6 bonds,
// coplanar) keeps 3 / m I and c I. Both bounds are relative to the textbook constants of the
// same (truncated) bond set, not to the interior's. `bonds`: rest vectors x0_q - x0_p with
// V_q; delta the horizon.
PdParticleFit pd_fit_particle(double delta, const std::vector<std::pair<Vec3d, double>>& bonds,
                              double max_stiffening);

// The bound pd_fit_particle is built with (docs/physics.md: the solid substep is set by the
// interior's wave speed, which a corner fitted without bound would exceed).
constexpr double kPdMaxStiffening = 2.0;

}  // namespace pec
