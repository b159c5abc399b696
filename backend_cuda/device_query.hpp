#pragma once
// What CUDA devices this machine has. Plain C++: callers need no CUDA headers.

#include <string>

namespace pec::cuda {

// Whether this build has the CUDA backend compiled in.
bool built_with_cuda();
// Number of usable devices; 0 when there is no driver or no device (any CUDA error).
int device_count();
// "NVIDIA H100 80GB HBM3 (sm_90, 79.1 GiB, driver 13.0)" or "no CUDA device (<reason>)".
std::string device_summary();

}  // namespace pec::cuda
