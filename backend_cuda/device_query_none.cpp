// Built when CUDA is off: the same interface, answering "no CUDA".
#include "backend_cuda/device_query.hpp"

namespace pec::cuda {

bool built_with_cuda() { return false; }
int device_count() { return 0; }
std::string device_summary() { return "no CUDA device (built without CUDA)"; }

}  // namespace pec::cuda
