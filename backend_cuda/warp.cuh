#pragma once
// A warp per item: the lanes of one warp take consecutive entries of the item's list (bonds,
// neighbours), so that their loads of the list coalesce, and their sums meet in a butterfly.
// The launch has kLanes threads per item and a block size that is a multiple of kLanes, so
// that a test on the item is uniform over the warp (warp_sum needs all 32 lanes).

#include <cstdint>

#include "core/math.hpp"

namespace pec::cuda {

constexpr unsigned kLanes = 32;

// The sum over the warp's lanes, in every lane.
template <typename T>
__device__ T warp_sum(T v) {
  for (unsigned o = kLanes / 2; o > 0; o /= 2) v += __shfl_xor_sync(0xffffffffu, v, o);
  return v;
}

template <typename Real>
__device__ Vec3<Real> warp_sum(Vec3<Real> v) {
  return {warp_sum(v.x), warp_sum(v.y), warp_sum(v.z)};
}

// The item of this thread's warp and its lane.
__device__ inline std::int64_t warp_item(unsigned& lane) {
  lane = threadIdx.x % kLanes;
  return (blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x) / kLanes;
}

// A group of L consecutive lanes per item (L a power of two dividing 32): the lanes of this
// thread's group, for the shuffles of group_sum (groups leave their loops independently).
template <unsigned L>
__device__ inline unsigned group_mask() {
  static_assert(L > 0 && (L & (L - 1)) == 0 && kLanes % L == 0, "L: a power of two <= 32");
  if constexpr (L == kLanes)
    return 0xffffffffu;
  else
    return ((1u << L) - 1u) << ((threadIdx.x % kLanes) & ~(L - 1u));
}

// The sum over the L lanes of this thread's group, in every lane of it.
template <unsigned L, typename T>
__device__ T group_sum(T v) {
  for (unsigned o = L / 2; o > 0; o /= 2) v += __shfl_xor_sync(group_mask<L>(), v, o, L);
  return v;
}

}  // namespace pec::cuda
