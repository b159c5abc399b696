#pragma once
// The uniform grid of core/grid_index.hpp, filled by a counting sort of the particles by cell.

#include <cstdint>
#include <vector>

#include "core/grid_index.hpp"

namespace pec::cpu {

template <typename Real>
class UniformGrid {
 public:
  // Throws std::runtime_error if the grid would need more than `max_cells` cells.
  void build(const std::vector<Vec3<Real>>& x, const Vec3d& lo, const Vec3d& hi, double cell,
             std::int64_t max_cells = 400'000'000);

  // Particle indices sorted by (cell, index): a stable counting sort.
  const std::vector<std::uint32_t>& sorted() const { return sorted_; }
  std::int64_t cell_count() const { return index_.cell_count(); }
  const GridIndex& index() const { return index_; }

  // Calls f(j) for every particle j in the 27 cells around p (candidates; the caller tests
  // the distance).
  template <typename F>
  void for_each_candidate(const Vec3<Real>& p, F&& f) const {
    int c[3];
    index_.coords(p, c);
    const int* dims = index_.dims;
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = c[2] + dz;
      if (z < 0 || z >= dims[2]) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = c[1] + dy;
        if (y < 0 || y >= dims[1]) continue;
        const std::int64_t row = index_.linear(0, y, z);
        const int x0 = c[0] > 0 ? c[0] - 1 : 0;
        const int x1 = c[0] + 1 < dims[0] ? c[0] + 1 : dims[0] - 1;
        // Cells of one row are contiguous in the sorted order: one range for up to 3 cells.
        const std::uint32_t b = cell_start_[row + x0], e = cell_start_[row + x1 + 1];
        for (std::uint32_t k = b; k < e; ++k) f(sorted_[k]);
      }
    }
  }

 private:
  GridIndex index_;
  std::vector<std::uint32_t> cell_start_;  // cell_count + 1 offsets into sorted_
  std::vector<std::uint32_t> sorted_;
  std::vector<std::int64_t> cell_of_;
};

}  // namespace pec::cpu
