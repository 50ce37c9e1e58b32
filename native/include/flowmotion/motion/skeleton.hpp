// The two skeletons of the HumanML3D feature format: HumanML3D's 22 joints (SMPL order) and
// KIT-ML's 21. The one definition of these tables; Python and the add-on ask the core for them.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "flowmotion/motion/quaternion.hpp"

namespace flowmotion {

// The last entries of every frame: foot contacts (0 or 1), two per foot.
constexpr int kContactChannels = 4;

// Where each block of a frame's feature vector lies, for J joints (dim = 12 J - 1):
// [0] root angular velocity, [1:3] root linear velocity x z, [3] root height,
// [ric: 3 (J-1)] rotation-invariant positions of joints 1.., [rot: 6 (J-1)] 6-D local rotations of
// joints 1.., [vel: 3 J] local velocities of all joints, [contacts: 4] foot contacts.
struct FeatureLayout {
  int joints = 0;
  int angular_velocity = 0;
  int linear_velocity = 1;
  int root_height = 3;
  int ric = 4;
  int rotations = 0;
  int velocities = 0;
  int contacts = 0;
  int dim = 0;

  explicit FeatureLayout(int joint_count);
};

struct Skeleton {
  std::string name;                      // "humanml3d" or "kit"
  std::vector<std::string> joint_names;  // snake_case
  std::vector<int> parents;              // parent joint index; -1 for the root
  std::vector<std::vector<int>> chains;  // kinematic chains, each starting at an existing joint
  std::vector<Vec3> raw_offsets;         // rest direction of each joint from its parent (unit axes)
  std::vector<Vec3> target_offsets;      // the uniform skeleton: raw offset x target bone length
  // Joints whose positions define the facing direction, in the roles the reference assigns them:
  // right hip, left hip, right shoulder, left shoulder.
  std::array<int, 4> face_joints{};
  std::array<int, 2> leg_joints{};  // the two bones whose lengths set the uniform-skeleton scale
  std::array<int, 2> left_foot{};   // (ankle, toe): contacts [0:2]
  std::array<int, 2> right_foot{};  // (ankle, toe): contacts [2:4]
  double contact_threshold = 0.0;   // squared displacement per frame, in the skeleton's units
  double fps = 0.0;
  FeatureLayout layout{0};
  std::vector<std::pair<int, int>> std_groups;  // [begin, end) feature ranges sharing one Std

  int joint_count() const { return static_cast<int>(joint_names.size()); }
  int feature_dim() const { return layout.dim; }
  // The four contact joints in feature order: left ankle, left toe, right ankle, right toe.
  std::array<int, 4> contact_joints() const { return {left_foot[0], left_foot[1], right_foot[0], right_foot[1]}; }
};

const Skeleton& humanml3d_skeleton();
const Skeleton& kit_skeleton();
// "humanml3d" or "kit"; anything else throws std::invalid_argument listing the known names.
const Skeleton& skeleton_by_name(const std::string& name);
std::vector<std::string> skeleton_names();

}  // namespace flowmotion
