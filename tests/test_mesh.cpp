// The mesh shape: OBJ loading, the inside test, distances, sampling and scene errors.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/scene/mesh.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"
#include "core/scene/shapes.hpp"

namespace {

const std::string kCube = std::string(PEC_TEST_DATA) + "/unit_cube.obj";

// A UV sphere of radius r about c, outward triangles, written as OBJ; `drop` triangles left
// out at the north pole (a hole).
std::string sphere_obj(double r, int n, int drop = 0) {
  std::ostringstream o;
  o << "v 0 0 " << r << "\n";
  for (int i = 1; i < n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      const double th = M_PI * i / n, ph = M_PI * j / n;
      o << "v " << r * std::sin(th) * std::cos(ph) << " " << r * std::sin(th) * std::sin(ph) << " "
        << r * std::cos(th) << "\n";
    }
  o << "v 0 0 " << -r << "\n";
  const int south = 2 + (n - 1) * 2 * n;
  auto ring = [&](int i, int j) { return 2 + (i - 1) * 2 * n + (j % (2 * n)); };
  int dropped = 0;
  for (int j = 0; j < 2 * n; ++j) {
    if (dropped++ < drop) continue;
    o << "f 1 " << ring(1, j) << " " << ring(1, j + 1) << "\n";
  }
  for (int i = 1; i + 1 < n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      o << "f " << ring(i, j) << " " << ring(i + 1, j) << " " << ring(i + 1, j + 1) << "\n";
      o << "f " << ring(i, j) << " " << ring(i + 1, j + 1) << " " << ring(i, j + 1) << "\n";
    }
  for (int j = 0; j < 2 * n; ++j)
    o << "f " << ring(n - 1, j) << " " << south << " " << ring(n - 1, j + 1) << "\n";
  return o.str();
}

std::filesystem::path temp_file(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("pec_mesh_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

}  // namespace

TEST(Mesh, CubeInsideDistanceAndVolume) {
  const auto m = pec::load_obj_mesh(kCube, pec::Vec3d(2, 2, 2), pec::Vec3d(1, 0, 0));
  EXPECT_EQ(m->triangle_count(), 12u);
  EXPECT_NEAR(m->volume(), 8.0, 1e-12);
  EXPECT_TRUE(m->inside(pec::Vec3d(2, 1, 1)));
  EXPECT_TRUE(m->inside(pec::Vec3d(1.01, 0.01, 1.99)));
  EXPECT_FALSE(m->inside(pec::Vec3d(0.99, 1, 1)));
  EXPECT_FALSE(m->inside(pec::Vec3d(2, 2.5, 1)));
  EXPECT_NEAR(m->distance(pec::Vec3d(2, 1, 1)), 1.0, 1e-12);
  EXPECT_NEAR(m->distance(pec::Vec3d(1.25, 1, 1)), 0.25, 1e-12);
  EXPECT_NEAR(m->signed_distance(pec::Vec3d(1.25, 1, 1)), -0.25, 1e-12);
  EXPECT_NEAR(m->distance(pec::Vec3d(4, 3, 1)), std::sqrt(2.0), 1e-12);  // to an edge
}

TEST(Mesh, SphereSamplesItsVolumeEvenWithAHole) {
  const double r = 0.1, dx = 0.01;
  for (const int drop : {0, 3}) {
    const auto path = temp_file("sphere.obj", sphere_obj(r, 24, drop));
    pec::Shape s;
    s.type = pec::ShapeType::Mesh;
    s.mesh = pec::load_obj_mesh(path.string(), pec::Vec3d(1, 1, 1), pec::Vec3d(0.5, 0.5, 0.5));
    s.center = pec::Vec3d(0.5, 0.5, 0.5);
    const auto pts = pec::sample_volume(s, dx);
    // The polyhedron's volume, within a lattice cell's worth of surface error.
    const double v = static_cast<double>(pts.size()) * dx * dx * dx;
    EXPECT_NEAR(v, 4.0 / 3.0 * M_PI * r * r * r, 0.05 * 4.0 / 3.0 * M_PI * r * r * r) << drop;
    for (const auto& p : pts) ASSERT_LT(pec::norm(p - s.center), r + 1e-9);
    std::filesystem::remove(path);
  }
}

TEST(Mesh, SceneKeyLoadsRelativeToTheSceneFileAndErrorsNameTheKey) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("pec_mesh_scene_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  fs::copy_file(kCube, dir / "cube.obj", fs::copy_options::overwrite_existing);
  nlohmann::json j = {
      {"spacing", 0.1},
      {"domain", {{"min", {-1, -1, -1}}, {"max", {2, 2, 2}}}},
      {"fluids",
       {{{"name", "water"}, {"shape", {{"type", "mesh"}, {"file", "cube.obj"}, {"scale", 0.5}}}}}}};
  std::ofstream(dir / "scene.json") << j.dump();
  const pec::Scene sc = pec::load_scene_file((dir / "scene.json").string());
  const pec::ParticleState st = pec::build_particles(sc);
  EXPECT_EQ(st.count(pec::Kind::Fluid), 125u);  // 0.5 m cube at 0.1 m: 5 x 5 x 5
  auto error = [&](const nlohmann::json& shape) {
    nlohmann::json k = j;
    k["fluids"][0]["shape"] = shape;
    std::ofstream(dir / "bad.json") << k.dump();
    try {
      pec::load_scene_file((dir / "bad.json").string());
    } catch (const pec::SceneError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error({{"type", "mesh"}, {"file", "nothere.obj"}}).find("fluids[0].shape.file"),
            std::string::npos);
  EXPECT_NE(error({{"type", "mesh"}, {"file", "nothere.obj"}}).find("no such file"),
            std::string::npos);
  std::ofstream(dir / "empty.obj") << "# nothing\nv 0 0 0\n";
  EXPECT_NE(error({{"type", "mesh"}, {"file", "empty.obj"}}).find("no triangle"),
            std::string::npos);
  EXPECT_NE(error({{"type", "mesh"}, {"file", "cube.obj"}, {"scale", -1}}).find("scale"),
            std::string::npos);
  EXPECT_NE(error({{"type", "mesh"}}).find("file"), std::string::npos);
  EXPECT_NE(error({{"type", "mesh"}, {"file", "/dev/zero"}}).find("no such file"),
            std::string::npos);  // not a regular file: never read
  fs::remove_all(dir);
}

TEST(Mesh, AMirroringScaleKeepsTheVolumeOutward) {
  const auto m = pec::load_obj_mesh(kCube, pec::Vec3d(-1, 1, 1), pec::Vec3d());
  EXPECT_NEAR(m->volume(), 1.0, 1e-12);
  EXPECT_TRUE(m->inside(pec::Vec3d(-0.5, 0.5, 0.5)));
}

// --resolution keeps a scene's relative mesh path relative to the scene file.
TEST(Mesh, ARelativeMeshPathSurvivesTheResolutionOption) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("pec_mesh_res_" + std::to_string(::getpid()));
  fs::create_directories(dir / "sub");
  fs::copy_file(kCube, dir / "sub" / "cube.obj", fs::copy_options::overwrite_existing);
  const nlohmann::json j = {
      {"spacing", 0.1},
      {"domain", {{"min", {-1, -1, -1}}, {"max", {2, 2, 2}}}},
      {"fluids", {{{"name", "w"}, {"shape", {{"type", "mesh"}, {"file", "cube.obj"}}}}}}};
  std::ofstream(dir / "sub" / "m.json") << j.dump();
  const pec::Scene s = pec::resolve_scene((dir / "sub" / "m.json").string(), 0.5);
  EXPECT_DOUBLE_EQ(s.spacing, 0.2);
  EXPECT_EQ(pec::build_particles(s).count(pec::Kind::Fluid), 125u);  // 1 m cube at 0.2 m
  fs::remove_all(dir);
}
