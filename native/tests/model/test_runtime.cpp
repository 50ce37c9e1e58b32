#include "flowmotion/model/runtime.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

namespace flowmotion {
namespace {

TEST(Runtime, FindsTheBlasLibTorchLinks) {
  BlasInfo blas = loaded_blas();
  ASSERT_FALSE(blas.library.empty()) << "no BLAS mapped into a process that links LibTorch";
  // scripts/setup.sh installs libopenblas0-openmp, which Debian's alternatives then select.
  EXPECT_EQ(blas.kind, "openblas") << blas.library;
  EXPECT_FALSE(blas.is_reference());
}

TEST(Runtime, ZeroThreadsMeansEveryCore) {
  const int before = threads();
  set_threads(0);
  EXPECT_EQ(threads(), static_cast<int>(std::thread::hardware_concurrency()));
  set_threads(1);
  EXPECT_EQ(threads(), 1);
  set_threads(before);
}

TEST(Runtime, NegativeThreadCountIsRejected) { EXPECT_THROW(set_threads(-2), std::invalid_argument); }

#if defined(__x86_64__) || defined(__i386__)
// The kernel's view of the CPU: the first "flags" line of /proc/cpuinfo, each flag between spaces.
std::string cpu_flags() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line))
    if (line.rfind("flags", 0) == 0) return line.substr(line.find(':') + 1) + " ";
  return "";
}

TEST(Runtime, NativeBfloat16AgreesWithTheKernelsCpuFlags) {
  const std::string flags = cpu_flags();
  ASSERT_FALSE(flags.empty()) << "no flags line in /proc/cpuinfo";
  const bool listed = flags.find(" avx512_bf16 ") != std::string::npos || flags.find(" amx_bf16 ") != std::string::npos;
  EXPECT_EQ(native_bfloat16(), listed) << "/proc/cpuinfo flags:" << flags;
}
#else
TEST(Runtime, NativeBfloat16IsOnlyClaimedOnX86) { EXPECT_FALSE(native_bfloat16()); }
#endif

}  // namespace
}  // namespace flowmotion
