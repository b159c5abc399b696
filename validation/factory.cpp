// make_backend: the one place that knows every backend.

#include <stdexcept>

#include "backend_cpu/cpu_backend.hpp"
#include "backend_cuda/device_query.hpp"
#include "core/backend.hpp"

namespace pec {

std::unique_ptr<Backend> make_backend(const std::string& name, Precision p) {
  if (name == "cpu") {
    if (p == Precision::Float) return std::make_unique<cpu::CpuBackend<float>>();
    return std::make_unique<cpu::CpuBackend<double>>();
  }
  if (name == "cuda") {
    if (!cuda::built_with_cuda())
      throw std::invalid_argument(
          "this pec was built without CUDA (configure with PEC_WITH_CUDA=ON)");
    if (cuda::device_count() == 0)
      throw std::invalid_argument("--backend cuda: " + cuda::device_summary());
    throw std::invalid_argument(
        "--backend cuda: the CUDA passes are not in this version yet (they come with the CUDA "
        "backend issue); use --backend cpu");
  }
  throw std::invalid_argument("unknown backend '" + name + "' (allowed: cpu, cuda)");
}

}  // namespace pec
