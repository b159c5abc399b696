#pragma once
// Emitters (a nozzle, a faucet): layers of fluid particles on a disc, one layer each time the
// emitted column has advanced one spacing. A slot that another particle already fills (fluid
// splashed back into the nozzle, a solid in front of it) stays empty: the nozzle is blocked
// there (core/physics/emitter_slots.hpp).

#include <cstdint>
#include <functional>
#include <vector>

#include "core/scene/scene.hpp"
#include "core/state.hpp"

namespace pec {

class EmitterState {
 public:
  // New particles get ids from `first_id` on.
  EmitterState(const Scene& scene, std::int64_t first_id);

  // The layers that leave the nozzles during [t, t + dt]: fluid particles with their
  // emitter's material, fractions and velocity. A layer sits on the nozzle's plane moved
  // along its direction by how far it has travelled since it left.
  // `occupied(points, velocities, horizon, clearance)` says which points a particle comes
  // closer to than clearance within the horizon (Backend::occupied; the step's dt); without
  // it every slot is free.
  using Occupancy = std::function<std::vector<std::uint8_t>(const std::vector<Vec3d>& points,
                                                            const std::vector<Vec3d>& velocities,
                                                            double horizon, double clearance)>;
  ParticleState emit(double t, double dt, const Occupancy& occupied = {});

  // Slots left empty since construction because a particle filled them.
  std::int64_t blocked_slots() const { return blocked_; }

  std::int64_t next_id() const { return next_id_; }
  // Particles in one layer of emitter e.
  std::size_t layer_size(std::size_t e) const { return disc_[e].size(); }
  // Distance each emitter's column has advanced beyond its last layer [m] (a checkpoint
  // keeps it).
  const std::vector<double>& travel() const { return travel_; }
  // Continues from a checkpoint's next id and travel (one entry per emitter); throws
  // std::invalid_argument if the emitter count differs.
  void restore(std::int64_t next_id, const std::vector<double>& travel);

 private:
  const Scene& scene_;
  std::int64_t next_id_;
  std::int64_t blocked_ = 0;
  std::vector<double> travel_;
  std::vector<std::vector<Vec3d>> disc_;  // per emitter: lattice offsets in its disc
};

}  // namespace pec
