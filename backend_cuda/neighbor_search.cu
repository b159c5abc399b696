// Neighbour search on the device: cell keys (the cell's Z-order code, id) sorted by a radix
// sort, every particle array gathered into that order, cell ranges marked, then CSR neighbour
// lists for fluid and solid particles (count, exclusive scan, fill), as the CPU reference.
// Sorting at every build keeps neighbours close in memory, the Z order closer than rows;
// sorting on (cell, id) makes the order a function of the positions alone. Each list holds
// the same neighbours in the same order as with any other cell order.

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>

#include "backend_cuda/cuda_backend.cuh"

namespace pec::cuda {

namespace {

// Sort keys (curve code of the cell, id): particles stored along the cells' Z-order curve
// (GridIndex::curve_code), by id within a cell.
template <typename Real>
__global__ void cell_key_kernel(GridIndex g, const Vec3<Real>* x, const std::int64_t* id,
                                int id_bits, std::int64_t n, std::uint64_t* key,
                                std::uint32_t* order) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i >= n) return;
  key[i] = (g.curve_code_of(x[i]) << id_bits) | static_cast<std::uint64_t>(id[i]);
  order[i] = static_cast<std::uint32_t>(i);
}

template <typename T>
__global__ void gather_kernel(const T* in, const std::uint32_t* order, std::int64_t n, T* out) {
  const std::int64_t k = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (k < n) out[k] = in[order[k]];
}

// Each cell's range of the sorted particles, in the (linear) cell table.
__global__ void cell_range_kernel(GridIndex g, const std::uint64_t* key, int id_bits,
                                  std::int64_t n, std::uint32_t* start, std::uint32_t* end) {
  const std::int64_t k = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (k >= n) return;
  const std::uint64_t code = key[k] >> id_bits;
  const std::int64_t c = g.cell_of_curve_code(code);
  if (k == 0 || (key[k - 1] >> id_bits) != code) start[c] = static_cast<std::uint32_t>(k);
  if (k == n - 1 || (key[k + 1] >> id_bits) != code) end[c] = static_cast<std::uint32_t>(k + 1);
}

// Who has a list and whom it lists (count and fill alike): keeps_neighbor_list and
// lists_neighbor of core/state.hpp, as the CPU reference; removed fluid is nobody's neighbour.
template <typename Real>
__global__ void neighbor_count_kernel(Particles<Real> p, GridIndex g, const std::uint32_t* start,
                                      const std::uint32_t* end, Real h2, bool walls,
                                      std::uint64_t* count) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i > p.n) return;
  if (i == p.n || !keeps_neighbor_list(p.kind[i], walls)) {
    count[i] = 0;  // count[n] = 0 makes the exclusive scan's last entry the total
    return;
  }
  const Vec3<Real> xi = p.x[i];
  std::uint64_t c = 0;
  for_each_candidate(g, start, end, xi, [&](std::uint32_t j) {
    if (j != i && lists_neighbor(p.kind[i], p.kind[j]) && within_support(xi, p.x[j], h2)) ++c;
  });
  count[i] = c;
}

template <typename Real>
__global__ void neighbor_fill_kernel(Particles<Real> p, GridIndex g, const std::uint32_t* start,
                                     const std::uint32_t* end, Real h2, bool walls,
                                     const std::uint64_t* offset, std::uint32_t* index) {
  const std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (i >= p.n) return;
  if (!keeps_neighbor_list(p.kind[i], walls)) {
    p.neighbor_count[i] = 0;
    return;
  }
  const Vec3<Real> xi = p.x[i];
  std::uint64_t a = offset[i];
  for_each_candidate(g, start, end, xi, [&](std::uint32_t j) {
    if (j != i && lists_neighbor(p.kind[i], p.kind[j]) && within_support(xi, p.x[j], h2))
      index[a++] = j;
  });
  p.neighbor_count[i] = static_cast<std::int32_t>(offset[i + 1] - offset[i]);
}

template <typename T>
void permute(DeviceArray<T>& a, DeviceArray<T>& spare, const DeviceArray<std::uint32_t>& order,
             std::int64_t n, const char* pass) {
  gather_kernel<<<blocks_for(n, 256), 256>>>(a.data(), order.data(), n, spare.data());
  check_launch(pass, "gather_kernel");
  a.swap(spare);
}

template <typename T>
__global__ void gather_blocks_kernel(const T* in, const std::uint32_t* order, std::int64_t n, int k,
                                     T* out) {
  const std::int64_t e = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x;
  if (e < n * k) out[e] = in[std::int64_t(order[e / k]) * k + e % k];
}

// An array of k consecutive elements per particle (the phase and porous per-phase fields;
// empty when the scene has none).
template <typename T>
void permute_blocks(DeviceArray<T>& a, DeviceArray<T>& spare,
                    const DeviceArray<std::uint32_t>& order, std::int64_t n, int k,
                    const char* pass) {
  if (a.size() == 0) return;
  spare.resize(a.size(), pass, "phase field spare");
  gather_blocks_kernel<<<blocks_for(n * k, 256), 256>>>(a.data(), order.data(), n, k, spare.data());
  check_launch(pass, "gather_blocks_kernel");
  a.swap(spare);
}

}  // namespace

template <typename Real>
void CudaBackend<Real>::reorder_by_cell() {
  const std::size_t n = static_cast<std::size_t>(n_);
  keys_.resize(n, pass_, "cell keys");
  keys_sorted_.resize(n, pass_, "sorted cell keys");
  order_in_.resize(n, pass_, "sort order");
  order_.resize(n, pass_, "sort order");
  cell_key_kernel<<<blocks_for(n_, 256), 256>>>(grid_, x_.data(), id_.data(), id_bits_, n_,
                                                keys_.data(), order_in_.data());
  check_launch(pass_, "cell_key_kernel");
  const int end_bit = id_bits_ + grid_.curve_bits();
  std::size_t bytes = 0;
  check(cub::DeviceRadixSort::SortPairs(nullptr, bytes, keys_.data(), keys_sorted_.data(),
                                        order_in_.data(), order_.data(), n_, 0, end_bit),
        pass_, "radix sort (size query)");
  temp_.resize(bytes, pass_, "sort temporary storage");
  check(cub::DeviceRadixSort::SortPairs(temp_.data(), bytes, keys_.data(), keys_sorted_.data(),
                                        order_in_.data(), order_.data(), n_, 0, end_bit),
        pass_, "radix sort");
  permute(x_, spare_v3_, order_, n_, pass_);
  permute(v_, spare_v3_, order_, n_, pass_);
  permute(x_rest_, spare_v3_, order_, n_, pass_);
  permute(u_, spare_v3_, order_, n_, pass_);
  permute(mass_, spare_real_, order_, n_, pass_);
  permute(volume_, spare_real_, order_, n_, pass_);
  permute(gamma_, spare_real_, order_, n_, pass_);
  permute(alpha_, spare_real_, order_, n_, pass_);
  permute(kappa_, spare_real_, order_, n_, pass_);
  permute(kappa_prior_, spare_real_, order_, n_, pass_);
  permute(kappa_v_, spare_real_, order_, n_, pass_);
  permute(pressure_, spare_real_, order_, n_, pass_);
  permute(kind_, spare_u8_, order_, n_, pass_);
  permute(material_, spare_i32_, order_, n_, pass_);
  permute(neighbor_count_, spare_i32_, order_, n_, pass_);
  permute(id_, spare_i64_, order_, n_, pass_);
  permute(rho_, spare_real_, order_, n_, pass_);
  permute(rho_solve_, spare_real_, order_, n_, pass_);
  permute(mu_, spare_real_, order_, n_, pass_);
  permute_blocks(frac_, spare_frac_, order_, n_, phases_, pass_);
  permute_blocks(phase_v_, spare_phase_v_, order_, n_, phases_, pass_);
  permute(dilation_, spare_real_, order_, n_, pass_);
  permute(damage_, spare_real_, order_, n_, pass_);
  permute(handle_, spare_i32_, order_, n_, pass_);
  if (porous_) {
    permute_blocks(sat_, spare_sat_, order_, n_, phases_, pass_);
    permute_blocks(absorption_rate_, spare_sat_, order_, n_, phases_, pass_);
    for (DeviceArray<Real>* a :
         {&porosity_, &pore_p_, &soft_, &swell_, &residual_, &support_count_})
      permute(*a, spare_real_, order_, n_, pass_);
  }
  check(cudaMemset(cell_start_.data(), 0xff, cell_start_.size() * sizeof(std::uint32_t)), pass_,
        "cell start reset");
  cell_range_kernel<<<blocks_for(n_, 256), 256>>>(grid_, keys_sorted_.data(), id_bits_, n_,
                                                  cell_start_.data(), cell_end_.data());
  check_launch(pass_, "cell_range_kernel");
  index_solids();
}

template <typename Real>
void CudaBackend<Real>::build_neighbors() {
  pass_ = "build_neighbors";
  if (n_ == 0) return;
  reorder_by_cell();
  const std::size_t n = static_cast<std::size_t>(n_);
  const Real h2 = h_ * h_;
  nb_count_.resize(n + 1, pass_, "neighbour counts");
  nb_offset_.resize(n + 1, pass_, "neighbour offsets");
  const bool walls = params_.solver.wall_pressure == WallPressure::Extrapolated;
  neighbor_count_kernel<<<blocks_for(n_ + 1, 128), 128>>>(
      particles(), grid_, cell_start_.data(), cell_end_.data(), h2, walls, nb_count_.data());
  check_launch(pass_, "neighbor_count_kernel");
  std::size_t bytes = 0;
  check(cub::DeviceScan::ExclusiveSum(nullptr, bytes, nb_count_.data(), nb_offset_.data(), n_ + 1),
        pass_, "neighbour scan (size query)");
  temp_.resize(bytes, pass_, "scan temporary storage");
  check(cub::DeviceScan::ExclusiveSum(temp_.data(), bytes, nb_count_.data(), nb_offset_.data(),
                                      n_ + 1),
        pass_, "neighbour scan");
  std::uint64_t total = 0;
  check(cudaMemcpy(&total, nb_offset_.data() + n, sizeof total, cudaMemcpyDeviceToHost), pass_,
        "neighbour total");
  // The lists grow with 25 % headroom so a slowly compressing fluid does not reallocate
  // every step; the counts are exact, so the fill can never overflow them.
  if (total > nb_index_.size()) nb_index_.resize(total + total / 4, pass_, "neighbour lists");
  neighbor_fill_kernel<<<blocks_for(n_, 128), 128>>>(particles(), grid_, cell_start_.data(),
                                                     cell_end_.data(), h2, walls, nb_offset_.data(),
                                                     nb_index_.data());
  check_launch(pass_, "neighbor_fill_kernel");
}

template void CudaBackend<float>::build_neighbors();
template void CudaBackend<double>::build_neighbors();
template void CudaBackend<float>::reorder_by_cell();
template void CudaBackend<double>::reorder_by_cell();

}  // namespace pec::cuda
