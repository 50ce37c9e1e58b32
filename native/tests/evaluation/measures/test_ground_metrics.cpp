#include <gtest/gtest.h>

#include <cmath>

#include "flowmotion/evaluation/measures/ground_metrics.hpp"

namespace mx = flowmotion::metrics;
using flowmotion::FloatArray;

namespace {

const flowmotion::Skeleton& skeleton() { return flowmotion::humanml3d_skeleton(); }

// A body of `frames` frames: every joint 1 m above the floor except the four foot-contact joints
// at `foot_height`; the whole body at x = step * f (step metres per frame).
FloatArray body(int64_t frames, double foot_height, double step) {
  FloatArray joints({frames, skeleton().joint_count(), 3});
  const auto feet = skeleton().contact_joints();
  for (int64_t f = 0; f < frames; ++f)
    for (int j = 0; j < skeleton().joint_count(); ++j) {
      float* p = &joints.data[static_cast<size_t>((f * skeleton().joint_count() + j) * 3)];
      const bool foot = std::find(feet.begin(), feet.end(), j) != feet.end();
      p[0] = static_cast<float>(step * f);
      p[1] = static_cast<float>(foot ? foot_height : 1.0);
      p[2] = 0.1f * static_cast<float>(j);
    }
  return joints;
}

void set_height(FloatArray& joints, int64_t frame, int joint, double y) {
  joints.data[static_cast<size_t>((frame * skeleton().joint_count() + joint) * 3 + 1)] = static_cast<float>(y);
}

}  // namespace

TEST(GroundMetrics, PlantedFeetDoNotSkate) { EXPECT_DOUBLE_EQ(mx::foot_skating_ratio(body(40, 0.02, 0.0), skeleton()), 0.0); }

TEST(GroundMetrics, FeetSlidingOnTheFloorSkateEveryFrame) {
  // 3 cm a frame at 20 fps is 0.6 m/s, above the 0.5 m/s limit.
  EXPECT_DOUBLE_EQ(mx::foot_skating_ratio(body(40, 0.02, 0.03), skeleton()), 1.0);
  // 2 cm a frame (0.4 m/s) is below it; feet sliding 10 cm above the floor are not in contact.
  EXPECT_DOUBLE_EQ(mx::foot_skating_ratio(body(40, 0.02, 0.02), skeleton()), 0.0);
  EXPECT_DOUBLE_EQ(mx::foot_skating_ratio(body(40, 0.10, 0.03), skeleton()), 0.0);
}

TEST(GroundMetrics, OneFootJointInContactForHalfTheStepsGivesHalf) {
  // Feet lifted to 10 cm, except the left toe, down for frames 0..10: steps 0..9 of 20 skate.
  FloatArray joints = body(21, 0.10, 0.03);
  const int left_toe = skeleton().left_foot[1];
  for (int64_t f = 0; f <= 10; ++f) set_height(joints, f, left_toe, 0.01);
  EXPECT_DOUBLE_EQ(mx::foot_skating_ratio(joints, skeleton()), 0.5);
}

TEST(GroundMetrics, FloorPenetrationIsTheDepthOfTheLowestJoint) {
  FloatArray joints = body(4, 0.02, 0.0);
  set_height(joints, 1, 0, -0.03);  // pelvis 3 cm below the floor in frame 1
  set_height(joints, 2, 5, -0.01);
  set_height(joints, 2, 7, -0.02);  // frame 2: the lowest of its two is 2 cm down
  const auto penetration = mx::floor_penetration(joints, skeleton());
  EXPECT_NEAR(penetration.mean_depth, (0.03 + 0.02) / 4.0, 1e-7);
  EXPECT_NEAR(penetration.max_depth, 0.03, 1e-7);
  EXPECT_DOUBLE_EQ(mx::floor_penetration(body(4, 0.0, 0.0), skeleton()).max_depth, 0.0);
}

TEST(GroundMetrics, RejectWrongShapesAndTooFewFrames) {
  EXPECT_THROW(mx::foot_skating_ratio(body(1, 0.0, 0.0), skeleton()), std::invalid_argument);
  EXPECT_THROW(mx::foot_skating_ratio(FloatArray({5, 21, 3}), skeleton()), std::invalid_argument);
  FloatArray broken = body(5, 0.0, 0.0);
  broken.data[7] = std::nanf("");
  EXPECT_THROW(mx::floor_penetration(broken, skeleton()), std::invalid_argument);
}
