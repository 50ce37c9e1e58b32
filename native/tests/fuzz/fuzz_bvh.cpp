// libFuzzer target for the BVH parser and its forward kinematics: any input must parse (and pose) or
// raise FormatError.
//   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz --target fuzz_bvh
//   build-fuzz/native/tests/fuzz/fuzz_bvh -max_total_time=60 /usr/share/assimp/models/BVH
#include <cstddef>
#include <cstdint>
#include <string>

#include "flowmotion/common/error.hpp"
#include "flowmotion/motion/bvh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const auto motion = flowmotion::parse_bvh(std::string(reinterpret_cast<const char*>(data), size), "fuzz input");
    flowmotion::bvh_world_positions(motion);
  } catch (const flowmotion::FormatError&) {
  }
  return 0;
}
