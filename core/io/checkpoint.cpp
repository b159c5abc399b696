#include "core/io/checkpoint.hpp"

#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <type_traits>

#include "core/io/atomic_file.hpp"
#include "core/simulation.hpp"

namespace pec {

namespace {

constexpr char kMagic[8] = {'P', 'E', 'C', 'C', 'K', 'P', 'T', '\0'};

class Writer {
 public:
  template <typename T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <typename T>
  void put_vector(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    put(static_cast<std::uint64_t>(v.size()));
    if (!v.empty()) out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void put_string(const std::string& s) {
    put(static_cast<std::uint64_t>(s.size()));
    out_.append(s);
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& b, std::size_t pos, const std::string& what)
      : b_(b), pos_(pos), what_(what) {}
  template <typename T>
  T get(const char* field) {
    T v;
    need(sizeof v, field);
    std::memcpy(&v, b_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  template <typename T>
  void get_vector(std::vector<T>& v, const char* field) {
    const std::uint64_t n = get<std::uint64_t>(field);
    if (n > (b_.size() - pos_) / sizeof(T))
      fail(std::string(field) + " claims " + std::to_string(n) +
           " elements, more than the file holds");
    v.resize(static_cast<std::size_t>(n));
    if (n > 0) std::memcpy(v.data(), b_.data() + pos_, v.size() * sizeof(T));  // (null if empty)
    pos_ += v.size() * sizeof(T);
  }
  std::string get_string(const char* field) {
    const std::uint64_t n = get<std::uint64_t>(field);
    need(n, field);
    std::string s = b_.substr(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return s;
  }
  bool done() const { return pos_ == b_.size(); }
  [[noreturn]] void fail(const std::string& why) const {
    throw CheckpointError("checkpoint " + what_ + ": " + why);
  }

 private:
  void need(std::uint64_t n, const char* field) const {
    if (n > b_.size() - pos_) fail(std::string("truncated in ") + field);
  }
  const std::string& b_;
  std::size_t pos_;
  std::string what_;
};

// Every array of the state, in one order for writing and reading.
template <typename State, typename F>
void for_each_array(State& s, F&& f) {
  f(s.x, "x");
  f(s.v, "v");
  f(s.x_rest, "x_rest");
  f(s.displacement, "displacement");
  f(s.mass, "mass");
  f(s.rest_volume, "rest_volume");
  f(s.kind, "kind");
  f(s.material, "material");
  f(s.id, "id");
  f(s.density, "density");
  f(s.factor, "factor");
  f(s.kappa, "kappa");
  f(s.kappa_prior, "kappa_prior");
  f(s.kappa_v, "kappa_v");
  f(s.pressure, "pressure");
  f(s.neighbor_count, "neighbor_count");
  f(s.dilation, "dilation");
  f(s.damage, "damage");
  f(s.handle, "handle");
  f(s.fraction, "fraction");
  f(s.phase_velocity, "phase_velocity");
  f(s.saturation, "saturation");
  f(s.porosity, "porosity");
  f(s.pore_pressure, "pore_pressure");
  f(s.stiffness, "stiffness");
  f(s.bonds.offset, "bonds.offset");
  f(s.bonds.partner, "bonds.partner");
  f(s.bonds.reverse, "bonds.reverse");
  f(s.bonds.rest_length, "bonds.rest_length");
  f(s.bonds.broken, "bonds.broken");
  f(s.bonds.plastic, "bonds.plastic");
  f(s.bonds.weighted_volume, "bonds.weighted_volume");
  f(s.bonds.dilation_weight, "bonds.dilation_weight");
  f(s.bonds.shear_weight, "bonds.shear_weight");
}

// The state's arrays must fit together, or a backend would read past them.
void check_consistent(const ParticleState& s, const Reader& r) {
  const std::size_t n = s.size();
  auto per = [&](std::size_t got, std::size_t want, const char* name) {
    if (got != want)
      r.fail(std::string(name) + " has " + std::to_string(got) + " entries, expected " +
             std::to_string(want));
  };
  per(s.v.size(), n, "v");
  per(s.x_rest.size(), n, "x_rest");
  per(s.displacement.size(), n, "displacement");
  per(s.mass.size(), n, "mass");
  per(s.rest_volume.size(), n, "rest_volume");
  per(s.kind.size(), n, "kind");
  per(s.material.size(), n, "material");
  per(s.id.size(), n, "id");
  per(s.density.size(), n, "density");
  per(s.factor.size(), n, "factor");
  per(s.kappa.size(), n, "kappa");
  per(s.kappa_prior.size(), n, "kappa_prior");
  per(s.kappa_v.size(), n, "kappa_v");
  per(s.pressure.size(), n, "pressure");
  per(s.neighbor_count.size(), n, "neighbor_count");
  per(s.dilation.size(), n, "dilation");
  per(s.damage.size(), n, "damage");
  per(s.handle.size(), n, "handle");
  if (s.n_phases < 1 || s.n_phases > 4) r.fail("n_phases " + std::to_string(s.n_phases));
  const std::size_t k = static_cast<std::size_t>(s.n_phases);
  per(s.fraction.size(), s.multiphase() ? n * k : 0, "fraction");
  per(s.phase_velocity.size(), s.multiphase() ? n * k : 0, "phase_velocity");
  for (std::size_t i = 0; i < n; ++i) {
    if (s.kind[i] > static_cast<std::uint8_t>(Kind::Removed)) r.fail("a particle of unknown kind");
    if (s.id[i] < 0) r.fail("a negative particle id");
  }
  try {
    s.check_displacement();
    s.check_porous_fields();
  } catch (const std::invalid_argument& e) {
    r.fail(e.what());
  }
  const Bonds& b = s.bonds;
  const std::size_t m = b.partner.size();
  per(b.reverse.size(), m, "bonds.reverse");
  per(b.rest_length.size(), m, "bonds.rest_length");
  per(b.broken.size(), m, "bonds.broken");
  per(b.plastic.size(), m, "bonds.plastic");
  per(b.dilation_weight.size(), m, "bonds.dilation_weight");
  per(b.shear_weight.size(), m, "bonds.shear_weight");
  if (b.offset.empty()) {
    if (m > 0) r.fail("bonds without offsets");
    return;
  }
  per(b.weighted_volume.size(), b.offset.size() - 1, "bonds.weighted_volume");

  if (b.offset.front() != 0 || b.offset.back() != m) r.fail("bond offsets do not span the bonds");
  for (std::size_t i = 1; i < b.offset.size(); ++i)
    if (b.offset[i] < b.offset[i - 1]) r.fail("bond offsets decrease");
  const std::int64_t ids = static_cast<std::int64_t>(b.offset.size()) - 1;
  for (std::size_t e = 0; e < m; ++e)
    if (b.partner[e] < 0 || b.partner[e] >= ids || b.reverse[e] >= m)
      r.fail("a bond names a particle or bond that does not exist");
}

}  // namespace

std::uint64_t checkpoint_checksum(const char* p, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(p[i]);
    h *= 1099511628211ull;
  }
  return h;
}

std::string serialize_checkpoint(const Checkpoint& c) {
  Writer w;
  w.put_string(c.scene);
  w.put(c.time);
  w.put(c.step);
  w.put(static_cast<std::int32_t>(c.next_frame));
  w.put(c.frame_steps);
  w.put(c.frame_density_iterations);
  w.put(c.frame_divergence_iterations);
  w.put(c.next_id);
  w.put_vector(c.travel);
  w.put(c.neighbor_builds);
  w.put(c.solver_scale);
  w.put(c.last_density_iterations);
  const ParticleState& s = c.state;
  w.put(static_cast<std::int32_t>(s.n_phases));
  w.put(static_cast<std::uint8_t>(s.porous ? 1 : 0));
  for_each_array(s, [&](auto& v, const char*) { w.put_vector(v); });
  const std::string& payload = w.bytes();
  std::string out(kMagic, sizeof kMagic);
  Writer head;
  head.put(Checkpoint::kVersion);
  head.put(static_cast<std::uint64_t>(payload.size()));
  head.put(checkpoint_checksum(payload.data(), payload.size()));
  out += head.bytes();
  out += payload;
  return out;
}

Checkpoint parse_checkpoint(const std::string& bytes, const std::string& what) {
  Reader head(bytes, 0, what);
  if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    head.fail("not a pecsph checkpoint (no PECCKPT header)");
  Reader r(bytes, sizeof kMagic, what);
  const auto version = r.get<std::uint32_t>("version");
  if (version != Checkpoint::kVersion)
    r.fail("format version " + std::to_string(version) + ", this build reads version " +
           std::to_string(Checkpoint::kVersion));
  const auto size = r.get<std::uint64_t>("payload size");
  const auto sum = r.get<std::uint64_t>("checksum");
  const std::size_t start = sizeof kMagic + 4 + 8 + 8;
  if (size != bytes.size() - start)
    r.fail("payload of " + std::to_string(bytes.size() - start) + " bytes, the header says " +
           std::to_string(size) + " (truncated or extended)");
  if (checkpoint_checksum(bytes.data() + start, static_cast<std::size_t>(size)) != sum)
    r.fail("checksum mismatch (the file is corrupt)");
  Checkpoint c;
  c.scene = r.get_string("scene");
  c.time = r.get<double>("time");
  c.step = r.get<std::int64_t>("step");
  c.next_frame = r.get<std::int32_t>("next_frame");
  c.frame_steps = r.get<std::int64_t>("frame_steps");
  c.frame_density_iterations = r.get<std::int64_t>("frame_density_iterations");
  c.frame_divergence_iterations = r.get<std::int64_t>("frame_divergence_iterations");
  c.next_id = r.get<std::int64_t>("next_id");
  r.get_vector(c.travel, "travel");
  c.neighbor_builds = r.get<std::int64_t>("neighbor_builds");
  c.solver_scale = r.get<double>("solver_scale");
  c.last_density_iterations = r.get<std::int64_t>("last_density_iterations");
  ParticleState& st = c.state;
  st.n_phases = r.get<std::int32_t>("n_phases");
  st.porous = r.get<std::uint8_t>("porous") != 0;
  for_each_array(st, [&](auto& v, const char* name) { r.get_vector(v, name); });
  if (!r.done()) r.fail("bytes after the last field");
  if (!(c.time >= 0) || c.step < 0 || c.next_frame < 1) r.fail("a negative time, step or frame");
  if (!(c.solver_scale >= kMinSolverScale && c.solver_scale <= 1))
    r.fail("a solver_scale outside [1/64, 1]");
  if (c.last_density_iterations < 0 ||
      c.last_density_iterations > std::numeric_limits<std::int32_t>::max())
    r.fail("a last_density_iterations outside [0, 2^31 - 1]");
  check_consistent(st, r);
  return c;
}

void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c) {
  write_file_atomic(path, serialize_checkpoint(c));
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError("cannot open checkpoint '" + path.string() + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_checkpoint(ss.str(), "'" + path.string() + "'");
}

}  // namespace pec
