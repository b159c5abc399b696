#pragma once
// Deterministic reduction on the device in one launch: each block reduces its threads'
// values in a fixed tree and writes a partial; the last block to arrive reduces the partials
// (each thread a fixed stride of them, then the same tree) and hands the result on
// (grid_reduce_then). Which block comes last varies, the order of operations does not: the
// same grid gives the same sum on every run (the arrival counter is the only atomic).
// device_reduce_then and device_reduce run gen(i) for i in [0, n) through it. (A kernel could call
// grid_reduce_then at its end on values it computes; the solver's residual kernel did, and was
// slower for it: dfsph.cu.)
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

// Where the result goes: the host's copy (device_reduce) or a consumer on the device.
template <typename T>
struct StoreAt {
  T* at;
  __device__ void operator()(unsigned, const T& value) const { *at = value; }
};

// A partial written by another block, read past L1 (which is not coherent across
// multiprocessors) in 4-byte words, so that any trivially copyable T loads alike.
template <typename T>
__device__ T load_partial(const T* p) {
  static_assert(sizeof(T) % 4 == 0, "partials are read in 4-byte words");
  T v;
  unsigned* d = reinterpret_cast<unsigned*>(&v);
  const unsigned* s = reinterpret_cast<const unsigned*>(p);
  for (unsigned w = 0; w < sizeof(T) / 4; ++w) d[w] = __ldcg(s + w);
  return v;
}

// A value of another lane, moved in 4-byte words (any trivially copyable T).
template <typename T>
__device__ T shuffle_down(const T& v, unsigned delta) {
  static_assert(sizeof(T) % 4 == 0 && alignof(T) >= 4, "values move in 4-byte words");
  T o;
  const unsigned* s = reinterpret_cast<const unsigned*>(&v);
  unsigned* d = reinterpret_cast<unsigned*>(&o);
  for (unsigned w = 0; w < sizeof(T) / 4; ++w) d[w] = __shfl_down_sync(0xffffffffu, s[w], delta);
  return o;
}

// The block's values, in thread 0: a halving tree in each warp's registers, then the warps'
// results in order. Only Threads / 32 values pass through shared memory: with a tree of all
// Threads values there, the driver gave the residual kernel that reduced at its end a 64 KB
// shared carveout instead of 32 KB, less L1 for its neighbour gathers (ncu, H100).
template <unsigned Threads, typename T, typename Op>
__device__ T block_reduce(T value, Op op) {
  static_assert(Threads % 32 == 0 && Threads <= 1024, "whole warps");
  __shared__ T warp_result[Threads / 32];
  for (unsigned d = 16; d > 0; d /= 2) op(value, shuffle_down(value, d));
  if (threadIdx.x % 32 == 0) warp_result[threadIdx.x / 32] = value;
  __syncthreads();
  if (threadIdx.x == 0)
    for (unsigned w = 1; w < Threads / 32; ++w) op(value, warp_result[w]);
  return value;
}

// Every thread of every block of the launch (blockDim.x == Threads) passes its value; the
// block that arrives last hands the grid's result to finish(0, result) in thread 0, after
// every other block has passed its own test of the launch's skip flag (so a finish may set
// it). `partial` holds gridDim.x values; `arrivals` is 0 before the launch and again after
// it. No thread may leave the kernel before calling it.
template <unsigned Threads, typename T, typename Op, typename Finish>
__device__ void grid_reduce_then(T value, Op op, T identity, T* partial, unsigned* arrivals,
                                 Finish finish) {
  __shared__ bool last;
  const T block = block_reduce<Threads>(value, op);
  if (threadIdx.x == 0) {
    partial[blockIdx.x] = block;
    // The arrival releases the partial (it is in L2 before the count that includes it). Not
    // __threadfence(): a device-scope fence also acquires, which invalidates the
    // multiprocessor's L1 under the other blocks still working there (a residual kernel that
    // reduced at its end: 55 % L1 hits and 268 us with the fence, 64.5 % and 232 us with the
    // release; dam break 1M, H100, docs/performance.md).
    unsigned before;
    asm volatile("atom.release.gpu.global.add.u32 %0, [%1], 1;"
                 : "=r"(before)
                 : "l"(arrivals)
                 : "memory");
    last = before == gridDim.x - 1;
    // The last arrival acquires every released partial (once a launch); the barrier below
    // orders the block's reads after it.
    if (last) asm volatile("fence.acq_rel.gpu;" ::: "memory");
  }
  __syncthreads();
  if (!last) return;
  T acc = identity;
  unsigned b = threadIdx.x;
  // Four loads in flight a thread: the last block's walk over the partials is on the path.
  for (; b + 3 * Threads < gridDim.x; b += 4 * Threads) {
    const T p0 = load_partial(partial + b), p1 = load_partial(partial + b + Threads),
            p2 = load_partial(partial + b + 2 * Threads),
            p3 = load_partial(partial + b + 3 * Threads);
    op(acc, p0);
    op(acc, p1);
    op(acc, p2);
    op(acc, p3);
  }
  for (; b < gridDim.x; b += Threads) op(acc, load_partial(partial + b));
  __syncthreads();  // warp_result is reused
  acc = block_reduce<Threads>(acc, op);
  if (threadIdx.x == 0) {
    *arrivals = 0;
    finish(0, acc);
  }
}

// `skip`, when given and set, makes the launch a no-op (each block reads it before its own
// arrival, so every read comes before the last block's finish: the same for all).
template <typename T, typename Gen, typename Op, typename Finish>
__global__ void reduce_blocks(std::int64_t n, Gen gen, Op op, T identity, T* partial,
                              unsigned* arrivals, Finish finish, const int* skip = nullptr) {
  if (skip && *skip) return;
  T acc = identity;
  for (std::int64_t i = blockIdx.x * std::int64_t(blockDim.x) + threadIdx.x; i < n;
       i += std::int64_t(blockDim.x) * gridDim.x)
    op(acc, gen(i));
  grid_reduce_then<kReduceThreads>(acc, op, identity, partial, arrivals, finish);
}

// The grid for n items (at least one block, so that n = 0 gives the identity).
inline unsigned reduce_grid(std::int64_t n) {
  return std::max(1u, std::min<unsigned>(kReduceMaxBlocks, blocks_for(n, kReduceThreads)));
}

// The arrival counter and room for `partials` values of T (and one more: device_reduce's
// result) in scratch: the counter first, zeroed when the scratch grows and reset by every
// last block, so it is 0 before each launch.
template <typename T>
struct ReduceScratch {
  unsigned* arrivals;
  T* partial;
};
constexpr std::size_t kArrivalBytes = 16;  // keeps the partials 16-byte aligned
template <typename T>
ReduceScratch<T> reduce_scratch(DeviceArray<unsigned char>& scratch, unsigned partials,
                                const char* pass) {
  static_assert(alignof(T) <= kArrivalBytes, "the partials start kArrivalBytes in");
  const std::size_t bytes = kArrivalBytes + (partials + std::size_t(1)) * sizeof(T);
  if (bytes > scratch.size()) {
    scratch.resize(bytes, pass, "reduction partials");
    scratch.zero(pass, "reduction partials");
  }
  return {reinterpret_cast<unsigned*>(scratch.data()),
          reinterpret_cast<T*>(scratch.data() + kArrivalBytes)};
}

// The reduction, without a wait, handed on the device to finish(0, result) by the last
// block (a consumer of the result saves its own launch that way); with `skip` set on the
// device by the time it runs, nothing is written.
template <typename T, typename Gen, typename Op, typename Finish>
void device_reduce_then(std::int64_t n, Gen gen, Op op, T identity, Finish finish,
                        DeviceArray<unsigned char>& scratch, const char* pass,
                        const int* skip = nullptr) {
  const unsigned blocks = reduce_grid(n);
  const ReduceScratch<T> r = reduce_scratch<T>(scratch, blocks, pass);
  reduce_blocks<<<blocks, kReduceThreads>>>(n, gen, op, identity, r.partial, r.arrivals, finish,
                                            skip);
  check_launch(pass, "reduce_blocks");
}

template <typename T, typename Gen, typename Op>
T device_reduce(std::int64_t n, Gen gen, Op op, T identity, DeviceArray<unsigned char>& scratch,
                const char* pass) {
  if (n <= 0) return identity;
  // The result after the partials (reduce_scratch keeps room for it).
  const unsigned blocks = reduce_grid(n);
  T* result = reduce_scratch<T>(scratch, blocks, pass).partial + blocks;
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
