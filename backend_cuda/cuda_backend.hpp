#pragma once
// The CUDA backend's factory. Plain C++: callers need no CUDA headers.

#include <memory>

#include "core/backend.hpp"

namespace pec::cuda {

// A CudaBackend in the given precision on device 0. Throws std::invalid_argument when this
// build has no CUDA or the machine has no device (the message says which).
std::unique_ptr<Backend> make_cuda_backend(Precision p);

}  // namespace pec::cuda
