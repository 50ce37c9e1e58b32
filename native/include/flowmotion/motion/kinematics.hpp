// Inverse and forward kinematics of the HumanML3D format (the spec's IK and FK), quirks included.
#pragma once

#include <vector>

#include "flowmotion/motion/array.hpp"
#include "flowmotion/motion/motion_arrays.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion {

// positions: [F, J] -> local rotations [F, J]. Joint 0 holds the root rotation, the one turning the
// body's facing direction onto +Z (frame 0 is identity, as in the reference); joint b of each chain
// holds the rotation relative to its chain's accumulated rotation. smooth: Gaussian-filter the
// facing direction along time (sigma 20 frames).
Rotations inverse_kinematics(const Positions& positions, const Skeleton& skeleton, bool smooth);

// local: [F, J], root_positions: F points, offsets: J vectors -> positions [F, J].
Positions forward_kinematics(const Rotations& local, const std::vector<Vec3>& root_positions, const Skeleton& skeleton,
                             const std::vector<Vec3>& offsets);

// The facing direction of every frame as IK uses it: normalise((0,1,0) x across), across from the
// face joints with the reference's mixed signs; Gaussian-filtered along time when smooth.
std::vector<Vec3> facing_directions(const Positions& positions, const Skeleton& skeleton, bool smooth);

// Array forms, checked: joints [F, J, 3] -> [F, J, 4].
FloatArray inverse_kinematics(const FloatArray& joints, const Skeleton& skeleton, bool smooth);
// local [F, J, 4], root_positions [F, 3], offsets J vectors (empty: the skeleton's target offsets)
// -> [F, J, 3].
FloatArray forward_kinematics(const FloatArray& local, const FloatArray& root_positions, const Skeleton& skeleton,
                              const std::vector<Vec3>& offsets = {});

}  // namespace flowmotion
