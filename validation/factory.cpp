// make_backend: the one place that knows every backend.

#include <stdexcept>

#include "backend_cpu/cpu_backend.hpp"
#include "backend_cuda/cuda_backend.hpp"
#include "core/backend.hpp"

namespace pec {

std::unique_ptr<Backend> make_backend(const std::string& name, Precision p) {
  if (name == "cpu") {
    if (p == Precision::Float) return std::make_unique<cpu::CpuBackend<float>>();
    return std::make_unique<cpu::CpuBackend<double>>();
  }
  if (name == "cuda") {
    return cuda::make_cuda_backend(p);
  }
  throw std::invalid_argument("unknown backend '" + name + "' (allowed: cpu, cuda)");
}

}  // namespace pec
