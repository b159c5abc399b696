#pragma once
// Uniform grid of cell size h over the scene's domain, filled by a counting sort of the
// particles by cell. Positions outside the domain are clamped to its border cells: clamping
// never moves two particles within h of each other more than one cell apart, so the 27-cell
// search stays exact (only slower for particles far outside).

#include <cstdint>
#include <vector>

#include "core/math.hpp"

namespace pec::cpu {

template <typename Real>
class UniformGrid {
 public:
  // Throws std::runtime_error if the grid would need more than `max_cells` cells.
  void build(const std::vector<Vec3<Real>>& x, const Vec3d& lo, const Vec3d& hi, double cell,
             std::int64_t max_cells = 400'000'000);

  // Particle indices sorted by (cell, index): a stable counting sort.
  const std::vector<std::uint32_t>& sorted() const { return sorted_; }
  std::int64_t cell_count() const { return static_cast<std::int64_t>(cell_start_.size()) - 1; }

  // Calls f(j) for every particle j in the 27 cells around p (candidates; the caller tests
  // the distance).
  template <typename F>
  void for_each_candidate(const Vec3<Real>& p, F&& f) const {
    int c[3];
    cell_coords(p, c);
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = c[2] + dz;
      if (z < 0 || z >= dims_[2]) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = c[1] + dy;
        if (y < 0 || y >= dims_[1]) continue;
        const std::int64_t row = (static_cast<std::int64_t>(z) * dims_[1] + y) * dims_[0];
        const int x0 = c[0] > 0 ? c[0] - 1 : 0;
        const int x1 = c[0] + 1 < dims_[0] ? c[0] + 1 : dims_[0] - 1;
        // Cells of one row are contiguous in the sorted order: one range for up to 3 cells.
        const std::uint32_t b = cell_start_[row + x0], e = cell_start_[row + x1 + 1];
        for (std::uint32_t k = b; k < e; ++k) f(sorted_[k]);
      }
    }
  }

 private:
  void cell_coords(const Vec3<Real>& p, int c[3]) const;
  double lo_[3] = {0, 0, 0};
  double inv_cell_ = 1;
  int dims_[3] = {1, 1, 1};
  std::vector<std::uint32_t> cell_start_;  // cell_count + 1 offsets into sorted_
  std::vector<std::uint32_t> sorted_;
  std::vector<std::int64_t> cell_of_;
};

}  // namespace pec::cpu
