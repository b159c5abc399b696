// libFuzzer target: any bytes as a checkpoint file. They parse or are refused with a
// CheckpointError; anything else is a bug. The checksum is recomputed over the payload first
// half the time, so the fuzzer also reaches the field and consistency checks behind it.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "core/io/checkpoint.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  constexpr std::size_t head = 8 + 4 + 8 + 8;
  if (size > head && (data[0] & 1)) {
    // Forge a valid header over whatever payload follows: magic, version, size, checksum.
    std::memcpy(bytes.data(), "PECCKPT", 8);
    const std::uint32_t v = pec::Checkpoint::kVersion;
    const std::uint64_t n = size - head, sum = pec::checkpoint_checksum(bytes.data() + head, n);
    std::memcpy(bytes.data() + 8, &v, 4);
    std::memcpy(bytes.data() + 12, &n, 8);
    std::memcpy(bytes.data() + 20, &sum, 8);
  }
  try {
    pec::parse_checkpoint(bytes, "fuzz");
  } catch (const pec::CheckpointError&) {
  }
  return 0;
}
