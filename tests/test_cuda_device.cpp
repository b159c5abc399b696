// The CUDA part: without a device these tests skip (CI has none); on the device machine they
// check the device query that `pec --version` prints.

#include <gtest/gtest.h>

#include "backend_cuda/device_query.hpp"
#include "core/backend.hpp"

TEST(CudaDevice, QueryNamesTheDeviceOrSkips) {
  if (pec::cuda::device_count() == 0) GTEST_SKIP() << pec::cuda::device_summary();
  const std::string s = pec::cuda::device_summary();
  EXPECT_NE(s.find("sm_"), std::string::npos) << s;
  EXPECT_EQ(s.find("no CUDA device"), std::string::npos) << s;
}

TEST(CudaDevice, SummarySaysNoDeviceWhenThereIsNone) {
  if (pec::cuda::device_count() > 0) GTEST_SKIP() << "a device is present";
  EXPECT_NE(pec::cuda::device_summary().find("no CUDA device"), std::string::npos);
}

TEST(CudaDevice, CudaBackendRequestWithoutADeviceIsAClearError) {
  if (pec::cuda::device_count() > 0) {
    EXPECT_EQ(pec::make_backend("cuda", pec::Precision::Float)->name(), "cuda");
    return;
  }
  try {
    pec::make_backend("cuda", pec::Precision::Float);
    FAIL() << "make_backend(cuda) returned a backend without a device";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cuda"), std::string::npos) << e.what();
  }
}
