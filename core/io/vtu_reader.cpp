#include "core/io/vtu_reader.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/io/atomic_file.hpp"

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "vtu_reader.cpp assumes a little-endian host"
#endif

namespace pec {

namespace {

int base64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

// Decodes [begin, end) skipping white space; false on a character outside base64.
bool decode_base64(const char* begin, const char* end, std::vector<unsigned char>& out) {
  out.clear();
  out.reserve(static_cast<std::size_t>(end - begin) / 4 * 3);
  std::uint32_t acc = 0;
  int bits = 0;
  for (const char* p = begin; p < end; ++p) {
    const char c = *p;
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    if (c == '=') break;
    const int v = base64_value(c);
    if (v < 0) return false;
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>((acc >> bits) & 0xFF));
    }
  }
  return true;
}

// The value of attribute `name` in the tag text, "" when absent.
std::string attribute(const std::string& tag, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const std::size_t a = tag.find(key);
  if (a == std::string::npos) return "";
  const std::size_t b = tag.find('"', a + key.size());
  if (b == std::string::npos) return "";
  return tag.substr(a + key.size(), b - a - key.size());
}

std::size_t type_bytes(const std::string& type) {
  if (type == "Float64" || type == "Int64" || type == "UInt64") return 8;
  if (type == "Float32" || type == "Int32" || type == "UInt32") return 4;
  if (type == "UInt8" || type == "Int8") return 1;
  return 0;
}

double element(const unsigned char* p, const std::string& type) {
  if (type == "Float64") {
    double v;
    std::memcpy(&v, p, 8);
    return v;
  }
  if (type == "Float32") {
    float v;
    std::memcpy(&v, p, 4);
    return v;
  }
  if (type == "Int64") {
    std::int64_t v;
    std::memcpy(&v, p, 8);
    return static_cast<double>(v);
  }
  if (type == "UInt64") {
    std::uint64_t v;
    std::memcpy(&v, p, 8);
    return static_cast<double>(v);
  }
  if (type == "Int32") {
    std::int32_t v;
    std::memcpy(&v, p, 4);
    return v;
  }
  if (type == "UInt32") {
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
  }
  if (type == "Int8") return static_cast<signed char>(*p);
  return *p;
}

}  // namespace

VtuFrame parse_vtu(const std::string& doc, const std::string& source,
                   const std::vector<std::string>& wanted) {
  auto fail = [&](const std::string& why) -> IoError {
    return IoError(source + ": not a pecsph frame (" + why + ")");
  };
  if (doc.find("<VTKFile type=\"UnstructuredGrid\"") == std::string::npos)
    throw fail("no VTKFile of type UnstructuredGrid");
  if (doc.find("header_type=\"UInt64\"") == std::string::npos ||
      doc.find("byte_order=\"LittleEndian\"") == std::string::npos)
    throw fail("expected byte_order LittleEndian and header_type UInt64");
  const std::size_t piece = doc.find("<Piece ");
  if (piece == std::string::npos) throw fail("no Piece");
  const std::string piece_tag = doc.substr(piece, doc.find('>', piece) - piece);
  const std::string count_text = attribute(piece_tag, "NumberOfPoints");
  char* end_ptr = nullptr;
  const unsigned long long n = std::strtoull(count_text.c_str(), &end_ptr, 10);
  if (count_text.empty() || *end_ptr != '\0') throw fail("NumberOfPoints missing or malformed");
  // Every point takes at least 4 base64 characters of Points: a larger count is a lie.
  if (n > doc.size() / 4) throw fail("NumberOfPoints " + count_text + " exceeds the file");

  VtuFrame frame;
  const std::size_t points_at = doc.find("<Points>");
  std::vector<unsigned char> bytes;
  std::size_t pos = 0;
  while ((pos = doc.find("<DataArray ", pos)) != std::string::npos) {
    const std::size_t tag_end = doc.find('>', pos);
    if (tag_end != std::string::npos && doc[tag_end - 1] == '/') {
      // <DataArray .../>: no data (not ours); its closing tag is not the next array's.
      const std::string name = attribute(doc.substr(pos, tag_end - pos), "Name");
      if (name == "Points") throw fail("Points has no data");
      pos = tag_end + 1;
      continue;
    }
    const std::size_t close = doc.find("</DataArray>", pos);
    if (tag_end == std::string::npos || close == std::string::npos || close < tag_end)
      throw fail("a DataArray is not closed");
    const std::string tag = doc.substr(pos, tag_end - pos);
    const std::string name = attribute(tag, "Name"), type = attribute(tag, "type");
    const bool is_points = points_at != std::string::npos && pos > points_at && name == "Points";
    const bool time_value = name == "TimeValue";
    const bool cell_array = name == "connectivity" || name == "offsets" || name == "types";
    const bool want = is_points || time_value ||
                      (!cell_array && (wanted.empty() || std::find(wanted.begin(), wanted.end(),
                                                                   name) != wanted.end()));
    const std::size_t next = close + 12;
    if (!want) {
      pos = next;
      continue;
    }
    if (attribute(tag, "format") != "binary") throw fail("array '" + name + "' is not binary");
    const std::size_t eb = type_bytes(type);
    if (eb == 0) throw fail("array '" + name + "' has unknown type '" + type + "'");
    const std::string comp_text = attribute(tag, "NumberOfComponents");
    const int components = comp_text.empty() ? 1 : std::atoi(comp_text.c_str());
    if (components < 1 || components > 64)
      throw fail("array '" + name + "' has NumberOfComponents '" + comp_text + "'");
    if (!decode_base64(doc.data() + tag_end + 1, doc.data() + close, bytes))
      throw fail("array '" + name + "' is not base64");
    std::uint64_t header = 0;
    if (bytes.size() < 8) throw fail("array '" + name + "' has no byte-count header");
    std::memcpy(&header, bytes.data(), 8);
    const std::uint64_t tuples = time_value ? 1 : n;
    const std::uint64_t expect = tuples * static_cast<std::uint64_t>(components) * eb;
    if (header != expect || bytes.size() < 8 + expect)
      throw fail("array '" + name + "' holds " + std::to_string(header) + " bytes, expected " +
                 std::to_string(expect));
    const unsigned char* data = bytes.data() + 8;
    if (time_value) {
      frame.time = element(data, type);
    } else if (is_points) {
      if (components != 3) throw fail("Points must have 3 components");
      frame.points.resize(n);
      for (std::size_t i = 0; i < n; ++i)
        frame.points[i] =
            Vec3d(element(data + (3 * i) * eb, type), element(data + (3 * i + 1) * eb, type),
                  element(data + (3 * i + 2) * eb, type));
    } else {
      VtuArray a;
      a.components = components;
      a.values.resize(n * static_cast<std::size_t>(components));
      for (std::size_t k = 0; k < a.values.size(); ++k) a.values[k] = element(data + k * eb, type);
      frame.arrays[name] = std::move(a);
    }
    pos = next;
  }
  if (frame.points.size() != n) throw fail("no Points array");
  return frame;
}

VtuFrame read_vtu(const std::filesystem::path& path, const std::vector<std::string>& wanted) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (!in && !in.eof()) throw IoError(path.string() + ": read failed");
  return parse_vtu(ss.str(), path.string(), wanted);
}

}  // namespace pec
