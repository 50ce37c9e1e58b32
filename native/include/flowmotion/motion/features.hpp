// The HumanML3D feature format (see the motion-representation spec): extraction of feature vectors
// from joint positions, and recovery of joint positions and rotations from them.
#pragma once

#include "flowmotion/motion/array.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion {

// joints: [F, J, 3], F >= 2, J = skeleton.joint_count() -> features [F-1, dim]. The spec's algorithm:
// uniform skeleton, floor, origin, face +Z, foot contacts, smoothed IK, velocities, ric, 6-D.
FloatArray extract_features(const FloatArray& joints, const Skeleton& skeleton);

// features: [T, dim], T >= 1 -> joints [T, J, 3], from the rotation-invariant positions.
FloatArray recover_joints(const FloatArray& features, const Skeleton& skeleton);

struct RecoveredRotations {
  FloatArray local_rotations;  // [T, J, 4] (w, x, y, z): root rotation r, then joints 1.. from the 6-D entries
  FloatArray root_positions;   // [T, 3]
  FloatArray joints;           // [T, J, 3]: forward kinematics of the above with the target offsets
};

// features: [T, dim], T >= 1. The reference's second route; HumanML3D's rotations carry no twist.
RecoveredRotations recover_rotations(const FloatArray& features, const Skeleton& skeleton);

}  // namespace flowmotion
