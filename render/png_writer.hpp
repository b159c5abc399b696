#pragma once
// PNG encoding through Debian's libpng; files are written atomically (core/io/atomic_file).

#include <filesystem>
#include <string>

#include "render/image.hpp"

namespace pec::render {

// The PNG file's bytes.
std::string encode_png(const Image& img);

// Throws IoError naming the path.
void write_png(const std::filesystem::path& path, const Image& img);

}  // namespace pec::render
