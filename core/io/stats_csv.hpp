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
  // `append`: continue an existing file (a resumed run), writing the header only if the
  // file is new or empty.
  explicit StatsCsv(const std::string& path, int phases = 1, bool append = false);
  // Appends and flushes one row, so a crashed run keeps every finished frame's row.
  void row(const FrameInfo& f, std::size_t n_particles);
  static const char* header();
  // A resumed run continues at frame `next_frame`: drops the rows of that frame and later
  // (a stopped run writes a last, partial frame), keeping the header; no file, no change.
  static void keep_frames_before(const std::string& path, int next_frame);

 private:
  std::string path_;
  int phases_;
  std::ofstream out_;
};

}  // namespace pec
