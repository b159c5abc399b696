#pragma once
// The schedule of the CPU backend's particle loops, which all say `schedule(runtime)`: dynamic
// chunks of kChunk particles, unless the user chose one with OMP_SCHEDULE. The cell sort gives
// each kind of particle index ranges of its own (the cell index runs z outermost, so a tank's
// back wall is one slab of cells), and static chunks left some threads with only walls to skip
// in every fluid loop: the imbalance grows with the thread count (docs/performance.md, OpenMP
// strong scaling). Every loop writes only its own particle's fields and every floating-point
// sum goes through blocked_reduce, so the results do not depend on the schedule.

#include <omp.h>

#include <cstdlib>

namespace pec::cpu {

inline void use_particle_loop_schedule() {
  constexpr int kChunk = 256;
  if (std::getenv("OMP_SCHEDULE") == nullptr) omp_set_schedule(omp_sched_dynamic, kChunk);
}

}  // namespace pec::cpu
