#pragma once
// What the pass tests share: a CPU reference (double) loaded with a state, its neighbours
// built, the passes under test run once, and the state read back.

#include "backend_cpu/cpu_backend.hpp"
#include "core/backend.hpp"
#include "core/state.hpp"

template <typename Passes>
pec::ParticleState cpu_after(const pec::ParticleState& s, const pec::SimParams& p,
                             Passes&& passes) {
  pec::cpu::CpuBackend<double> b;
  b.upload(s, p);
  b.build_neighbors();
  passes(b);
  pec::ParticleState out;
  b.download(out);
  return out;
}
