// Named groups of a skeleton's joints, and the entries of the HumanML3D feature vector that belong to
// them: what layering prompts on body parts and keeping parts of a motion work with.
#pragma once

#include <string>
#include <vector>

#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion {

// "root", "spine", "head", "left_arm", "right_arm", "arms", "left_leg", "right_leg", "legs",
// "upper_body" (spine, head, arms), "lower_body" (root, legs).
std::vector<std::string> body_part_names();

// The joints of a part, ascending, found by the skeleton's joint names (the root is joint 0; arms hold
// collar, shoulder, elbow, wrist; legs hip, knee, ankle, foot, metatarsal, toe; head the neck and head
// joints; spine the rest). Throws std::invalid_argument naming the known parts for another name.
std::vector<int> body_part_joints(const std::string& part, const Skeleton& skeleton);

// The joints of several parts, ascending, each once.
std::vector<int> body_parts_joints(const std::vector<std::string>& parts, const Skeleton& skeleton);

// [dim]: true where a feature belongs to one of `joints`: for the root (joint 0) its angular and
// linear velocity, height and local velocity; for joint j >= 1 its ric position, 6-D rotation and
// local velocity; a foot contact with its ankle or toe joint.
std::vector<bool> joint_feature_mask(const std::vector<int>& joints, const Skeleton& skeleton);

}  // namespace flowmotion
