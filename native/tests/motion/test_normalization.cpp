#include "flowmotion/motion/normalization.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "flowmotion/motion/npy.hpp"
#include "test_support.hpp"

namespace flowmotion {
namespace {

const Skeleton& humanml3d() { return humanml3d_skeleton(); }

// [frames, 263] with entry (f, i) = value(f, i).
template <class Value>
FloatArray clip_of(int64_t frames, Value value) {
  FloatArray out({frames, 263});
  for (int64_t f = 0; f < frames; ++f)
    for (int64_t i = 0; i < 263; ++i) out.data[static_cast<size_t>(f * 263 + i)] = value(f, i);
  return out;
}

TEST(Normalization, NormalizeIsFeaturesMinusMeanOverStd) {
  const FloatArray mean({3}, {1.0f, -2.0f, 0.5f});
  const FloatArray std({3}, {2.0f, 0.5f, 4.0f});
  const FloatArray features({2, 3}, {3.0f, -2.0f, 2.5f, 1.0f, -1.0f, -3.5f});
  const FloatArray expected({2, 3}, {1.0f, 0.0f, 0.5f, 0.0f, 2.0f, -1.0f});
  EXPECT_EQ(normalize(features, mean, std).data, expected.data);
  EXPECT_EQ(denormalize(expected, mean, std).data, features.data);
  // Any leading shape, e.g. a batch [B, T, D].
  FloatArray batch = features;
  batch.shape = {1, 2, 3};
  EXPECT_EQ(normalize(batch, mean, std).shape, batch.shape);
}

TEST(Normalization, ReferenceStatisticsRoundTrip) {
  FLOWMOTION_REQUIRE_REFERENCE_DATA(reference);
  const FloatArray mean = read_npy(reference + "/Mean.npy"), std = read_npy(reference + "/Std.npy");
  const FloatArray features = read_npy(reference + "/new_joint_vecs/012314.npy");
  const FloatArray back = denormalize(normalize(features, mean, std), mean, std);
  for (size_t i = 0; i < back.data.size(); ++i) ASSERT_NEAR(back.data[i], features.data[i], 1e-5) << i;
  // The dataset's Std is grouped: constant within each group of the spec.
  for (const auto& [begin, end] : humanml3d().std_groups)
    for (int i = begin; i < end; ++i) EXPECT_NEAR(std.data[static_cast<size_t>(i)], std.data[static_cast<size_t>(begin)], 1e-6);
}

TEST(Normalization, BadStatisticsAreRejected) {
  const FloatArray features({2, 3});
  const FloatArray mean({3});
  EXPECT_THROW(normalize(features, mean, FloatArray({3}, {1.0f, 0.0f, 1.0f})), std::invalid_argument);
  EXPECT_THROW(normalize(features, mean, FloatArray({3}, {1.0f, NAN, 1.0f})), std::invalid_argument);
  EXPECT_THROW(normalize(features, mean, FloatArray({4}, {1.0f, 1.0f, 1.0f, 1.0f})), std::invalid_argument);
  EXPECT_THROW(normalize(FloatArray({2, 4}), FloatArray({4}), FloatArray({3}, {1.0f, 1.0f, 1.0f})), std::invalid_argument);
  EXPECT_THROW(normalize(FloatArray({2, 4}), mean, FloatArray({3}, {1.0f, 1.0f, 1.0f})), std::invalid_argument);
  EXPECT_THROW(normalize(FloatArray({2, 3}, {0, 0, NAN, 0, 0, 0}), mean, FloatArray({3}, {1.0f, 1.0f, 1.0f})),
               std::invalid_argument);
  EXPECT_THROW(denormalize(features, FloatArray({1, 3}), FloatArray({3}, {1.0f, 1.0f, 1.0f})), std::invalid_argument);
}

TEST(Normalization, StatisticsAreTheMeanAndTheGroupedStd) {
  // Clip A: entry i is i + f (f = 0, 1); clip B: entry i is i + 2 f' (f' = 0, 1, 2) for even i and
  // -i for odd i. Over the 5 frames, even entries take i + {0, 1, 0, 2, 4}: mean i + 1.4, variance
  // (1.96 + 0.16 + 1.96 + 0.36 + 6.76) / 5 = 2.24; odd entries take i + {0, 1} and -i three times.
  const FloatArray a = clip_of(2, [](int64_t f, int64_t i) { return static_cast<float>(i + f); });
  const FloatArray b = clip_of(3, [](int64_t f, int64_t i) { return static_cast<float>(i % 2 ? -i : i + 2 * f); });
  const FloatArray poisoned = clip_of(4, [](int64_t f, int64_t) { return f == 2 ? NAN : 100.0f; });
  const FeatureStatistics stats = compute_statistics({a, poisoned, b}, humanml3d());
  std::vector<double> per_entry_std(263);
  for (int64_t i = 0; i < 263; ++i) {
    const double x = static_cast<double>(i);
    const double expected_mean = i % 2 ? (2 * x + 1 - 3 * x) / 5 : x + 1.4;
    EXPECT_NEAR(stats.mean.data[static_cast<size_t>(i)], expected_mean, 1e-4) << i;
    if (i % 2) {
      const double m = expected_mean;
      per_entry_std[static_cast<size_t>(i)] =
          std::sqrt(((x - m) * (x - m) + (x + 1 - m) * (x + 1 - m) + 3 * (x + m) * (x + m)) / 5);
    } else {
      per_entry_std[static_cast<size_t>(i)] = std::sqrt(2.24);
    }
  }
  for (const auto& [begin, end] : humanml3d().std_groups) {
    double group = 0.0;
    for (int i = begin; i < end; ++i) group += per_entry_std[static_cast<size_t>(i)];
    group /= end - begin;
    for (int i = begin; i < end; ++i) EXPECT_NEAR(stats.std.data[static_cast<size_t>(i)], group, 1e-3 * group) << i;
  }
}

TEST(Normalization, StatisticsNeedUsableClips) {
  EXPECT_THROW(compute_statistics({}, humanml3d()), std::invalid_argument);
  const FloatArray nan_clip = clip_of(2, [](int64_t, int64_t) { return NAN; });
  EXPECT_THROW(compute_statistics({nan_clip}, humanml3d()), std::invalid_argument);
  EXPECT_THROW(compute_statistics({FloatArray({3, 251})}, humanml3d()), std::invalid_argument);
  EXPECT_THROW(compute_statistics({FloatArray({263})}, humanml3d()), std::invalid_argument);
}

}  // namespace
}  // namespace flowmotion
