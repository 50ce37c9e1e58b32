#include "flowmotion/model/runtime.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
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

}  // namespace
}  // namespace flowmotion
