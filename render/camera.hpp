#pragma once
// A pinhole camera: eye, target, up and the vertical field of view.

#include <cmath>

#include "core/math.hpp"

namespace pec::render {

struct Camera {
  Vec3d eye{0, 0, 1}, target{0, 0, 0}, up{0, 1, 0};
  double fov_deg = 35;
};

// Looks at the box [lo, hi] from the direction given by azimuth (about +y, from +z towards
// +x) and elevation (above the xz plane), far enough that the box's bounding sphere fills
// the shorter image side (aspect = width / height).
inline Camera fit_camera(const Vec3d& lo, const Vec3d& hi, double azimuth_deg, double elevation_deg,
                         double aspect, double fov_deg = 35) {
  constexpr double kDeg = 3.14159265358979323846 / 180;
  const Vec3d center = 0.5 * (lo + hi);
  const double radius = std::max(0.5 * norm(hi - lo), 1e-6);
  const double az = azimuth_deg * kDeg, el = elevation_deg * kDeg;
  const Vec3d dir(std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az));
  const double half = 0.5 * fov_deg * kDeg;
  // The narrower half-angle decides: the vertical one, or the horizontal when taller.
  const double narrow = aspect >= 1 ? half : std::atan(std::tan(half) * aspect);
  Camera c;
  c.target = center;
  c.eye = center + (radius / std::sin(narrow)) * dir;
  c.fov_deg = fov_deg;
  return c;
}

}  // namespace pec::render
