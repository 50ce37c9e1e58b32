// libFuzzer target for the checkpoint readers (the generator's and the evaluator's): any file must load
// or raise FormatError. The readers take a path, so each input is written to a file in /dev/shm first.
//   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz --target fuzz_checkpoint fuzz_seeds
//   build-fuzz/native/tests/fuzz/fuzz_seeds seeds && build-fuzz/native/tests/fuzz/fuzz_checkpoint -max_total_time=60
//   seeds/checkpoint
#include <cstddef>
#include <cstdint>

#include "flowmotion/common/error.hpp"
#include "flowmotion/evaluation/evaluator.hpp"
#include "flowmotion/model/flow_model.hpp"
#include "fuzz_input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = flowmotion::fuzz::input_file(data, size, "pt");
  try {
    flowmotion::load_checkpoint(path);
  } catch (const flowmotion::FormatError&) {
  }
  try {
    flowmotion::Evaluator::load(path);
  } catch (const flowmotion::FormatError&) {
  }
  return 0;
}
