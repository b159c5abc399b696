#pragma once
// Shapes a scene fills with particles. Solid shapes (box, sphere, ellipsoid, cylinder, torus,
// capsule, a triangle mesh from an OBJ file, and a union of solid shapes)
// are filled for fluid bodies, or sampled as a shell `layers` spacings thick for boundary
// bodies. Containers (box_container, cylinder_tank, funnel, bowl) are walls around a cavity:
// their particles sit at (k + 1/2) spacing outside the cavity, k = 0 .. layers-1, so a fluid
// lattice that starts half a spacing in from a face is one spacing from its first wall layer.
// A fluid box and a box container's rows across the cavity stretch to fill a width that is
// not a whole number of spacings (sample_box_flush), so that holds at the max faces too.

#include <memory>
#include <string>
#include <vector>

#include "core/math.hpp"
#include "core/scene/mesh.hpp"

namespace pec {

enum class ShapeType {
  Box,
  Sphere,
  Cylinder,
  Torus,
  Capsule,
  Ellipsoid,
  Mesh,
  Union,
  BoxContainer,
  CylinderTank,
  Funnel,
  Bowl,
};

struct Shape {
  ShapeType type = ShapeType::Box;
  // box, box_container: axis-aligned [min, max] (the cavity for the container)
  Vec3d min, max;
  // box: turned by `angle` [rad] about the unit `turn_axis` through its centre (0: axis aligned)
  Vec3d turn_axis{0, 0, 1};
  double angle = 0;
  // sphere, cylinder, torus, bowl: centre; cylinder_tank, funnel: centre of the bottom
  Vec3d center;
  // cylinder, torus, cylinder_tank, funnel: unit axis (cylinder_tank, funnel: the "up" axis)
  Vec3d axis{0, 1, 0};
  double radius = 0;  // sphere, cylinder, capsule, cylinder_tank, bowl (cavity radius)
  double height = 0;  // cylinder (total length along axis), cylinder_tank, funnel
  double major_radius = 0, minor_radius = 0;  // torus
  Vec3d p0, p1;                               // capsule segment ends
  double radius_bottom = 0, radius_top = 0;   // funnel cavity radii at the bottom and top
  bool open_top = true;                       // box_container, cylinder_tank
  Vec3d radii;                                // ellipsoid semi-axes along x, y, z
  std::vector<Shape> parts;                   // union: solid shapes (no containers)
  std::shared_ptr<const TriangleMesh> mesh;   // mesh: the triangles, scaled and placed
  std::string file;                           // mesh: the OBJ file it came from
};

const char* shape_type_name(ShapeType t);
bool is_container(ShapeType t);

// Signed distance to the surface of a solid shape (negative inside). For containers: the
// signed distance to the cavity (negative inside the cavity).
double signed_distance(const Shape& s, const Vec3d& p);

// Axis-aligned bounds of everything the shape can sample (containers include their walls).
void shape_bounds(const Shape& s, double spacing, int layers, Vec3d& lo, Vec3d& hi);

// Lattice points (spacing apart) strictly inside a solid shape. The lattice is aligned so a
// box [min,max] gets points at min + (i + 1/2) spacing; other shapes centre it on the shape.
std::vector<Vec3d> sample_volume(const Shape& s, double spacing);

// A fluid's box filled flush with its faces: n = round(W / spacing) particles along each
// axis, W / n apart, so that the water fills a container of any width and meets each wall at
// about one spacing (the lattice of sample_volume leaves the last row 1 + f spacings from a
// wall when the width is m + f spacings: at f = 0.875 a missing layer the water slumps into at
// the first step). An axis whose step would differ from the spacing by more than 5 % (a box
// under 10 spacings) keeps the spacing. `cell` is each particle's volume, the product of the
// three steps.
struct BoxFill {
  std::vector<Vec3d> points;
  double cell = 0;
};
BoxFill sample_box_flush(const Shape& box, double spacing);

// Boundary particles: for a container, the wall layers around the cavity (open sides left
// open); for a solid shape, the lattice points inside it within `layers` spacings of its
// surface.
std::vector<Vec3d> sample_boundary(const Shape& s, double spacing, int layers);

// sample_boundary's points with each one's lattice cell: the product of its rows' steps (a
// box container's rows across its cavity stretch, sample_box_flush), spacing^3 elsewhere.
// compute_boundary_volumes caps each wall particle's volume at it.
struct BoundaryFill {
  std::vector<Vec3d> points;
  std::vector<double> cells;
};
BoundaryFill sample_boundary_cells(const Shape& s, double spacing, int layers);

}  // namespace pec
