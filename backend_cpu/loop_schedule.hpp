#pragma once
// The schedules of the CPU backend's loops. The cell sort gives each kind of particle index
// ranges of its own (the cell index runs z outermost, so a tank's back wall is one slab of
// cells), and static chunks left some threads with only walls to skip in every fluid loop:
// from 4 threads on, the busiest of the scaling dam break's chunks held 1.35x the mean work
// (`pec_chunk_balance`, docs/performance.md, "OpenMP strong scaling").
// - Loops over all particles say `schedule(runtime)`: dynamic chunks of kParticleChunk,
//   unless the user chose a schedule with a non-empty OMP_SCHEDULE.
// - Loops over the compact list of solid particles (PEC_OMP_FOR_SOLIDS) take dynamic chunks
//   of 16: a body may have only a thousand particles, each with its ~60-80 bonds, so chunks
//   of 256 would leave most threads idle.
// Every loop writes only its own particle's fields and every floating-point sum goes through
// blocked_reduce, so the results do not depend on the schedule.

#include <omp.h>

#include <cstdlib>

#define PEC_OMP_FOR_SOLIDS _Pragma("omp parallel for schedule(dynamic, 16)")

namespace pec::cpu {

// Sets the run-sched-var of the calling thread, the one that then runs the passes (an
// OpenMP ICV is per thread: a pipeline driven from another thread gets libgomp's default,
// dynamic chunks of 1).
inline void use_particle_loop_schedule() {
  constexpr int kParticleChunk = 256;
  const char* user = std::getenv("OMP_SCHEDULE");
  if (user == nullptr || *user == '\0') omp_set_schedule(omp_sched_dynamic, kParticleChunk);
}

}  // namespace pec::cpu
