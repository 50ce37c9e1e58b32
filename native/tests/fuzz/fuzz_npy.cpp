// libFuzzer target for the NPY parser: any input must parse or raise FormatError.
//   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz --target fuzz_npy
//   build-fuzz/native/tests/fuzz/fuzz_npy -max_total_time=60
#include <cstddef>
#include <cstdint>

#include "flowmotion/common/error.hpp"
#include "flowmotion/motion/npy.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    flowmotion::parse_npy(reinterpret_cast<const char*>(data), size, "fuzz input");
  } catch (const flowmotion::FormatError&) {
  }
  return 0;
}
