// pec render: the frame reader, the sphere splats, the PNG encoder and the command.

#include <gtest/gtest.h>
#include <omp.h>
#include <png.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/io/atomic_file.hpp"
#include "core/io/vtu_reader.hpp"
#include "core/io/vtu_writer.hpp"
#include "render/png_writer.hpp"
#include "render/render_frames.hpp"
#include "render/splat.hpp"
#include "tests/cli_helpers.hpp"
#include "validation/cross_states.hpp"

namespace {

using pec::render::Camera;
using pec::render::Image;
using pec::render::Sprite;

// Pixels that are not the background colour `bg` (a flat fill).
std::size_t covered(const Image& img, std::uint8_t bg) {
  std::size_t n = 0;
  for (std::size_t k = 0; k < img.rgb.size(); k += 3)
    n += img.rgb[k] != bg || img.rgb[k + 1] != bg || img.rgb[k + 2] != bg;
  return n;
}

Image flat(int w, int h, std::uint8_t v) {
  Image img(w, h);
  std::fill(img.rgb.begin(), img.rgb.end(), v);
  return img;
}

// Looking down -z from z = 1 with a 90 degree field: focal length H / 2 pixels.
Camera axis_camera() {
  Camera c;
  c.eye = pec::Vec3d(0, 0, 1);
  c.target = pec::Vec3d(0, 0, 0);
  c.fov_deg = 90;
  return c;
}

}  // namespace

TEST(VtuReader, ReadsBackEveryFieldTheWriterWrote) {
  const auto c = pec::validation::random_cross_state(3);
  const pec::ParticleState& s = c.state;
  const std::string doc = pec::vtu_document(s, 1.25);
  const pec::VtuFrame f = pec::parse_vtu(doc, "mem");
  EXPECT_EQ(f.time, 1.25);
  ASSERT_EQ(f.points.size(), s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(f.points[i].x, s.x[i].x);
    EXPECT_EQ(f.points[i].z, s.x[i].z);
  }
  ASSERT_TRUE(f.arrays.count("kind"));
  ASSERT_TRUE(f.arrays.count("velocity"));
  EXPECT_EQ(f.arrays.at("velocity").components, 3);
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(f.arrays.at("kind").values[i], s.kind[i]);
    EXPECT_EQ(f.arrays.at("id").values[i], static_cast<double>(s.id[i]));
    EXPECT_EQ(f.arrays.at("velocity").values[3 * i + 1], s.v[i].y);
  }
  // Only the arrays asked for are decoded.
  const pec::VtuFrame g = pec::parse_vtu(doc, "mem", {"kind"});
  EXPECT_EQ(g.arrays.size(), 1u);
  EXPECT_EQ(g.points.size(), s.size());
}

TEST(VtuReader, RefusesABrokenFileNamingIt) {
  const auto c = pec::validation::random_cross_state(3);
  const std::string doc = pec::vtu_document(c.state, 0.0);
  auto message = [](const std::string& d) {
    try {
      pec::parse_vtu(d, "frames/frame_0007.vtu");
    } catch (const pec::IoError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("<xml/>").find("frames/frame_0007.vtu: not a pecsph frame"), std::string::npos);
  EXPECT_NE(message(doc.substr(0, doc.size() / 2)).find("not a pecsph frame"), std::string::npos);
  std::string lying = doc;
  const std::size_t at = lying.find("NumberOfPoints=\"") + 16;
  lying.replace(at, lying.find('"', at) - at, "99999999999");
  EXPECT_NE(message(lying).find("exceeds the file"), std::string::npos) << message(lying);
  std::string bad = doc;
  bad[bad.find("Name=\"Points\"") + 80] = '*';  // inside the Points base64
  EXPECT_NE(message(bad).find("Points"), std::string::npos) << message(bad);
}

TEST(Splat, OneSphereCoversItsProjectedDisc) {
  Image img = flat(200, 200, 0);
  const Sprite s{pec::Vec3d(0, 0, 0), 0.1, {1.0f, 0.5f, 0.25f}};
  const auto st = pec::render::splat({s}, axis_camera(), img);
  EXPECT_EQ(st.drawn, 1u);
  // Focal length 100 px at depth 1: a disc of radius 10 px, pi r^2 = 314 pixels.
  const double n = static_cast<double>(covered(img, 0));
  EXPECT_NEAR(n, 314.0, 25.0);
  // Pixel (100, 100) samples the sphere at (dx, dy) = (0.05, 0.05) of its radius from the
  // centre: ambient 0.35 + 0.65 (n . light), light (-0.45, 0.6, 0.66) in camera space.
  const std::uint8_t* c = img.at(100, 100);
  const double nz = std::sqrt(1 - 2 * 0.05 * 0.05);
  const double shade = 0.35 + 0.65 * (0.05 * -0.45 - 0.05 * 0.6 + nz * 0.66);
  EXPECT_NEAR(c[0], 255 * shade, 1.0);
  EXPECT_NEAR(c[1], 255 * 0.5 * shade, 1.0);
  // Behind the camera: not drawn.
  Image img2 = flat(50, 50, 0);
  EXPECT_EQ(pec::render::splat({{pec::Vec3d(0, 0, 2), 0.1, {1, 1, 1}}}, axis_camera(), img2).drawn,
            0u);
  EXPECT_EQ(covered(img2, 0), 0u);
}

TEST(Splat, TheNearerSphereHidesTheFartherWhateverTheOrder) {
  const Sprite near{pec::Vec3d(0, 0, 0.2), 0.05, {0, 1, 0}},
      far{pec::Vec3d(0, 0, -0.5), 0.2, {1, 0, 0}};
  for (const auto& list : {std::vector<Sprite>{near, far}, std::vector<Sprite>{far, near}}) {
    Image img = flat(100, 100, 0);
    pec::render::splat(list, axis_camera(), img);
    const std::uint8_t* c = img.at(50, 50);
    EXPECT_EQ(c[0], 0);
    EXPECT_GT(c[1], 100);
    // Focal length 50 px: the near disc is 3.1 px wide in radius, the far one 6.7 px.
    EXPECT_GT(img.at(50, 55)[0], 0);
  }
}

TEST(Splat, ThePictureDoesNotDependOnTheThreadCount) {
  const auto c = pec::validation::random_cross_state(5);
  pec::VtuFrame f =
      pec::parse_vtu(pec::vtu_document(c.state, 0.0), "mem", pec::render::render_arrays());
  pec::render::RenderOptions opt;
  opt.width = 160;
  opt.height = 120;
  opt.walls = true;
  const Camera cam = pec::render::fit_camera(pec::Vec3d(-0.1, -0.1, -0.1),
                                             pec::Vec3d(0.3, 0.3, 0.3), 35, 25, 160.0 / 120.0);
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const Image one = pec::render::render_frame(f, cam, opt, 1.0);
  omp_set_num_threads(3);
  const Image three = pec::render::render_frame(f, cam, opt, 1.0);
  omp_set_num_threads(before);
  EXPECT_EQ(one.rgb, three.rgb);
  EXPECT_GT(covered(one, one.rgb[0]), 100u);  // something was drawn
}

TEST(Png, LibpngReadsBackWhatWeEncode) {
  Image img(5, 3);
  for (std::size_t k = 0; k < img.rgb.size(); ++k) img.rgb[k] = static_cast<std::uint8_t>(17 * k);
  const std::string bytes = pec::render::encode_png(img);
  png_image in{};
  in.version = PNG_IMAGE_VERSION;
  ASSERT_NE(png_image_begin_read_from_memory(&in, bytes.data(), bytes.size()), 0);
  EXPECT_EQ(in.width, 5u);
  EXPECT_EQ(in.height, 3u);
  in.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> back(PNG_IMAGE_SIZE(in));
  ASSERT_NE(png_image_finish_read(&in, nullptr, back.data(), 0, nullptr), 0);
  EXPECT_EQ(back, img.rgb);
}

TEST(RenderCli, DrawsEveryFrameOfARunAndRefusesADirectoryWithout) {
  namespace fs = std::filesystem;
  const fs::path dir = fresh_dir("pec_render_" + std::to_string(::getpid()));
  const std::string pec = pec_binary();
  ASSERT_EQ(sh(tiny_run(dir, 0.04) + "--out '" + (dir / "run").string() + "'"), 0);
  ASSERT_EQ(sh(pec + " render '" + (dir / "run").string() +
               "' --quiet --no-movie --width 64 --height 48 --color speed"),
            0);
  for (const char* f : {"frame_0000.png", "frame_0001.png", "frame_0002.png"})
    EXPECT_TRUE(fs::exists(dir / "run" / "render" / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "run" / "render" / "frame_0003.png"));
  EXPECT_EQ(sh(pec + " render '" + (dir / "nothing").string() + "' --quiet"), 2);
  EXPECT_EQ(sh(pec + " render '" + (dir / "run").string() + "' --color rainbow"), 2);
  fs::remove_all(dir);
}

// A NaN in a frame (a run that went bad) is drawn as the scale's bottom, never a crash.
TEST(Splat, ANonFiniteFrameRendersWithoutCrashing) {
  pec::VtuFrame f;
  f.points = {pec::Vec3d(0, 0, 0), pec::Vec3d(0.01, 0, 0), pec::Vec3d(NAN, 0, 0)};
  f.arrays["kind"] = {1, {0, 0, 0}};
  f.arrays["rest_volume"] = {1, {1e-6, 1e-6, 1e-6}};
  f.arrays["speed"] = {1, {NAN, 1.0, 0.5}};
  f.arrays["material"] = {1, {NAN, 1e300, 0}};
  pec::render::RenderOptions opt;
  opt.width = 64;
  opt.height = 48;
  const Camera cam = pec::render::fit_camera(pec::Vec3d(-0.1, -0.1, -0.1),
                                             pec::Vec3d(0.1, 0.1, 0.1), 35, 25, 64.0 / 48.0);
  for (const auto c : {pec::render::ColorBy::Speed, pec::render::ColorBy::Phase}) {
    opt.color = c;
    const Image img = pec::render::render_frame(f, cam, opt, 1.0);
    EXPECT_EQ(img.rgb.size(), 64u * 48u * 3u);
  }
}
