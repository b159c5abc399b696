#pragma once
// Heights of a scene's solid bodies, for the cases that watch a body sink, fall or stay.

#include <algorithm>
#include <cmath>

#include "core/state.hpp"

namespace pec::validation {

// Lowest, highest and mean height [m] of the solid particles of solid body `body` (its
// index in the scene's `solids`), or of all solid particles when body < 0.
struct HeightRange {
  double lo = INFINITY, hi = -INFINITY, mean = NAN;
};

inline HeightRange solid_heights(const ParticleState& s, int body = -1) {
  HeightRange e;
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.kind[i] != static_cast<std::uint8_t>(Kind::Solid)) continue;
    if (body >= 0 && s.material[i] != body) continue;
    e.lo = std::min(e.lo, s.x[i].y);
    e.hi = std::max(e.hi, s.x[i].y);
    sum += s.x[i].y;
    ++n;
  }
  if (n) e.mean = sum / static_cast<double>(n);
  return e;
}

}  // namespace pec::validation
