#include "render/png_writer.hpp"

#include <png.h>

#include <stdexcept>

#include "core/io/atomic_file.hpp"

namespace pec::render {

namespace {

void append(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  bool ok = true;
  try {
    out->append(reinterpret_cast<const char*>(data), n);
  } catch (...) {  // no C++ exception may cross libpng's C frames
    ok = false;
  }
  if (!ok) png_error(png, "out of memory while encoding");
}

void no_flush(png_structp) {}

// libpng reports errors by longjmp to the setjmp in encode_png (its documented way; C++
// exceptions must not cross its C frames); the message waits here.
thread_local std::string png_error_text;

void on_error(png_structp png, png_const_charp msg) {
  png_error_text = msg ? msg : "unknown error";
  png_longjmp(png, 1);
}

void on_warning(png_structp, png_const_charp) {}

// Everything between setjmp and the end: no C++ object with a destructor lives here.
bool write_rows(png_structp png, png_infop info, const Image& img) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_IHDR(png, info, static_cast<png_uint_32>(img.width), static_cast<png_uint_32>(img.height),
               8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  // Level 3 is about 3x faster than the default 6 for a few percent larger frames.
  png_set_compression_level(png, 3);
  png_write_info(png, info);
  for (int y = 0; y < img.height; ++y) png_write_row(png, const_cast<png_bytep>(img.at(0, y)));
  png_write_end(png, nullptr);
  return true;
}

}  // namespace

std::string encode_png(const Image& img) {
  if (img.width <= 0 || img.height <= 0 ||
      img.rgb.size() != static_cast<std::size_t>(3) * img.width * img.height)
    throw std::invalid_argument("encode_png: image size and buffer disagree");
  std::string out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, on_error, on_warning);
  if (!png) throw std::runtime_error("libpng: cannot create a write struct");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw std::runtime_error("libpng: cannot create an info struct");
  }
  png_set_write_fn(png, &out, append, no_flush);
  const bool ok = write_rows(png, info, img);
  png_destroy_write_struct(&png, &info);
  if (!ok) throw std::runtime_error("libpng: " + png_error_text);
  return out;
}

void write_png(const std::filesystem::path& path, const Image& img) {
  write_file_atomic(path, encode_png(img));
}

}  // namespace pec::render
