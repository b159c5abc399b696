#pragma once
// What CUDA devices this machine has. Plain C++: callers need no CUDA headers.

#include <cstddef>
#include <string>
#include <vector>

namespace pec::cuda {

// Whether this build has the CUDA backend compiled in.
bool built_with_cuda();
// Number of usable devices; 0 when there is no driver or no device (any CUDA error).
int device_count();
// "NVIDIA H100 80GB HBM3 (sm_90, 79.1 GiB, driver 13.0)" or "no CUDA device (<reason>)".
std::string device_summary();

// Takes all but `leave` bytes of device 0's free memory until destroyed, so that tests can
// meet the out-of-memory paths on a card of any size. Holds nothing without a device.
class DeviceMemoryHold {
 public:
  explicit DeviceMemoryHold(std::size_t leave);
  ~DeviceMemoryHold();
  DeviceMemoryHold(const DeviceMemoryHold&) = delete;
  DeviceMemoryHold& operator=(const DeviceMemoryHold&) = delete;
  std::size_t held() const { return held_; }

 private:
  std::vector<void*> blocks_;
  std::size_t held_ = 0;
};

}  // namespace pec::cuda
