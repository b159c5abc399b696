#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <stdexcept>
#include <vector>

#include "core/scene/shapes.hpp"

namespace pec {
namespace {

constexpr double kH = 0.02;  // spacing used throughout

Shape make_box(Vec3d mn, Vec3d mx, ShapeType t = ShapeType::Box) {
  Shape s;
  s.type = t;
  s.min = mn;
  s.max = mx;
  return s;
}

Shape make_sphere(Vec3d c, double r) {
  Shape s;
  s.type = ShapeType::Sphere;
  s.center = c;
  s.radius = r;
  return s;
}

Shape make_cylinder(Vec3d c, Vec3d axis, double r, double height) {
  Shape s;
  s.type = ShapeType::Cylinder;
  s.center = c;
  s.axis = axis;
  s.radius = r;
  s.height = height;
  return s;
}

Shape make_torus(Vec3d c, Vec3d axis, double major, double minor) {
  Shape s;
  s.type = ShapeType::Torus;
  s.center = c;
  s.axis = axis;
  s.major_radius = major;
  s.minor_radius = minor;
  return s;
}

Shape make_capsule(Vec3d p0, Vec3d p1, double r) {
  Shape s;
  s.type = ShapeType::Capsule;
  s.p0 = p0;
  s.p1 = p1;
  s.radius = r;
  return s;
}

Shape make_tank(Vec3d bottom, Vec3d axis, double r, double height, bool open_top) {
  Shape s;
  s.type = ShapeType::CylinderTank;
  s.center = bottom;
  s.axis = axis;
  s.radius = r;
  s.height = height;
  s.open_top = open_top;
  return s;
}

Shape make_funnel(Vec3d bottom, double rb, double rt, double height) {
  Shape s;
  s.type = ShapeType::Funnel;
  s.center = bottom;
  s.radius_bottom = rb;
  s.radius_top = rt;
  s.height = height;
  return s;
}

Shape make_bowl(Vec3d c, double r) {
  Shape s;
  s.type = ShapeType::Bowl;
  s.center = c;
  s.radius = r;
  return s;
}

double radial(const Vec3d& p, const Vec3d& c, const Vec3d& axis) {
  const Vec3d d = p - c;
  return norm(d - dot(d, axis) * axis);
}

void expect_within_bounds(const Shape& s, const std::vector<Vec3d>& pts, int layers) {
  Vec3d lo, hi;
  shape_bounds(s, kH, layers, lo, hi);
  for (const Vec3d& p : pts)
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(p[i], lo[i]);
      EXPECT_LE(p[i], hi[i]);
    }
}

TEST(Shapes, NamesAndContainerFlag) {
  const std::array<ShapeType, 9> types{
      ShapeType::Box,          ShapeType::Sphere,  ShapeType::Cylinder,
      ShapeType::Torus,        ShapeType::Capsule, ShapeType::BoxContainer,
      ShapeType::CylinderTank, ShapeType::Funnel,  ShapeType::Bowl};
  const std::array<const char*, 9> names{"box",           "sphere",  "cylinder",
                                         "torus",         "capsule", "box_container",
                                         "cylinder_tank", "funnel",  "bowl"};
  for (std::size_t i = 0; i < types.size(); ++i) {
    EXPECT_STREQ(shape_type_name(types[i]), names[i]);
    EXPECT_EQ(is_container(types[i]), i >= 5) << names[i];
  }
}

TEST(ShapesSdf, Box) {
  const Shape b = make_box({0, 0, 0}, {1, 2, 3});
  EXPECT_NEAR(signed_distance(b, {0.5, 1, 1.5}), -0.5, 1e-12);  // nearest face x
  EXPECT_NEAR(signed_distance(b, {1.3, 1, 1.5}), 0.3, 1e-12);   // 0.3 outside a face
  EXPECT_NEAR(signed_distance(b, {0.5, -0.3, 1.5}), 0.3, 1e-12);
  EXPECT_NEAR(signed_distance(b, {0.9, 1, 1.5}), -0.1, 1e-12);
  EXPECT_NEAR(signed_distance(b, {1.3, 2.4, 1.5}), 0.5, 1e-12);          // off an edge
  EXPECT_NEAR(signed_distance(b, {-1, -2, -2}), std::sqrt(9.0), 1e-12);  // off a corner
  EXPECT_NEAR(signed_distance(b, {1, 1, 1.5}), 0.0, 1e-12);
}

TEST(ShapesSdf, Sphere) {
  const Shape s = make_sphere({1, 2, 3}, 0.5);
  EXPECT_NEAR(signed_distance(s, {1, 2, 3}), -0.5, 1e-12);
  EXPECT_NEAR(signed_distance(s, {1, 2.5, 3}), 0.0, 1e-12);
  EXPECT_NEAR(signed_distance(s, {1 + 0.6, 2 + 0.8, 3}), 0.5, 1e-12);
  EXPECT_NEAR(signed_distance(s, {1, 2, 3.2}), -0.3, 1e-12);
}

TEST(ShapesSdf, Cylinder) {
  // Centre is the midpoint: the y-axis cylinder spans y in [-1, 1].
  const Shape c = make_cylinder({0, 0, 0}, {0, 1, 0}, 0.5, 2.0);
  EXPECT_NEAR(signed_distance(c, {0, 0, 0}), -0.5, 1e-12);
  EXPECT_NEAR(signed_distance(c, {0, 0.9, 0}), -0.1, 1e-12);
  EXPECT_NEAR(signed_distance(c, {0.8, 0, 0}), 0.3, 1e-12);
  EXPECT_NEAR(signed_distance(c, {0, -1.25, 0.2}), 0.25, 1e-12);
  EXPECT_NEAR(signed_distance(c, {0, 1.4, 0.8}), 0.5, 1e-12);  // off the rim: (0.3, 0.4)
  // An oblique axis: the same cylinder rotated so its axis is (1,1,0)/sqrt 2.
  const Vec3d a = Vec3d{1, 1, 0} / std::sqrt(2.0);
  const Shape o = make_cylinder({1, 1, 1}, a, 0.5, 2.0);
  EXPECT_NEAR(signed_distance(o, Vec3d{1, 1, 1} + 1.25 * a), 0.25, 1e-12);
  EXPECT_NEAR(signed_distance(o, Vec3d{1, 1, 1.8}), 0.3, 1e-12);
  EXPECT_NEAR(signed_distance(o, Vec3d{1, 1, 1} + 0.9 * a), -0.1, 1e-12);
}

TEST(ShapesSdf, Torus) {
  const Shape t = make_torus({0, 1, 0}, {0, 1, 0}, 1.0, 0.25);
  EXPECT_NEAR(signed_distance(t, {1, 1, 0}), -0.25, 1e-12);  // tube centre
  EXPECT_NEAR(signed_distance(t, {0, 1, -1}), -0.25, 1e-12);
  EXPECT_NEAR(signed_distance(t, {0, 1, 0}), 0.75, 1e-12);  // hole centre
  EXPECT_NEAR(signed_distance(t, {0, 2, 0}), std::sqrt(2.0) - 0.25, 1e-12);
  EXPECT_NEAR(signed_distance(t, {1.5, 1, 0}), 0.25, 1e-12);
  EXPECT_NEAR(signed_distance(t, {1, 1.1, 0}), -0.15, 1e-12);
  // Symmetry axis x: the tube lies in the y-z plane.
  const Shape tx = make_torus({0, 0, 0}, {1, 0, 0}, 1.0, 0.25);
  EXPECT_NEAR(signed_distance(tx, {0, 1, 0}), -0.25, 1e-12);
  EXPECT_NEAR(signed_distance(tx, {1, 0, 0}), std::sqrt(2.0) - 0.25, 1e-12);
}

TEST(ShapesSdf, Capsule) {
  const Shape c = make_capsule({0, 0, 0}, {2, 0, 0}, 0.5);
  EXPECT_NEAR(signed_distance(c, {1, 0, 0}), -0.5, 1e-12);  // segment midpoint
  EXPECT_NEAR(signed_distance(c, {1, 0.8, 0}), 0.3, 1e-12);
  EXPECT_NEAR(signed_distance(c, {2.6, 0, 0.8}), 0.5, 1e-12);  // off the p1 cap
  EXPECT_NEAR(signed_distance(c, {-0.3, 0, 0}), -0.2, 1e-12);
  // A zero-length segment is a sphere.
  const Shape p = make_capsule({1, 1, 1}, {1, 1, 1}, 0.5);
  EXPECT_NEAR(signed_distance(p, {1, 1, 1}), -0.5, 1e-12);
  EXPECT_NEAR(signed_distance(p, {1, 2, 1}), 0.5, 1e-12);
}

TEST(ShapesSdf, Containers) {
  const Shape bc = make_box({0, 0, 0}, {1, 1, 1}, ShapeType::BoxContainer);
  EXPECT_NEAR(signed_distance(bc, {0.5, 0.5, 0.5}), -0.5, 1e-12);
  EXPECT_NEAR(signed_distance(bc, {0.5, -0.3, 0.5}), 0.3, 1e-12);

  // Tank: bottom centre at y = 1, cavity y in [1, 3].
  const Shape tank = make_tank({0, 1, 0}, {0, 1, 0}, 0.5, 2.0, true);
  EXPECT_NEAR(signed_distance(tank, {0, 2, 0}), -0.5, 1e-12);
  EXPECT_NEAR(signed_distance(tank, {0, 1.1, 0}), -0.1, 1e-12);
  EXPECT_NEAR(signed_distance(tank, {0.2, 0.7, 0}), 0.3, 1e-12);
  EXPECT_NEAR(signed_distance(tank, {0, 2, 0.7}), 0.2, 1e-12);
  EXPECT_NEAR(signed_distance(tank, {0, 3.2, 0}), 0.2, 1e-12);

  // Funnel: r = 1 at y = 0, r = 2 at y = 1, so theta = 45 degrees.
  const Shape f = make_funnel({0, 0, 0}, 1.0, 2.0, 1.0);
  const double c45 = 1 / std::sqrt(2.0);
  EXPECT_NEAR(signed_distance(f, {1.5 + 0.3, 0.5, 0}), 0.3 * c45, 1e-12);  // off the side
  EXPECT_NEAR(signed_distance(f, {0, 0.5, 1.5 - 0.1}), -0.1 * c45, 1e-12);
  EXPECT_NEAR(signed_distance(f, {0, 0.5, 0}), -0.5, 1e-12);                // the caps are nearest
  EXPECT_NEAR(signed_distance(f, {0.5, -0.2, 0}), 0.2, 1e-12);              // under the bottom cap
  EXPECT_NEAR(signed_distance(f, {0, 1.4, 0}), 0.4, 1e-12);                 // over the top cap
  EXPECT_NEAR(signed_distance(f, {1.2, -0.3, 0}), std::sqrt(0.13), 1e-12);  // off the rim
  EXPECT_NEAR(signed_distance(f, {0.9, 0.05, 0}), -0.05, 1e-12);  // bottom nearer than side
  // A narrowing funnel (radius_top < radius_bottom), negative inside too.
  const Shape nf = make_funnel({0, 0, 0}, 2.0, 1.0, 1.0);
  EXPECT_NEAR(signed_distance(nf, {1.5 + 0.3, 0.5, 0}), 0.3 * c45, 1e-12);
  EXPECT_LT(signed_distance(nf, {1.7, 0.2, 0}), 0.0);

  const Shape bowl = make_bowl({0, 1, 0}, 0.5);
  EXPECT_NEAR(signed_distance(bowl, {0, 1, 0}), -0.5, 1e-12);
  EXPECT_NEAR(signed_distance(bowl, {0, 0.4, 0}), 0.1, 1e-12);
}

TEST(ShapesVolume, BoxCountIsExact) {
  const int nx = 7, ny = 5, nz = 3;
  const Vec3d mn{-0.13, 0.07, 1.01};
  const Shape b = make_box(mn, mn + Vec3d{nx * kH, ny * kH, nz * kH});
  const std::vector<Vec3d> pts = sample_volume(b, kH);
  EXPECT_EQ(pts.size(), static_cast<std::size_t>(nx * ny * nz));
  for (const Vec3d& p : pts) {
    EXPECT_LT(signed_distance(b, p), 0.0);
    for (int i = 0; i < 3; ++i) {
      const double k = (p[i] - mn[i]) / kH - 0.5;  // integer: the lattice is min + (i+1/2) h
      EXPECT_NEAR(k, std::round(k), 1e-9);
    }
  }
  // A width a hair short of (or over) n spacings still gets n particles.
  const Shape shy = make_box({0, 0, 0}, {4 * kH * (1 - 1e-13), 4 * kH, 4 * kH * (1 + 1e-13)});
  EXPECT_EQ(sample_volume(shy, kH).size(), 64u);
  // Only whole cells: 3.7 spacings get 3 particles.
  EXPECT_EQ(sample_volume(make_box({0, 0, 0}, {3.7 * kH, kH, kH}), kH).size(), 3u);
  EXPECT_TRUE(sample_volume(make_box({0, 0, 0}, {0.5 * kH, kH, kH}), kH).empty());
}

// A turned box keeps n particles per axis on its own lattice, turned with it: every point
// lies inside, at the same distance from the centre as the unturned one, and the faces are
// where the turn puts them (a point just inside and one just outside each turned face).
TEST(ShapesVolume, TurnedBoxTurnsItsLatticeAndItsFaces) {
  const int nx = 6, ny = 2, nz = 3;
  const Vec3d mn{0.1, 0.2, 0.3};
  Shape b = make_box(mn, mn + Vec3d{nx * kH, ny * kH, nz * kH});
  const std::vector<Vec3d> flat = sample_volume(b, kH);
  b.turn_axis = {0, 0, 1};
  b.angle = 30 * kPi / 180;
  const std::vector<Vec3d> pts = sample_volume(b, kH);
  ASSERT_EQ(pts.size(), flat.size());
  const Vec3d c = 0.5 * (b.min + b.max);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    EXPECT_LT(signed_distance(b, pts[i]), -0.49 * kH);
    EXPECT_NEAR(norm(pts[i] - c), norm(flat[i] - c), 1e-12);
    EXPECT_NEAR(pts[i].z, flat[i].z, 1e-12);  // turned about z
  }
  // The top face's normal is (-sin 30, cos 30, 0); its centre is c + (ny h / 2) n.
  const Vec3d n{-0.5, std::sqrt(3.0) / 2, 0};
  const Vec3d top = c + (0.5 * ny * kH) * n;
  EXPECT_NEAR(signed_distance(b, top + 1e-4 * n), 1e-4, 1e-12);
  EXPECT_NEAR(signed_distance(b, top - 1e-4 * n), -1e-4, 1e-12);
  // The bounds hold every turned corner: the x extent is w cos 30 + t sin 30.
  Vec3d lo, hi;
  shape_bounds(b, kH, 0, lo, hi);
  EXPECT_NEAR(hi.x - lo.x, nx * kH * std::sqrt(3.0) / 2 + ny * kH * 0.5, 1e-12);
  EXPECT_NEAR(hi.z - lo.z, nz * kH, 1e-12);
  for (const Vec3d& p : pts)
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(p[a], lo[a]);
      EXPECT_LE(p[a], hi[a]);
    }
}

TEST(ShapesVolume, SphereCountMatchesVolume) {
  const Vec3d c{0.3, -0.1, 0.05};
  const double r = 10 * kH;
  const Shape s = make_sphere(c, r);
  const std::vector<Vec3d> pts = sample_volume(s, kH);
  const double expected = 4.0 / 3.0 * kPi * r * r * r / (kH * kH * kH);
  EXPECT_NEAR(static_cast<double>(pts.size()), expected, 0.02 * expected);
  for (const Vec3d& p : pts) {
    EXPECT_LT(norm(p - c), r);
    for (int i = 0; i < 3; ++i) {
      const double k = (p[i] - c[i]) / kH;  // lattice centred on the centre
      EXPECT_NEAR(k, std::round(k), 1e-9);
    }
  }
  expect_within_bounds(s, pts, 0);
}

TEST(ShapesVolume, OtherSolidsMatchTheirVolumes) {
  const double h3 = kH * kH * kH;
  struct Case {
    Shape shape;
    double volume;
    const char* what;
  };
  // Sizes off the centred lattice: with whole-spacing radii (or an even number of spacings in
  // length) whole rings or planes of points lie on the surface, are left out, and bias a small
  // count low.
  const double r = 6.3 * kH, len = 21 * kH, R = 12 * kH, rt = 4.3 * kH;
  const std::vector<Case> cases{
      {make_cylinder({0.1, 0.2, 0.3}, {0, 1, 0}, r, len), kPi * r * r * len, "cylinder"},
      {make_cylinder({0, 0, 0}, Vec3d{1, 2, 2} / 3.0, r, len), kPi * r * r * len,
       "oblique cylinder"},
      {make_torus({0, 0, 0}, {0, 0, 1}, R, rt), 2 * kPi * kPi * R * rt * rt, "torus"},
      {make_capsule({0, 0, 0}, {len, 0.5 * len, 0}, r),
       kPi * r * r * norm(Vec3d{len, 0.5 * len, 0}) + 4.0 / 3.0 * kPi * r * r * r, "capsule"},
  };
  for (const Case& c : cases) {
    const std::vector<Vec3d> pts = sample_volume(c.shape, kH);
    EXPECT_NEAR(static_cast<double>(pts.size()), c.volume / h3, 0.03 * c.volume / h3) << c.what;
    for (const Vec3d& p : pts) EXPECT_LT(signed_distance(c.shape, p), 0.0) << c.what;
    expect_within_bounds(c.shape, pts, 0);
  }
}

TEST(ShapesVolume, ContainerThrows) {
  for (ShapeType t :
       {ShapeType::BoxContainer, ShapeType::CylinderTank, ShapeType::Funnel, ShapeType::Bowl}) {
    Shape s = make_box({0, 0, 0}, {1, 1, 1}, t);
    s.radius = s.radius_bottom = s.radius_top = s.height = 1;
    EXPECT_THROW(sample_volume(s, kH), std::invalid_argument) << shape_type_name(t);
  }
}

TEST(ShapesVolume, BadSpacingThrows) {
  const Shape s = make_sphere({0, 0, 0}, 1);
  EXPECT_THROW(sample_volume(s, 0.0), std::invalid_argument);
  EXPECT_THROW(sample_volume(s, -kH), std::invalid_argument);
  EXPECT_THROW(sample_boundary(s, 0.0, 2), std::invalid_argument);
  EXPECT_THROW(sample_volume(s, 1e-6), std::invalid_argument);  // 2e6^3 lattice cells
}

TEST(ShapesVolume, DegenerateInputsDoNotCrash) {
  const Shape zero_axis = make_cylinder({0, 0, 0}, {0, 0, 0}, 4 * kH, 4 * kH);
  const std::vector<Vec3d> pts = sample_volume(zero_axis, kH);
  EXPECT_FALSE(pts.empty());
  for (const Vec3d& p : pts) EXPECT_TRUE(is_finite(p));
  EXPECT_TRUE(sample_boundary(make_funnel({0, 0, 0}, kH, kH, 0.0), kH, 2).empty());
  EXPECT_TRUE(sample_boundary(make_sphere({0, 0, 0}, 1), kH, 0).empty());
  EXPECT_TRUE(std::isfinite(signed_distance(make_funnel({0, 0, 0}, 0, 0, 0), {1, 1, 1})));
}

// Index of a box-lattice point: (p - min) / h - 1/2, an integer per axis.
std::array<int, 3> box_cell(const Vec3d& p, const Vec3d& mn) {
  std::array<int, 3> c{};
  for (int i = 0; i < 3; ++i) {
    const double k = (p[i] - mn[i]) / kH - 0.5;
    EXPECT_NEAR(k, std::round(k), 1e-9);
    c[static_cast<std::size_t>(i)] = static_cast<int>(std::lround(k));
  }
  return c;
}

void check_box_container(bool open_top) {
  const int nx = 6, ny = 4, nz = 5, layers = 2;
  const Vec3d mn{0.1, -0.05, 0.3};
  Shape s = make_box(mn, mn + Vec3d{nx * kH, ny * kH, nz * kH}, ShapeType::BoxContainer);
  s.open_top = open_top;
  const std::vector<Vec3d> pts = sample_boundary(s, kH, layers);

  std::set<std::array<int, 3>> got;
  for (const Vec3d& p : pts) {
    EXPECT_GT(signed_distance(s, p), 0.0);
    if (open_top) {
      EXPECT_LT(p.y, s.max.y);
    }
    // Outside by (k + 1/2) h, k < layers, along every axis where it is outside; for the wall
    // particles off one face this is the distance to that face.
    for (int i = 0; i < 3; ++i) {
      const double out = std::max(s.min[i] - p[i], p[i] - s.max[i]);
      if (out > 0) {
        const double k = out / kH - 0.5;
        EXPECT_NEAR(k, std::round(k), 1e-9);
        EXPECT_LT(std::lround(k), layers);
      }
    }
    got.insert(box_cell(p, mn));
  }
  EXPECT_EQ(got.size(), pts.size()) << "duplicate particles";

  // The shell, counted cell by cell: the (n + 2 layers) block, less the cavity, less the lid
  // when the top is open.
  std::set<std::array<int, 3>> want;
  const int y_end = open_top ? ny : ny + layers;
  for (int i = -layers; i < nx + layers; ++i)
    for (int j = -layers; j < y_end; ++j)
      for (int k = -layers; k < nz + layers; ++k) {
        const bool cavity = i >= 0 && i < nx && j >= 0 && j < ny && k >= 0 && k < nz;
        if (!cavity) want.insert({i, j, k});
      }
  EXPECT_EQ(pts.size(), want.size());
  EXPECT_EQ(got, want);
  // Outer corner cells are part of the shell.
  EXPECT_EQ(got.count({-layers, -layers, -layers}), 1u);
  expect_within_bounds(s, pts, layers);
}

TEST(ShapesBoundary, BoxContainerOpenTop) { check_box_container(true); }
TEST(ShapesBoundary, BoxContainerClosed) { check_box_container(false); }

// A box container whose widths are no whole number of spacings (the seed scenes at a
// --resolution rarely fit one): every face, the max faces too, gets exactly `layers` planes at
// (k + 1/2) h outside it; each plane is a full grid of the other two axes' rows; no point lies
// in the cavity or the lid of an open top; the rows across an axis are never further apart
// than h (a wider seam let fluid through the floor; 5 % more where the rows stretch to fill
// the width) nor closer than h / 2. The fluid box that fills the cavity (sample_box_flush)
// stretches where it can (round(W / h) rows within 5 % of h): there it is (step + h) / 2 from
// both faces' first planes and every one of its rows is one of the walls' (the floor runs
// under the water's columns); where it cannot it is one spacing from the min face's plane
// and 1 + f spacings from the max face's, for a width of m + f spacings.
void check_box_container_off_lattice(const Vec3d& cells, int layers, bool open_top) {
  SCOPED_TRACE(::testing::Message() << "cells " << cells.x << " " << cells.y << " " << cells.z
                                    << " layers " << layers << " open_top " << open_top);
  const Vec3d mn{0.100000013, -0.05, 0.3};
  Shape s = make_box(mn, mn + kH * cells, ShapeType::BoxContainer);
  s.open_top = open_top;
  const std::vector<Vec3d> pts = sample_boundary(s, kH, layers);
  std::array<std::vector<double>, 3> rows;
  for (const Vec3d& p : pts)
    for (int i = 0; i < 3; ++i) rows[static_cast<std::size_t>(i)].push_back(p[i]);
  for (auto& r : rows) {  // the distinct coordinates (each computed once per row: exact)
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  std::set<std::array<double, 3>> distinct;
  for (const Vec3d& p : pts) {
    distinct.insert({p.x, p.y, p.z});
    EXPECT_GT(signed_distance(s, p), 0.0);
    if (open_top) {
      EXPECT_LT(p.y, s.max.y);
    }
  }
  EXPECT_EQ(distinct.size(), pts.size()) << "duplicate particles";
  std::array<std::size_t, 3> inside{};
  for (int a = 0; a < 3; ++a) {
    const std::vector<double>& r = rows[static_cast<std::size_t>(a)];
    std::vector<double> below, above;
    for (double x : r) {
      if (x < s.min[a]) below.push_back(s.min[a] - x);
      if (x > s.max[a]) above.push_back(x - s.max[a]);
      if (x > s.min[a] && x < s.max[a]) ++inside[static_cast<std::size_t>(a)];
    }
    std::sort(below.begin(), below.end());
    ASSERT_EQ(below.size(), static_cast<std::size_t>(layers)) << "axis " << a;
    for (int k = 0; k < layers; ++k) EXPECT_NEAR(below[k], (k + 0.5) * kH, 1e-12) << "axis " << a;
    const std::size_t planes_above = a == 1 && open_top ? 0 : static_cast<std::size_t>(layers);
    ASSERT_EQ(above.size(), planes_above) << "axis " << a;
    for (std::size_t k = 0; k < planes_above; ++k)
      EXPECT_NEAR(above[k], (k + 0.5) * kH, 1e-12) << "axis " << a;
    for (std::size_t k = 1; k < r.size(); ++k) {
      EXPECT_LE(r[k] - r[k - 1], kH * 1.05 * (1 + 1e-6)) << "axis " << a << " row " << k;
      EXPECT_GE(r[k] - r[k - 1], 0.5 * kH - 1e-12) << "axis " << a << " row " << k;
    }
  }
  // The shell: every row triple but the cavity's (and, open, the lid's, which has no rows).
  const std::size_t all = rows[0].size() * rows[1].size() * rows[2].size();
  EXPECT_EQ(pts.size(), all - inside[0] * inside[1] * inside[2]);
  // The fluid box filling the cavity against the planes actually sampled.
  const BoxFill fluid = sample_box_flush(make_box(s.min, s.max), kH);
  double cell = 1;
  for (int a = 0; a < 3; ++a) {
    std::vector<double> own;
    for (const Vec3d& p : fluid.points) own.push_back(p[a]);
    std::sort(own.begin(), own.end());
    own.erase(std::unique(own.begin(), own.end()), own.end());
    ASSERT_GE(own.size(), 2u);
    const double lo = own.front(), hi = own.back(), step = own[1] - own[0];
    const double whole = std::round(cells[a]);
    const bool stretched =
        std::abs(cells[a] - whole) > 1e-9 && std::abs(cells[a] / whole - 1) <= 0.05;
    SCOPED_TRACE(::testing::Message() << "axis " << a << (stretched ? " stretched" : " kept"));
    EXPECT_NEAR(step, stretched ? kH * cells[a] / whole : kH, 1e-12);
    EXPECT_EQ(own.size(), stretched ? static_cast<std::size_t>(whole)
                                    : static_cast<std::size_t>(std::floor(cells[a])));
    cell *= step;
    const std::vector<double>& r = rows[static_cast<std::size_t>(a)];
    const double first_below = *std::prev(std::lower_bound(r.begin(), r.end(), s.min[a]));
    EXPECT_NEAR(lo - first_below, stretched ? 0.5 * (step + kH) : kH, 1e-12);
    if (stretched)
      for (double x : own)
        EXPECT_TRUE(std::binary_search(r.begin(), r.end(), x)) << "fluid row " << x;
    if (a == 1 && open_top) continue;
    const double first_above = *std::upper_bound(r.begin(), r.end(), s.max[a]);
    const double f = cells[a] - std::floor(cells[a]);
    EXPECT_NEAR(first_above - hi, stretched ? 0.5 * (step + kH) : (1 + f) * kH, 1e-9);
  }
  EXPECT_NEAR(fluid.cell, cell, 1e-12 * cell);
}

TEST(ShapesBoundary, BoxContainerKeepsItsLayersWhenTheWidthIsNoWholeNumberOfSpacings) {
  for (const int layers : {1, 2, 8})
    for (const bool open_top : {false, true}) {
      check_box_container_off_lattice({6.4, 4.7, 5.5}, layers, open_top);
      check_box_container_off_lattice({5.1, 3.25, 7.9}, layers, open_top);
      check_box_container_off_lattice({37.5, 12.25, 25.0}, layers, open_top);     // the duck's
      check_box_container_off_lattice({127.875, 10.4, 85.25}, layers, open_top);  // at 3.41
    }
}

TEST(ShapesBoundary, CylinderTank) {
  const int layers = 2;
  const Vec3d bottom{0.05, -0.2, 0.1}, up{0, 1, 0};
  const double r = 8 * kH, height = 12 * kH;
  const Shape s = make_tank(bottom, up, r, height, true);
  const std::vector<Vec3d> pts = sample_boundary(s, kH, layers);
  ASSERT_FALSE(pts.empty());
  int bottom_count = 0, rim_count = 0;
  for (const Vec3d& p : pts) {
    const double d = signed_distance(s, p);
    EXPECT_GT(d, 0.0);
    EXPECT_LT(d, layers * kH);
    const double h = dot(p - bottom, up);
    EXPECT_LE(h, height);
    if (h < 0 && radial(p, bottom, up) < r) ++bottom_count;
    if (h > height - kH && radial(p, bottom, up) > r) ++rim_count;
  }
  // The bottom is `layers` planes at (k + 1/2) h below the cavity, each covering the disc.
  EXPECT_NEAR(bottom_count, layers * kPi * r * r / (kH * kH),
              0.1 * layers * kPi * r * r / (kH * kH));
  EXPECT_GT(rim_count, 0);
  for (const Vec3d& p : pts) {
    const double h = dot(p - bottom, up);
    if (h < 0 && radial(p, bottom, up) < r) {
      const double k = -h / kH - 0.5;
      EXPECT_NEAR(k, std::round(k), 1e-9);
    }
  }
  expect_within_bounds(s, pts, layers);

  // Closed: a lid appears above the top; the side and bottom are unchanged.
  const Shape closed = make_tank(bottom, up, r, height, false);
  const std::vector<Vec3d> all = sample_boundary(closed, kH, layers);
  const auto above = std::count_if(all.begin(), all.end(),
                                   [&](const Vec3d& p) { return dot(p - bottom, up) > height; });
  EXPECT_GT(above, 0);
  EXPECT_EQ(all.size() - static_cast<std::size_t>(above), pts.size());
}

TEST(ShapesBoundary, CylinderTankOnItsSide) {
  const Vec3d bottom{0, 0, 0}, axis{1, 0, 0};
  const double r = 5 * kH, height = 10 * kH;
  const Shape s = make_tank(bottom, axis, r, height, true);
  const std::vector<Vec3d> pts = sample_boundary(s, kH, 3);
  ASSERT_FALSE(pts.empty());
  bool has_bottom = false;
  for (const Vec3d& p : pts) {
    EXPECT_GT(signed_distance(s, p), 0.0);
    EXPECT_LT(signed_distance(s, p), 3 * kH);
    EXPECT_LE(p.x, height);
    has_bottom = has_bottom || (p.x < 0 && radial(p, bottom, axis) < r);
  }
  EXPECT_TRUE(has_bottom);
}

TEST(ShapesBoundary, Funnel) {
  const int layers = 2;
  const Vec3d bottom{0, 0.1, 0}, up{0, 1, 0};
  const double height = 15 * kH;
  for (const auto& radii : {std::array<double, 2>{3 * kH, 10 * kH}, {9 * kH, 4 * kH}}) {
    const Shape s = make_funnel(bottom, radii[0], radii[1], height);
    const std::vector<Vec3d> pts = sample_boundary(s, kH, layers);
    ASSERT_FALSE(pts.empty());
    int low = 0, high = 0;
    for (const Vec3d& p : pts) {
      const double h = dot(p - bottom, up);
      EXPECT_GT(h, 0.0);
      EXPECT_LT(h, height);
      const double d = signed_distance(s, p);
      EXPECT_GT(d, 0.0);
      EXPECT_LT(d, layers * kH);
      // Open ends: nothing in the bottom or top opening.
      const double rho = radial(p, bottom, up);
      EXPECT_GT(rho, std::min(radii[0], radii[1]));
      low += h < kH;
      high += h > height - kH;
    }
    EXPECT_GT(low, 0);
    EXPECT_GT(high, 0);
    expect_within_bounds(s, pts, layers);
  }
}

TEST(ShapesBoundary, Bowl) {
  const int layers = 2;
  const Vec3d c{0.1, 0.5, -0.2};
  const double r = 10 * kH;
  const Shape s = make_bowl(c, r);
  const std::vector<Vec3d> pts = sample_boundary(s, kH, layers);
  ASSERT_FALSE(pts.empty());
  bool has_bottom = false, has_rim = false;
  for (const Vec3d& p : pts) {
    EXPECT_LE(p.y, c.y);
    const double rho = norm(p - c);
    EXPECT_GT(rho, r);
    EXPECT_LT(rho, r + layers * kH);
    has_bottom = has_bottom || p.y < c.y - r;
    has_rim = has_rim || p.y > c.y - kH;
  }
  EXPECT_TRUE(has_bottom);
  EXPECT_TRUE(has_rim);
  // About half a spherical shell of the wall volume.
  const double shell = 2.0 / 3.0 * kPi * (std::pow(r + layers * kH, 3) - std::pow(r, 3));
  const double expected = shell / (kH * kH * kH);
  EXPECT_NEAR(static_cast<double>(pts.size()), expected, 0.1 * expected);
  expect_within_bounds(s, pts, layers);
}

TEST(ShapesBoundary, SolidSphereShell) {
  // 10.25 spacings: no lattice point lies exactly on the surface or `layers` spacings in, so
  // the band's strict bounds decide nothing by round-off.
  const int layers = 3;
  const Vec3d c{0, 0, 0};
  const double r = 10.25 * kH;
  const Shape s = make_sphere(c, r);
  const std::vector<Vec3d> shell = sample_boundary(s, kH, layers);
  const std::vector<Vec3d> volume = sample_volume(s, kH);
  ASSERT_FALSE(shell.empty());
  for (const Vec3d& p : shell) {
    const double d = signed_distance(s, p);
    EXPECT_LT(d, 0.0);
    EXPECT_GT(d, -layers * kH);
  }
  // Exactly the volume points in the band: the deep ones are the only ones left out.
  const auto deep = std::count_if(volume.begin(), volume.end(), [&](const Vec3d& p) {
    return signed_distance(s, p) < -layers * kH;
  });
  EXPECT_EQ(shell.size() + static_cast<std::size_t>(deep), volume.size());
}

TEST(ShapesBoundary, SolidBoxShell) {
  const int n = 8, layers = 2;
  const Shape b = make_box({0, 0, 0}, {n * kH, n * kH, n * kH});
  const std::vector<Vec3d> shell = sample_boundary(b, kH, layers);
  const int inner = n - 2 * layers;
  EXPECT_EQ(shell.size(), static_cast<std::size_t>(n * n * n - inner * inner * inner));
}

// A wall box whose sides are no whole number of spacings meets every face half a row inside,
// so that it seals against the walls it abuts: along each axis n = ceil(W / spacing) rows W /
// n apart (never sparser than the spacing), the `layers` rows nearest each face kept, each
// particle's cell the product of its steps. Checked point by point on the cookie's divider (12
// x 90 x 80 mm at 1.47 mm: 8.16 x 61.2 x 54.4 spacings), on a box with one axis off the
// lattice and a side of 1.3 spacings (2 rows), and turned.
void check_box_wall_off_lattice(const Vec3d& lo, const Vec3d& hi, double dx, int layers) {
  const BoundaryFill fill = sample_boundary_cells(make_box(lo, hi), dx, layers);
  ASSERT_FALSE(fill.points.empty());
  ASSERT_EQ(fill.cells.size(), fill.points.size());
  std::array<double, 3> step{};
  std::array<long long, 3> rows{};
  double cell = 1;
  for (int a = 0; a < 3; ++a) {
    const double w = hi[a] - lo[a];
    rows[a] = static_cast<long long>(std::ceil(w / dx - 1e-9));
    step[a] = w / static_cast<double>(rows[a]);
    EXPECT_LE(step[a], dx * (1 + 1e-12));
    cell *= step[a];
  }
  std::set<std::array<long long, 3>> seen;
  for (std::size_t q = 0; q < fill.points.size(); ++q) {
    std::array<long long, 3> idx{};
    bool near_face = false;
    for (int a = 0; a < 3; ++a) {
      const double r = (fill.points[q][a] - lo[a]) / step[a] - 0.5;
      idx[a] = std::llround(r);
      EXPECT_NEAR(r, static_cast<double>(idx[a]), 1e-6) << "a point off its rows, axis " << a;
      EXPECT_GE(idx[a], 0);
      EXPECT_LT(idx[a], rows[a]);
      near_face = near_face || idx[a] < layers || idx[a] >= rows[a] - layers;
    }
    EXPECT_TRUE(near_face) << "a point deeper than " << layers << " rows";
    EXPECT_TRUE(seen.insert(idx).second) << "a point twice";
    EXPECT_NEAR(fill.cells[q], cell, 1e-12 * cell);
  }
  // All of the shell's points: the lattice less its core.
  long long all = 1, core = 1;
  for (int a = 0; a < 3; ++a) {
    all *= rows[a];
    core *= std::max(0LL, rows[a] - 2LL * layers);
  }
  EXPECT_EQ(static_cast<long long>(fill.points.size()), all - core);
  const std::vector<Vec3d> plain = sample_boundary(make_box(lo, hi), dx, layers);
  ASSERT_EQ(plain.size(), fill.points.size());
  for (std::size_t q = 0; q < plain.size(); ++q) EXPECT_EQ(norm(plain[q] - fill.points[q]), 0.0);
}

TEST(ShapesBoundary, SolidBoxShellMeetsItsFacesOffTheLattice) {
  for (const int layers : {1, 2, 3}) {
    check_box_wall_off_lattice({0.2, 0, 0}, {0.212, 0.09, 0.08}, 0.003 / 2.04, layers);
    check_box_wall_off_lattice({0, 0, 0}, {1.3 * kH, 4 * kH, 5 * kH}, kH, layers);
  }
  // Turned: the unturned box's points, turned about its centre.
  Shape b = make_box({0.1, 0.2, 0.3}, {0.1 + 3.4 * kH, 0.2 + 2 * kH, 0.3 + 4.6 * kH});
  const std::vector<Vec3d> flat = sample_boundary(b, kH, 2);
  b.turn_axis = {0, 0, 1};
  b.angle = 30 * kPi / 180;
  const std::vector<Vec3d> turned = sample_boundary(b, kH, 2);
  ASSERT_EQ(turned.size(), flat.size());
  const Vec3d c = 0.5 * (b.min + b.max);
  for (std::size_t i = 0; i < turned.size(); ++i) {
    const Vec3d expect = c + rotate(flat[i] - c, Vec3d{0, 0, 1}, b.angle);
    EXPECT_NEAR(norm(turned[i] - expect), 0.0, 1e-12);
    EXPECT_LT(signed_distance(b, turned[i]), 0.0);
  }
}

}  // namespace
}  // namespace pec

namespace pec {
namespace {

Shape make_ellipsoid(Vec3d c, Vec3d r) {
  Shape s;
  s.type = ShapeType::Ellipsoid;
  s.center = c;
  s.radii = r;
  return s;
}

TEST(ShapesSdf, EllipsoidIsExactOnItsAxesAndSurface) {
  const Shape e = make_ellipsoid({1, 2, 3}, {0.3, 0.2, 0.1});
  EXPECT_NEAR(signed_distance(e, {1.4, 2, 3}), 0.1, 1e-12);     // along x: exact
  EXPECT_NEAR(signed_distance(e, {1, 2, 2.95}), -0.05, 1e-12);  // along z, inside
  EXPECT_LT(signed_distance(e, {1, 2, 3}), 0.0);                // the centre
  const double c = std::cos(0.7), s = std::sin(0.7);            // a surface point
  EXPECT_NEAR(signed_distance(e, {1 + 0.3 * c, 2 + 0.2 * s, 3}), 0.0, 1e-12);
  EXPECT_GT(signed_distance(e, {1 + 0.31 * c, 2 + 0.21 * s, 3}), 0.0);
}

TEST(ShapesSample, EllipsoidHoldsItsVolumeAndAUnionItsParts) {
  const double h = 0.01;
  const Shape e = make_ellipsoid({0, 0, 0}, {0.2, 0.1, 0.15});
  const double volume = 4.0 / 3.0 * M_PI * 0.2 * 0.1 * 0.15;
  const auto pts = sample_volume(e, h);
  EXPECT_NEAR(pts.size() * h * h * h / volume, 1.0, 0.03);
  for (const Vec3d& p : pts) EXPECT_LT(signed_distance(e, p), 0.0);
  // A union of two overlapping spheres: no point twice, every point inside one of them,
  // fewer points than the two apart.
  Shape u;
  u.type = ShapeType::Union;
  u.parts = {make_sphere({0, 0, 0}, 0.1), make_sphere({0.1, 0, 0}, 0.1)};
  const auto both = sample_volume(u, h);
  const auto one = sample_volume(u.parts[0], h);
  EXPECT_GT(both.size(), one.size());
  EXPECT_LT(both.size(), 2 * one.size());
  std::set<std::array<long long, 3>> seen;
  for (const Vec3d& p : both) {
    EXPECT_LT(std::min(signed_distance(u.parts[0], p), signed_distance(u.parts[1], p)), 0.0);
    EXPECT_TRUE(seen.insert({std::llround(p.x / h * 2), std::llround(p.y / h * 2),
                             std::llround(p.z / h * 2)})
                    .second);
  }
  Vec3d lo, hi;
  shape_bounds(u, h, 0, lo, hi);
  EXPECT_NEAR(lo.x, -0.1, 1e-12);
  EXPECT_NEAR(hi.x, 0.2, 1e-12);
  EXPECT_STREQ(shape_type_name(ShapeType::Union), "union");
  EXPECT_FALSE(is_container(ShapeType::Ellipsoid));
}

}  // namespace
}  // namespace pec
