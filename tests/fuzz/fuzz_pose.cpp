// libFuzzer target: see fuzz_entry.hpp for the contract (success or idmp::InvalidInput, nothing else).
#include "fuzz_entry.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    idmp_fuzz::pose_entry(data, size);
  } catch (const idmp::InvalidInput&) {
    // The documented way to reject input; anything else propagates and is reported as a crash.
  }
  return 0;
}
