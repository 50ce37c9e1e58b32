// Shared helpers for the GoogleTest suites.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace flowmotion::testing {

// The HumanML3D reference folder, or "" when it is absent.
inline std::string reference_data_dir() {
  if (const char* env = std::getenv("FLOWMOTION_REFERENCE_DATA"); env && *env) return env;
  std::filesystem::path fallback(FLOWMOTION_DEFAULT_REFERENCE_DATA);
  return std::filesystem::is_directory(fallback) ? fallback.string() : std::string();
}

// A fresh empty directory under the system temp dir, unique per test.
inline std::filesystem::path scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto dir =
      std::filesystem::temp_directory_path() / "flowmotion_tests" / (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace flowmotion::testing

// Skips the current test, saying what is missing, when the reference data is absent.
#define FLOWMOTION_REQUIRE_REFERENCE_DATA(dir_var)                                        \
  const std::string dir_var = ::flowmotion::testing::reference_data_dir();                \
  if (dir_var.empty())                                                                    \
  GTEST_SKIP() << "HumanML3D reference data not found: set FLOWMOTION_REFERENCE_DATA or " \
                  "place it at " FLOWMOTION_DEFAULT_REFERENCE_DATA
