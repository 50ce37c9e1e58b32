#include "flowmotion/motion/skeleton.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace flowmotion {
namespace {

TEST(Skeleton, HumanML3DTablesAreTheSpecs) {
  const Skeleton& s = skeleton_by_name("humanml3d");
  EXPECT_EQ(s.name, "humanml3d");
  ASSERT_EQ(s.joint_count(), 22);
  EXPECT_EQ(s.feature_dim(), 263);
  EXPECT_EQ(s.joint_names[0], "pelvis");
  EXPECT_EQ(s.joint_names[9], "spine3");
  EXPECT_EQ(s.joint_names[17], "right_shoulder");
  EXPECT_EQ(s.joint_names[21], "right_wrist");
  const std::vector<int> parents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19};
  EXPECT_EQ(s.parents, parents);
  EXPECT_EQ((std::array<int, 4>{2, 1, 17, 16}), s.face_joints);
  EXPECT_EQ((std::array<int, 4>{7, 10, 8, 11}), s.contact_joints());
  EXPECT_EQ((std::array<int, 2>{5, 8}), s.leg_joints);
  EXPECT_DOUBLE_EQ(s.contact_threshold, 0.002);
  EXPECT_DOUBLE_EQ(s.fps, 20.0);
  const std::vector<std::pair<int, int>> groups = {{0, 1}, {1, 3}, {3, 4}, {4, 67}, {67, 193}, {193, 259}, {259, 263}};
  EXPECT_EQ(s.std_groups, groups);
  EXPECT_EQ(s.layout.rotations, 67);
  EXPECT_EQ(s.layout.velocities, 193);
  EXPECT_EQ(s.layout.contacts, 259);
}

TEST(Skeleton, HumanML3DTargetOffsetsMatchTheSpecsRoundedBoneLengths) {
  // The spec's table, joints 1..21, rounded to 1e-5.
  const std::vector<double> rounded = {0.10307, 0.10988, 0.13157, 0.39362, 0.39019, 0.14319, 0.43243,
                                       0.42564, 0.05736, 0.14338, 0.14942, 0.21936, 0.13749, 0.14338,
                                       0.10304, 0.13161, 0.12298, 0.25684, 0.26309, 0.26601, 0.26988};
  const Skeleton& s = humanml3d_skeleton();
  EXPECT_EQ(norm(s.target_offsets[0]), 0.0);
  for (int j = 1; j < 22; ++j) {
    const Vec3& offset = s.target_offsets[static_cast<size_t>(j)];
    EXPECT_NEAR(norm(offset), rounded[static_cast<size_t>(j - 1)], 5.01e-6) << j;
    // Along the rest direction.
    EXPECT_NEAR(dot(offset, s.raw_offsets[static_cast<size_t>(j)]), norm(offset), 1e-15) << j;
  }
}

TEST(Skeleton, KitTablesAreTheSpecs) {
  const Skeleton& s = skeleton_by_name("kit");
  ASSERT_EQ(s.joint_count(), 21);
  EXPECT_EQ(s.feature_dim(), 251);
  EXPECT_EQ((std::array<int, 4>{11, 16, 5, 8}), s.face_joints);
  EXPECT_EQ((std::array<int, 4>{19, 20, 14, 15}), s.contact_joints());
  EXPECT_EQ((std::array<int, 2>{17, 18}), s.leg_joints);
  EXPECT_DOUBLE_EQ(s.contact_threshold, 0.05);
  EXPECT_DOUBLE_EQ(s.fps, 12.5);
  const std::vector<std::pair<int, int>> groups = {{0, 1}, {1, 3}, {3, 4}, {4, 64}, {64, 184}, {184, 247}, {247, 251}};
  EXPECT_EQ(s.std_groups, groups);
  // A plausible adult in millimetres: leg of hip + thigh + shin between 0.8 and 1.1 m.
  const double leg = norm(s.target_offsets[16]) + norm(s.target_offsets[17]) + norm(s.target_offsets[18]);
  EXPECT_GT(leg, 800.0);
  EXPECT_LT(leg, 1100.0);
}

TEST(Skeleton, TablesAreConsistent) {
  for (const std::string& name : skeleton_names()) {
    const Skeleton& s = skeleton_by_name(name);
    const size_t joints = static_cast<size_t>(s.joint_count());
    ASSERT_EQ(s.parents.size(), joints) << name;
    ASSERT_EQ(s.raw_offsets.size(), joints) << name;
    ASSERT_EQ(s.target_offsets.size(), joints) << name;
    EXPECT_EQ(s.feature_dim(), 12 * s.joint_count() - 1) << name;
    // Every joint but the root is reached by exactly one chain step from an earlier joint.
    std::vector<int> reached(joints, 0);
    for (const auto& chain : s.chains) {
      for (size_t i = 1; i < chain.size(); ++i) {
        ++reached[static_cast<size_t>(chain[i])];
        EXPECT_EQ(s.parents[static_cast<size_t>(chain[i])], chain[i - 1]) << name;
        EXPECT_LT(chain[i - 1], chain[i]) << name;
      }
    }
    EXPECT_EQ(reached[0], 0) << name;
    for (size_t j = 1; j < joints; ++j) EXPECT_EQ(reached[j], 1) << name << " joint " << j;
    // Std groups tile the feature vector.
    int next = 0;
    for (const auto& [begin, end] : s.std_groups) {
      EXPECT_EQ(begin, next) << name;
      EXPECT_LT(begin, end) << name;
      next = end;
    }
    EXPECT_EQ(next, s.feature_dim()) << name;
  }
}

TEST(Skeleton, UnknownNameListsTheKnownOnes) {
  try {
    skeleton_by_name("smplx");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("smplx"), std::string::npos) << message;
    EXPECT_NE(message.find("humanml3d"), std::string::npos) << message;
    EXPECT_NE(message.find("kit"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace flowmotion
