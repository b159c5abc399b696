// Built when CUDA is off: the same interface, answering "no CUDA".
#include <stdexcept>

#include "backend_cuda/cuda_backend.hpp"
#include "backend_cuda/device_query.hpp"

namespace pec::cuda {

bool built_with_cuda() { return false; }
int device_count() { return 0; }
std::string device_summary() { return "no CUDA device (built without CUDA)"; }

DeviceMemoryHold::DeviceMemoryHold(std::size_t) {}
DeviceMemoryHold::~DeviceMemoryHold() = default;

std::unique_ptr<Backend> make_cuda_backend(Precision) {
  throw std::invalid_argument(
      "--backend cuda: this pec was built without CUDA (configure with PEC_WITH_CUDA=ON)");
}

}  // namespace pec::cuda
