#include "core/io/stats_csv.hpp"

#include <cstdio>
#include <filesystem>

#include "core/io/atomic_file.hpp"

namespace pec {

const char* StatsCsv::header() {
  return "frame,step,time,wall_s,n_particles,n_fluid,n_porous,kinetic_energy,momentum_x,"
         "momentum_y,momentum_z,fluid_mass,absorbed_volume,max_density_error,"
         "avg_compression_inside,avg_compression_outside,pressure_iterations,"
         "divergence_iterations,dt,max_speed";
}

StatsCsv::StatsCsv(const std::string& path, int phases, bool append)
    : path_(path), phases_(phases) {
  std::error_code ec;
  const bool fresh = !append || std::filesystem::file_size(path, ec) == 0 || ec;
  out_.open(path, append ? std::ios::app : std::ios::trunc);
  if (!out_) throw IoError("cannot write '" + path + "'");
  if (!fresh) return;
  out_ << header();
  for (int k = 0; k < (phases_ > 1 ? phases_ : 0); ++k) out_ << ",phase_volume_" << k;
  out_ << '\n';
  out_.flush();
}

void StatsCsv::row(const FrameInfo& f, std::size_t n_particles) {
  char buf[640];
  const Reductions& r = f.red;
  std::snprintf(
      buf, sizeof buf,
      "%d,%lld,%.9g,%.6g,%zu,%zu,%zu,%.9g,%.9g,%.9g,%.9g,%.12g,%.9g,%.6g,%.6g,%.6g,%.4g,%.4g,%.6g,"
      "%.6g",
      f.frame, static_cast<long long>(f.step), f.time, f.wall_s, n_particles, r.n_fluid, r.n_porous,
      r.kinetic_energy, r.momentum.x, r.momentum.y, r.momentum.z, r.fluid_mass, r.absorbed_volume,
      r.max_density_error, r.avg_compression_inside, r.avg_compression_outside,
      f.pressure_iterations, f.divergence_iterations, f.dt, r.max_speed);
  out_ << buf;
  for (int k = 0; k < (phases_ > 1 ? phases_ : 0); ++k) {
    const double v = static_cast<std::size_t>(k) < r.phase_volume.size() ? r.phase_volume[k] : 0.0;
    std::snprintf(buf, sizeof buf, ",%.15g", v);
    out_ << buf;
  }
  out_ << '\n';
  out_.flush();
  if (!out_) throw IoError("cannot write '" + path_ + "' (disk full?)");
}

void StatsCsv::keep_frames_before(const std::string& path, int next_frame) {
  std::ifstream in(path);
  if (!in) return;
  std::string line, kept;
  bool first = true;
  while (std::getline(in, line)) {
    if (first || (!line.empty() && std::stoll(line.substr(0, line.find(','))) < next_frame))
      kept += line + '\n';
    first = false;
  }
  in.close();
  write_file_atomic(path, kept);
}

}  // namespace pec
