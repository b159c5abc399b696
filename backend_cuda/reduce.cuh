#pragma once
// Deterministic two-stage reduction on the device: a fixed grid of blocks reduces
// gen(i) for i in [0, n) with op into one partial per block, one block reduces the
// partials, the result comes back to the host (device_reduce) or goes to a consumer on the
// device (device_reduce_then). The same n gives the same order of operations on every run
// (no atomics).
//
// An op combines in place, op(acc, x) with acc <- acc (+) x, rather than returning a new
// value: with `acc = op(acc, x)` and a struct-valued op that aggregate-initialised its
// result, nvcc 13 (sm_90, -O3) lost elements of each thread's loop (a stand-alone repro on an
// H100 summed 600,000 elements to 1,048,574 instead of 2,399,995; docs/validation.md, "Long
// run"). Writing into acc leaves no temporary to alias.

#include <cuda_runtime.h>

#include <algorithm>
#include <cstdint>

#include "backend_cuda/cuda_check.cuh"
#include "backend_cuda/device_array.cuh"

namespace pec::cuda {

constexpr unsigned kReduceThreads = 256;
constexpr unsigned kReduceMaxBlocks = 1024;

// Where a block's result goes: partial[b] of the first stage, or the final result.
template <typename T>
struct StoreAt {
  T* at;
  __device__ void operator()(unsigned b, const T& value) const { at[b] = value; }
};

// `skip`, when given and set, makes the launch a no-op (the same for every thread of a block,
// so none waits at a barrier the others left). Thread 0 hands the block's result to finish
// after the last barrier, so a finish of the one-block final stage may set *skip itself.
template <typename T, typename Gen, typename Op, typename Finish>
__global__ void reduce_blocks(std::int64_t n, Gen gen, Op op, T identity, Finish finish,
                              const int* skip = nullptr) {
  if (skip && *skip) return;
  __shared__ T s[kReduceThreads];
  T acc = identity;
  for (std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x; i < n;
       i += std::int64_t(blockDim.x) * gridDim.x)
    op(acc, gen(i));
  s[threadIdx.x] = acc;
  __syncthreads();
  for (unsigned w = blockDim.x / 2; w > 0; w /= 2) {
    if (threadIdx.x < w) op(s[threadIdx.x], s[threadIdx.x + w]);
    __syncthreads();
  }
  if (threadIdx.x == 0) finish(blockIdx.x, s[0]);
}

template <typename T>
struct PartialsGen {
  const T* p;
  __device__ T operator()(std::int64_t i) const { return p[i]; }
};

// The first stage's grid for n items (at least one block, so that n = 0 gives the identity).
inline unsigned reduce_grid(std::int64_t n) {
  return std::max(1u, std::min<unsigned>(kReduceMaxBlocks, blocks_for(n, kReduceThreads)));
}

// The reduction, without a wait, handed on the device to finish(0, result) by the final
// block (a consumer of the result saves its own launch that way); with `skip` set on the
// device by the time it runs, nothing is written. `scratch` is resized to hold the partials.
template <typename T, typename Gen, typename Op, typename Finish>
void device_reduce_then(std::int64_t n, Gen gen, Op op, T identity, Finish finish,
                        DeviceArray<unsigned char>& scratch, const char* pass,
                        const int* skip = nullptr) {
  const unsigned blocks = reduce_grid(n);
  scratch.resize((blocks + 1) * sizeof(T), pass, "reduction partials");
  T* partial = reinterpret_cast<T*>(scratch.data());
  reduce_blocks<<<blocks, kReduceThreads>>>(n, gen, op, identity, StoreAt<T>{partial}, skip);
  check_launch(pass, "reduce_blocks");
  reduce_blocks<<<1, kReduceThreads>>>(std::int64_t(blocks), PartialsGen<T>{partial}, op, identity,
                                       finish, skip);
  check_launch(pass, "reduce_blocks (final)");
}

template <typename T, typename Gen, typename Op>
T device_reduce(std::int64_t n, Gen gen, Op op, T identity, DeviceArray<unsigned char>& scratch,
                const char* pass) {
  if (n <= 0) return identity;
  // The result after the partials: device_reduce_then resizes scratch to this size again.
  const unsigned blocks = reduce_grid(n);
  scratch.resize((blocks + 1) * sizeof(T), pass, "reduction partials");
  T* result = reinterpret_cast<T*>(scratch.data()) + blocks;
  device_reduce_then(n, gen, op, identity, StoreAt<T>{result}, scratch, pass);
  T out;
  check(cudaMemcpy(&out, result, sizeof(T), cudaMemcpyDeviceToHost), pass, "reduction result");
  return out;
}

struct SumOp {
  template <typename T>
  __device__ void operator()(T& acc, const T& x) const {
    acc += x;
  }
};
struct MinOp {
  template <typename T>
  __device__ void operator()(T& acc, const T& x) const {
    if (x < acc) acc = x;
  }
};

}  // namespace pec::cuda
