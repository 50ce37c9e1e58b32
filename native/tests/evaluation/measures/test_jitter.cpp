#include "flowmotion/evaluation/measures/jitter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "flowmotion/motion/npy.hpp"
#include "test_support.hpp"

namespace flowmotion {
namespace {

// joints[f, j] = a_j * t^3 + b_j * t + c_j with t = f / fps.
FloatArray cubic_motion(int64_t frames, double fps, const std::vector<std::array<double, 3>>& cubic) {
  const int64_t joints = static_cast<int64_t>(cubic.size());
  FloatArray out({frames, joints, 3});
  for (int64_t f = 0; f < frames; ++f)
    for (int64_t j = 0; j < joints; ++j)
      for (int k = 0; k < 3; ++k) {
        const double t = static_cast<double>(f) / fps;
        out.data[static_cast<size_t>((f * joints + j) * 3 + k)] =
            static_cast<float>(cubic[static_cast<size_t>(j)][static_cast<size_t>(k)] * t * t * t + 0.5 * t - 1.0);
      }
  return out;
}

TEST(Jitter, ConstantVelocityHasNone) {
  // Multiples of 0.25 are exact in float32, so the third differences are exactly zero.
  FloatArray joints({12, 2, 3});
  for (int64_t f = 0; f < 12; ++f)
    for (int k = 0; k < 6; ++k) joints.data[static_cast<size_t>(f * 6 + k)] = 0.25f * static_cast<float>(f * (k + 1)) - 3.0f;
  EXPECT_EQ(mean_jitter(joints, 20.0), 0.0);
}

TEST(Jitter, CubicTrajectoryHasTheClosedFormValue) {
  // The third derivative of a t^3 is 6 a, and the third difference of a cubic is exact: the
  // jitter is the mean over joints of 6 |a_j|.
  const std::vector<std::array<double, 3>> cubic = {{1.0, -2.0, 0.5}, {0.0, 3.0, 0.0}, {-1.0, 0.0, 0.0}};
  const double expected = (6.0 * std::sqrt(5.25) + 18.0 + 6.0) / 3.0;
  // At 1 fps every position is a small integer plus 0.5 t - 1: exact in float32.
  EXPECT_DOUBLE_EQ(mean_jitter(cubic_motion(20, 1.0, cubic), 1.0), expected);
  // At 20 fps, float32 rounding of the positions leaves a relative error near 1e-4.
  EXPECT_NEAR(mean_jitter(cubic_motion(40, 20.0, cubic), 20.0), expected, 1e-3 * expected);
}

TEST(Jitter, ReferenceClip) {
  FLOWMOTION_REQUIRE_REFERENCE_DATA(reference);
  // Issue 3: the shared clip measures about 113 m/s^3 (113.214 by an independent numpy computation).
  EXPECT_NEAR(mean_jitter(read_npy(reference + "/new_joints/012314.npy"), 20.0), 113.214, 0.01);
}

TEST(Jitter, BadInputIsRejected) {
  const std::vector<std::array<double, 3>> one_joint = {{1.0, 0.0, 0.0}};
  EXPECT_THROW(mean_jitter(cubic_motion(3, 20.0, one_joint), 20.0), std::invalid_argument);
  EXPECT_THROW(mean_jitter(cubic_motion(8, 20.0, one_joint), 0.0), std::invalid_argument);
  EXPECT_THROW(mean_jitter(cubic_motion(8, 20.0, one_joint), -20.0), std::invalid_argument);
  EXPECT_THROW(mean_jitter(cubic_motion(8, 20.0, one_joint), NAN), std::invalid_argument);
  EXPECT_THROW(mean_jitter(FloatArray({8, 0, 3}), 20.0), std::invalid_argument);
  EXPECT_THROW(mean_jitter(FloatArray({8, 3}), 20.0), std::invalid_argument);
  FloatArray with_nan = cubic_motion(8, 20.0, one_joint);
  with_nan.data[4] = NAN;
  EXPECT_THROW(mean_jitter(with_nan, 20.0), std::invalid_argument);
}

}  // namespace
}  // namespace flowmotion
