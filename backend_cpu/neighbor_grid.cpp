#include "backend_cpu/neighbor_grid.hpp"

namespace pec::cpu {

template <typename Real>
void UniformGrid<Real>::build(const std::vector<Vec3<Real>>& x, const Vec3d& lo, const Vec3d& hi,
                              double cell, std::int64_t max_cells) {
  index_ = GridIndex::make(lo, hi, cell, max_cells);
  const std::int64_t total = index_.cell_count();
  const std::int64_t n = static_cast<std::int64_t>(x.size());
  cell_of_.resize(n);
#pragma omp parallel for schedule(runtime)
  for (std::int64_t i = 0; i < n; ++i) cell_of_[i] = index_.cell_of(x[i]);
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
