#pragma once
// ParticleState: the host-side structure of arrays every backend uploads from and downloads
// to. It is always double: the CPU reference in double is the truth, and backends in float
// convert on upload/download. Particles of all kinds live in one set of arrays.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/math.hpp"

namespace pec {

// Removed: fluid that left the domain (integrate). It keeps its mass, id and last position
// for the frames, but is in no neighbour list and no pass (docs/output.md).
enum class Kind : std::uint8_t { Fluid = 0, Boundary = 1, Solid = 2, Removed = 3 };

// Who keeps a neighbour list (both backends' build_neighbors): fluid for every fluid pass,
// solids for the fluid's push on them, walls only for the extrapolated wall pressure
// (solver.wall_pressure); and whom it lists: a wall its fluid neighbours, the others every
// particle but Removed.
PEC_HD inline bool keeps_neighbor_list(std::uint8_t kind, bool wall_lists) {
  return kind == static_cast<std::uint8_t>(Kind::Fluid) ||
         kind == static_cast<std::uint8_t>(Kind::Solid) ||
         (wall_lists && kind == static_cast<std::uint8_t>(Kind::Boundary));
}
PEC_HD inline bool lists_neighbor(std::uint8_t kind, std::uint8_t neighbor) {
  return kind == static_cast<std::uint8_t>(Kind::Boundary)
             ? neighbor == static_cast<std::uint8_t>(Kind::Fluid)
             : neighbor != static_cast<std::uint8_t>(Kind::Removed);
}

// Peridynamic bonds of solid particles, built once in the rest configuration (CSR). Indexed
// by particle *id* (not position), so reordering particles never moves them: the bonds of
// the particle with id k are [offset[k], offset[k+1]), each naming its partner's id.
struct Bonds {
  std::vector<std::uint64_t> offset;    // size max_id + 2 (or empty: no solid)
  std::vector<std::int64_t> partner;    // partner id
  std::vector<std::uint64_t> reverse;   // index of the bond partner -> this particle
  std::vector<double> rest_length;      // |x_q - x_p| at rest [m]
  std::vector<std::uint8_t> broken;     // 1 once its stretch passed the critical stretch
  std::vector<double> plastic;          // plastic extension e^p [m]
  std::vector<double> weighted_volume;  // m_p = sum_q omega x^2 V_q, by id [m^5]
  // Each bond's weights at its owner, n^T A n [1/m^5] and n^T C n from the owner's fitted
  // tensors (core/physics/peridynamics_fit.hpp), computed once from the exact rest
  // positions: a float run's checkpoint holds them rounded, so nothing is derived from them.
  std::vector<double> dilation_weight;
  std::vector<double> shear_weight;
  std::size_t size() const { return partner.size(); }
};

// A named per-particle array, for writers and comparisons that treat every field alike.
struct FieldView {
  enum class Type { Float64, Int32, Int64, UInt8 };
  std::string name;
  Type type;
  int components;    // 1 or 3
  const void* data;  // components * size() elements
  // Bytes of one element, and of the field over n particles.
  std::size_t element_bytes() const;
  std::size_t bytes(std::size_t n) const {
    return n * element_bytes() * static_cast<std::size_t>(components);
  }
};

struct ParticleState {
  std::vector<Vec3d> x;       // position [m]
  std::vector<Vec3d> v;       // velocity [m/s]
  std::vector<Vec3d> x_rest;  // rest position (kinematic motion is evaluated from it)
  // Solid: displacement u from x_rest, the solid's own position state (x = x_rest + u is
  // kept for the neighbour search and the fluid). Bonds stretch by differences of u, which
  // float resolves far below the rounding of x (docs/validation.md). Zero for other kinds.
  std::vector<Vec3d> displacement;
  std::vector<double> mass;            // [kg]; boundary: rho_0 of the fluid times rest_volume
  std::vector<double> rest_volume;     // V^0 [m^3]; boundary: Akinci et al. 2012 volume
  std::vector<std::uint8_t> kind;      // Kind
  std::vector<std::int32_t> material;  // fluid: fluid body; boundary: boundary body
  std::vector<std::int64_t> id;        // index at creation, stable under reordering

  // DFSPH
  std::vector<double> density;  // compression ratio gamma = sum_j V_j^0 W_ij
  std::vector<double> factor;   // DFSPH factor alpha_i
  std::vector<double> kappa;    // density-solve stiffness [Pa], kept for warm start
  std::vector<double>
      kappa_prior;               // the density-solve total of the step before (bounded warm start)
  std::vector<double> kappa_v;   // divergence-solve stiffness [Pa], kept for warm start
  std::vector<double> pressure;  // p = kappa * gamma^2 [Pa]
  std::vector<std::int32_t> neighbor_count;

  // peridynamic solid (zero for other kinds)
  std::vector<double> dilation;      // theta_p, Eq. (14) [-]
  std::vector<double> damage;        // broken fraction of the particle's bonds [-]
  std::vector<std::int32_t> handle;  // index into the scene's handles of its body, -1: none
  Bonds bonds;

  // multiphase fluid (empty unless n_phases > 1): phase k of particle i at [i * n_phases + k]
  int n_phases = 1;
  std::vector<double> fraction;       // volume fraction alpha_k, Eq. (5) [-]
  std::vector<Vec3d> phase_velocity;  // phase velocity v_k, Eq. (7) [m/s]
  bool multiphase() const { return n_phases > 1; }

  // porous media (empty unless the scene has a porous solid; docs/physics.md "Porous solid"):
  // saturation has n_phases entries per particle (fluid: absorbed fraction S_f,k of its
  // volume; porous solid: S_p,k of its pore volume), porosity and pore pressure one (0 for
  // non-porous particles).
  bool porous = false;
  std::vector<double> saturation;     // [-]
  std::vector<double> porosity;       // phi, Eq. (16) [-]
  std::vector<double> pore_pressure;  // p^D, Eq. (12) [Pa]
  // s of Eq. (13), the fraction of its dry stiffness a porous particle keeps (1 for others):
  // the lowest that wetting has taken it to, unless its material's softening recovers
  // (docs/physics.md, "Softening").
  std::vector<double> stiffness;  // [-]
  // sum_k of particle i's saturations (0 without porous media)
  double saturation_sum(std::size_t i) const {
    double sum = 0;
    if (porous)
      for (int k = 0; k < n_phases; ++k) sum += saturation[i * n_phases + k];
    return sum;
  }

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n);
  std::size_t count(Kind k) const;

  // Appends one particle with every per-particle field at its default.
  void push_back(const Vec3d& pos, const Vec3d& vel, double m, double volume, Kind k,
                 std::int32_t mat);

  // Moves particle i by d; a solid moves through its displacement, so x = x_rest + u holds.
  void displace(std::size_t i, const Vec3d& d) {
    x[i] += d;
    if (kind[i] == static_cast<std::uint8_t>(Kind::Solid)) displacement[i] += d;
  }

  // Throws std::invalid_argument naming the first solid particle whose x is not
  // x_rest + displacement (to float rounding): a caller that moved x alone.
  void check_displacement() const;
  // Throws std::invalid_argument naming the first particle whose kind is not 0 to 3 or whose
  // body index (material) is outside the scene's tables: fluid and removed particles index
  // `fluids` bodies (fluid bodies, then emitters), walls `boundaries`, solids `solids`.
  // Backends call it in upload, before any table is read with it.
  void check_bodies(std::size_t fluids, std::size_t boundaries, std::size_t solids) const;
  // Throws std::invalid_argument unless every per-particle field a backend appends in
  // add_particles is sized for size() particles (its phases, its pores): a layer whose arrays
  // fell out of step would be read past its end.
  void check_layer_sizes() const;
  // Throws std::invalid_argument naming the first porous array (saturation, porosity,
  // pore_pressure, stiffness) not sized for the particles, the first porosity outside [0, 1]
  // or above 0 on a particle that is not solid, or the first stiffness outside (0, 1] or other
  // than 1 on a particle without pores (porosity 0): a state assembled or edited by hand. The
  // solid's forces read the stiffness of every solid particle, the pressure solve every
  // neighbour's porosity.
  void check_porous_fields() const;

  // Every per-particle array, in a fixed order (the VTU writer and the comparator use it).
  std::vector<FieldView> fields() const;
};

}  // namespace pec
