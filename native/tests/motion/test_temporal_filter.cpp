// The Gaussian filter over time (the generator's output smoothing).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "flowmotion/common/numbers.hpp"
#include "flowmotion/motion/temporal_filter.hpp"

using flowmotion::FloatArray;
using flowmotion::gaussian_over_time;
using flowmotion::kPi;

namespace {

// [F, D] with channel d's value at frame f given by `value`.
template <typename Value>
FloatArray motion_of(int64_t frames, int64_t channels, Value value) {
  FloatArray m({frames, channels});
  for (int64_t f = 0; f < frames; ++f)
    for (int64_t d = 0; d < channels; ++d) m.data[size_t(f * channels + d)] = static_cast<float>(value(f, d));
  return m;
}

}  // namespace

TEST(TemporalFilter, ConstantAndLinearChannelsPassUnchangedToTheEnds) {
  for (int64_t frames : {3, 30})
    for (double sigma : {0.6, 2.0}) {
      const auto line = [](int64_t f, int64_t d) { return d == 0 ? 1.5 : d == 1 ? 0.25 * double(f) - 2 : -0.1 * double(f); };
      const FloatArray m = motion_of(frames, 3, line);
      const FloatArray y = gaussian_over_time(m, sigma, 3);
      ASSERT_EQ(y.shape, m.shape);
      for (size_t i = 0; i < m.data.size(); ++i)
        EXPECT_NEAR(y.data[i], m.data[i], 1e-5) << frames << " frames, sigma " << sigma << ", entry " << i;
    }
}

TEST(TemporalFilter, ASinusoidKeepsTheGaussiansGain) {
  // The gain of the header's kernel at f cycles a frame: sum_k g[k] cos(2 pi f k), close to the
  // continuous Gaussian's exp(-2 pi² sigma² f²).
  const double sigma = 0.6, period = 5.0;
  const FloatArray m = motion_of(200, 1, [&](int64_t f, int64_t) { return std::sin(2 * kPi * double(f) / period); });
  const FloatArray y = gaussian_over_time(m, sigma, 1);
  double weight = 0, gain = 0;
  for (int k = -2; k <= 2; ++k) {  // radius ceil(3 sigma) = 2
    const double g = std::exp(-0.5 * k * k / (sigma * sigma));
    weight += g, gain += g * std::cos(2 * kPi * k / period);
  }
  gain /= weight;
  EXPECT_NEAR(gain, std::exp(-2 * kPi * kPi * sigma * sigma / (period * period)), 0.03);
  for (int64_t f = 20; f < 180; ++f) EXPECT_NEAR(y.data[size_t(f)], gain * m.data[size_t(f)], 1e-4) << "frame " << f;
}

TEST(TemporalFilter, WhiteNoiseLosesTheExpectedPower) {
  // Independent noise of variance 1 leaves variance sum_k g[k]², about 1 / (2 sigma sqrt(pi)).
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  const double sigma = 1.0;
  const FloatArray m = motion_of(20000, 1, [&](int64_t, int64_t) { return normal(rng); });
  const FloatArray y = gaussian_over_time(m, sigma, 1);
  double power = 0;
  for (float v : y.data) power += double(v) * double(v);
  EXPECT_NEAR(power / double(y.data.size()), 1.0 / (2 * sigma * std::sqrt(kPi)), 0.02);
}

TEST(TemporalFilter, UnfilteredChannelsEndsAndSigmaZeroCopyTheMotion) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> uniform;
  FloatArray m = motion_of(12, 5, [&](int64_t, int64_t) { return uniform(rng); });
  m.shape = {2, 6, 5};  // two samples of 6 frames
  const FloatArray y = gaussian_over_time(m, 1.0, 3);
  for (int64_t i = 0; i < 12; ++i)
    for (int64_t d = 0; d < 5; ++d) {
      const size_t at = size_t(i * 5 + d);
      // The odd reflection pins each sample's first and last frame: y[0] = x[0] (g0 + 2 sum g[k>0]).
      const bool end = i % 6 == 0 || i % 6 == 5;
      if (d >= 3) EXPECT_EQ(y.data[at], m.data[at]);
      else if (end) EXPECT_NEAR(y.data[at], m.data[at], 1e-6);
      else EXPECT_NE(y.data[at], m.data[at]);
    }
  EXPECT_EQ(gaussian_over_time(m, 0.0, 5).data, m.data);
}

TEST(TemporalFilter, BadArgumentsAreRejected) {
  const FloatArray m({4, 2});
  EXPECT_THROW(gaussian_over_time(m, -1.0, 2), std::invalid_argument);
  EXPECT_THROW(gaussian_over_time(m, std::nan(""), 2), std::invalid_argument);
  EXPECT_THROW(gaussian_over_time(m, 1.0, 3), std::invalid_argument);
  EXPECT_THROW(gaussian_over_time(FloatArray({4}), 1.0, 0), std::invalid_argument);
}

TEST(TemporalFilter, SamplesAreFilteredApart) {
  FloatArray m({2, 8, 1});
  for (int64_t f = 0; f < 8; ++f) m.data[size_t(8 + f)] = 5.0f;  // sample 0 holds 0, sample 1 holds 5
  EXPECT_EQ(gaussian_over_time(m, 2.0, 1).data, m.data);
}
