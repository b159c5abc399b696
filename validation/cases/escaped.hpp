#pragma once
// Fluid that got out: the scenes poured into a box container count what passed its walls.

#include <nlohmann/json.hpp>

#include "core/state.hpp"

namespace pec::validation {

// Fluid particles more than a spacing past a box container's cavity (`box`: its shape's
// JSON), and those removed for leaving the domain.
inline double escaped_from(const nlohmann::json& box, const ParticleState& s, double dx) {
  double n = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.kind[i] == static_cast<std::uint8_t>(Kind::Removed)) {
      ++n;
      continue;
    }
    if (s.kind[i] != static_cast<std::uint8_t>(Kind::Fluid)) continue;
    for (int a = 0; a < 3; ++a)
      if (s.x[i][a] < box["min"][a].get<double>() - dx ||
          s.x[i][a] > box["max"][a].get<double>() + dx) {
        ++n;
        break;
      }
  }
  return n;
}

}  // namespace pec::validation
