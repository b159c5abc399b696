#pragma once
// Checkpoints: everything a run needs to continue bit-identically on the CPU backend in
// double (docs/output.md, "Checkpoints"): the whole particle state with the bonds, the time
// loop's position (time, step, frame, the per-frame solver statistics so far), the emitters'
// next id and travel, and the backend's neighbour-build count (its reorder schedule). A
// binary file with a magic, a format version and an FNV-1a checksum of the payload, written
// atomically (core/io/atomic_file.hpp); the reader checks every length against the bytes
// that are left, so a truncated or hostile file is an error, never a crash.

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/state.hpp"

namespace pec {

struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Checkpoint {
  // 2: solid displacement; 3: fitted bond weights; 4: stiffness; 5: kappa_prior;
  // 6: solver_scale, last_density_iterations
  static constexpr std::uint32_t kVersion = 6;
  std::string scene;  // the scene's name, checked on resume
  double time = 0;
  std::int64_t step = 0;
  int next_frame = 1;  // the next frame the run will write
  std::int64_t frame_steps = 0, frame_density_iterations = 0, frame_divergence_iterations = 0;
  std::int64_t next_id = 0;                  // the emitters' next particle id
  std::vector<double> travel;                // per emitter [m]
  std::int64_t neighbor_builds = 0;          // Backend::neighbor_builds()
  double solver_scale = 1.0;                 // the adaptive step's factor (next_solver_scale)
  std::int64_t last_density_iterations = 0;  // the last step's, which that factor reads
  ParticleState state;
};

// The payload checksum (FNV-1a, 64 bit): detects any flipped or missing byte, not an
// adversary. Public so the fuzz target can forge headers and reach the checks behind it.
std::uint64_t checkpoint_checksum(const char* payload, std::size_t n);

std::string serialize_checkpoint(const Checkpoint& c);
// Throws CheckpointError naming what is wrong (`what` names the source in the message).
Checkpoint parse_checkpoint(const std::string& bytes, const std::string& what);

void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c);
Checkpoint read_checkpoint(const std::filesystem::path& path);

}  // namespace pec
