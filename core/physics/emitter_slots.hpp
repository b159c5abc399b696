#pragma once
// Which slots of an emitter's next layer another particle already fills (core/scene/
// emitter.hpp). A nozzle that placed its layer on top of fluid splashed back into it gave the
// bunny's tap a particle at 1.67 times its rest density and stopped the run at 109 m/s
// (docs/physics.md, "Emitters"); a blocked slot stays empty instead.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "core/grid_index.hpp"
#include "core/math.hpp"

namespace pec {

// An emitter slot counts as filled when a particle lies closer than this many spacings: a
// neighbour at 0.9 spacings adds 2.6 % more to the new one's compression than one at its
// lattice place a spacing away (cubic spline, support two spacings: W(0.45 h) - W(0.5 h)
// against the lattice sum), which the density solve absorbs; a downward or fast jet's own
// previous layer sits a spacing or more ahead.
constexpr double kEmitterClearance = 0.9;

template <typename T>
struct SlotQuery {
  const Vec3<T>* slot;    // the layer's positions
  const Vec3<T>* slot_v;  // the velocities its particles leave with
  std::int64_t count;
  Vec3<T> lo, hi;  // the box the slots sweep over the horizon, grown by the clearance
  T clearance2;
  T horizon;  // [s]
};

// Whether a particle at x moving at v comes closer than the clearance to the slot at s
// moving at vs within the horizon, both at their present velocities. A slot tested at its
// position alone was filled on top of fluid that a splash sent up the jet: the pair then
// met within the step at the sum of their speeds (a plug tap's new layer at 24-41 kPa,
// thrown sideways at 1.3-2.4 m/s and out of the sink; docs/physics.md, "Emitters").
// Rounded alike on both backends (the _rn helpers), so they block the same slots.
template <typename T>
PEC_HD inline bool comes_within(const Vec3<T>& x, const Vec3<T>& v, const Vec3<T>& s,
                                const Vec3<T>& vs, T horizon, T clearance2) {
  const Vec3<T> r = x - s, w = (v - vs) * horizon;
  const T rw = dot_rn(r, w), ww = dot_rn(w, w);
  // The relative path's closest point to the slot: t = -r.w / w.w, clamped to [0, 1].
  T t = 0;
  if (rw < 0 && ww > 0) t = -rw >= ww ? T(1) : -rw / ww;
  const Vec3<T> d = madd_rn(r, t, w);
  return dot_rn(d, d) < clearance2;
}

// Calls mark(s) for every slot s that the particle at x moving at v comes closer to than the
// clearance within the horizon.
template <typename T, typename Mark>
PEC_HD inline void mark_occupied_slots(const SlotQuery<T>& q, const Vec3<T>& x, const Vec3<T>& v,
                                       Mark&& mark) {
  // The particle's path over the horizon must reach the slots' box on every axis.
  const Vec3<T> end = madd_rn(x, q.horizon, v);
  for (int a = 0; a < 3; ++a) {
    const bool rising = end[a] > x[a];
    if ((rising ? end[a] : x[a]) < q.lo[a] || (rising ? x[a] : end[a]) > q.hi[a]) return;
  }
  for (std::int64_t s = 0; s < q.count; ++s)
    if (comes_within(x, v, q.slot[s], q.slot_v[s], q.horizon, q.clearance2)) mark(s);
}

// Backend::occupied's contract: one velocity per slot.
inline void require_slot_velocities(std::size_t slots, std::size_t velocities) {
  if (velocities != slots)
    throw std::invalid_argument("occupied: " + std::to_string(slots) + " slots, " +
                                std::to_string(velocities) + " velocities");
}

// The query for `slots` leaving at `slot_v` (already in the backend's precision) over
// `horizon` [s] at `clearance` [m].
template <typename T>
inline SlotQuery<T> make_slot_query(const Vec3<T>* slots, const Vec3<T>* slot_v, std::int64_t count,
                                    T horizon, T clearance) {
  SlotQuery<T> q{slots, slot_v, count, Vec3<T>(), Vec3<T>(), clearance * clearance, horizon};
  if (count == 0) return q;
  q.lo = q.hi = slots[0];
  for (std::int64_t s = 0; s < count; ++s)
    for (const Vec3<T>& p : {slots[s], slots[s] + slot_v[s] * horizon})
      for (int a = 0; a < 3; ++a) {
        q.lo[a] = p[a] < q.lo[a] ? p[a] : q.lo[a];
        q.hi[a] = p[a] > q.hi[a] ? p[a] : q.hi[a];
      }
  // A margin of a few roundings: the box only saves work, it must never drop a slot.
  const T m = clearance * T(1.001);
  const Vec3<T> c(m, m, m);
  q.lo -= c;
  q.hi += c;
  return q;
}

}  // namespace pec
