#pragma once
// Particles as shaded spheres: each is projected, its screen disc filled with a z-buffer
// and the sphere's normal shading (Lambert + ambient). Parallel by rows of the image (each
// thread owns a band of rows and draws every particle that reaches it), so no two threads
// write one pixel and the result does not depend on the thread count.

#include <array>
#include <vector>

#include "core/math.hpp"
#include "render/camera.hpp"
#include "render/image.hpp"

namespace pec::render {

struct Sprite {
  Vec3d center;
  double radius;               // world units
  std::array<float, 3> color;  // linear RGB in [0, 1]
};

struct SplatStats {
  std::size_t drawn = 0;  // sprites in front of the camera and on screen
};

// Draws over `img` (its pixels are the background); returns what it drew.
SplatStats splat(const std::vector<Sprite>& sprites, const Camera& cam, Image& img);

// A vertical gradient background.
void fill_background(Image& img);

}  // namespace pec::render
