#include "backend_cpu/neighbor_grid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pec::cpu {

template <typename Real>
void UniformGrid<Real>::cell_coords(const Vec3<Real>& p, int c[3]) const {
  for (int k = 0; k < 3; ++k) {
    const double f = std::floor((static_cast<double>(p[k]) - lo_[k]) * inv_cell_);
    c[k] = static_cast<int>(std::clamp(f, 0.0, static_cast<double>(dims_[k] - 1)));
  }
}

template <typename Real>
void UniformGrid<Real>::build(const std::vector<Vec3<Real>>& x, const Vec3d& lo, const Vec3d& hi,
                              double cell, std::int64_t max_cells) {
  inv_cell_ = 1.0 / cell;
  std::int64_t total = 1;
  for (int k = 0; k < 3; ++k) {
    lo_[k] = lo[k];
    dims_[k] = std::max(1, static_cast<int>(std::ceil((hi[k] - lo[k]) * inv_cell_)));
    total *= dims_[k];
  }
  if (total > max_cells)
    throw std::runtime_error("the domain needs " + std::to_string(total) + " grid cells (limit " +
                             std::to_string(max_cells) +
                             "): shrink the domain or raise the spacing");
  const std::int64_t n = static_cast<std::int64_t>(x.size());
  cell_of_.resize(n);
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    int c[3];
    cell_coords(x[i], c);
    cell_of_[i] = (static_cast<std::int64_t>(c[2]) * dims_[1] + c[1]) * dims_[0] + c[0];
  }
  // Counting sort: histogram, exclusive scan, then a stable placement in index order.
  cell_start_.assign(total + 1, 0);
  for (std::int64_t i = 0; i < n; ++i) ++cell_start_[cell_of_[i] + 1];
  for (std::int64_t c = 0; c < total; ++c) cell_start_[c + 1] += cell_start_[c];
  sorted_.resize(n);
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::int64_t i = 0; i < n; ++i) sorted_[fill[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
}

template class UniformGrid<float>;
template class UniformGrid<double>;

}  // namespace pec::cpu
