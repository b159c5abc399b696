#include "core/memory_estimate.hpp"

#include <cmath>

#include "core/math.hpp"

namespace pec {

namespace {

template <typename T>
double bytes_of(const std::vector<T>& v) {
  return static_cast<double>(v.size() * sizeof(T));
}

double host_bytes(const ParticleState& s) {
  double b = bytes_of(s.x);
  for (const FieldView& f : s.fields()) b += static_cast<double>(f.bytes(s.size()));
  const Bonds& k = s.bonds;
  b += bytes_of(k.offset) + bytes_of(k.partner) + bytes_of(k.reverse) + bytes_of(k.rest_length) +
       bytes_of(k.broken) + bytes_of(k.plastic) + bytes_of(k.weighted_volume) +
       bytes_of(k.dilation_weight) + bytes_of(k.shear_weight);
  return b;
}

// Neighbours per particle of a full lattice neighbourhood at the scene's support factor.
double lattice_neighbors(double support_factor) {
  return 4.0 / 3.0 * kPi * support_factor * support_factor * support_factor;
}

// One backend's arrays at R bytes per real; `cuda` adds its sort keys and reorder spares.
double backend_bytes(const ParticleState& s, const Scene& scene, double R, bool cuda) {
  const double n = static_cast<double>(s.size());
  const double moving = static_cast<double>(s.count(Kind::Fluid) + s.count(Kind::Solid));
  const double np = s.n_phases, mp = s.multiphase() ? np : 0.0, pp = s.porous ? np : 0.0;
  double per = 25 * R + 21;  // x, v, x_rest, u, 13 scalars, kind, material, count, id, handle
  per += 7 * R;              // solver residual, increments, totals, previous; accelerations
  if (cuda) per += 4 * R + 13 + 16 + 8;  // reorder spares, cell keys (2), sort order (2)
  if (cuda) per += 10 * R;               // the solve's packed (x, A), (v, B) and (B, c)
  per += mp * (4 * R) * (cuda ? 2 : 1) + (mp > 0 ? 5 * R + 1 : 0);   // fractions, phase v
  per += pp * R * (cuda ? 3 : 2) + (s.porous ? 6 * R + 12 * R : 0);  // saturation, pore coupling
  const double nbrs = lattice_neighbors(scene.support_factor);
  double total = per * n + moving * (4 * nbrs) + 16 * n;  // neighbour lists, offsets, counts
  // Extrapolated wall pressure: a wall lists its fluid neighbours (at most half a
  // neighbourhood); the CPU keeps a stiffness per particle (CUDA's is in (B, c)).
  if (scene.solver.wall_pressure == WallPressure::Extrapolated)
    total += static_cast<double>(s.count(Kind::Boundary)) * (2 * nbrs) + (cuda ? 0.0 : R * n);
  const double bonds = static_cast<double>(s.bonds.size());
  const double ids = s.bonds.offset.empty() ? 0 : static_cast<double>(s.bonds.offset.size());
  // per bond: partner, reverse, broken, rest length, plastic extension and the two weights
  // (CUDA: the partner's slot too); per id: offset, index, m; the CPU's moment D per particle
  // (sized like the state), CUDA's four 4-vectors per solid (SolidPack)
  const double solids = static_cast<double>(s.count(Kind::Solid));
  total += bonds * (17 + 4 * R + (cuda ? 4 : 0)) + ids * (12 + R) +
           (cuda ? 16 * R * solids : (s.bonds.offset.empty() ? 0.0 : n * R));
  // Wall face normals at rest and turned, by id (walls are sampled last: ids up to n), when
  // solids can touch them (wall_face_normals_by_id).
  if (s.count(Kind::Solid) > 0 && s.count(Kind::Boundary) > 0) total += 2 * 3 * R * n;
  // The grid: two 4-byte cell bounds per cell of the support radius.
  const double h = scene.support_radius();
  double cells = 1;
  for (int a = 0; a < 3; ++a)
    cells *= std::ceil((scene.domain_max[a] - scene.domain_min[a]) / h) + 1;
  return total + 8 * cells;
}

}  // namespace

MemoryEstimate estimate_memory(const ParticleState& s, const Scene& scene) {
  MemoryEstimate m;
  m.host_state = host_bytes(s);
  m.cpu_double = backend_bytes(s, scene, 8, false);
  m.cuda_float = backend_bytes(s, scene, 4, true);
  m.cuda_double = backend_bytes(s, scene, 8, true);
  return m;
}

}  // namespace pec
