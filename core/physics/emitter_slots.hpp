#pragma once
// Which slots of an emitter's next layer another particle already fills (core/scene/
// emitter.hpp). A nozzle that placed its layer on top of fluid splashed back into it gave the
// bunny's tap a particle at 1.67 times its rest density and stopped the run at 109 m/s
// (docs/physics.md, "Emitters"); a blocked slot stays empty instead.

#include <cstdint>

#include "core/grid_index.hpp"
#include "core/math.hpp"
#include "core/physics/advect.hpp"

namespace pec {

// An emitter slot counts as filled when a particle lies closer than this many spacings: a
// neighbour at 0.9 spacings adds 2.6 % more to the new one's compression than one at its
// lattice place a spacing away (cubic spline, support two spacings: W(0.45 h) - W(0.5 h)
// against the lattice sum), which the density solve absorbs; a downward or fast jet's own
// previous layer sits a spacing or more ahead.
constexpr double kEmitterClearance = 0.9;

template <typename T>
struct SlotQuery {
  const Vec3<T>* slot;  // the layer's positions
  std::int64_t count;
  Vec3<T> lo, hi;  // their bounding box grown by the clearance
  T clearance2;
};

// Calls mark(s) for every slot s closer than the clearance to the particle at x.
template <typename T, typename Mark>
PEC_HD inline void mark_occupied_slots(const SlotQuery<T>& q, const Vec3<T>& x, Mark&& mark) {
  if (outside_box(x, q.lo, q.hi)) return;
  // within_support rounds alike on both backends, so they block the same slots.
  for (std::int64_t s = 0; s < q.count; ++s)
    if (within_support(x, q.slot[s], q.clearance2)) mark(s);
}

// The query for `slots` (already in the backend's precision) at `clearance` [m].
template <typename T>
inline SlotQuery<T> make_slot_query(const Vec3<T>* slots, std::int64_t count, T clearance) {
  SlotQuery<T> q{slots, count, Vec3<T>(), Vec3<T>(), clearance * clearance};
  if (count == 0) return q;
  q.lo = q.hi = slots[0];
  for (std::int64_t s = 1; s < count; ++s)
    for (int a = 0; a < 3; ++a) {
      q.lo[a] = slots[s][a] < q.lo[a] ? slots[s][a] : q.lo[a];
      q.hi[a] = slots[s][a] > q.hi[a] ? slots[s][a] : q.hi[a];
    }
  const Vec3<T> c(clearance, clearance, clearance);
  q.lo -= c;
  q.hi += c;
  return q;
}

}  // namespace pec
