#pragma once
// States the cross-backend comparison runs from: a random-but-valid one with edge cases
// planted, and the start of every built-in scene.

#include <string>
#include <vector>

#include "core/scene/scene.hpp"
#include "core/state.hpp"

namespace pec::validation {

struct CrossState {
  std::string name;
  Scene scene;
  ParticleState state;
};

// A jittered fluid block with random velocities in a tank with a moving paddle, plus an
// isolated fluid particle, particles exactly on cell borders, a particle outside the domain
// (clamped to the border cells) and a compressed cluster. Deterministic for a seed.
// `projected`: the same state with the projected density scheme, relaxation, Chebyshev
// acceleration and a partial warm start, so every branch of the density solve is compared.
CrossState random_cross_state(unsigned seed, bool projected = false);
// The same tank with a three-phase mixture (drift, diffusion, a tight Sec. 5.2 threshold),
// random fractions (some phases absent) and phase velocities, and a few particles whose
// drift must be flagged, so every branch of the mixture passes is compared.
CrossState random_mixture_state(unsigned seed);
// Solids next to fluid: a porous, softening, swelling, breakable block (permeable to water
// only in the mixture variant) beside a pool holding absorbed fluid, and a plastic, breakable bar
// held by a moving handle, in a tank. Planted: jittered solids (stretched bonds), broken bonds and
// plastic extensions, fluid particles dry, saturated and in between, random pore contents,
// porosities and pore pressures. `mixture`: two phases (water, oil), else one (water).
CrossState random_porous_state(unsigned seed, bool mixture);

// Every built-in scene at its own resolution, as `pec run` starts it.
std::vector<CrossState> builtin_cross_states();

}  // namespace pec::validation
