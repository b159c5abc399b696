#pragma once
// What a scene will hold in memory, before any backend allocates it (`pec check`, issue 9
// and 10): the host state exactly, and each backend's arrays by counting them (the fields,
// solver and reorder scratch, neighbour lists at the lattice's neighbour count, bonds, the
// grid). An estimate: neighbour counts of a moving fluid vary by some percent.

#include <cstddef>

#include "core/scene/scene.hpp"
#include "core/state.hpp"

namespace pec {

struct MemoryEstimate {
  double host_state = 0;                                   // bytes of the ParticleState, exact
  double cpu_double = 0, cuda_float = 0, cuda_double = 0;  // bytes
};

MemoryEstimate estimate_memory(const ParticleState& s, const Scene& scene);

}  // namespace pec
