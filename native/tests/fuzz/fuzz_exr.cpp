// libFuzzer target for the motion EXR reader: any file must read or raise FormatError. OpenEXR reads
// from a path, so each input is written to a file in /dev/shm (memory) first.
//   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz --target fuzz_exr fuzz_seeds
//   build-fuzz/native/tests/fuzz/fuzz_seeds seeds && build-fuzz/native/tests/fuzz/fuzz_exr -max_total_time=60 seeds/exr
#include <cstddef>
#include <cstdint>

#include "flowmotion/common/error.hpp"
#include "flowmotion/motion/exr.hpp"
#include "fuzz_input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = flowmotion::fuzz::input_file(data, size, "exr");
  try {
    flowmotion::read_exr(path);
  } catch (const flowmotion::FormatError&) {
  }
  return 0;
}
