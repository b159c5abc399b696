#include <omp.h>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "app/commands.hpp"
#include "core/io/atomic_file.hpp"
#include "render/render_frames.hpp"

namespace pec::app {

int cmd_render(const RenderArgs& a) {
  if (a.threads > 0) omp_set_num_threads(a.threads);
  render::RenderOptions opt;
  opt.color = render::color_by_name(a.color);
  opt.width = a.width;
  opt.height = a.height;
  opt.azimuth_deg = a.azimuth;
  opt.elevation_deg = a.elevation;
  opt.speed_max = a.speed_max;
  opt.walls = a.walls;
  opt.movie = !a.no_movie;
  opt.quiet = a.quiet;
  const std::filesystem::path out =
      a.out.empty() ? std::filesystem::path(a.dir) / "render" : std::filesystem::path(a.out);
  render::RenderSummary s;
  try {
    s = render::render_directory(a.dir, out, opt);
  } catch (const IoError& e) {
    std::cerr << "pec render: " << e.what() << "\n";
    return kExitRunError;
  } catch (const std::exception& e) {
    std::cerr << "pec render: " << e.what() << "\n";
    return kExitBadInput;
  }
  std::printf(
      "pec render: %zu frames (%zu particles in the last) in %.2f s, %.3f s/frame; "
      "PNGs in %s\n",
      s.frames, s.particles_last, s.seconds, s.seconds_per_frame, out.string().c_str());
  if (!s.movie.empty()) std::printf("pec render: movie %s\n", s.movie.c_str());
  if (!s.movie_note.empty()) std::printf("pec render: %s\n", s.movie_note.c_str());
  return kExitOk;
}

}  // namespace pec::app
