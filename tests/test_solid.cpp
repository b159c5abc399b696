// The peridynamic solid of the CPU reference against hand values and exact properties.

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "backend_cpu/cpu_backend.hpp"
#include "backend_cuda/device_query.hpp"
#include "core/physics/contact.hpp"
#include "core/physics/peridynamics.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"
#include "validation/cases/cases.hpp"

namespace {

using pec::Vec3d;

pec::Scene block_scene(double dx, int n, nlohmann::json extra = nlohmann::json::object()) {
  nlohmann::json solid = {
      {"name", "block"},
      {"density", 1000},
      {"young", 1e5},
      {"poisson", 0.25},
      {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {n * dx, n * dx, n * dx}}}}};
  for (const auto& [k, v] : extra.items()) solid[k] = v;
  nlohmann::json j = {{"spacing", dx},
                      {"gravity", {0, 0, 0}},
                      {"domain", {{"min", {-1, -1, -1}}, {"max", {1, 1, 1}}}},
                      {"time", {{"end", 0.01}, {"frame_dt", 0.01}}},
                      {"solids", {solid}}};
  return pec::load_scene(j, "test");
}

TEST(Peridynamics, ModuliFromYoungAndPoissonByHand) {
  EXPECT_NEAR(pec::bulk_modulus(1e5, 0.25), 1e5 / 1.5, 1e-9);
  EXPECT_NEAR(pec::shear_modulus(1e5, 0.25), 4e4, 1e-9);
  EXPECT_NEAR(pec::p_wave_speed(1e5 / 1.5, 4e4, 1000.0), std::sqrt((1e5 / 1.5 + 4e4 * 4 / 3) / 1e3),
              1e-12);
}

TEST(Peridynamics, BondsOfALatticeAreSymmetricWithEightyPartnersInside) {
  const double dx = 0.01;
  const pec::Scene sc = block_scene(dx, 9);
  const pec::ParticleState s = pec::build_particles(sc);
  const pec::Bonds& b = s.bonds;
  std::size_t max_bonds = 0;
  for (std::size_t k = 0; k + 1 < b.offset.size(); ++k) {
    max_bonds = std::max<std::size_t>(max_bonds, b.offset[k + 1] - b.offset[k]);
    for (std::uint64_t e = b.offset[k]; e < b.offset[k + 1]; ++e) {
      // the reverse bond points back, with the same rest length
      EXPECT_EQ(b.partner[b.reverse[e]], static_cast<std::int64_t>(k));
      EXPECT_DOUBLE_EQ(b.rest_length[b.reverse[e]], b.rest_length[e]);
      EXPECT_LE(b.rest_length[e], 2.5 * dx * (1 + 1e-6));
    }
  }
  // i^2 + j^2 + k^2 <= 6.25 on the unit lattice, the ties at the horizon included: 80.
  EXPECT_EQ(max_bonds, 80u);
  // A full neighbourhood keeps the textbook weights: a = 3 / m, c = 1 (docs/physics.md).
  int full = 0;
  for (std::size_t k = 0; k + 1 < b.offset.size(); ++k)
    if (b.offset[k + 1] - b.offset[k] == 80) {
      ++full;
      for (std::uint64_t e = b.offset[k]; e < b.offset[k + 1]; ++e) {
        EXPECT_NEAR(b.dilation_weight[e] * b.weighted_volume[k] / 3, 1.0, 1e-12);
        EXPECT_NEAR(b.shear_weight[e], 1.0, 1e-12);
      }
    }
  EXPECT_GT(full, 0);
}

TEST(Peridynamics, UniformExpansionGivesDilationThreeEpsilonEverywhereAndNoForceInside) {
  const double dx = 0.01, eps = 1e-3;
  const pec::Scene sc = block_scene(dx, 12);
  pec::ParticleState s = pec::build_particles(sc);
  for (std::size_t i = 0; i < s.size(); ++i) s.displace(i, s.x[i] * eps);  // about the origin
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(sc));
  b.solid_forces(0.0, 1e-7);  // one tiny substep: forces act, positions barely move
  pec::ParticleState out;
  b.download(out);
  // theta = (3/m) sum omega x e V with e = eps x: exactly 3 eps for any bond set.
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_NEAR(out.dilation[i], 3 * eps, 1e-9);
  // A uniform stress has no divergence: a particle whose neighbours' neighbourhoods are all
  // complete (4 spacings from every face) feels no force; a corner particle does (it springs
  // back), which is the check that forces act at all.
  double v_inside = 1, v_corner = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (norm(out.x_rest[i] - Vec3d(5.5, 5.5, 5.5) * dx) < 1e-9) v_inside = norm(out.v[i]);
    if (norm(out.x_rest[i] - Vec3d(0.5, 0.5, 0.5) * dx) < 1e-9) v_corner = norm(out.v[i]);
  }
  EXPECT_LT(v_inside, 1e-12);
  EXPECT_GT(v_corner, 1e-6);
}

TEST(Peridynamics, UploadRefusesASolidMovedWithoutItsDisplacement) {
  const pec::Scene sc = block_scene(0.01, 4);
  pec::ParticleState s = pec::build_particles(sc);
  s.x[5].x += 1e-4;  // x alone: the bonds would not see it
  pec::cpu::CpuBackend<double> b;
  try {
    b.upload(s, pec::SimParams::from_scene(sc));
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("solid particle 5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("displacement"), std::string::npos) << e.what();
  }
  s.displacement[5].x += 1e-4;
  EXPECT_NO_THROW(b.upload(s, pec::SimParams::from_scene(sc)));
}

TEST(Peridynamics, ForceStateAndPlasticityByHand) {
  // t = K theta a w x + (15 mu / m) w (c (e^d - e^p) - a x D / 3), w = delta / x; a full
  // sphere's weights (a = 3 / m, c = 1, D = 0) give the textbook LPS
  const double K = 2.0, mu = 3.0, m = 5.0, c = 1.0, theta = 0.1, delta = 2.0, x = 1.0, e = 0.2;
  const double ed = 0.2 - theta / 3;
  EXPECT_NEAR(pec::pd_force_state(K, mu, m, 3 / m, c, 0.0, theta, delta, x, e, 0.0),
              3 * K * theta / m * 2 + 15 * mu / m * 2 * ed, 1e-14);
  const double a = 0.7, c2 = 1.3, D = 0.05;
  EXPECT_NEAR(pec::pd_force_state(K, mu, m, a, c2, D, theta, delta, x, e, 0.01),
              K * theta * a * 2 + 15 * mu / m * 2 * (c2 * (ed - 0.01) - a * D / 3), 1e-14);
  // yield 0.05: the elastic deviatoric part is held at +-0.05 x
  EXPECT_NEAR(pec::pd_plastic_update(theta, x, e, 0.0, 0.05), ed - 0.05, 1e-14);
  EXPECT_NEAR(pec::pd_plastic_update(theta, x, e, ed - 0.01, 0.05), ed - 0.01, 1e-14);
  EXPECT_NEAR(pec::pd_plastic_update(theta, x, -0.3, 0.0, 0.05), (-0.3 - theta / 3) + 0.05, 1e-14);
}

TEST(Peridynamics, BondExtensionFromDisplacementsKeepsTinyStretchesInFloat) {
  // A bond of 1 cm whose ends sit 100 m from the origin, stretched by 1e-9 m: y - x of the
  // float positions is all rounding (ulp(100) = 7.6e-6), du . (2 xi + du) / (y + x) of the
  // displacements keeps the stretch to float precision.
  const pec::Vec3<float> xi(0.01f, 0.0f, 0.0f), du(1e-9f, 0.0f, 0.0f);
  const auto g = pec::pd_bond_geometry(xi, du, 0.01f);
  EXPECT_NEAR(g.e, 1e-9f, 1e-15f);
  EXPECT_NEAR(g.y, 0.01f, 1e-9f);
  const pec::Vec3<float> p(100.0f, 0.0f, 0.0f), q = p + xi + du;
  EXPECT_GT(std::abs((pec::norm(q - p) - 0.01f) - 1e-9f), 1e-7f);  // the old form fails
  // a rotation carries no extension at any size of displacement
  const double c = std::cos(0.3), s = std::sin(0.3);
  const pec::Vec3d xr(0.01, 0.004, 0.0), rot(c * xr.x - s * xr.y, s * xr.x + c * xr.y, 0.0);
  EXPECT_NEAR(pec::pd_bond_geometry(xr, rot - xr, pec::norm(xr)).e, 0.0, 1e-18);
}

TEST(Peridynamics, HandlesFollowTheirScript) {
  const double dx = 0.01;
  const pec::Scene sc =
      block_scene(dx, 4,
                  {{"handles",
                    {{{"region", {{"type", "box"}, {"min", {-1, -1, -1}}, {"max", {1, 0.02, 1}}}},
                      {"motion", {{"velocity", {0, 0, 0.5}}}}}}}});
  pec::ParticleState s = pec::build_particles(sc);
  std::size_t held = 0;
  for (const int h : s.handle) held += h == 0;
  EXPECT_EQ(held, 2u * 16u);  // the two bottom layers of the 4 x 4 x 4 block
  pec::cpu::CpuBackend<double> b;
  b.upload(s, pec::SimParams::from_scene(sc));
  b.solid_forces(0.0, 0.01);
  pec::ParticleState out;
  b.download(out);
  for (std::size_t i = 0; i < out.size(); ++i)
    if (out.handle[i] == 0) {
      EXPECT_NEAR(out.x[i].z, out.x_rest[i].z + 0.005, 1e-12);
      EXPECT_NEAR(out.v[i].z, 0.5, 1e-12);
    }
}

TEST(SolidWallContact, ADroppedBlockComesToRestOnTheFloorWithoutTunnelling) {
  const double dx = 0.01;
  nlohmann::json scene = {
      {"spacing", dx},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {0.15, 0.25, 0.15}}}},
      {"time", {{"end", 0.6}, {"frame_dt", 0.05}, {"dt_max", 0.002}}},
      {"boundaries",
       {{{"layers", 2},
         {"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {0.1, 0.2, 0.1}}}}}}},
      {"solids",
       {{{"young", 2e5},
         {"damping", 0.3},
         {"velocity", {0, -1.0, 0}},
         {"shape", {{"type", "box"}, {"min", {0.02, 0.05, 0.02}}, {"max", {0.08, 0.09, 0.08}}}}}}}};
  double lowest = 1e9, com_speed = 1e9;
  pec::validation::CaseOptions opt;
  pec::validation::run_case_scene(
      scene, "drop", opt, [&](const pec::ParticleState& s, const pec::FrameInfo& f) {
        pec::Vec3d p;
        double m = 0;
        for (std::size_t i = 0; i < s.size(); ++i)
          if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Solid)) {
            lowest = std::min(lowest, s.x[i].y);
            p += s.mass[i] * s.v[i];
            m += s.mass[i];
          }
        if (f.frame == f.frames_total - 1) com_speed = norm(p) / m;
      });
  // No solid particle ever crosses the floor's surface y = 0 (the first layer rests at dx/2,
  // the 1 m/s impact compresses the contact spring by a fraction of a spacing).
  EXPECT_GT(lowest, 0.0);
  // The block as a whole has stopped (its elastic vibration, undamped, goes on).
  EXPECT_LT(com_speed, 0.05);
}

// Coulomb friction of the walls (wall_friction_acceleration, by hand): at most the budget,
// at most what stops the tangential velocity in the substep, nothing along the normal.
TEST(SolidWallContact, FrictionByHand) {
  const Vec3d n(0, 9.81, 0);
  const Vec3d a = pec::wall_friction_acceleration(n, 0.5, Vec3d(0.2, 0.3, 0), 1e-3);
  EXPECT_NEAR(a.x, -0.5 * 9.81, 1e-12);
  EXPECT_EQ(a.y, 0.0);
  EXPECT_EQ(a.z, 0.0);
  const Vec3d stop = pec::wall_friction_acceleration(n, 0.5, Vec3d(0, 0, -1e-3), 1e-3);
  EXPECT_NEAR(stop.z, 1.0, 1e-12);  // stops the sliding in the substep, no further
  EXPECT_EQ(norm(pec::wall_friction_acceleration(n, 0.5, Vec3d(0, -2, 0), 1e-3)), 0.0);
  EXPECT_EQ(norm(pec::wall_friction_acceleration(n, 0.0, Vec3d(1, 0, 0), 1e-3)), 0.0);
  EXPECT_EQ(norm(pec::wall_friction_acceleration(Vec3d(), 0.5, Vec3d(1, 0, 0), 1e-3)), 0.0);
}

// Block walls standing on a container's floor (the cookie's divider): the faces the floor
// covers have no normal, so no face points down into the floor, whose push drove a solid
// fragment landing beside a block through the floor at 20 m/s; the free faces keep theirs,
// the floor of a slot two particles wide between two blocks too.
TEST(SolidWallContact, AWallStandingOnAFloorHasNoFaceIntoIt) {
  const nlohmann::json j = {
      {"spacing", 0.01},
      {"domain", {{"min", {-0.1, -0.1, -0.1}}, {"max", {0.4, 0.3, 0.3}}}},
      {"boundaries",
       {{{"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {0.3, 0.2, 0.1}}}}},
        {{"shape", {{"type", "box"}, {"min", {0.1, 0, 0}}, {"max", {0.14, 0.1, 0.1}}}}},
        {{"shape", {{"type", "box"}, {"min", {0.16, 0, 0}}, {"max", {0.2, 0.1, 0.1}}}}}}},
      {"solids",
       {{{"young", 1e5},
         {"shape", {{"type", "box"}, {"min", {0.22, 0.0, 0.03}}, {"max", {0.26, 0.04, 0.07}}}}}}}};
  const pec::Scene scene = pec::load_scene(j, "test");
  const pec::ParticleState s = pec::build_particles(scene);
  const auto n = pec::wall_face_normals_by_id(s, scene.support_radius());
  int down = 0, side = 0, floor_up = 0, floor_free = 0, free_seen = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.kind[i] != static_cast<std::uint8_t>(pec::Kind::Boundary)) continue;
    const Vec3d ni = n[static_cast<std::size_t>(s.id[i])];
    const Vec3d x = s.x[i];
    if (s.material[i] >= 1) {
      down += x.y < 0.03 && ni.y < -0.1 ? 1 : 0;  // a face of a block's base
      side += x.y > 0.01 && x.y < 0.03 && x.x > 0.12 && x.x < 0.14 && ni.x > 0.9 ? 1 : 0;
    } else if (x.y < 0 && x.y > -0.01) {                            // the floor's inner layer
      if (x.x > 0.1 && x.x < 0.14) floor_up += ni.y > 0.9 ? 1 : 0;  // under a block
      // Beside the blocks: in the slot between them and past the second.
      const bool beside = (x.x > 0.14 && x.x < 0.16) || (x.x > 0.2 && x.x < 0.28);
      if (beside && x.z > 0.02 && x.z < 0.08) {
        ++free_seen;
        floor_free += ni.y > 0.99 ? 0 : 1;
      }
    }
  }
  EXPECT_EQ(down, 0);
  EXPECT_EQ(floor_up, 0);
  EXPECT_GT(side, 0);  // the block's side face keeps its normal above its bottom row
  EXPECT_GT(free_seen, 0);
  EXPECT_EQ(floor_free, 0);  // the free floor beside the blocks keeps its own, in the slot too
}

// Face normals of a box container's two-layer walls (wall_face_normals_by_id): on the floor,
// away from the side walls, the inner layer's points up into the cavity and the outer
// layer's down, exactly (the in-plane neighbours cancel on the lattice); a wall of four
// layers has no face in its two middle layers.
TEST(SolidWallContact, FaceNormalsPointOutOfEachSideOfTheWall) {
  const auto normals = [](int layers) {
    const nlohmann::json j = {
        {"spacing", 0.01},
        {"domain", {{"min", {-0.1, -0.1, -0.1}}, {"max", {0.3, 0.3, 0.3}}}},
        {"boundaries",
         {{{"layers", layers},
           {"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {0.2, 0.1, 0.2}}}}}}},
        {"solids",
         {{{"young", 1e5},
           {"shape",
            {{"type", "box"}, {"min", {0.05, 0.0, 0.05}}, {"max", {0.09, 0.04, 0.09}}}}}}}};
    const pec::Scene scene = pec::load_scene(j, "test");
    const pec::ParticleState s = pec::build_particles(scene);
    const auto n = pec::wall_face_normals_by_id(s, scene.support_radius());
    std::map<int, std::pair<int, Vec3d>> by_layer;  // floor layers under the cavity's middle
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Vec3d x = s.x[i];
      if (s.kind[i] != static_cast<std::uint8_t>(pec::Kind::Boundary) || x.y > 0 || x.x < 0.05 ||
          x.x > 0.15 || x.z < 0.05 || x.z > 0.15)
        continue;
      const int layer = static_cast<int>(std::lround(-x.y / 0.01 - 0.5));
      auto& [count, sum] = by_layer[layer];
      const Vec3d ni = n[static_cast<std::size_t>(s.id[i])];
      EXPECT_NEAR(ni.x, 0.0, 1e-12);
      EXPECT_NEAR(ni.z, 0.0, 1e-12);
      ++count;
      sum += ni;
    }
    return by_layer;
  };
  const auto two = normals(2);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_NEAR(two.at(0).second.y / two.at(0).first, 1.0, 1e-12);   // inner layer: up
  EXPECT_NEAR(two.at(1).second.y / two.at(1).first, -1.0, 1e-12);  // outer layer: down
  const auto four = normals(4);
  ASSERT_EQ(four.size(), 4u);
  EXPECT_NEAR(four.at(0).second.y / four.at(0).first, 1.0, 1e-12);
  EXPECT_EQ(four.at(1).second.y, 0.0);
  EXPECT_EQ(four.at(2).second.y, 0.0);
  EXPECT_NEAR(four.at(3).second.y / four.at(3).first, -1.0, 1e-12);
}

// A plate sampled one particle thick has faces only at its rim, in its plane:
// wall_sheet_particles finds all of it (what `pec check` and `pec run` warn of), and a
// ledge two particles wide too; a container's two-layer walls have none.
TEST(SolidWallContact, ASheetOneParticleThickIsFound) {
  const nlohmann::json j = {
      {"spacing", 0.01},
      {"domain", {{"min", {-0.1, -0.1, -0.1}}, {"max", {0.4, 0.3, 0.3}}}},
      {"boundaries",
       {{{"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {0.3, 0.2, 0.2}}}}},
        {{"shape", {{"type", "box"}, {"min", {0.05, 0.1, 0.05}}, {"max", {0.25, 0.11, 0.15}}}}},
        {{"shape", {{"type", "box"}, {"min", {0.05, 0.15, 0.17}}, {"max", {0.25, 0.16, 0.19}}}}}}},
      {"solids",
       {{{"young", 1e5},
         {"shape", {{"type", "box"}, {"min", {0.1, 0.13, 0.08}}, {"max", {0.14, 0.17, 0.12}}}}}}}};
  const pec::Scene scene = pec::load_scene(j, "test");
  const pec::ParticleState s = pec::build_particles(scene);
  const auto sheets = pec::wall_sheet_particles(s, scene.support_radius(), 3);
  std::size_t in_body[3] = {0, 0, 0};
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Boundary)) ++in_body[s.material[i]];
  EXPECT_EQ(sheets[0], 0u);
  EXPECT_EQ(in_body[1], 200u);       // 20 x 10 x 1
  EXPECT_EQ(sheets[1], in_body[1]);  // rim included: its faces lie in the sheet's plane
  EXPECT_EQ(in_body[2], 40u);        // a ledge 20 x 2 x 1
  EXPECT_EQ(sheets[2], in_body[2]);
  nlohmann::json fluid_only = j;  // no solid to fall through: nothing to say
  fluid_only.erase("solids");
  fluid_only["fluids"] = {
      {{"shape", {{"type", "box"}, {"min", {0.1, 0.13, 0.08}}, {"max", {0.14, 0.17, 0.12}}}}}};
  const pec::Scene fs = pec::load_scene(fluid_only, "test");
  for (const std::size_t c :
       pec::wall_sheet_particles(pec::build_particles(fs), fs.support_radius(), 3))
    EXPECT_EQ(c, 0u);
}

// The push of a box container's floor on a solid particle a little inside one spacing of it
// (WallContactSums, the container's own face normals): omega^2 times the depth, straight up,
// wherever along the floor the particle is (the springs to single wall particles varied by
// more than the weight) and however near a side wall it rests without touching it; damped by
// the approach speed; never a pull.
TEST(SolidWallContact, AFloorPushesTheSameEverywhereAlongIt) {
  const double dx = 0.01, reach = dx, omega = 1400.0, depth = 0.02 * dx;
  const nlohmann::json j = {
      {"spacing", dx},
      {"domain", {{"min", {-0.1, -0.1, -0.1}}, {"max", {0.3, 0.3, 0.3}}}},
      {"boundaries",
       {{{"layers", 2},
         {"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {0.2, 0.1, 0.2}}}}}}},
      {"solids",
       {{{"young", 1e5},
         {"shape", {{"type", "box"}, {"min", {0.05, 0.0, 0.05}}, {"max", {0.09, 0.04, 0.09}}}}}}}};
  const pec::Scene scene = pec::load_scene(j, "test");
  const pec::ParticleState s = pec::build_particles(scene);
  const auto normal = pec::wall_face_normals_by_id(s, scene.support_radius());
  const auto push = [&](const Vec3d& xi, const Vec3d& vi) {
    pec::WallContactSums<double> sums;
    for (std::size_t k = 0; k < s.size(); ++k)
      if (s.kind[k] == static_cast<std::uint8_t>(pec::Kind::Boundary) &&
          norm(xi - s.x[k]) < scene.support_radius())
        sums.add(xi - s.x[k], vi, normal[static_cast<std::size_t>(s.id[k])], Vec3d(), 0.0, reach,
                 omega);
    return sums.contact();
  };
  const double y = -0.5 * dx + reach - depth;  // the floor's faces are at y = -dx / 2
  const double a0 = omega * omega * depth;
  for (const double from_wall : {5.0, 3.0, 2.0, 1.7, 1.2})  // spacings from the side wall's faces
    for (const double oz : {0.0, 0.13, 0.5, 0.77}) {
      const Vec3d xi((from_wall - 0.5) * dx, y, (10 + oz) * dx);
      const Vec3d a = push(xi, Vec3d());
      // At 1.2 spacings a floor face beside the corner, its normal tilted by the side wall,
      // just touches: 0.988 measured.
      const double tol = from_wall < 1.5 ? 0.02 : 1e-12;
      EXPECT_NEAR(a.y, a0, tol * a0) << from_wall << " spacings from the side wall, z + " << oz;
      EXPECT_NEAR(a.x, 0.0, tol * a0);
      EXPECT_NEAR(a.z, 0.0, 1e-12 * a0);
    }
  const Vec3d mid(0.1, y, 0.1);
  const double vn = -0.5 * omega * depth;  // approaching: the damping adds 2 omega |vn|
  EXPECT_NEAR(push(mid, Vec3d(0, vn, 0)).y, a0 - 2 * omega * vn, 1e-9 * a0);
  EXPECT_EQ(norm(push(mid, Vec3d(0, -2 * vn, 0))), 0.0);                   // leaving fast: no pull
  EXPECT_EQ(norm(push(Vec3d(0.1, y + 1.01 * depth, 0.1), Vec3d())), 0.0);  // out of reach
}

// A box wall's edges and corners are rounded (wall_face_normals_by_id marks them with a normal
// of length 2; WallContactSums::add_rounded), and only they: the top row one in from the edge
// keeps its unit normal. A solid particle resting on the top face near the edge, which the
// edge's 45-degree plane put 0.66 spacings deep (a push of 0.66 omega^2 dx), feels only the
// top face's push; one straight above the edge none; one diagonally off the edge is pushed
// along its distance to it. The middle of the top face keeps unit normals.
TEST(SolidWallContact, AWallsEdgesAreRounded) {
  const double dx = 0.003, omega = 1e4;
  const nlohmann::json j = {
      {"spacing", dx},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {0.1, 0.1, 0.08}}}},
      {"boundaries",
       {{{"layers", 2},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.03, 0.03, 0.03}}}}}}},
      {"solids",
       {{{"young", 1e6},
         {"shape",
          {{"type", "box"}, {"min", {0.012, 0.033, 0.012}}, {"max", {0.018, 0.039, 0.018}}}}}}}};
  const pec::Scene scene = pec::load_scene(j, "test");
  const pec::ParticleState s = pec::build_particles(scene);
  const auto normal = pec::wall_face_normals_by_id(s, scene.support_radius());
  int edges = 0, mid_unit = 0;
  Vec3d edge_x;
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (s.kind[k] != static_cast<std::uint8_t>(pec::Kind::Boundary)) continue;
    const Vec3d x = s.x[k], n = normal[static_cast<std::size_t>(s.id[k])];
    const bool top_edge = std::abs(x.y - 0.0285) < 1e-9 && std::abs(x.x - 0.0285) < 1e-9 &&
                          std::abs(x.z - 0.0135) < 1e-9;
    if (top_edge) {
      EXPECT_NEAR(norm(n), 2.0, 1e-12);
      edge_x = x;
    }
    if (std::abs(x.y - 0.0285) < 1e-9 && std::abs(x.x - 0.0255) < 1e-9 &&
        std::abs(x.z - 0.0135) < 1e-9)
      EXPECT_NEAR(norm(n), 1.0, 1e-12);  // one row in: a flat face
    edges += norm(n) > 1.5 ? 1 : 0;
    if (std::abs(x.y - 0.0285) < 1e-9 && std::abs(x.x - 0.015) < 0.004 &&
        std::abs(x.z - 0.015) < 0.004) {
      EXPECT_NEAR(norm(n), 1.0, 1e-12);
      mid_unit += n.y > 0.99 ? 1 : 0;
    }
  }
  EXPECT_GT(edges, 0);
  EXPECT_GT(mid_unit, 0);
  const auto push = [&](const Vec3d& xi) {
    pec::WallContactSums<double> sums;
    for (std::size_t k = 0; k < s.size(); ++k)
      if (s.kind[k] == static_cast<std::uint8_t>(pec::Kind::Boundary) &&
          norm(xi - s.x[k]) < scene.support_radius())
        sums.add(xi - s.x[k], Vec3d(), normal[static_cast<std::size_t>(s.id[k])], Vec3d(), 0.0, dx,
                 omega);
    return sums.contact();
  };
  const double full = omega * omega * dx;  // a spacing deep
  // Half a row in from the edge, 0.02 spacings into the top face: the top face's 0.02 full,
  // straight up (the 45-degree plane read 0.66 spacings deep there).
  const Vec3d near_edge = push(edge_x + Vec3d(-0.5 * dx, 0.98 * dx, 0));
  EXPECT_NEAR(near_edge.y, 0.02 * full, 1e-9 * full);
  EXPECT_LT(std::abs(near_edge.x), 1e-9 * full);
  // A spacing above the top face, one row in from the edge and straight above it: no push.
  EXPECT_LT(norm(push(edge_x + Vec3d(-dx, dx, 0))), 1e-12 * full);
  EXPECT_LT(norm(push(edge_x + Vec3d(0, dx, 0))), 1e-12 * full);
  // Off the edge diagonally, 0.8 spacings from it: pushed away from it, omega^2 times the depth.
  const Vec3d off = edge_x + (0.8 * dx / std::sqrt(2.0)) * Vec3d(1, 1, 0);
  const Vec3d a = push(off);
  EXPECT_GT(a.x, 0.0);
  EXPECT_GT(a.y, 0.0);
  EXPECT_LT(norm(a), omega * omega * 0.2 * dx * 1.0001);
}

// A crumb resting on a wall's top flush with its edge (seed Fig. 10's debris on the cookie's
// divider) settles where it was dropped: before the edges were rounded it was thrown off
// diagonally at 2.4 m/s from a drop of 1.5 mm (0.17 m/s).
TEST(SolidWallContact, ACrumbAtAWallsEdgeIsNotThrown) {
  const double dx = 0.003;
  const nlohmann::json scene = {
      {"spacing", dx},
      {"gravity", {0, -9.81, 0}},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {0.1, 0.1, 0.08}}}},
      {"time", {{"end", 0.1}, {"frame_dt", 0.01}, {"dt_max", 0.001}}},
      {"boundaries",
       {{{"layers", 2},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.03, 0.03, 0.03}}}}}}},
      {"solids",
       {{{"density", 400},
         {"young", 1e6},
         {"damping", 0.3},
         {"critical_stretch", 0.02},
         {"shape",
          {{"type", "box"}, {"min", {0.018, 0.0315, 0.009}}, {"max", {0.03, 0.0435, 0.021}}}}}}}};
  double fastest = 0, lowest = 1;
  pec::validation::CaseOptions opt;
  pec::validation::run_case_scene(
      scene, "crumb", opt, [&](const pec::ParticleState& s, const pec::FrameInfo&) {
        for (std::size_t i = 0; i < s.size(); ++i)
          if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Solid)) {
            fastest = std::max(fastest, norm(s.v[i]));
            lowest = std::min(lowest, s.x[i].y);
          }
      });
  EXPECT_LT(fastest, 0.3);   // the drop's 0.17 m/s and its settling
  EXPECT_GT(lowest, 0.031);  // still on the wall's top (its faces at y = 0.0285 + dx / 2)
}

// A block sliding on a floor with friction mu stops after v0^2 / (2 mu g), as Coulomb's law
// says for the whole body (the bottom layer carries the block's weight, so its friction
// budget is mu times the weight); without friction it keeps its speed.
TEST(SolidWallContact, ASlidingBlockStopsWhereCoulombSays) {
  const double dx = 0.01, v0 = 0.5, g = 9.81;
  const auto slide = [&](double mu) {
    nlohmann::json scene = {
        {"spacing", dx},
        {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {0.35, 0.15, 0.15}}}},
        {"time", {{"end", 0.2}, {"frame_dt", 0.01}, {"dt_max", 0.002}}},
        {"boundaries",
         {{{"layers", 2},
           {"friction", mu},
           {"shape", {{"type", "box_container"}, {"min", {0, 0, 0}}, {"max", {0.3, 0.1, 0.1}}}}}}},
        {"solids",
         {{{"young", 2e5},
           {"damping", 0.3},
           {"velocity", {v0, 0, 0}},
           {"shape",
            {{"type", "box"}, {"min", {0.02, 0.0, 0.03}}, {"max", {0.08, 0.04, 0.07}}}}}}}};
    std::vector<double> x, v;
    pec::validation::CaseOptions opt;
    pec::validation::run_case_scene(
        scene, "slide", opt, [&](const pec::ParticleState& s, const pec::FrameInfo&) {
          double m = 0, mx = 0, mv = 0;
          for (std::size_t i = 0; i < s.size(); ++i)
            if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Solid)) {
              m += s.mass[i];
              mx += s.mass[i] * s.x[i].x;
              mv += s.mass[i] * s.v[i].x;
            }
          x.push_back(mx / m);
          v.push_back(mv / m);
        });
    return std::pair{x.back() - x.front(), v.back()};
  };
  const auto [free_distance, free_speed] = slide(0.0);
  EXPECT_GT(free_distance, 0.99 * v0 * 0.2);  // 0.1000 m measured
  EXPECT_GT(free_speed, 0.99 * v0);           // 0.5000 m/s
  const double mu = 0.5, expected = v0 * v0 / (2 * mu * g);
  const auto [distance, speed] = slide(mu);
  EXPECT_NEAR(distance, expected, 0.05 * expected) << "stopping distance";  // 25.41 mm
  EXPECT_LT(std::abs(speed), 0.01);
}

// Friction acts on the velocity relative to the wall: a block set down at rest on a plate
// that moves at 0.3 m/s is dragged at mu g until it moves with the plate.
TEST(SolidWallContact, AMovingPlateCarriesABlockAlong) {
  const double dx = 0.01, u = 0.3, mu = 0.5, g = 9.81;
  nlohmann::json scene = {
      {"spacing", dx},
      {"domain", {{"min", {-0.05, -0.05, -0.05}}, {"max", {0.4, 0.15, 0.15}}}},
      {"time", {{"end", 0.2}, {"frame_dt", 0.01}, {"dt_max", 0.002}}},
      {"boundaries",
       {{{"layers", 2},
         {"friction", mu},
         {"shape", {{"type", "box"}, {"min", {0, -0.02, 0}}, {"max", {0.25, 0, 0.1}}}},
         {"motion", {{"velocity", {u, 0, 0}}}}}}},
      {"solids",
       {{{"young", 2e5},
         {"damping", 0.3},
         {"shape", {{"type", "box"}, {"min", {0.02, 0.0, 0.03}}, {"max", {0.08, 0.04, 0.07}}}}}}}};
  std::vector<double> t, v;
  pec::validation::CaseOptions opt;
  pec::validation::run_case_scene(
      scene, "carry", opt, [&](const pec::ParticleState& s, const pec::FrameInfo& f) {
        double m = 0, mv = 0;
        for (std::size_t i = 0; i < s.size(); ++i)
          if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Solid)) {
            m += s.mass[i];
            mv += s.mass[i] * s.v[i].x;
          }
        t.push_back(f.time);
        v.push_back(mv / m);
      });
  ASSERT_GE(t.size(), 10u);
  // Coulomb: v = mu g t until u (at 0.061 s), then u.
  for (std::size_t k = 0; k < t.size(); ++k)
    EXPECT_NEAR(v[k], std::min(u, mu * g * t[k]), 0.1 * u) << "t = " << t[k];
  EXPECT_NEAR(v.back(), u, 0.01 * u);
}

// The faces turn with their wall: a plate flipped upside down (a half turn about its long
// axis) before a block lands on it holds the block on its new top face, the layer that was
// its underside (with the normals left as they were at rest, the block would sink through
// that layer and rest a spacing lower, on the old top layer). On every backend built.
TEST(SolidWallContact, AFlippedPlateHoldsABlockOnItsNewTopFace) {
  const double dx = 0.01, flip = 0.05;
  const nlohmann::json scene = {
      {"spacing", dx},
      {"domain", {{"min", {-0.05, -0.1, -0.05}}, {"max", {0.3, 0.15, 0.15}}}},
      {"time", {{"end", 0.4}, {"frame_dt", 0.05}, {"dt_max", 0.002}}},
      {"boundaries",
       {{{"layers", 2},
         {"shape", {{"type", "box"}, {"min", {0, -0.02, 0}}, {"max", {0.25, 0, 0.1}}}},
         {"motion",
          {{"axis", {1, 0, 0}},
           {"center", {0.125, -0.01, 0.05}},
           {"angular_velocity", M_PI / flip},
           {"start", 0.0},
           {"end", flip}}}}}},
      {"solids",
       {{{"young", 2e5},
         {"damping", 0.3},
         {"shape", {{"type", "box"}, {"min", {0.1, 0.05, 0.03}}, {"max", {0.16, 0.09, 0.07}}}}}}}};
  std::vector<std::pair<std::string, pec::Precision>> backends = {{"cpu", pec::Precision::Double}};
  if (pec::cuda::built_with_cuda() && pec::cuda::device_count() > 0) {
    backends.emplace_back("cuda", pec::Precision::Double);
    backends.emplace_back("cuda", pec::Precision::Float);
  }
  for (const auto& [backend, precision] : backends) {
    double lowest = 1e9, speed = 0;
    pec::validation::CaseOptions opt;
    opt.backend = backend;
    opt.precision = precision;
    pec::validation::run_case_scene(
        scene, "flip", opt, [&](const pec::ParticleState& s, const pec::FrameInfo& f) {
          if (f.frame != f.frames_total - 1) return;
          double m = 0;
          Vec3d mv;
          for (std::size_t i = 0; i < s.size(); ++i)
            if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Solid)) {
              lowest = std::min(lowest, s.x[i].y);
              m += s.mass[i];
              mv += s.mass[i] * s.v[i];
            }
          speed = norm(mv / m);
        });
    // The bottom layer rests a spacing above the top face (y = -dx / 2).
    EXPECT_NEAR(lowest, 0.5 * dx, 0.25 * dx) << backend << " " << pec::precision_name(precision);
    EXPECT_LT(speed, 0.02) << backend;
  }
}

TEST(SolidFluidCoupling, PressureAndXsphConserveTheMomentumOfFluidAndSolidTogether) {
  // A water blob thrown at a free elastic block, no gravity, no walls, no viscosity: pressure
  // and XSPH are the exchanges, and the solid takes exactly the opposite of each.
  const double dx = 0.01;
  nlohmann::json scene = {
      {"spacing", dx},
      {"gravity", {0, 0, 0}},
      {"domain", {{"min", {-0.3, -0.3, -0.3}}, {"max", {0.4, 0.3, 0.3}}}},
      {"time", {{"end", 0.06}, {"frame_dt", 0.01}, {"dt_max", 1e-3}}},
      {"solver", {{"xsph", 0.2}}},
      {"fluids",
       {{{"viscosity", 0.0},
         {"velocity", {1.0, 0, 0}},
         {"shape",
          {{"type", "box"}, {"min", {-0.06, -0.03, -0.03}}, {"max", {0.0, 0.03, 0.03}}}}}}},
      {"solids",
       {{{"young", 1e5},
         {"density", 800},
         {"shape",
          {{"type", "box"}, {"min", {0.015, -0.04, -0.04}}, {"max", {0.055, 0.04, 0.04}}}}}}}};
  std::vector<pec::Vec3d> p;
  double scale = 0;
  std::vector<double> solid_px;
  pec::validation::CaseOptions opt;
  pec::validation::run_case_scene(scene, "coupling", opt,
                                  [&](const pec::ParticleState& s, const pec::FrameInfo&) {
                                    pec::Vec3d total, solid;
                                    for (std::size_t i = 0; i < s.size(); ++i) {
                                      total += s.mass[i] * s.v[i];
                                      if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Solid))
                                        solid += s.mass[i] * s.v[i];
                                    }
                                    if (p.empty())
                                      for (std::size_t i = 0; i < s.size(); ++i)
                                        scale += s.mass[i] * norm(s.v[i]);
                                    p.push_back(total);
                                    solid_px.push_back(solid.x);
                                  });
  ASSERT_GE(p.size(), 2u);
  for (const auto& q : p) EXPECT_LT(norm(q - p.front()), 1e-10 * scale);
  // ... and the exchange happened: the block was pushed along +x.
  EXPECT_GT(solid_px.back(), 0.05 * p.front().x);
}

TEST(SolidCases, MomentumFractureWaveSpeedAndCantileverMeetTheirLimits) {
  pec::validation::CaseOptions opt;
  opt.quick = true;
  for (const auto& run : {pec::validation::run_solid_momentum, pec::validation::run_fracture,
                          pec::validation::run_wave_speed, pec::validation::run_cantilever}) {
    const pec::validation::CaseResult r = run(opt);
    EXPECT_TRUE(r.passed) << r.name;
    for (const auto& [k, v] : r.metrics) std::printf("%s.%s = %g\n", r.name.c_str(), k.c_str(), v);
  }
}

}  // namespace
