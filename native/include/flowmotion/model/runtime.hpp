// Process-wide run-time facts and settings: which BLAS LibTorch is running on, its threads, and
// whether the CPU computes bfloat16 natively.
#pragma once

#include <string>

namespace flowmotion {

struct BlasInfo {
  std::string library;  // resolved path of the loaded BLAS shared object, "" if none found
  std::string kind;     // "openblas", "reference", "mkl", "blis" or "unknown"
  bool is_reference() const { return kind == "reference"; }
};

// Inspects the shared objects mapped into this process (LibTorch links libblas.so.3 through
// Debian's alternatives: the reference BLAS is about 35x slower than OpenBLAS here).
BlasInfo loaded_blas();

// Sets LibTorch's intra-op thread count; 0 means every core of the machine.
void set_threads(int threads);
int threads();

// True where the CPU has bfloat16 instructions (x86: AVX512-BF16 or AMX-BF16, as the OS enables
// them); elsewhere LibTorch emulates bfloat16 in float32 instructions, which can be far slower than
// float32 itself. False on other architectures, which are not checked.
bool native_bfloat16();

std::string torch_version();

}  // namespace flowmotion
