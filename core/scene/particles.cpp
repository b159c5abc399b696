#include "core/scene/particles.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "core/kernels.hpp"
#include "core/physics/peridynamics.hpp"
#include "core/physics/peridynamics_fit.hpp"
#include "core/physics/porous.hpp"
#include "core/scene/json_reader.hpp"

namespace pec {

namespace {

// The largest compression gamma - 1 that fluid placed beside a solid may start with.
constexpr double kStartCompression = 0.02;

// A hash grid for the one-time set-up queries here (the backends have their own grids).
class SetupGrid {
 public:
  SetupGrid(const std::vector<Vec3d>& pts, double cell) : pts_(pts), cell_(cell) {
    for (std::size_t i = 0; i < pts.size(); ++i) cells_[cell_of(pts[i])].push_back(i);
  }
  template <typename F>
  void for_each_near(const Vec3d& p, double radius, F&& f) const {
    const auto c = cell_of(p);
    const double r2 = radius * radius;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == cells_.end()) continue;
          for (std::size_t j : it->second)
            if (norm2(pts_[j] - p) < r2) f(j);
        }
  }

 private:
  using Cell = std::array<std::int64_t, 3>;
  Cell cell_of(const Vec3d& p) const {
    return {static_cast<std::int64_t>(std::floor(p.x / cell_)),
            static_cast<std::int64_t>(std::floor(p.y / cell_)),
            static_cast<std::int64_t>(std::floor(p.z / cell_))};
  }
  // Keyed by the cell coordinates themselves: a hash collision then costs time, never a
  // cell visited twice.
  struct CellHash {
    std::size_t operator()(const Cell& c) const {
      return static_cast<std::size_t>((static_cast<std::uint64_t>(c[0]) * 73856093ULL) ^
                                      (static_cast<std::uint64_t>(c[1]) * 19349663ULL) ^
                                      (static_cast<std::uint64_t>(c[2]) * 83492791ULL));
    }
  };
  const std::vector<Vec3d>& pts_;
  double cell_;
  std::unordered_map<Cell, std::vector<std::size_t>, CellHash> cells_;
};

bool in_domain(const Scene& s, const Vec3d& p) {
  for (int k = 0; k < 3; ++k)
    if (p[k] < s.domain_min[k] || p[k] > s.domain_max[k]) return false;
  return true;
}

// Sampling is refused before it starts when a body's lattice would hold more points than
// this, or all bodies' lattices together more than the total: the host state alone would
// then need tens of GB (about 250 B per particle with the backend's copy).
constexpr double kMaxLatticePoints = 2e8;
constexpr double kMaxTotalLatticePoints = 4e8;

double lattice_points(const Shape& shape, int layers, double dx) {
  Vec3d lo, hi;
  shape_bounds(shape, dx, layers, lo, hi);
  double cells = 1;
  for (int k = 0; k < 3; ++k) cells *= std::ceil((hi[k] - lo[k]) / dx) + 1;
  return cells;
}

void expect_sampleable(const Shape& shape, int layers, const char* list, std::size_t i, double dx) {
  const double cells = lattice_points(shape, layers, dx);
  if (!(cells <= kMaxLatticePoints))
    throw SceneError(json_read::index_path(list, i) + ".shape",
                     "would be sampled on a lattice of " + json_read::number_text(cells) +
                         " points at spacing " + json_read::number_text(dx) +
                         " (limit 2e8): raise the spacing or shrink the shape");
}

void expect_total_sampleable(const Scene& scene) {
  double total = 0;
  for (const auto& b : scene.boundaries) total += lattice_points(b.shape, b.layers, scene.spacing);
  for (const auto& b : scene.solids) total += lattice_points(b.shape, 0, scene.spacing);
  for (const auto& b : scene.fluids) total += lattice_points(b.shape, 0, scene.spacing);
  if (!(total <= kMaxTotalLatticePoints))
    throw SceneError("spacing",
                     "the bodies would be sampled on " + json_read::number_text(total) +
                         " lattice points in all at spacing " +
                         json_read::number_text(scene.spacing) +
                         " (limit 4e8, ~100 GB): raise the spacing or shrink the bodies");
}

void expect_samples(const std::vector<Vec3d>& pts, const char* list, std::size_t i, double dx) {
  if (pts.empty())
    throw SceneError(json_read::index_path(list, i) + ".shape",
                     "samples no particle at spacing " + json_read::number_text(dx) +
                         " (make the shape larger than one spacing)");
}

}  // namespace

void compute_boundary_volumes(ParticleState& s, double support_radius, double spacing) {
  const double cell = spacing * spacing * spacing;
  const CubicSpline<double> kernel(support_radius);
  std::vector<Vec3d> wall;
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(Kind::Boundary)) {
      wall.push_back(s.x[i]);
      index.push_back(i);
    }
  const SetupGrid grid(wall, support_radius);
#pragma omp parallel for schedule(static)
  for (std::int64_t a = 0; a < static_cast<std::int64_t>(wall.size()); ++a) {
    const std::size_t i = index[a];
    double sum = 0;
    grid.for_each_near(wall[a], support_radius, [&](std::size_t b) {
      if (s.material[index[b]] == s.material[i]) sum += kernel.W(norm(wall[a] - wall[b]));
    });
    // The cap is the particle's own lattice cell where the sampler gave one (a box
    // container's stretched rows), else spacing^3.
    const double own = s.rest_volume[i] > 0 ? s.rest_volume[i] : cell;
    s.rest_volume[i] = sum > 0 ? std::min(own, 1.0 / sum) : own;
  }
}

namespace {
// The wall particles at rest (positions and their indices in s), gathered only where a
// solid could touch them: empty in a scene without solids.
struct RestWalls {
  std::vector<Vec3d> x;
  std::vector<std::size_t> index;
  std::int64_t max_id = -1;
};
RestWalls rest_walls_near_solids(const ParticleState& s) {
  RestWalls w;
  if (s.count(Kind::Solid) == 0) return w;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(Kind::Boundary)) {
      w.x.push_back(s.x_rest[i]);
      w.index.push_back(i);
      w.max_id = std::max(w.max_id, s.id[i]);
    }
  return w;
}
}  // namespace

std::vector<Vec3d> wall_face_normals_by_id(const ParticleState& s, double support_radius) {
  const RestWalls walls = rest_walls_near_solids(s);
  const std::vector<Vec3d>& wall = walls.x;
  const std::vector<std::size_t>& index = walls.index;
  if (wall.empty()) return {};
  const CubicSpline<double> kernel(support_radius);
  const SetupGrid grid(wall, support_radius);
  std::vector<Vec3d> face(wall.size());
  std::vector<double> spacing(wall.size(), support_radius);  // to the nearest of its body
#pragma omp parallel for schedule(static)
  for (std::int64_t a = 0; a < static_cast<std::int64_t>(wall.size()); ++a) {
    const std::size_t i = index[a];
    Vec3d sum;
    double magnitude = 0;
    grid.for_each_near(wall[a], support_radius, [&](std::size_t b) {
      if (s.material[index[b]] != s.material[i]) return;
      const Vec3d g = kernel.gradW(wall[a] - wall[b]);
      sum -= g;
      magnitude += norm(g);
      if (b != static_cast<std::size_t>(a))
        spacing[a] = std::min(spacing[a], norm(wall[a] - wall[b]));
    });
    const double n = norm(sum);
    if (!(n > 0.1 * magnitude && n > 0)) continue;
    const Vec3d f = sum / n;
    // Covered: another wall's particle near where a solid particle resting on this face would
    // sit, a spacing ahead along the normal.
    bool covered = false;
    grid.for_each_near(wall[a] + spacing[a] * f, 0.9 * spacing[a], [&](std::size_t b) {
      covered = covered || s.material[index[b]] != s.material[i];
    });
    if (!covered) face[a] = f;
  }
  // An edge or a corner: a face whose plane cuts into the seat of a neighbour's face (where a
  // solid particle resting on that face sits, a spacing ahead along its normal), a quarter
  // spacing deep or more, within its lateral reach, the neighbour's face turned by 30 to 120
  // degrees from it (120 and more: the far side of a thin wall; under 30: the steps of a
  // curved wall sampled on the lattice, whose rounding caught the plug in its funnel). On a flat
  // face every neighbour's seat lies exactly a spacing ahead; the 45-degree face of a box's edge
  // takes the seat one row in at depth one spacing. Its normal is given length 2, which
  // WallContactSums::add reads as a rounded feature (contact.hpp).
  const double kEdgeTurn = std::cos(kPi / 6);
  std::vector<Vec3d> normal(static_cast<std::size_t>(walls.max_id + 1));
#pragma omp parallel for schedule(static)
  for (std::int64_t a = 0; a < static_cast<std::int64_t>(wall.size()); ++a) {
    if (!(norm2(face[a]) > 0)) continue;
    const std::size_t i = index[a];
    const double h = spacing[a], lateral2 = 2.25 * h * h;
    bool edge = false;
    grid.for_each_near(wall[a], 1.5 * h, [&](std::size_t b) {
      const double turn = dot(face[a], face[b]);
      if (edge || s.material[index[b]] != s.material[i] || !(norm2(face[b]) > 0) ||
          !(turn > -0.5 && turn < kEdgeTurn))
        return;
      const Vec3d seat = wall[b] + spacing[b] * face[b] - wall[a];
      const double depth = dot(seat, face[a]);
      edge = depth > -0.25 * h && depth < 0.75 * h && norm2(seat) - depth * depth < lateral2;
    });
    normal[static_cast<std::size_t>(s.id[i])] = edge ? 2.0 * face[a] : face[a];
  }
  return normal;
}

std::vector<std::size_t> wall_sheet_particles(const ParticleState& s, double support_radius,
                                              std::size_t bodies) {
  std::vector<std::size_t> count(bodies, 0);
  const RestWalls walls = rest_walls_near_solids(s);
  const std::vector<Vec3d>& wall = walls.x;
  const std::vector<std::size_t>& index = walls.index;
  if (wall.empty()) return count;
  const SetupGrid grid(wall, support_radius);
  std::vector<std::uint8_t> sheet(wall.size(), 0);
  // Every particle, faced or not: a sheet's rim particles have faces, but in its plane.
#pragma omp parallel for schedule(static)
  for (std::int64_t a = 0; a < static_cast<std::int64_t>(wall.size()); ++a) {
    const std::size_t i = index[a];
    // The second moment of the neighbours' offsets: singular for a plane or a line.
    double c[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    grid.for_each_near(wall[a], support_radius, [&](std::size_t b) {
      if (s.material[index[b]] != s.material[i]) return;
      const Vec3d r = wall[b] - wall[a];
      for (int u = 0; u < 3; ++u)
        for (int v = 0; v < 3; ++v) c[u][v] += r[u] * r[v];
    });
    const double trace = c[0][0] + c[1][1] + c[2][2];
    const double det = c[0][0] * (c[1][1] * c[2][2] - c[1][2] * c[2][1]) -
                       c[0][1] * (c[1][0] * c[2][2] - c[1][2] * c[2][0]) +
                       c[0][2] * (c[1][0] * c[2][1] - c[1][1] * c[2][0]);
    // A full 3-D neighbourhood has det ~ (trace / 3)^3; a sheet's or a rod's is zero.
    sheet[a] = !(det > 1e-3 * std::pow(trace / 3, 3));
  }
  for (std::size_t a = 0; a < wall.size(); ++a) {
    const std::size_t body = static_cast<std::size_t>(s.material[index[a]]);
    if (sheet[a] && body < bodies) ++count[body];
  }
  return count;
}

std::vector<double> pore_shepard_sums(const ParticleState& s, const Scene& scene,
                                      std::size_t solid_body) {
  std::vector<double> out(s.size(), NAN);
  const double h = scene.support_radius();
  const CubicSpline<double> kernel(h);
  std::vector<Vec3d> pts;
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(Kind::Solid) &&
        s.material[i] == static_cast<std::int32_t>(solid_body)) {
      pts.push_back(s.x[i]);
      index.push_back(i);
    }
  const SetupGrid grid(pts, h);
  for (std::size_t a = 0; a < pts.size(); ++a) {
    double shepard = 0;  // itself included (distance 0), as pore_pressure sums it
    grid.for_each_near(pts[a], h, [&](std::size_t b) {
      shepard += s.rest_volume[index[b]] * kernel.W(norm(pts[a] - pts[b]));
    });
    out[index[a]] = shepard;
  }
  return out;
}

MicroscaleSampling microscale_sampling(const ParticleState& s, const Scene& scene,
                                       std::size_t solid_body) {
  MicroscaleSampling out;
  const PorousMaterial& m = scene.solids.at(solid_body).porous;
  if (!m.active || !m.microscale.active) return out;
  out.min_porosity = 1;
  for (const double shepard : pore_shepard_sums(s, scene, solid_body)) {
    if (std::isnan(shepard)) continue;
    const double phi = microscale_porosity(m.microscale.coefficient * m.porosity, shepard);
    out.min_porosity = std::min(out.min_porosity, phi);
    out.max_porosity = std::max(out.max_porosity, phi);
    out.in_lines += shepard < 0.5;
    ++out.particles;
  }
  return out;
}

void build_bonds(ParticleState& s, const std::vector<double>& horizons) {
  const double support_radius = *std::max_element(horizons.begin(), horizons.end());
  const std::size_t n = s.size();
  std::vector<Vec3d> pts;
  std::vector<std::size_t> index;
  std::int64_t max_id = 0;
  for (std::size_t i = 0; i < n; ++i) {
    max_id = std::max(max_id, s.id[i]);
    if (s.kind[i] == static_cast<std::uint8_t>(Kind::Solid)) {
      pts.push_back(s.x_rest[i]);
      index.push_back(i);
    }
  }
  std::vector<std::size_t> pos_of_id(static_cast<std::size_t>(max_id) + 1, n);
  for (std::size_t i = 0; i < n; ++i) pos_of_id[static_cast<std::size_t>(s.id[i])] = i;
  // Lattice neighbours at exactly the horizon are bonds too, by a relative tolerance: decided
  // by rounding they would make some particles stiffer than others.
  const double horizon = support_radius * (1.0 + 1e-6);
  const SetupGrid grid(pts, horizon);
  // Partners of each solid particle (same body, within the horizon at rest), sorted by id.
  std::vector<std::vector<std::int64_t>> partners(static_cast<std::size_t>(max_id) + 1);
#pragma omp parallel for schedule(dynamic, 256)
  for (std::int64_t a = 0; a < static_cast<std::int64_t>(pts.size()); ++a) {
    const std::size_t i = index[a];
    auto& list = partners[static_cast<std::size_t>(s.id[i])];
    const double delta = horizons[s.material[i]] * (1.0 + 1e-6);
    grid.for_each_near(pts[a], delta, [&](std::size_t b) {
      const std::size_t j = index[b];
      if (j != i && s.material[j] == s.material[i]) list.push_back(s.id[j]);
    });
    std::sort(list.begin(), list.end());
  }
  Bonds& bd = s.bonds;
  bd = Bonds();
  bd.offset.assign(partners.size() + 1, 0);
  for (std::size_t k = 0; k < partners.size(); ++k)
    bd.offset[k + 1] = bd.offset[k] + partners[k].size();
  const std::size_t nb = bd.offset.back();
  bd.partner.resize(nb);
  bd.reverse.resize(nb);
  bd.rest_length.resize(nb);
  bd.broken.assign(nb, 0);
  bd.plastic.assign(nb, 0.0);
  bd.weighted_volume.assign(partners.size(), 0.0);
  bd.dilation_weight.assign(nb, 0.0);
  bd.shear_weight.assign(nb, 0.0);
  std::vector<double> delta_of_id(partners.size(), 0.0);
  for (std::size_t i = 0; i < n; ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(Kind::Solid))
      delta_of_id[static_cast<std::size_t>(s.id[i])] = horizons[s.material[i]];
  for (std::size_t k = 0; k < partners.size(); ++k) {
    for (std::size_t a = 0; a < partners[k].size(); ++a) {
      const std::size_t e = bd.offset[k] + a;
      const std::int64_t q = partners[k][a];
      bd.partner[e] = q;
      const auto& back = partners[static_cast<std::size_t>(q)];
      const auto it = std::lower_bound(back.begin(), back.end(), static_cast<std::int64_t>(k));
      bd.reverse[e] = bd.offset[static_cast<std::size_t>(q)] + (it - back.begin());
      const double x =
          norm(s.x_rest[pos_of_id[static_cast<std::size_t>(q)]] - s.x_rest[pos_of_id[k]]);
      bd.rest_length[e] = x;
    }
  }
  // Each particle's constants from its own bonds at rest (ids without bonds keep zeros).
#pragma omp parallel for schedule(dynamic, 256)
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(partners.size()); ++k) {
    const auto& list = partners[static_cast<std::size_t>(k)];
    if (list.empty()) continue;
    std::vector<std::pair<Vec3d, double>> xi;
    for (const std::int64_t q : list) {
      const std::size_t jq = pos_of_id[static_cast<std::size_t>(q)];
      xi.emplace_back(s.x_rest[jq] - s.x_rest[pos_of_id[static_cast<std::size_t>(k)]],
                      s.rest_volume[jq]);
    }
    const PdParticleFit fit =
        pd_fit_particle(delta_of_id[static_cast<std::size_t>(k)], xi, kPdMaxStiffening);
    bd.weighted_volume[static_cast<std::size_t>(k)] = fit.m;
    std::uint64_t e = bd.offset[static_cast<std::size_t>(k)];
    for (const auto& [rest, vol] : xi) {  // xi is in the bonds' order
      bd.dilation_weight[e] = pd_bond_weight(fit.dilation.data(), rest);
      bd.shear_weight[e] = pd_bond_weight(fit.shear.data(), rest);
      ++e;
    }
  }
}

namespace {
bool holds_mesh(const Shape& shape) {
  if (shape.type == ShapeType::Mesh) return true;
  for (const Shape& part : shape.parts)
    if (holds_mesh(part)) return true;
  return false;
}
}  // namespace

ParticleState build_particles(const Scene& scene, SamplingReport* report) {
  SamplingReport rep;
  const double dx = scene.spacing;
  const double volume = dx * dx * dx;

  // Appends the points of body b inside the domain to (pts, body_of); returns how many.
  auto keep_in_domain = [&](const std::vector<Vec3d>& sampled, std::size_t b,
                            std::vector<Vec3d>& pts, std::vector<std::int32_t>& body_of) {
    std::size_t kept = 0;
    for (const Vec3d& p : sampled) {
      if (!in_domain(scene, p)) {
        ++rep.removed_outside;
        continue;
      }
      pts.push_back(p);
      body_of.push_back(static_cast<std::int32_t>(b));
      ++kept;
    }
    return kept;
  };

  for (std::size_t b = 0; b < scene.boundaries.size(); ++b)
    expect_sampleable(scene.boundaries[b].shape, scene.boundaries[b].layers, "boundaries", b, dx);
  for (std::size_t b = 0; b < scene.solids.size(); ++b)
    expect_sampleable(scene.solids[b].shape, 0, "solids", b, dx);
  for (std::size_t b = 0; b < scene.fluids.size(); ++b)
    expect_sampleable(scene.fluids[b].shape, 0, "fluids", b, dx);
  expect_total_sampleable(scene);

  std::vector<Vec3d> wall;
  std::vector<std::int32_t> wall_body;
  std::vector<double> wall_cell;  // each wall particle's lattice cell (sample_boundary_cells)
  for (std::size_t b = 0; b < scene.boundaries.size(); ++b) {
    const BoundaryBody& body = scene.boundaries[b];
    const BoundaryFill fill = sample_boundary_cells(body.shape, dx, body.layers);
    expect_samples(fill.points, "boundaries", b, dx);
    for (std::size_t a = 0; a < fill.points.size(); ++a)
      if (in_domain(scene, fill.points[a])) wall_cell.push_back(fill.cells[a]);
    rep.boundary_counts.push_back(keep_in_domain(fill.points, b, wall, wall_body));
  }

  // Solid bodies, sampled like fluid; fluid that overlaps a wall or a solid is removed.
  std::vector<Vec3d> solid;
  std::vector<std::int32_t> solid_body;
  for (std::size_t b = 0; b < scene.solids.size(); ++b) {
    const SolidBody& body = scene.solids[b];
    const auto pts = sample_volume(body.shape, dx);
    expect_samples(pts, "solids", b, dx);
    rep.solid_counts.push_back(keep_in_domain(pts, b, solid, solid_body));
    if (rep.solid_counts.back() == 0)
      throw SceneError("domain", "excludes every particle of " +
                                     json_read::index_path("solids", b) +
                                     " (domain min/max must contain the body)");
  }
  std::vector<Vec3d> obstacles = wall;
  obstacles.insert(obstacles.end(), solid.begin(), solid.end());
  const SetupGrid wall_grid(obstacles, dx);
  std::vector<double> solid_band;  // fluid closer than this to a solid's surface overlaps it
  for (const SolidBody& body : scene.solids)
    solid_band.push_back(holds_mesh(body.shape) ? 0.0 : 0.25 * dx);
  ParticleState s;
  s.n_phases = scene.phase_count();
  s.porous = scene.has_porous();
  const SetupGrid solid_grid(solid, scene.support_radius());  // cells as wide as the queries
  const CubicSpline<double> kernel(scene.support_radius());
  for (std::size_t f = 0; f < scene.fluids.size(); ++f) {
    const FluidBody& body = scene.fluids[f];
    // A box of water fills its box (a container's cavity) flush; absorbed fluid stays on its
    // porous solid's lattice.
    BoxFill fill;
    if (body.shape.type == ShapeType::Box && !body.absorbed)
      fill = sample_box_flush(body.shape, dx);
    else
      fill = {sample_volume(body.shape, dx), volume};
    const std::vector<Vec3d>& pts = fill.points;
    const double cell = fill.cell;
    expect_samples(pts, "fluids", f, dx);
    std::size_t overlapped = 0;
    std::vector<Vec3d> fits;
    for (const Vec3d& p : pts) {
      if (!in_domain(scene, p)) {
        ++rep.removed_outside;
        continue;
      }
      bool overlaps = false;
      wall_grid.for_each_near(p, 0.5 * dx, [&](std::size_t) { overlaps = true; });
      // A solid's lattice need not line up with the fluid's: a fluid particle up to 0.87 dx
      // from every solid particle can still sit inside the body (the cracker's coffee did,
      // and a non-porous ring placed in water burst at the first step). Inside, or closer
      // to the surface than a quarter spacing, is an overlap whatever the lattices (a body
      // touching the fluid's box on the same lattice has the fluid at half a spacing: kept).
      // A mesh's distance outside its bounding box is only a lower bound (mesh.hpp): there
      // the band would cut a slab out of the fluid, so a mesh counts by its inside alone.
      // Absorbed fluid starts in a porous body's pores on purpose.
      for (std::size_t b = 0; b < scene.solids.size() && !overlaps && !body.absorbed; ++b)
        overlaps = signed_distance(scene.solids[b].shape, p) < solid_band[b];
      if (overlaps) {
        ++rep.removed_overlap;
        ++overlapped;
        continue;
      }
      fits.push_back(p);
    }
    // Outside a curved solid the two lattices can still crowd: the duck's and the cookie's
    // water started at gamma up to 1.16 and 1.20 (a 16-20 % compression the first step
    // throws out). Fluid beside a solid whose compression with its fluid and solid
    // neighbours exceeds kStartCompression is not placed (one pass over the body).
    std::vector<bool> crowded(fits.size(), false);
    if (!solid.empty() && !body.absorbed) {
      const double h = scene.support_radius();
      const SetupGrid fluid_grid(fits, h);
      for (std::size_t a = 0; a < fits.size(); ++a) {
        double g = 0;
        solid_grid.for_each_near(
            fits[a], h, [&](std::size_t j) { g += volume * kernel.W(norm(fits[a] - solid[j])); });
        if (g == 0) continue;
        fluid_grid.for_each_near(
            fits[a], h, [&](std::size_t j) { g += cell * kernel.W(norm(fits[a] - fits[j])); });
        crowded[a] = g > 1.0 + kStartCompression;
      }
    }
    std::size_t kept = 0;
    for (std::size_t a = 0; a < fits.size(); ++a) {
      if (crowded[a]) {
        ++rep.removed_overlap;
        ++overlapped;
        continue;
      }
      const Vec3d& p = fits[a];
      s.push_back(p, body.velocity, body.density * cell, cell, Kind::Fluid,
                  static_cast<std::int32_t>(f));
      const std::size_t i = s.size() - 1;
      for (int k = 0; k < (s.multiphase() ? s.n_phases : 0); ++k) {
        s.fraction[i * s.n_phases + k] = body.fractions[k];
        s.phase_velocity[i * s.n_phases + k] = body.velocity;
      }
      if (body.absorbed)
        for (int k = 0; k < s.n_phases; ++k)
          s.saturation[i * s.n_phases + k] = s.multiphase() ? body.fractions[k] : 1.0;
      ++kept;
    }
    // A body that loses every particle is a scene error, not an empty run: an absorbed body
    // on its porous solid's lattice sits within half a spacing of its particles.
    if (kept == 0 && overlapped == 0)
      throw SceneError("domain", "excludes every fluid particle of " +
                                     json_read::index_path("fluids", f) +
                                     " (domain min/max must contain the body)");
    if (kept == 0)
      throw SceneError(json_read::index_path("fluids", f) + ".shape",
                       "keeps no particle: " + std::to_string(overlapped) + " of its " +
                           std::to_string(pts.size()) +
                           " overlap a wall or solid (within half a spacing of their "
                           "particles, or inside a solid)" +
                           (overlapped < pts.size() ? ", the rest outside the domain" : "") +
                           (body.absorbed ? " (offset an absorbed body from its porous "
                                            "solid's lattice by half a spacing)"
                                          : ""));
    rep.fluid_counts.push_back(kept);
  }
  for (std::size_t i = 0; i < solid.size(); ++i) {
    const SolidBody& body = scene.solids[solid_body[i]];
    s.push_back(solid[i], body.velocity, body.density * volume, volume, Kind::Solid, solid_body[i]);
    for (std::size_t k = 0; k < body.handles.size(); ++k)
      if (signed_distance(body.handles[k].region, solid[i]) <= 0.0)
        s.handle.back() = static_cast<std::int32_t>(k);
    if (body.porous.active) {
      const std::size_t j = s.size() - 1;
      s.porosity[j] = body.porous.porosity;
      for (int k = 0; k < s.n_phases; ++k)
        s.saturation[j * s.n_phases + k] = body.porous.initial_saturation[k];
    }
  }
  if (s.size() == 0 && scene.emitters.empty())
    throw SceneError("domain",
                     "excludes every particle (domain min/max must contain the "
                     "bodies)");

  for (std::size_t i = 0; i < wall.size(); ++i)
    s.push_back(wall[i], Vec3d(), 0.0, wall_cell[i], Kind::Boundary, wall_body[i]);
  compute_boundary_volumes(s, scene.support_radius(), dx);
  if (!solid.empty()) {
    std::vector<double> horizons;
    for (const SolidBody& b : scene.solids) horizons.push_back(b.horizon * dx);
    build_bonds(s, horizons);
  }
  if (report) *report = rep;
  return s;
}

}  // namespace pec
