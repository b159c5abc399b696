#pragma once
// VTK XML UnstructuredGrid (.vtu) frames that ParaView opens: one vertex cell per particle,
// every field of ParticleState::fields() as point data (plus "speed"), binary data inline in
// base64 with a UInt64 header, no compression.

#include <filesystem>
#include <string>

#include "core/state.hpp"

namespace pec {

std::string vtu_document(const ParticleState& s, double time);

// Writes atomically (core/io/atomic_file.hpp); throws IoError.
void write_vtu(const std::filesystem::path& path, const ParticleState& s, double time);

}  // namespace pec
