#pragma once
// Every CUDA call and kernel launch goes through check(): an error becomes a
// std::runtime_error that names the pass it happened in.

#include <cuda_runtime.h>

#include <stdexcept>
#include <string>

namespace pec::cuda {

inline void check(cudaError_t e, const char* pass, const char* what) {
  if (e == cudaSuccess) return;
  cudaGetLastError();  // clear a non-sticky error so the next call can report its own
  throw std::runtime_error(std::string("CUDA error in pass '") + pass + "' (" + what +
                           "): " + cudaGetErrorName(e) + ": " + cudaGetErrorString(e));
}

// After a kernel launch: launch-configuration errors now, execution errors at the next sync.
inline void check_launch(const char* pass, const char* kernel) {
  check(cudaGetLastError(), pass, kernel);
}

inline unsigned blocks_for(std::int64_t n, unsigned threads) {
  return static_cast<unsigned>((n + threads - 1) / threads);
}

}  // namespace pec::cuda
