#pragma once
// The imbibition front of a porous column, shared by `washburn` and `jurin`: the solid
// particles' mean saturation S_p in slabs one spacing thick along an axis, and the position
// where it first falls below half its plateau (the largest slab mean near the inlet).

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "core/state.hpp"

namespace pec::validation {

struct SaturationFront {
  double front = 0;    // distance from `origin` along the axis; 0: nothing absorbed
  double plateau = 0;  // the saturation behind the front
  std::vector<std::pair<double, double>> profile;  // (distance, mean S_p) per slab
};

// axis: 0, 1, 2 for x, y, z; the plateau is the largest mean among the first `inlet_slabs`
// slabs past the first (the first is the inlet's face, half in the fluid).
inline SaturationFront saturation_front(const ParticleState& s, int axis, double origin, double dx,
                                        std::size_t inlet_slabs) {
  std::map<long, std::pair<double, int>> slabs;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(Kind::Solid)) {
      // floor, not round: lattice layers sit at origin + (k + 1/2) dx, where rounding
      // would split them between slabs k and k + 1 by the last bit.
      auto& e = slabs[static_cast<long>(std::floor((s.x[i][axis] - origin) / dx))];
      e.first += s.saturation[i * s.n_phases];
      ++e.second;
    }
  SaturationFront out;
  for (const auto& [b, e] : slabs) out.profile.push_back({(b + 0.5) * dx, e.first / e.second});
  for (std::size_t j = 1; j < std::min(out.profile.size(), inlet_slabs + 1); ++j)
    out.plateau = std::max(out.plateau, out.profile[j].second);
  const double half = 0.5 * out.plateau;
  for (std::size_t j = 0; j + 1 < out.profile.size() && out.plateau > 0; ++j) {
    const auto [xa, sa] = out.profile[j];
    const auto [xb, sb] = out.profile[j + 1];
    if (sa >= half && sb < half) {
      out.front = xa + (sa - half) / (sa - sb) * (xb - xa);
      break;
    }
  }
  return out;
}

}  // namespace pec::validation
