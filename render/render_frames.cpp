#include "render/render_frames.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "core/io/shell.hpp"
#include "core/state.hpp"
#include "render/png_writer.hpp"

namespace pec::render {

namespace {

using Rgb = std::array<float, 3>;

Rgb mix(const Rgb& a, const Rgb& b, double t) {
  const float u = static_cast<float>(std::clamp(t, 0.0, 1.0));
  return {a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]), a[2] + u * (b[2] - a[2])};
}

// A perceptually ordered ramp (dark blue, teal, green, yellow), t in [0, 1].
Rgb ramp(double t) {
  if (!std::isfinite(t)) t = 0;  // a NaN speed must not index the table
  static const Rgb stops[] = {{0.27f, 0.00f, 0.33f},
                              {0.23f, 0.32f, 0.55f},
                              {0.13f, 0.57f, 0.55f},
                              {0.37f, 0.79f, 0.38f},
                              {0.99f, 0.91f, 0.14f}};
  const double s = std::clamp(t, 0.0, 1.0) * 4;
  const int k = std::min(3, static_cast<int>(s));
  return mix(stops[k], stops[k + 1], s - k);
}

// Materials of a multiphase-less run told apart by hue.
Rgb palette(double material) {
  const int k =
      std::isfinite(material) && std::abs(material) < 1e6 ? static_cast<int>(material) : 0;
  static const Rgb p[] = {{0.20f, 0.45f, 0.85f}, {0.85f, 0.35f, 0.20f}, {0.25f, 0.70f, 0.35f},
                          {0.75f, 0.30f, 0.70f}, {0.95f, 0.70f, 0.15f}, {0.30f, 0.75f, 0.80f}};
  return p[((k % 6) + 6) % 6];
}

const Rgb kFreeWater{0.55f, 0.76f, 0.96f}, kAbsorbedWater{0.06f, 0.22f, 0.62f};
const Rgb kDry{0.88f, 0.73f, 0.48f}, kWet{0.38f, 0.23f, 0.11f};
const Rgb kSolid{0.74f, 0.74f, 0.78f}, kWall{0.55f, 0.55f, 0.57f};

const VtuArray* find(const VtuFrame& f, const char* name) {
  const auto it = f.arrays.find(name);
  return it == f.arrays.end() ? nullptr : &it->second;
}

// Sum over the components of particle i (the phases' saturations).
double total(const VtuArray* a, std::size_t i) {
  if (!a) return 0;
  double s = 0;
  for (int c = 0; c < a->components; ++c) s += a->values[i * a->components + c];
  return s;
}

double value(const VtuArray* a, std::size_t i, double fallback = 0) {
  return a ? a->values[i * a->components] : fallback;
}

// The speed colour scale of a run: the 99th percentile of a few frames' speeds.
double run_speed_max(const std::vector<std::filesystem::path>& frames) {
  std::vector<double> tops;
  const std::size_t stride = std::max<std::size_t>(1, frames.size() / 8);
  for (std::size_t k = 0; k < frames.size(); k += stride) {
    const VtuFrame f = read_vtu(frames[k], {"speed", "kind"});
    const VtuArray* s = find(f, "speed");
    const VtuArray* kind = find(f, "kind");
    if (!s) continue;
    std::vector<double> v;
    for (std::size_t i = 0; i < f.points.size(); ++i)
      if (value(kind, i) != static_cast<double>(Kind::Boundary) &&
          value(kind, i) != static_cast<double>(Kind::Removed) && std::isfinite(s->values[i]))
        v.push_back(s->values[i]);
    if (v.empty()) continue;
    const std::size_t q = v.size() * 99 / 100;
    std::nth_element(v.begin(), v.begin() + q, v.end());
    tops.push_back(v[q]);
  }
  const double top = tops.empty() ? 0 : *std::max_element(tops.begin(), tops.end());
  return top > 0 ? top : 1.0;
}

}  // namespace

ColorBy color_by_name(const std::string& name) {
  if (name == "saturation") return ColorBy::Saturation;
  if (name == "phase") return ColorBy::Phase;
  if (name == "kind") return ColorBy::Kind;
  if (name == "speed") return ColorBy::Speed;
  throw std::invalid_argument("unknown colour '" + name +
                              "' (allowed: saturation, phase, kind, speed)");
}

const std::vector<std::string>& render_arrays() {
  static const std::vector<std::string> a = {"kind",  "rest_volume", "saturation", "porosity",
                                             "speed", "color",       "material",   "fraction"};
  return a;
}

std::vector<Sprite> frame_sprites(const VtuFrame& f, const RenderOptions& opt, double speed_max) {
  const std::size_t n = f.points.size();
  const VtuArray* kind = find(f, "kind");
  const VtuArray* vol = find(f, "rest_volume");
  const VtuArray* sat = find(f, "saturation");
  const VtuArray* phi = find(f, "porosity");
  const VtuArray* speed = find(f, "speed");
  const VtuArray* color = find(f, "color");
  if (color && color->components != 3) color = nullptr;  // not ours: colour by material
  const VtuArray* material = find(f, "material");
  // Walls carry Akinci volumes, not spacing^3: they take the others' typical radius.
  double typical = 0;
  std::size_t counted = 0;
  for (std::size_t i = 0; i < n && counted < 4096; ++i)
    if (value(kind, i) != static_cast<double>(Kind::Boundary) && value(vol, i) > 0) {
      typical += 0.5 * std::cbrt(value(vol, i));
      ++counted;
    }
  typical = counted ? typical / counted : 0.005;
  std::vector<Sprite> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int k = static_cast<int>(value(kind, i));
    const bool wall = k == static_cast<int>(Kind::Boundary);
    if ((wall && !opt.walls) || k == static_cast<int>(Kind::Removed)) continue;
    const bool fluid = k == static_cast<int>(Kind::Fluid);
    const bool porous = k == static_cast<int>(Kind::Solid) && value(phi, i) > 0;
    Sprite s;
    s.center = f.points[i];
    s.radius = wall || !(value(vol, i) > 0) ? typical : 0.5 * std::cbrt(value(vol, i));
    switch (opt.color) {
      case ColorBy::Saturation:
        s.color = wall     ? kWall
                  : fluid  ? mix(kFreeWater, kAbsorbedWater, total(sat, i))
                  : porous ? mix(kDry, kWet, total(sat, i))
                           : kSolid;
        break;
      case ColorBy::Phase:
        if (wall)
          s.color = kWall;
        else if (fluid && color)
          s.color = {static_cast<float>(color->values[3 * i]),
                     static_cast<float>(color->values[3 * i + 1]),
                     static_cast<float>(color->values[3 * i + 2])};
        else if (fluid)
          s.color = palette(value(material, i));
        else
          s.color = porous ? kDry : kSolid;
        break;
      case ColorBy::Kind:
        s.color = wall ? kWall : fluid ? palette(0.0) : porous ? kDry : kSolid;
        break;
      case ColorBy::Speed:
        s.color = wall ? kWall : ramp(value(speed, i) / speed_max);
        break;
    }
    out.push_back(s);
  }
  return out;
}

Image render_frame(const VtuFrame& f, const Camera& cam, const RenderOptions& opt,
                   double speed_max) {
  Image img(opt.width, opt.height);
  fill_background(img);
  splat(frame_sprites(f, opt, speed_max), cam, img);
  return img;
}

std::vector<std::filesystem::path> find_frames(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw std::runtime_error(dir.string() + ": not a directory (expected a run's output)");
  const fs::path where = fs::is_directory(dir / "frames", ec) ? dir / "frames" : dir;
  std::vector<fs::path> frames;
  for (const auto& e : fs::directory_iterator(where, ec)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.rfind("frame_", 0) == 0 && e.path().extension() == ".vtu")
      frames.push_back(e.path());
  }
  if (ec) throw std::runtime_error(where.string() + ": " + ec.message());
  if (frames.empty())
    throw std::runtime_error(where.string() + ": no frame_*.vtu (run `pec run` with --out " +
                             dir.string() + " first)");
  std::sort(frames.begin(), frames.end());
  return frames;
}

RenderSummary render_directory(const std::filesystem::path& dir,
                               const std::filesystem::path& out_dir, const RenderOptions& opt) {
  namespace fs = std::filesystem;
  if (opt.width < 16 || opt.height < 16 || opt.width > 16384 || opt.height > 16384)
    throw std::invalid_argument("image size must be 16 to 16384 pixels a side");
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<fs::path> frames = find_frames(dir);
  fs::create_directories(out_dir);
  const double vmax = opt.speed_max > 0             ? opt.speed_max
                      : opt.color == ColorBy::Speed ? run_speed_max(frames)
                                                    : 1.0;
  // One camera for the whole run, so that the view stays still: fitted to what the first
  // and the last frame draw (with --walls the walls, else the fluid and solids), so that a
  // body lifted or an emitted jet stays in view.
  // The first and last frames are read once and kept for their own pictures: reading a
  // large VTU is most of a frame's time.
  VtuFrame first = read_vtu(frames.front(), render_arrays());
  VtuFrame last = frames.size() > 1 ? read_vtu(frames.back(), render_arrays()) : VtuFrame();
  Vec3d lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
  for (const VtuFrame* f : {&first, &last})
    for (const Sprite& sp : frame_sprites(*f, opt, vmax))
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], sp.center[a] - sp.radius);
        hi[a] = std::max(hi[a], sp.center[a] + sp.radius);
      }
  if (!(lo.x <= hi.x)) lo = hi = Vec3d();
  const Camera cam = fit_camera(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo), opt.azimuth_deg,
                                opt.elevation_deg, static_cast<double>(opt.width) / opt.height);
  RenderSummary sum;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    VtuFrame f = k == 0                   ? std::move(first)
                 : k + 1 == frames.size() ? std::move(last)
                                          : read_vtu(frames[k], render_arrays());
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04zu.png", k);
    write_png(out_dir / name, render_frame(f, cam, opt, vmax));
    sum.particles_last = f.points.size();
    ++sum.frames;
    if (!opt.quiet) std::fprintf(stderr, "\rpec render: frame %zu/%zu", k + 1, frames.size());
  }
  if (!opt.quiet) std::fprintf(stderr, "\n");
  if (opt.movie) {
    if (!have_program("ffmpeg")) {
      sum.movie_note = "no ffmpeg on the PATH: PNGs only";
    } else {
      const fs::path movie = out_dir / "movie.mp4";
      // -frames:v: only this render's frames, not older ones left in the directory.
      const std::string cmd = "ffmpeg -loglevel error -y -framerate 25 -i " +
                              shell_quoted((out_dir / "frame_%04d.png").string()) + " -frames:v " +
                              std::to_string(sum.frames) +
                              " -pix_fmt yuv420p -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' " +
                              shell_quoted(movie.string());
      if (std::system(cmd.c_str()) == 0)
        sum.movie = movie.string();
      else
        sum.movie_note = "ffmpeg failed: PNGs only";
    }
  }
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  sum.seconds_per_frame = sum.frames ? sum.seconds / sum.frames : 0;
  return sum;
}

}  // namespace pec::render
