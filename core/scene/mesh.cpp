#include "core/scene/mesh.hpp"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

namespace pec {

namespace {

double cross2(double au, double av, double bu, double bv) { return au * bv - av * bu; }

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3d closest_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3d bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3d cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1 / (va + vb + vc);
  return a + (vb * denom) * ab + (vc * denom) * ac;
}

// Counting sort of (cell, item) pairs into CSR arrays.
void to_csr(std::size_t cells, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs,
            std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& items) {
  start.assign(cells + 1, 0);
  for (const auto& [c, t] : pairs) ++start[c + 1];
  for (std::size_t c = 0; c < cells; ++c) start[c + 1] += start[c];
  items.assign(pairs.size(), 0);
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (const auto& [c, t] : pairs) items[fill[c]++] = t;
}

int cell_of(double x, double lo, double d, int n) {
  return std::clamp(static_cast<int>(std::floor((x - lo) / d)), 0, n - 1);
}

}  // namespace

TriangleMesh::TriangleMesh(std::vector<Vec3d> vertices,
                           std::vector<std::array<std::uint32_t, 3>> triangles)
    : v_(std::move(vertices)), tris_(std::move(triangles)) {
  if (tris_.empty()) throw std::invalid_argument("the mesh has no triangle");
  lo_ = Vec3d(1e300, 1e300, 1e300);
  hi_ = Vec3d(-1e300, -1e300, -1e300);
  for (const auto& t : tris_)
    for (const std::uint32_t k : t) {
      if (k >= v_.size())
        throw std::invalid_argument("a triangle names vertex " + std::to_string(k + 1) + " of " +
                                    std::to_string(v_.size()));
      const Vec3d& x = v_[k];
      if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z))
        throw std::invalid_argument("vertex " + std::to_string(k + 1) + " is not finite");
      for (int a = 0; a < 3; ++a) {
        lo_[a] = std::min(lo_[a], x[a]);
        hi_[a] = std::max(hi_[a], x[a]);
      }
    }
  for (int a = 0; a < 3; ++a) build_grid2(rays_[a], a);
  build_grid3();
}

void TriangleMesh::build_grid2(Grid2& g, int axis) {
  const int u = (axis + 1) % 3, w = (axis + 2) % 3;
  g.axis = axis;
  g.n = std::clamp(static_cast<int>(std::sqrt(static_cast<double>(tris_.size()) / 2)), 1, 256);
  g.lo_u = lo_[u];
  g.lo_v = lo_[w];
  g.du = std::max(hi_[u] - lo_[u], 1e-300) / g.n;
  g.dv = std::max(hi_[w] - lo_[w], 1e-300) / g.n;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  for (std::uint32_t t = 0; t < tris_.size(); ++t) {
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (const std::uint32_t k : tris_[t]) {
      umin = std::min(umin, v_[k][u]);
      umax = std::max(umax, v_[k][u]);
      vmin = std::min(vmin, v_[k][w]);
      vmax = std::max(vmax, v_[k][w]);
    }
    const int i0 = cell_of(umin, g.lo_u, g.du, g.n), i1 = cell_of(umax, g.lo_u, g.du, g.n);
    const int j0 = cell_of(vmin, g.lo_v, g.dv, g.n), j1 = cell_of(vmax, g.lo_v, g.dv, g.n);
    for (int i = i0; i <= i1; ++i)
      for (int j = j0; j <= j1; ++j) pairs.push_back({static_cast<std::uint32_t>(i * g.n + j), t});
  }
  to_csr(static_cast<std::size_t>(g.n) * g.n, pairs, g.start, g.items);
}

void TriangleMesh::build_grid3() {
  n3_ = std::clamp(static_cast<int>(std::cbrt(static_cast<double>(tris_.size()))), 1, 64);
  for (int a = 0; a < 3; ++a) cell_[a] = std::max(hi_[a] - lo_[a], 1e-300) / n3_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  for (std::uint32_t t = 0; t < tris_.size(); ++t) {
    int c0[3], c1[3];
    for (int a = 0; a < 3; ++a) {
      double mn = 1e300, mx = -1e300;
      for (const std::uint32_t k : tris_[t]) {
        mn = std::min(mn, v_[k][a]);
        mx = std::max(mx, v_[k][a]);
      }
      c0[a] = cell_of(mn, lo_[a], cell_[a], n3_);
      c1[a] = cell_of(mx, lo_[a], cell_[a], n3_);
    }
    for (int i = c0[0]; i <= c1[0]; ++i)
      for (int j = c0[1]; j <= c1[1]; ++j)
        for (int k = c0[2]; k <= c1[2]; ++k)
          pairs.push_back({static_cast<std::uint32_t>((i * n3_ + j) * n3_ + k), t});
  }
  to_csr(static_cast<std::size_t>(n3_) * n3_ * n3_, pairs, start3_, items3_);
}

// The winding number of the mesh about p counted along the ray p + s e_axis, s > 0: each
// triangle the ray crosses adds the sign of its normal's axis component. The ray is nudged
// off p by an irrational fraction of the mesh size, so it never grazes an edge or a vertex.
int TriangleMesh::winding_along(const Grid2& g, const Vec3d& p) const {
  const int a = g.axis, u = (a + 1) % 3, w = (a + 2) % 3;
  const double size = norm(hi_ - lo_);
  const double qu = p[u] + 3.1830988618e-9 * size, qv = p[w] + 5.7721566490e-9 * size;
  if (qu < lo_[u] || qu > hi_[u] || qv < lo_[w] || qv > hi_[w]) return 0;
  const int cell = cell_of(qu, g.lo_u, g.du, g.n) * g.n + cell_of(qv, g.lo_v, g.dv, g.n);
  int winding = 0;
  for (std::uint32_t k = g.start[cell]; k < g.start[cell + 1]; ++k) {
    const auto& t = tris_[g.items[k]];
    const Vec3d &A = v_[t[0]], &B = v_[t[1]], &C = v_[t[2]];
    const double d = cross2(B[u] - A[u], B[w] - A[w], C[u] - A[u], C[w] - A[w]);
    if (d == 0) continue;  // parallel to the ray
    const double l0 = cross2(B[u] - qu, B[w] - qv, C[u] - qu, C[w] - qv) / d;
    const double l1 = cross2(C[u] - qu, C[w] - qv, A[u] - qu, A[w] - qv) / d;
    const double l2 = 1 - l0 - l1;
    if (l0 < 0 || l1 < 0 || l2 < 0) continue;
    if (l0 * A[a] + l1 * B[a] + l2 * C[a] > p[a]) winding += d > 0 ? 1 : -1;
  }
  return winding;
}

bool TriangleMesh::inside(const Vec3d& p) const {
  for (int a = 0; a < 3; ++a)
    if (p[a] < lo_[a] || p[a] > hi_[a]) return false;
  int votes = 0;
  for (int a = 0; a < 3; ++a) votes += winding_along(rays_[a], p) != 0 ? 1 : 0;
  return votes >= 2;
}

double TriangleMesh::distance(const Vec3d& p) const {
  int c[3];
  for (int a = 0; a < 3; ++a) c[a] = cell_of(p[a], lo_[a], cell_[a], n3_);
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < n3_; ++r) {
    for (int i = std::max(0, c[0] - r); i <= std::min(n3_ - 1, c[0] + r); ++i)
      for (int j = std::max(0, c[1] - r); j <= std::min(n3_ - 1, c[1] + r); ++j)
        for (int k = std::max(0, c[2] - r); k <= std::min(n3_ - 1, c[2] + r); ++k) {
          if (std::max({std::abs(i - c[0]), std::abs(j - c[1]), std::abs(k - c[2])}) != r)
            continue;  // an inner ring, already searched
          const std::size_t cell = (static_cast<std::size_t>(i) * n3_ + j) * n3_ + k;
          for (std::uint32_t e = start3_[cell]; e < start3_[cell + 1]; ++e) {
            const auto& t = tris_[items3_[e]];
            best = std::min(best, norm(p - closest_on_triangle(p, v_[t[0]], v_[t[1]], v_[t[2]])));
          }
        }
    // Every cell not searched yet lies beyond a face of the block of rings 0..r that does not
    // reach the grid's edge: at least that far from p.
    double bound = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      if (c[a] - r > 0) bound = std::min(bound, std::abs(p[a] - (lo_[a] + (c[a] - r) * cell_[a])));
      if (c[a] + r < n3_ - 1)
        bound = std::min(bound, std::abs(lo_[a] + (c[a] + r + 1) * cell_[a] - p[a]));
    }
    if (best <= bound) break;
  }
  return best;
}

double TriangleMesh::signed_distance(const Vec3d& p) const {
  double outside_box = 0;
  for (int a = 0; a < 3; ++a) outside_box = std::max({outside_box, lo_[a] - p[a], p[a] - hi_[a]});
  if (outside_box > 0) return outside_box;
  const double d = distance(p);
  return inside(p) ? -d : d;
}

double TriangleMesh::volume() const {
  double v = 0;
  for (const auto& t : tris_) v += dot(v_[t[0]], cross(v_[t[1]], v_[t[2]]));
  return v / 6;
}

std::shared_ptr<const TriangleMesh> load_obj_mesh(const std::string& path, const Vec3d& scale,
                                                  const Vec3d& translate) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw std::runtime_error(path + ": no such file");
  if (fs::file_size(path, ec) > (std::uintmax_t(1) << 30))
    throw std::runtime_error(path + ": larger than 1 GiB");
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, config))
    throw std::runtime_error(
        path + ": " + (reader.Error().empty() ? "cannot read the OBJ file" : reader.Error()));
  const auto& att = reader.GetAttrib();
  std::vector<Vec3d> v(att.vertices.size() / 3);
  for (std::size_t k = 0; k < v.size(); ++k)
    for (int a = 0; a < 3; ++a)
      v[k][a] = scale[a] * static_cast<double>(att.vertices[3 * k + a]) + translate[a];
  std::vector<std::array<std::uint32_t, 3>> tris;
  for (const auto& shape : reader.GetShapes()) {
    const auto& m = shape.mesh;
    std::size_t at = 0;
    for (const unsigned char fv : m.num_face_vertices) {
      if (fv == 3) {
        std::array<std::uint32_t, 3> t{};
        for (int c = 0; c < 3; ++c) {
          const int idx = m.indices[at + c].vertex_index;
          if (idx < 0) throw std::runtime_error(path + ": a face names a missing vertex");
          t[c] = static_cast<std::uint32_t>(idx);
        }
        tris.push_back(t);
      }
      at += fv;
    }
  }
  // A mirroring scale turns the triangles inside out; flip them back so outward stays out.
  if (scale.x * scale.y * scale.z < 0)
    for (auto& t : tris) std::swap(t[1], t[2]);
  try {
    return std::make_shared<const TriangleMesh>(std::move(v), std::move(tris));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

}  // namespace pec
