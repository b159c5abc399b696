#pragma once
// VTK XML UnstructuredGrid (.vtu) frames that ParaView opens: one vertex cell per particle,
// every field of ParticleState::fields() as point data (plus "speed"), binary data inline in
// base64 with a UInt64 header, no compression.

#include <filesystem>
#include <string>
#include <vector>

#include "core/state.hpp"

namespace pec {

// `phase_colors` (one per phase of a multiphase state) adds a point array "color": the
// fraction-weighted colour of each fluid particle, grey for the others.
std::string vtu_document(const ParticleState& s, double time,
                         const std::vector<Vec3d>& phase_colors = {});

// Writes atomically (core/io/atomic_file.hpp); throws IoError.
void write_vtu(const std::filesystem::path& path, const ParticleState& s, double time,
               const std::vector<Vec3d>& phase_colors = {});

}  // namespace pec
