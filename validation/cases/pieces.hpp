#pragma once
// Pieces of a fractured solid: connected components of the solid particles through their
// unbroken bonds (shared by `fracture` and the breaking scenes).

#include <algorithm>
#include <functional>
#include <numeric>
#include <vector>

#include "core/state.hpp"

namespace pec::validation {

// Pieces that hold at least `min_particles` solid particles i with counted(i) (all solids
// by default): a piece reaching into both halves of a body counts in each half where it
// holds that many.
inline int count_pieces(const ParticleState& s,
                        const std::function<bool(std::size_t)>& counted = {},
                        int min_particles = 1) {
  const Bonds& b = s.bonds;
  std::vector<std::int64_t> parent(b.weighted_volume.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::int64_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (std::size_t k = 0; k + 1 < b.offset.size(); ++k)
    for (std::uint64_t e = b.offset[k]; e < b.offset[k + 1]; ++e)
      if (!b.broken[e]) parent[find(static_cast<std::int64_t>(k))] = find(b.partner[e]);
  std::vector<int> held(parent.size(), 0);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(Kind::Solid) && (!counted || counted(i)))
      ++held[find(s.id[i])];
  int pieces = 0;
  for (const int n : held) pieces += n >= std::max(1, min_particles) ? 1 : 0;
  return pieces;
}

}  // namespace pec::validation
