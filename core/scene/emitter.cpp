#include "core/scene/emitter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/physics/emitter_slots.hpp"

namespace pec {

namespace {
// Two unit vectors that span the plane normal to the unit vector d.
void plane_basis(const Vec3d& d, Vec3d& u, Vec3d& w) {
  const Vec3d a = std::abs(d.x) < 0.9 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
  u = cross(d, a);
  u = u / norm(u);
  w = cross(d, u);
}
}  // namespace

EmitterState::EmitterState(const Scene& scene, std::int64_t first_id)
    : scene_(scene), next_id_(first_id), travel_(scene.emitters.size(), 0.0) {
  const double dx = scene.spacing;
  for (const Emitter& e : scene.emitters) {
    Vec3d u, w;
    plane_basis(e.direction, u, w);
    const int m = static_cast<int>(std::floor(e.radius / dx));
    std::vector<Vec3d> pts;
    for (int a = -m; a <= m; ++a)
      for (int b = -m; b <= m; ++b)
        if ((a * a + b * b) * dx * dx <= e.radius * e.radius)
          pts.push_back(double(a) * dx * u + double(b) * dx * w);
    disc_.push_back(pts);
  }
}

ParticleState EmitterState::emit(double t, double dt, const Occupancy& occupied) {
  ParticleState out;
  out.n_phases = scene_.phase_count();
  const double dx = scene_.spacing, volume = dx * dx * dx;
  // Every slot of every layer that leaves a nozzle in this step, then one query for all.
  std::vector<Vec3d> slot, slot_v;
  std::vector<std::size_t> owner;
  for (std::size_t e = 0; e < scene_.emitters.size(); ++e) {
    const Emitter& em = scene_.emitters[e];
    const double active = std::min(t + dt, em.end) - std::max(t, em.start);
    if (active <= 0) continue;
    travel_[e] += em.speed * active;
    while (travel_[e] >= dx) {
      travel_[e] -= dx;
      const Vec3d base = em.center + travel_[e] * em.direction;
      for (const Vec3d& off : disc_[e]) {
        slot.push_back(base + off);
        slot_v.push_back(em.speed * em.direction);
        owner.push_back(e);
      }
    }
  }
  if (slot.empty()) return out;
  const double clearance = kEmitterClearance * dx;
  std::vector<std::uint8_t> taken =
      occupied ? occupied(slot, slot_v, dt, clearance) : std::vector<std::uint8_t>(slot.size(), 0);
  if (taken.size() != slot.size())
    throw std::logic_error("emit: the occupancy query answered for " +
                           std::to_string(taken.size()) + " of " + std::to_string(slot.size()) +
                           " slots");
  // Two nozzles open at once in the same place must not fill each other's slots either.
  const bool several =
      std::any_of(owner.begin(), owner.end(), [&](std::size_t e) { return e != owner.front(); });
  for (std::size_t a = 0; several && a < slot.size(); ++a)
    for (std::size_t b = 0; b < a && !taken[a]; ++b)
      if (owner[b] != owner[a] && !taken[b] && norm2(slot[a] - slot[b]) < clearance * clearance)
        taken[a] = 1;
  for (std::size_t a = 0; a < slot.size(); ++a) {
    if (taken[a]) {
      ++blocked_;
      continue;
    }
    const Emitter& em = scene_.emitters[owner[a]];
    const Vec3d vel = em.speed * em.direction;
    const auto material = static_cast<std::int32_t>(scene_.fluids.size() + owner[a]);
    out.push_back(slot[a], vel, em.density * volume, volume, Kind::Fluid, material);
    const std::size_t i = out.size() - 1;
    out.id[i] = next_id_++;
    for (int k = 0; k < (out.multiphase() ? out.n_phases : 0); ++k) {
      out.fraction[i * out.n_phases + k] = em.fractions[k];
      out.phase_velocity[i * out.n_phases + k] = vel;
    }
  }
  return out;
}

void EmitterState::restore(std::int64_t next_id, const std::vector<double>& travel) {
  if (travel.size() != travel_.size())
    throw std::invalid_argument("the checkpoint has " + std::to_string(travel.size()) +
                                " emitters, the scene " + std::to_string(travel_.size()));
  next_id_ = next_id;
  travel_ = travel;
}

}  // namespace pec
