// Body parts of both skeletons, found by joint name, and the feature entries that belong to them.
#include <gtest/gtest.h>

#include <algorithm>

#include "flowmotion/motion/body_parts.hpp"
#include "flowmotion/motion/skeleton.hpp"

using namespace flowmotion;

TEST(BodyParts, HumanMl3dPartsAreTheSkeletonsChains) {
  const Skeleton& s = humanml3d_skeleton();
  // The spec's chains: [9, 14, 17, 19, 21] right arm from spine3, [0, 1, 4, 7, 10] left leg.
  EXPECT_EQ(body_part_joints("right_arm", s), (std::vector<int>{14, 17, 19, 21}));
  EXPECT_EQ(body_part_joints("left_leg", s), (std::vector<int>{1, 4, 7, 10}));
  EXPECT_EQ(body_part_joints("head", s), (std::vector<int>{12, 15}));
  EXPECT_EQ(body_part_joints("spine", s), (std::vector<int>{3, 6, 9}));
  EXPECT_EQ(body_part_joints("root", s), (std::vector<int>{0}));
  // The composite parts are unions, and upper and lower body tile the skeleton.
  std::vector<int> all = body_parts_joints({"upper_body", "lower_body"}, s);
  EXPECT_EQ(all.size(), 22u);
  EXPECT_EQ(body_parts_joints({"legs", "left_leg"}, s), body_part_joints("legs", s));
}

TEST(BodyParts, KitPartsFollowItsJointNames) {
  const Skeleton& s = kit_skeleton();
  for (int j : body_part_joints("left_arm", s)) EXPECT_EQ(s.joint_names[static_cast<size_t>(j)].rfind("left_", 0), 0u);
  EXPECT_EQ(body_parts_joints({"upper_body", "lower_body"}, s).size(), 21u);
}

TEST(BodyParts, FeatureMasksHoldEachJointsEntriesOnce) {
  const Skeleton& s = humanml3d_skeleton();
  const FeatureLayout& l = s.layout;
  const std::vector<bool> root = joint_feature_mask({0}, s);
  EXPECT_EQ(std::count(root.begin(), root.end(), true), 4 + 3);  // angular, linear x z, height; velocity
  EXPECT_TRUE(root[static_cast<size_t>(l.velocities)]);
  const std::vector<bool> wrist = joint_feature_mask({21}, s);
  EXPECT_EQ(std::count(wrist.begin(), wrist.end(), true), 3 + 6 + 3);
  EXPECT_TRUE(wrist[static_cast<size_t>(l.ric + 3 * 20)]);
  const std::vector<bool> left_foot = joint_feature_mask({10}, s);  // left toe: its contact
  EXPECT_TRUE(left_foot[static_cast<size_t>(l.contacts + 1)]);
  // Every joint's mask together covers every feature once.
  std::vector<int> joints(22);
  for (int j = 0; j < 22; ++j) joints[static_cast<size_t>(j)] = j;
  const std::vector<bool> whole = joint_feature_mask(joints, s);
  EXPECT_EQ(std::count(whole.begin(), whole.end(), true), 263);
}

TEST(BodyParts, UnknownPartsAndJointsAreNamed) {
  const Skeleton& s = humanml3d_skeleton();
  try {
    body_part_joints("tail", s);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'tail'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("right_arm"), std::string::npos);
  }
  EXPECT_THROW(joint_feature_mask({22}, s), std::invalid_argument);
}
