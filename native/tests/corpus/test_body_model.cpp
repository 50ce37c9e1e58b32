#include <gtest/gtest.h>

#include <cmath>

#include "flowmotion/corpus/segments.hpp"

namespace flowmotion::corpus {
namespace {

double bone(const JointPositions& p, int child, int parent) { return norm(p[child] - p[parent]); }

TEST(BodyModel, TwoBoneIkReachesReachableTargetsWithBoneLengthsKept) {
  const Vec3 root{0.1, 0.9, -0.2};
  for (const Vec3& target : {Vec3{0.1, 0.2, 0.1}, Vec3{0.5, 0.6, 0.3}, Vec3{-0.2, 0.5, -0.4}}) {
    Vec3 end;
    const Vec3 middle = two_bone_ik(root, target, {0, 0, 1}, 0.4, 0.43, &end);
    EXPECT_NEAR(norm(end - target), 0.0, 1e-9);
    EXPECT_NEAR(norm(middle - root), 0.4, 1e-9);
    EXPECT_NEAR(norm(end - middle), 0.43, 1e-9);
  }
}

TEST(BodyModel, TwoBoneIkFallsShortOfFarTargetsOnTheLineToThem) {
  const Vec3 root{0, 1, 0}, target{0, -1, 0};
  Vec3 end;
  const Vec3 middle = two_bone_ik(root, target, {0, 0, 1}, 0.4, 0.43, &end);
  EXPECT_NEAR(norm(middle - root), 0.4, 1e-9);
  EXPECT_NEAR(norm(end - middle), 0.43, 1e-9);
  EXPECT_NEAR(end.x, 0.0, 1e-12);
  EXPECT_NEAR(end.z, 0.0, 1e-12);
  EXPECT_LT(norm(end - root), 0.83);
  EXPECT_GT(norm(end - root), 0.98 * 0.83);
  EXPECT_GT(middle.z, 0.0);  // bends towards the pole
}

TEST(BodyModel, BoneLengthsAreTheUniformSkeletons) {
  const Skeleton& skeleton = humanml3d_skeleton();
  const BodyModel body(skeleton);
  std::mt19937_64 rng(11);
  const Style style = sample_style(body, rng);
  Pose pose = neutral_pose(body, style, initial_state(body, style));
  pose[kSpinePitch] = 0.4;
  pose[kNeckYaw] = 0.6;
  pose[arm_channel(kLeft, kHandUp)] = 0.3;
  pose[leg_channel(kRight, kAnkleZ)] += 0.2;
  const JointPositions p = body.joints(pose);
  for (int j = 1; j < kJointCount; ++j) EXPECT_NEAR(bone(p, j, skeleton.parents[j]), norm(skeleton.target_offsets[j]), 1e-6) << j;
}

TEST(BodyModel, NeutralStanceFacesPlusZWithToesOnTheFloor) {
  const BodyModel body(humanml3d_skeleton());
  std::mt19937_64 rng(5);
  const Style style = sample_style(body, rng);
  const JointPositions p = body.joints(neutral_pose(body, style, initial_state(body, style)));
  EXPECT_NEAR(p[10].y, 0.0, 1e-9);
  EXPECT_NEAR(p[11].y, 0.0, 1e-9);
  for (const Vec3& joint : p) EXPECT_GE(joint.y, -1e-9);
  EXPECT_GT(p[1].x, p[2].x);    // left hip on +X
  EXPECT_GT(p[16].x, p[17].x);  // left shoulder on +X
  EXPECT_GT(p[10].z, p[7].z);   // toes in front of the ankles
  EXPECT_GT(p[15].y, 1.4);      // an adult's head height
  EXPECT_LT(p[15].y, 1.8);
}

}  // namespace
}  // namespace flowmotion::corpus
