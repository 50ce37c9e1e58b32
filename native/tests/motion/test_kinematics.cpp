#include "flowmotion/motion/kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "flowmotion/motion/npy.hpp"
#include "test_support.hpp"

namespace flowmotion {
namespace {

const Skeleton& humanml3d() { return humanml3d_skeleton(); }

TEST(Kinematics, IdentityRotationsStackTheOffsets) {
  const Skeleton& s = humanml3d();
  FloatArray local({1, 22, 4});
  for (int j = 0; j < 22; ++j) local.data[static_cast<size_t>(4 * j)] = 1.0f;
  const FloatArray root({1, 3}, {0.5f, 1.0f, -2.0f});
  const FloatArray joints = forward_kinematics(local, root, s);
  // Left ankle (7) = root + offsets of 1 (left hip), 4 (left knee), 7.
  const Vec3 ankle = Vec3{0.5, 1.0, -2.0} + s.target_offsets[1] + s.target_offsets[4] + s.target_offsets[7];
  EXPECT_NEAR(joints.data[21], ankle.x, 1e-6);
  EXPECT_NEAR(joints.data[22], ankle.y, 1e-6);
  EXPECT_NEAR(joints.data[23], ankle.z, 1e-6);
}

TEST(Kinematics, InverseThenForwardReproducesTheReferenceClip) {
  FLOWMOTION_REQUIRE_REFERENCE_DATA(reference);
  const Skeleton& s = humanml3d();
  const FloatArray joints = read_npy(reference + "/new_joints/012314.npy");
  FloatArray root({joints.dim(0), 3});
  for (int64_t f = 0; f < joints.dim(0); ++f)
    for (int k = 0; k < 3; ++k) root.data[static_cast<size_t>(3 * f + k)] = joints.data[static_cast<size_t>(66 * f + k)];
  for (bool smooth : {false, true}) {
    const FloatArray again = forward_kinematics(inverse_kinematics(joints, s, smooth), root, s);
    double worst = 0.0;
    for (size_t i = 0; i < joints.data.size(); ++i) worst = std::max(worst, double(std::abs(again.data[i] - joints.data[i])));
    EXPECT_LT(worst, 1e-5) << "smooth " << smooth;
  }
}

TEST(Kinematics, InverseFollowsTheReferenceQuirks) {
  FLOWMOTION_REQUIRE_REFERENCE_DATA(reference);
  const Skeleton& s = humanml3d();
  const Positions p = positions_from_array(read_npy(reference + "/new_joints/012314.npy"), 22, 1, "clip");
  const Rotations local = inverse_kinematics(p, s, false);
  // Frame 0's root rotation is the identity.
  EXPECT_EQ(local.at(0, 0).w, 1.0);
  EXPECT_EQ(norm(local.at(0, 0).vector()), 0.0);
  for (int64_t f : {1, 50, 169}) {
    const Quat& root = local.at(f, 0);
    // The root turns the facing direction (0,1,0) x across, across = (P1 - P2) + (P17 - P16), onto +Z.
    const Vec3 across = normalized((p.at(f, 1) - p.at(f, 2)) + (p.at(f, 17) - p.at(f, 16)));
    const Vec3 facing = normalized(cross({0, 1, 0}, across));
    const Vec3 turned = rotate(root, facing);
    EXPECT_NEAR(turned.z, 1.0, 1e-9) << f;
    // The right arm chain starts again from the root: joint 14's rotation is relative to the root,
    // not to spine3's accumulated rotation.
    const Quat expected = inverse(root) * between(s.raw_offsets[14], normalized(p.at(f, 14) - p.at(f, 9)));
    const Quat& got = local.at(f, 14);
    EXPECT_NEAR(got.w, expected.w, 1e-12);
    EXPECT_NEAR(got.x, expected.x, 1e-12);
    EXPECT_NEAR(got.y, expected.y, 1e-12);
    EXPECT_NEAR(got.z, expected.z, 1e-12);
  }
}

TEST(Kinematics, SmoothingAveragesTheFacingOverTime) {
  // A body facing +X for 100 frames, then +Z: smoothing spreads the turn, and a constant facing
  // stays as it is.
  const Skeleton& s = humanml3d();
  Positions p(200, 22);
  for (int64_t f = 0; f < p.frames; ++f) {
    const Quat heading = f < 100 ? from_axis_angle({0, 1, 0}, M_PI / 2) : Quat::identity();
    for (int j = 0; j < 22; ++j) {
      Vec3 position;
      for (int k = j; k > 0; k = s.parents[static_cast<size_t>(k)]) position += s.target_offsets[static_cast<size_t>(k)];
      p.at(f, j) = rotate(heading, position);
    }
  }
  const std::vector<Vec3> raw = facing_directions(p, s, false);
  const std::vector<Vec3> smooth = facing_directions(p, s, true);
  // In the rest pose the mixed-sign across, (0.213 - 0.280, y, 0) by the target offsets, points
  // to -X, so the facing is +Z, turned to +X for the first 100 frames.
  EXPECT_NEAR(raw[99].x, 1.0, 1e-12);
  EXPECT_NEAR(raw[100].z, 1.0, 1e-12);
  // Far from the step (beyond the kernel's 80 frames) nothing changes; at the step the two
  // directions mix evenly up to the one frame of asymmetry.
  EXPECT_NEAR(smooth[10].x, 1.0, 1e-12);
  EXPECT_NEAR(smooth[190].z, 1.0, 1e-12);
  EXPECT_NEAR(smooth[99].x, smooth[100].z, 0.05);
  EXPECT_NEAR(std::abs(smooth[99].x), std::sqrt(0.5), 0.05);
}

TEST(Kinematics, ArrayFormsCheckTheirArguments) {
  const Skeleton& s = humanml3d();
  EXPECT_THROW(inverse_kinematics(FloatArray({3, 21, 3}), s, false), std::invalid_argument);
  EXPECT_THROW(inverse_kinematics(FloatArray({0, 22, 3}), s, false), std::invalid_argument);
  EXPECT_THROW(forward_kinematics(FloatArray({2, 22, 4}), FloatArray({2, 3}), s), std::invalid_argument);  // zero quaternions
  FloatArray identity({2, 22, 4});
  for (size_t i = 0; i < identity.data.size(); i += 4) identity.data[i] = 1.0f;
  EXPECT_NO_THROW(forward_kinematics(identity, FloatArray({2, 3}), s));
  EXPECT_THROW(forward_kinematics(identity, FloatArray({3, 3}), s), std::invalid_argument);
  EXPECT_THROW(forward_kinematics(identity, FloatArray({2, 2}), s), std::invalid_argument);
  EXPECT_THROW(forward_kinematics(identity, FloatArray({2, 3}), s, std::vector<Vec3>(21)), std::invalid_argument);
}

}  // namespace
}  // namespace flowmotion
