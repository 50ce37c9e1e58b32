// The kinematic body model of the procedural corpus: a pose is a vector of named channels (root
// position and heading, pelvis/spine/neck angles, hand targets, ankle targets); the model turns it
// into the 22 joint positions of the HumanML3D skeleton (SMPL order) with its own forward
// kinematics for the trunk and two-bone inverse kinematics for the limbs. Bone lengths are the
// dataset's uniform skeleton, so feature extraction leaves the positions unchanged; bone
// directions at rest are a natural standing posture rather than the format's axis-aligned one.
// Frame: metres, Y up, heading 0 faces +Z, the body's left is +X, positive yaw turns left.
#pragma once

#include <array>

#include "flowmotion/motion/quaternion.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion::corpus {

constexpr int kJointCount = 22;
constexpr int kLeft = 0;
constexpr int kRight = 1;
// +1 for the left side (+X), -1 for the right.
inline double side_sign(int side) { return side == kLeft ? 1.0 : -1.0; }

enum Channel : int {
  kRootX,
  kRootY,
  kRootZ,    // pelvis joint, world
  kHeading,  // yaw of the body, radians
  kPelvisPitch,
  kPelvisRoll,
  kPelvisYaw,  // relative to the heading; pitch > 0 tilts forward
  kSpinePitch,
  kSpineRoll,
  kSpineYaw,  // spread over spine1..3; roll > 0 leans to the right
  kNeckPitch,
  kNeckYaw,
  kNeckRoll,                               // head relative to the chest
  kArmBase,                                // per arm (left, then right), kArmChannels each:
  kArmChannels = 4,                        //   hand out, up, forward from the shoulder (chest
                                           //   frame, "out" towards the arm's side), elbow out
  kLegBase = kArmBase + 2 * kArmChannels,  // per leg (left, then right), kLegChannels each:
  kLegChannels = 8,                        //   ankle x, y, z (world), foot pitch (> 0 heel up),
                                           //   foot yaw (world), knee out (radians), contact
                                           //   (1 planted .. 0 free; weights the reach limit),
                                           //   knee down (0 .. 1: the knee bends forward, not up,
                                           //   so that it reaches the floor kneeling)
  kChannelCount = kLegBase + 2 * kLegChannels
};
enum ArmChannel : int { kHandOut, kHandUp, kHandForward, kElbowOut };
enum LegChannel : int { kAnkleX, kAnkleY, kAnkleZ, kFootPitch, kFootYaw, kKneeOut, kContact, kKneeDown };
inline int arm_channel(int side, ArmChannel c) { return kArmBase + side * kArmChannels + c; }
inline int leg_channel(int side, LegChannel c) { return kLegBase + side * kLegChannels + c; }

using Pose = std::array<double, kChannelCount>;
using JointPositions = std::array<Vec3, kJointCount>;

class BodyModel {
 public:
  // Bone lengths come from the skeleton's target offsets (HumanML3D's uniform skeleton).
  explicit BodyModel(const Skeleton& skeleton);

  JointPositions joints(const Pose& pose) const;

  // Ankle -> toe joint for a foot with world yaw `yaw` and pitch `pitch` (> 0 heel up).
  Vec3 foot_vector(int side, double yaw, double pitch) const;
  // Ankle -> heel contact point (not a joint), same frame as foot_vector.
  Vec3 heel_vector(double yaw, double pitch) const;
  // Ankle height above the floor when the foot is flat on it.
  double flat_ankle_height(int side) const;
  // Hip joint relative to the pelvis joint, body frame (heading 0, pelvis level).
  Vec3 hip_offset(int side) const;
  double leg_length(int side) const;  // thigh + shin
  double arm_length(int side) const;  // upper arm + forearm
  // The highest pelvis height at which the leg of `side` reaches its ankle target with the knee
  // no straighter than `extension` (a share of the leg length), the rest of `pose` unchanged.
  double reachable_root_height(const Pose& pose, int side, double extension) const;
  static Quat pelvis_rotation(const Pose& pose);
  // Pelvis height standing with the ankles `half_width` from the midline and knees slightly soft.
  double standing_pelvis_height(double half_width) const;

 private:
  std::array<Vec3, kJointCount> bone_;  // rest vector from parent to joint, body frame
};

// Rotation helpers in the model's conventions (angles in radians).
Quat yaw_rotation(double angle);    // about +Y
Quat pitch_rotation(double angle);  // about +X: > 0 tilts +Y towards +Z
Quat roll_rotation(double angle);   // about +Z: > 0 tilts +Y towards -X

// Two-bone inverse kinematics: the middle joint for a chain of lengths `upper`, `lower` from
// `root` towards `target`, bending towards `pole`. The end joint is written to `end`: the target,
// or, when it is out of reach, the nearest point that the chain reaches with a softly limited
// extension (the chain never locks straight, which keeps it smooth).
Vec3 two_bone_ik(const Vec3& root, const Vec3& target, const Vec3& pole, double upper, double lower, Vec3* end);

}  // namespace flowmotion::corpus
