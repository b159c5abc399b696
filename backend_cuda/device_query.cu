#include <cuda_runtime.h>

#include <cstdio>

#include "backend_cuda/device_query.hpp"

namespace pec::cuda {

bool built_with_cuda() { return true; }

int device_count() {
  int n = 0;
  // Without a driver this is cudaErrorInsufficientDriver (35), not cudaErrorNoDevice: treat
  // every error as "no device".
  if (cudaGetDeviceCount(&n) != cudaSuccess) {
    cudaGetLastError();
    return 0;
  }
  return n;
}

std::string device_summary() {
  int n = 0;
  const cudaError_t e = cudaGetDeviceCount(&n);
  if (e != cudaSuccess || n == 0) {
    cudaGetLastError();
    return std::string("no CUDA device (") +
           (e != cudaSuccess ? cudaGetErrorString(e) : "none found") + ")";
  }
  cudaDeviceProp p{};
  cudaGetDeviceProperties(&p, 0);
  int driver = 0, runtime = 0;
  cudaDriverGetVersion(&driver);
  cudaRuntimeGetVersion(&runtime);
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s (sm_%d%d, %.1f GiB, %d SMs, driver %d.%d, runtime %d.%d)%s",
                p.name, p.major, p.minor, double(p.totalGlobalMem) / (1024.0 * 1024.0 * 1024.0),
                p.multiProcessorCount, driver / 1000, (driver % 1000) / 10, runtime / 1000,
                (runtime % 1000) / 10, n > 1 ? " and more" : "");
  return buf;
}

DeviceMemoryHold::DeviceMemoryHold(std::size_t leave) {
  if (device_count() == 0) return;
  // Blocks of halving size: one allocation of nearly all free memory may fail on
  // fragmentation where several succeed.
  for (std::size_t block = std::size_t(1) << 34; block >= (std::size_t(1) << 20);) {
    std::size_t free = 0, total = 0;
    if (cudaMemGetInfo(&free, &total) != cudaSuccess || free <= leave + block) {
      block /= 2;
      continue;
    }
    void* p = nullptr;
    if (cudaMalloc(&p, block) != cudaSuccess) {
      cudaGetLastError();
      block /= 2;
      continue;
    }
    blocks_.push_back(p);
    held_ += block;
  }
}

DeviceMemoryHold::~DeviceMemoryHold() {
  for (void* p : blocks_) cudaFree(p);
}

}  // namespace pec::cuda
