#pragma once
// Triangle meshes as solid shapes (scene shape "mesh", an OBJ file). Inside is decided by
// the winding number along rays parallel to the three axes, the majority of the three
// voting, so that a mesh with a small hole or a stray flipped triangle still samples right;
// overlapping closed parts count as inside (non-zero rule). Distances to the surface, for
// the shells of boundary bodies, come from a uniform grid of triangle bins.

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/math.hpp"

namespace pec {

class TriangleMesh {
 public:
  // Takes vertices and triangles (vertex indices); throws std::invalid_argument when there
  // is no triangle, an index is out of range or a vertex is not finite.
  TriangleMesh(std::vector<Vec3d> vertices, std::vector<std::array<std::uint32_t, 3>> triangles);

  bool inside(const Vec3d& p) const;
  // Distance from p to the nearest triangle.
  double distance(const Vec3d& p) const;
  // Negative inside (-distance), positive outside (a lower bound of the distance outside
  // the bounding box, the distance inside it).
  double signed_distance(const Vec3d& p) const;

  const Vec3d& lo() const { return lo_; }
  const Vec3d& hi() const { return hi_; }
  std::size_t triangle_count() const { return tris_.size(); }
  // The enclosed volume (divergence theorem; positive for outward-facing triangles).
  double volume() const;

 private:
  struct Grid2 {  // triangles binned by their projection on the plane normal to `axis`
    int axis = 0, n = 1;
    double lo_u = 0, lo_v = 0, du = 1, dv = 1;
    std::vector<std::uint32_t> start, items;
  };
  int winding_along(const Grid2& g, const Vec3d& p) const;
  void build_grid2(Grid2& g, int axis);
  void build_grid3();

  std::vector<Vec3d> v_;
  std::vector<std::array<std::uint32_t, 3>> tris_;
  Vec3d lo_, hi_;
  std::array<Grid2, 3> rays_;
  // Distance grid: n3_ cells per axis over the bounding box.
  int n3_ = 1;
  Vec3d cell_;
  std::vector<std::uint32_t> start3_, items3_;
};

// Reads an OBJ file (tinyobjloader; faces are triangulated), scales it about the origin and
// then translates it. Throws std::runtime_error naming the file and what is wrong.
std::shared_ptr<const TriangleMesh> load_obj_mesh(const std::string& path, const Vec3d& scale,
                                                  const Vec3d& translate);

}  // namespace pec
