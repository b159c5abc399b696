#include "render/splat.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pec::render {

namespace {

struct Projected {
  float sx, sy, depth, pr;  // screen centre [px], camera depth, screen radius [px]
};

Vec3d unit(const Vec3d& v) { return v / norm(v); }

std::uint8_t to_byte(float v) {
  return static_cast<std::uint8_t>(std::lround(255.0f * std::clamp(v, 0.0f, 1.0f)));
}

}  // namespace

void fill_background(Image& img) {
  for (int y = 0; y < img.height; ++y) {
    const float t = static_cast<float>(y) / static_cast<float>(std::max(1, img.height - 1));
    const std::uint8_t c = to_byte(0.96f - 0.16f * t);
    for (int x = 0; x < img.width; ++x) {
      std::uint8_t* p = img.at(x, y);
      p[0] = p[1] = c;
      p[2] = to_byte(0.97f - 0.14f * t);
    }
  }
}

SplatStats splat(const std::vector<Sprite>& sprites, const Camera& cam, Image& img) {
  const int W = img.width, H = img.height;
  const Vec3d fwd = unit(cam.target - cam.eye);
  const Vec3d right = unit(cross(fwd, cam.up));
  const Vec3d up = cross(right, fwd);
  const double focal = 0.5 * H / std::tan(0.5 * cam.fov_deg * 3.14159265358979323846 / 180);
  const double near = 1e-4;
  const std::int64_t n = static_cast<std::int64_t>(sprites.size());
  std::vector<Projected> proj(sprites.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    const Vec3d d = sprites[i].center - cam.eye;
    const double z = dot(d, fwd);
    Projected& p = proj[i];
    if (!(z > near) || !std::isfinite(z) || !std::isfinite(sprites[i].radius)) {
      p.pr = -1;  // behind the camera, or not a number: not drawn
      continue;
    }
    p.sx = static_cast<float>(0.5 * W + focal * dot(d, right) / z);
    p.sy = static_cast<float>(0.5 * H - focal * dot(d, up) / z);
    p.depth = static_cast<float>(z);
    p.pr = static_cast<float>(focal * sprites[i].radius / z);
    // Far off screen (or huge just past the near plane): clamped before any cast to int.
    if (!std::isfinite(p.sx) || !std::isfinite(p.sy) || !std::isfinite(p.pr) ||
        std::abs(p.sx) > 1e7f || std::abs(p.sy) > 1e7f || p.pr > 1e7f)
      p.pr = -1;
  }
  std::size_t drawn = 0;
#pragma omp parallel for schedule(static) reduction(+ : drawn)
  for (std::int64_t i = 0; i < n; ++i) {
    const Projected& p = proj[i];
    const float r = std::max(p.pr, 0.5f);
    drawn += p.pr > 0 && p.sx + r >= 0 && p.sx - r < W && p.sy + r >= 0 && p.sy - r < H;
  }
  std::vector<float> zbuf(static_cast<std::size_t>(W) * H, std::numeric_limits<float>::infinity());
  // Light from the upper left, in front: a direction in camera space (x right, y up, z to
  // the viewer).
  const float lx = -0.45f, ly = 0.6f, lz = 0.66f;
#pragma omp parallel
  {
    const int threads = omp_get_num_threads(), t = omp_get_thread_num();
    const int y0 = H * t / threads, y1 = H * (t + 1) / threads;
    for (std::int64_t i = 0; i < n; ++i) {
      const Projected& p = proj[i];
      if (p.pr <= 0) continue;
      const float r = std::max(p.pr, 0.5f);
      const int ya = std::max(y0, static_cast<int>(std::floor(p.sy - r)));
      const int yb = std::min(y1 - 1, static_cast<int>(std::ceil(p.sy + r)));
      const int xa = std::max(0, static_cast<int>(std::floor(p.sx - r)));
      const int xb = std::min(W - 1, static_cast<int>(std::ceil(p.sx + r)));
      if (ya > yb || xa > xb) continue;
      const Sprite& s = sprites[i];
      const float world_r = static_cast<float>(s.radius);
      for (int y = ya; y <= yb; ++y) {
        const float dy = (static_cast<float>(y) + 0.5f - p.sy) / r;
        for (int x = xa; x <= xb; ++x) {
          const float dx = (static_cast<float>(x) + 0.5f - p.sx) / r;
          const float q = dx * dx + dy * dy;
          if (q > 1.0f) continue;
          const float nz = std::sqrt(1.0f - q);
          const float depth = p.depth - nz * world_r;
          float& zb = zbuf[static_cast<std::size_t>(y) * W + x];
          if (depth >= zb) continue;
          zb = depth;
          const float lambert = std::max(0.0f, dx * lx - dy * ly + nz * lz);
          const float shade = 0.35f + 0.65f * lambert;
          std::uint8_t* px = img.at(x, y);
          for (int c = 0; c < 3; ++c) px[c] = to_byte(s.color[c] * shade);
        }
      }
    }
  }
  SplatStats st;
  st.drawn = drawn;
  return st;
}

}  // namespace pec::render
