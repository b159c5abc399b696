#pragma once
// DeviceArray<T>: an owning, checked device allocation of n elements (no value semantics
// beyond move and swap; contents are not preserved by resize, they are by grow and append).

#include <cuda_runtime.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "backend_cuda/cuda_check.cuh"

namespace pec::cuda {

// The bytes every DeviceArray of the process holds now, and the most it has held (what a run
// needs of the card: `pec run` writes it to summary.json beside `pec check`'s estimate).
struct DeviceBytes {
  std::atomic<std::size_t> now{0}, peak{0};
  void add(std::size_t b) {
    const std::size_t v = now += b;
    std::size_t p = peak.load();
    while (v > p && !peak.compare_exchange_weak(p, v)) {
    }
  }
  void sub(std::size_t b) { now -= b; }
};
inline DeviceBytes& device_bytes() {
  static DeviceBytes counter;
  return counter;
}

template <typename T>
class DeviceArray {
 public:
  DeviceArray() = default;
  DeviceArray(const DeviceArray&) = delete;
  DeviceArray& operator=(const DeviceArray&) = delete;
  DeviceArray(DeviceArray&& o) noexcept { swap(o); }
  DeviceArray& operator=(DeviceArray&& o) noexcept {
    swap(o);
    return *this;
  }
  ~DeviceArray() {
    if (p_) {
      cudaFree(p_);
      device_bytes().sub(cap_ * sizeof(T));
    }
  }

  // Capacity grows only; `what` names the array in an out-of-memory message. A first
  // allocation is exact; a later growth takes an eighth more, so that an emitter adding a
  // layer of particles each step does not reallocate every array every step.
  void resize(std::size_t n, const char* pass, const char* what) {
    if (n > cap_) reallocate(cap_ ? std::max(n, cap_ + cap_ / 8) : n, false, pass, what);
    n_ = n;
  }
  // Resizes to n keeping the first min(n, size()) elements; new ones are zero.
  void grow(std::size_t n, const char* pass, const char* what) {
    if (n > cap_) reallocate(cap_ ? std::max(n, cap_ + cap_ / 8) : n, true, pass, what);
    if (n > n_) check(cudaMemset(p_ + n_, 0, (n - n_) * sizeof(T)), pass, what);
    n_ = n;
  }
  // Appends the host elements `tail` after the current ones.
  void append(const std::vector<T>& tail, const char* pass, const char* what) {
    const std::size_t n0 = n_;
    grow(n0 + tail.size(), pass, what);
    if (!tail.empty())
      check(cudaMemcpy(p_ + n0, tail.data(), tail.size() * sizeof(T), cudaMemcpyHostToDevice), pass,
            what);
  }
  void upload(const std::vector<T>& h, const char* pass, const char* what) {
    resize(h.size(), pass, what);
    if (n_) check(cudaMemcpy(p_, h.data(), n_ * sizeof(T), cudaMemcpyHostToDevice), pass, what);
  }
  void download(std::vector<T>& h, const char* pass, const char* what) const {
    h.resize(n_);
    if (n_) check(cudaMemcpy(h.data(), p_, n_ * sizeof(T), cudaMemcpyDeviceToHost), pass, what);
  }
  void zero(const char* pass, const char* what) {
    if (n_) check(cudaMemset(p_, 0, n_ * sizeof(T)), pass, what);
  }
  void swap(DeviceArray& o) noexcept {
    std::swap(p_, o.p_);
    std::swap(n_, o.n_);
    std::swap(cap_, o.cap_);
  }

  T* data() { return p_; }
  const T* data() const { return p_; }
  std::size_t size() const { return n_; }

 private:
  // Unless contents are kept, the old block is freed first, so that a regrown array never
  // holds two.
  void reallocate(std::size_t cap, bool keep, const char* pass, const char* what) {
    keep = keep && n_ > 0;
    if (!keep) release(pass, what);
    T* q = nullptr;
    const cudaError_t e = cudaMalloc(&q, cap * sizeof(T));
    if (e != cudaSuccess) {
      cudaGetLastError();
      throw std::runtime_error(std::string("CUDA out of memory in pass '") + pass +
                               "': cannot allocate " + std::to_string((cap * sizeof(T)) >> 20) +
                               " MiB for " + what + " (" + cudaGetErrorString(e) + ")");
    }
    device_bytes().add(cap * sizeof(T));
    if (keep) check(cudaMemcpy(q, p_, n_ * sizeof(T), cudaMemcpyDeviceToDevice), pass, what);
    release(pass, what);
    p_ = q;
    cap_ = cap;
  }
  void release(const char* pass, const char* what) {
    if (p_) check(cudaFree(p_), pass, what);
    device_bytes().sub(cap_ * sizeof(T));
    p_ = nullptr;
    cap_ = 0;
  }

  T* p_ = nullptr;
  std::size_t n_ = 0;
  std::size_t cap_ = 0;
};

}  // namespace pec::cuda
