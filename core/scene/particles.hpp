#pragma once
// Scene -> particles: samples every body at the scene's spacing, crops to the domain, removes
// fluid particles that overlap a wall or lie inside a solid body, and gives each boundary
// particle its Akinci et al. (2012) volume.

#include <cstddef>
#include <vector>

#include "core/scene/scene.hpp"
#include "core/state.hpp"

namespace pec {

struct SamplingReport {
  std::vector<std::size_t> fluid_counts;     // per fluid body, after cropping and overlap removal
  std::vector<std::size_t> boundary_counts;  // per boundary body, after cropping
  std::vector<std::size_t> solid_counts;     // per solid body, after cropping
  std::size_t removed_outside = 0;           // particles outside the domain
  // fluid within spacing/2 of a wall or solid particle, inside a solid body (or within
  // spacing/4 of its surface), or compressed beside one (kStartCompression)
  std::size_t removed_overlap = 0;
};

// Throws SceneError for a body whose shape samples no particle at the scene's spacing, and
// for a domain that excludes every fluid particle.
ParticleState build_particles(const Scene& scene, SamplingReport* report = nullptr);

// Peridynamic bonds between solid particles of the same body within its horizon in the rest
// configuration, with their reverse bonds, rest lengths and each particle's
// weighted volume (core/physics/peridynamics.hpp). Called by build_particles.
// `horizon[b]` is the bond horizon of solid body b [m].
void build_bonds(ParticleState& s, const std::vector<double>& horizon);

// V_b = min(spacing^3, 1 / sum_{b'} W_bb') over the boundary particles of the same body
// (Akinci et al. 2012, Eq. 4 divided by rho_0). Akinci's volume alone over-weights the layer
// that faces the fluid, whose sum misses the fluid side: right for the single surface layer
// it was made for, 18 % too heavy for our lattice walls, several layers deep, where each
// particle is one lattice cell. The cap keeps the cell volume there and Akinci's
// correction where walls are sampled more densely (overlaps, curved staircases). A wall
// particle that comes with a rest volume (its lattice cell, sample_boundary_cells) is capped at it.
// See docs/physics.md, "Boundaries".
void compute_boundary_volumes(ParticleState& s, double support_radius, double spacing);

// The face normal of every wall particle, by particle id (core/physics/contact.hpp): the
// unit vector (of length 2 at an edge or corner, where the face's plane cuts into a
// neighbouring face's seat: contact.hpp's add_rounded) of -sum_k gradW_jk over the
// particles k of j's own wall body at rest, which
// points out of the wall's material; zero where that sum is below a tenth of sum_k |gradW_jk|
// (inside a wall three or more layers thick, or in a one-layer sheet: no side is a face
// there). Also zero where another wall covers the face at rest: a particle of another body
// within 0.9 spacings of where a solid particle resting on the face would sit, a spacing
// ahead along the normal (the spacing: to the nearest particle of the face's own body). A
// block standing on a floor then has no face down into the floor, whose push would drive a
// solid through it, while a slot a particle wide between two walls keeps its floor. The
// walls are read at rest: a kinematic wall that starts against another hides the faces they
// share for the whole run, and one that moves into contact keeps its faces toward the other.
// Empty when the state has no solid particle (only solids touch the faces).
std::vector<Vec3d> wall_face_normals_by_id(const ParticleState& s, double support_radius);
// Per boundary body, its particles whose own body's neighbours all lie in one plane or line
// through them (a sheet or rod one particle thick, rim included): a solid there has no face
// to rest on and passes through. `pec check` and `pec run` warn of them; all zero in a scene
// without solids.
std::vector<std::size_t> wall_sheet_particles(const ParticleState& s, double support_radius,
                                              std::size_t bodies);

// What Eq. (19) makes of a microscale body's sampling (`pec check`): the range of its pore
// particles' capillary porosity phi_p at rest, and how many sit in a cavity one particle
// across (shepard < 1/2: a line of pore particles, whose capillary lift is about half of
// its law's; docs/physics.md, "Microscale pores").
struct MicroscaleSampling {
  double min_porosity = 0, max_porosity = 0;
  std::size_t particles = 0, in_lines = 0;
};
// Eq. (19)'s sum sum_pp V_pp W_p,pp at each solid particle of body `solid_body` (itself and
// its body's particles within the support, rest volumes, current positions); NaN elsewhere.
std::vector<double> pore_shepard_sums(const ParticleState& s, const Scene& scene,
                                      std::size_t solid_body);
MicroscaleSampling microscale_sampling(const ParticleState& s, const Scene& scene,
                                       std::size_t solid_body);

}  // namespace pec
