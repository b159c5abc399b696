#pragma once
// Reads back the frames core/io/vtu_writer.cpp writes (binary inline base64 arrays with a
// UInt64 byte-count header, little-endian): the points, the frame time and the named point
// arrays, each as doubles. Not a general VTK reader: a file of another layout is refused
// with a message naming it.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/math.hpp"

namespace pec {

struct VtuArray {
  int components = 1;
  std::vector<double> values;  // components * points, point-major
};

struct VtuFrame {
  double time = 0;
  std::vector<Vec3d> points;
  std::map<std::string, VtuArray> arrays;  // the point arrays asked for that the file has
};

// `wanted`: the point-array names to decode (others are skipped); empty: all of them.
// Throws IoError naming the file and what is wrong with it.
VtuFrame read_vtu(const std::filesystem::path& path, const std::vector<std::string>& wanted = {});

// The same from a document in memory; `source` names it in errors.
VtuFrame parse_vtu(const std::string& doc, const std::string& source,
                   const std::vector<std::string>& wanted = {});

}  // namespace pec
