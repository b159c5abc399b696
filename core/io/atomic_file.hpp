#pragma once
// Files are written to NAME.tmp, flushed to disk and renamed over NAME, so a crash or a full
// disk never leaves a half-written frame or report under the real name.

#include <filesystem>
#include <stdexcept>
#include <string>

namespace pec {

struct IoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Throws IoError naming the path and the reason (errno text) on any failure; the temporary
// file is removed then.
void write_file_atomic(const std::filesystem::path& path, const std::string& contents);

}  // namespace pec
