// libFuzzer entry point; HIPS_FUZZ_FN names the target function (fuzz/CMakeLists.txt).
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  return hips::fuzz::HIPS_FUZZ_FN(data, size);
}
