#pragma once
// `pec render`: every frame of a run (DIR/frames/frame_NNNN.vtu) to a PNG, and an MP4 when
// ffmpeg is on the PATH.

#include <filesystem>
#include <string>
#include <vector>

#include "core/io/vtu_reader.hpp"
#include "render/camera.hpp"
#include "render/splat.hpp"

namespace pec::render {

enum class ColorBy { Saturation, Phase, Kind, Speed };

// "saturation", "phase", "kind", "speed"; throws std::invalid_argument otherwise.
ColorBy color_by_name(const std::string& name);

struct RenderOptions {
  ColorBy color = ColorBy::Saturation;
  int width = 960, height = 720;
  double azimuth_deg = 35, elevation_deg = 25;
  bool walls = false;    // draw boundary particles (they hide what is inside a tank)
  double speed_max = 0;  // colour scale top for ColorBy::Speed [m/s]; 0: from the run
  bool movie = true;     // an MP4 when ffmpeg is there
  bool quiet = false;
};

// The point arrays a frame needs for rendering.
const std::vector<std::string>& render_arrays();

// Colours and radii of a frame's particles (walls left out unless opt.walls).
std::vector<Sprite> frame_sprites(const VtuFrame& f, const RenderOptions& opt, double speed_max);

// One frame's picture.
Image render_frame(const VtuFrame& f, const Camera& cam, const RenderOptions& opt,
                   double speed_max);

// The frames of a run directory (DIR/frames/frame_*.vtu, or DIR/frame_*.vtu), in order;
// throws std::runtime_error when there are none.
std::vector<std::filesystem::path> find_frames(const std::filesystem::path& dir);

struct RenderSummary {
  std::size_t frames = 0;
  double seconds = 0, seconds_per_frame = 0;
  std::size_t particles_last = 0;
  std::string movie;  // the MP4's path, "" when none was made (and why in movie_note)
  std::string movie_note;
};

// Renders every frame into out_dir/frame_NNNN.png (and out_dir/movie.mp4).
RenderSummary render_directory(const std::filesystem::path& dir,
                               const std::filesystem::path& out_dir, const RenderOptions& opt);

}  // namespace pec::render
