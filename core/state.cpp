#include "core/state.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace pec {

std::size_t FieldView::element_bytes() const {
  switch (type) {
    case Type::Float64:
    case Type::Int64:
      return 8;
    case Type::Int32:
      return 4;
    case Type::UInt8:
      return 1;
  }
  return 8;
}

void ParticleState::resize(std::size_t n) {
  x.resize(n);
  v.resize(n);
  x_rest.resize(n);
  displacement.resize(n);
  mass.resize(n, 0.0);
  rest_volume.resize(n, 0.0);
  kind.resize(n, 0);
  material.resize(n, 0);
  id.resize(n, 0);
  density.resize(n, 1.0);
  factor.resize(n, 0.0);
  kappa.resize(n, 0.0);
  kappa_prior.resize(n, 0.0);
  kappa_v.resize(n, 0.0);
  pressure.resize(n, 0.0);
  neighbor_count.resize(n, 0);
  dilation.resize(n, 0.0);
  damage.resize(n, 0.0);
  handle.resize(n, -1);
  const std::size_t k = multiphase() ? static_cast<std::size_t>(n_phases) : 0;
  fraction.resize(n * k, 0.0);
  phase_velocity.resize(n * k);
  const std::size_t kp = porous ? static_cast<std::size_t>(n_phases) : 0;
  saturation.resize(n * kp, 0.0);
  porosity.resize(porous ? n : 0, 0.0);
  pore_pressure.resize(porous ? n : 0, 0.0);
  stiffness.resize(porous ? n : 0, 1.0);
}

std::size_t ParticleState::count(Kind k) const {
  return static_cast<std::size_t>(
      std::count(kind.begin(), kind.end(), static_cast<std::uint8_t>(k)));
}

void ParticleState::push_back(const Vec3d& pos, const Vec3d& vel, double m, double volume, Kind k,
                              std::int32_t mat) {
  const std::size_t i = size();
  resize(i + 1);
  x[i] = pos;
  x_rest[i] = pos;
  v[i] = vel;
  mass[i] = m;
  rest_volume[i] = volume;
  kind[i] = static_cast<std::uint8_t>(k);
  material[i] = mat;
  id[i] = static_cast<std::int64_t>(i);
}

void ParticleState::check_porous_fields() const {
  const std::size_t n = size(), k = static_cast<std::size_t>(n_phases);
  auto need = [&](std::size_t got, std::size_t want, const char* name) {
    if (got != want)
      throw std::invalid_argument(std::string("porous state: ") + name + " has " +
                                  std::to_string(got) + " entries, expected " +
                                  std::to_string(want));
  };
  need(saturation.size(), porous ? n * k : 0, "saturation");
  need(porosity.size(), porous ? n : 0, "porosity");
  need(pore_pressure.size(), porous ? n : 0, "pore_pressure");
  need(stiffness.size(), porous ? n : 0, "stiffness");
  // Only a solid particle has pores, and at most all of its volume (Eq. 16's clamp): the
  // pressure solve reads a neighbour's porosity without asking its kind.
  for (std::size_t i = 0; i < porosity.size(); ++i)
    if (!(porosity[i] >= 0 && porosity[i] <= 1) ||
        (porosity[i] > 0 && kind[i] != static_cast<std::uint8_t>(Kind::Solid)))
      throw std::invalid_argument("porous state: particle " + std::to_string(i) + " (id " +
                                  std::to_string(id[i]) + ") has porosity " +
                                  std::to_string(porosity[i]) +
                                  (kind[i] == static_cast<std::uint8_t>(Kind::Solid)
                                       ? ", expected a value in [0, 1]"
                                       : ", expected 0 (only solid particles have pores)"));
  for (std::size_t i = 0; i < stiffness.size(); ++i)
    if (!(stiffness[i] > 0 && stiffness[i] <= 1) || (porosity[i] == 0 && stiffness[i] != 1))
      throw std::invalid_argument(
          "porous state: particle " + std::to_string(i) + " (id " + std::to_string(id[i]) +
          ") has stiffness " + std::to_string(stiffness[i]) +
          (porosity[i] == 0 ? ", expected 1 without pores" : ", expected a value in (0, 1]"));
}

void ParticleState::check_bodies(std::size_t fluids, std::size_t boundaries,
                                 std::size_t solids) const {
  for (std::size_t i = 0; i < size(); ++i) {
    std::size_t count = 0;
    const char* what = "";
    switch (static_cast<Kind>(kind[i])) {
      case Kind::Fluid:
      case Kind::Removed:
        count = fluids, what = "fluid bodies and emitters";
        break;
      case Kind::Boundary:
        count = boundaries, what = "boundaries";
        break;
      case Kind::Solid:
        count = solids, what = "solids";
        break;
      default:
        throw std::invalid_argument("state: particle id " + std::to_string(id[i]) + " has kind " +
                                    std::to_string(int(kind[i])) + ", not 0 to 3");
    }
    if (material[i] < 0 || static_cast<std::size_t>(material[i]) >= count)
      throw std::invalid_argument("state: particle id " + std::to_string(id[i]) +
                                  " belongs to body " + std::to_string(material[i]) +
                                  " of the scene's " + what + ", which has " +
                                  std::to_string(count));
  }
}

void ParticleState::check_layer_sizes() const {
  const std::size_t m = size(), k = static_cast<std::size_t>(n_phases),
                    mk = multiphase() ? m * k : 0;
  if (v.size() != m || x_rest.size() != m || displacement.size() != m || mass.size() != m ||
      rest_volume.size() != m || kind.size() != m || material.size() != m || id.size() != m ||
      density.size() != m || factor.size() != m || kappa.size() != m || kappa_prior.size() != m ||
      kappa_v.size() != m || pressure.size() != m || neighbor_count.size() != m ||
      dilation.size() != m || damage.size() != m || handle.size() != m || fraction.size() != mk ||
      phase_velocity.size() != mk ||
      (porous && (saturation.size() != m * k || porosity.size() != m || pore_pressure.size() != m)))
    throw std::invalid_argument("add_particles: the layer's fields are not all sized for its " +
                                std::to_string(m) + " particles");
}

void ParticleState::check_displacement() const {
  if (displacement.size() != size())
    throw std::invalid_argument("state: displacement has " + std::to_string(displacement.size()) +
                                " entries for " + std::to_string(size()) + " particles");
  for (std::size_t i = 0; i < size(); ++i) {
    if (kind[i] != static_cast<std::uint8_t>(Kind::Solid)) continue;
    const Vec3d d = x[i] - (x_rest[i] + displacement[i]);
    // A float backend rounds x = x_rest + u once: half an ulp of |x| per component.
    const double tol = 4e-7 * (norm(x[i]) + norm(displacement[i])) + 1e-300;
    if (!(norm(d) <= tol))
      throw std::invalid_argument(
          "state: solid particle " + std::to_string(i) + " (id " + std::to_string(id[i]) +
          ") has a position x that is not x_rest + displacement (off by " +
          std::to_string(norm(d)) + " m); move a solid through its displacement");
  }
}

std::vector<FieldView> ParticleState::fields() const {
  using T = FieldView::Type;
  std::vector<FieldView> f = {
      {"velocity", T::Float64, 3, v.data()},
      {"rest_position", T::Float64, 3, x_rest.data()},
      {"displacement", T::Float64, 3, displacement.data()},
      {"mass", T::Float64, 1, mass.data()},
      {"rest_volume", T::Float64, 1, rest_volume.data()},
      {"kind", T::UInt8, 1, kind.data()},
      {"material", T::Int32, 1, material.data()},
      {"id", T::Int64, 1, id.data()},
      {"density", T::Float64, 1, density.data()},
      {"factor", T::Float64, 1, factor.data()},
      {"kappa", T::Float64, 1, kappa.data()},
      {"kappa_prior", T::Float64, 1, kappa_prior.data()},
      {"kappa_v", T::Float64, 1, kappa_v.data()},
      {"pressure", T::Float64, 1, pressure.data()},
      {"neighbor_count", T::Int32, 1, neighbor_count.data()},
      {"dilation", T::Float64, 1, dilation.data()},
      {"damage", T::Float64, 1, damage.data()},
      {"handle", T::Int32, 1, handle.data()},
  };
  if (multiphase()) {
    f.push_back({"fraction", T::Float64, n_phases, fraction.data()});
    f.push_back({"phase_velocity", T::Float64, 3 * n_phases, phase_velocity.data()});
  }
  if (porous) {
    f.push_back({"saturation", T::Float64, n_phases, saturation.data()});
    f.push_back({"porosity", T::Float64, 1, porosity.data()});
    f.push_back({"pore_pressure", T::Float64, 1, pore_pressure.data()});
    f.push_back({"stiffness", T::Float64, 1, stiffness.data()});
  }
  return f;
}

}  // namespace pec
