#pragma once
// stats.csv: one row per frame, columns of DESIGN.md §5 and a few more (docs/output.md).

#include <fstream>
#include <string>

#include "core/simulation.hpp"

namespace pec {

class StatsCsv {
 public:
  // Writes the header; throws IoError if the file cannot be created. A multiphase scene
  // (phases > 1) gets a column phase_volume_K per phase (sum_i V_i alpha_ik [m^3]).
  explicit StatsCsv(const std::string& path, int phases = 1);
  // Appends and flushes one row, so a crashed run keeps every finished frame's row.
  void row(const FrameInfo& f, std::size_t n_particles);
  static const char* header();

 private:
  std::string path_;
  int phases_;
  std::ofstream out_;
};

}  // namespace pec
