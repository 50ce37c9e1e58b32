#include "flowmotion/motion/body_parts.hpp"

#include <algorithm>
#include <stdexcept>

namespace flowmotion {
namespace {

bool contains_any(const std::string& name, const std::vector<std::string>& words) {
  return std::any_of(words.begin(), words.end(), [&](const std::string& w) { return name.find(w) != std::string::npos; });
}

const std::vector<std::string> kArmWords = {"collar", "shoulder", "elbow", "wrist"};
const std::vector<std::string> kLegWords = {"hip", "knee", "ankle", "foot", "metatarsal", "toe"};
const std::vector<std::string> kHeadWords = {"neck", "head"};

// The single parts, by a joint's name; joint 0 is the root.
std::string part_of_joint(int joint, const std::string& name) {
  if (joint == 0) return "root";
  const bool left = name.rfind("left_", 0) == 0, right = name.rfind("right_", 0) == 0;
  if ((left || right) && contains_any(name, kArmWords)) return left ? "left_arm" : "right_arm";
  if ((left || right) && contains_any(name, kLegWords)) return left ? "left_leg" : "right_leg";
  if (contains_any(name, kHeadWords)) return "head";
  return "spine";
}

std::vector<std::string> single_parts(const std::string& part) {
  if (part == "arms") return {"left_arm", "right_arm"};
  if (part == "legs") return {"left_leg", "right_leg"};
  if (part == "upper_body") return {"spine", "head", "left_arm", "right_arm"};
  if (part == "lower_body") return {"root", "left_leg", "right_leg"};
  return {part};
}

}  // namespace

std::vector<std::string> body_part_names() {
  return {"root", "spine", "head", "left_arm", "right_arm", "arms", "left_leg", "right_leg", "legs", "upper_body", "lower_body"};
}

std::vector<int> body_part_joints(const std::string& part, const Skeleton& skeleton) {
  const std::vector<std::string> names = body_part_names();
  if (std::find(names.begin(), names.end(), part) == names.end()) {
    std::string known;
    for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown body part '" + part + "'; the parts are " + known);
  }
  const std::vector<std::string> wanted = single_parts(part);
  std::vector<int> joints;
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    const std::string own = part_of_joint(j, skeleton.joint_names[static_cast<size_t>(j)]);
    if (std::find(wanted.begin(), wanted.end(), own) != wanted.end()) joints.push_back(j);
  }
  return joints;
}

std::vector<int> body_parts_joints(const std::vector<std::string>& parts, const Skeleton& skeleton) {
  std::vector<int> joints;
  for (const std::string& part : parts)
    for (int j : body_part_joints(part, skeleton)) joints.push_back(j);
  std::sort(joints.begin(), joints.end());
  joints.erase(std::unique(joints.begin(), joints.end()), joints.end());
  return joints;
}

std::vector<bool> joint_feature_mask(const std::vector<int>& joints, const Skeleton& s) {
  const FeatureLayout& l = s.layout;
  std::vector<bool> mask(static_cast<size_t>(l.dim), false);
  const auto mark = [&](int begin, int count) { std::fill_n(mask.begin() + begin, count, true); };
  const std::array<int, 4> contact_joints = s.contact_joints();
  for (int j : joints) {
    if (j < 0 || j >= s.joint_count())
      throw std::invalid_argument("joint " + std::to_string(j) + " is not one of the " + std::to_string(s.joint_count()) +
                                  " joints of the '" + s.name + "' skeleton");
    if (j == 0) {
      mark(l.angular_velocity, 1);
      mark(l.linear_velocity, 2);
      mark(l.root_height, 1);
    } else {
      mark(l.ric + 3 * (j - 1), 3);
      mark(l.rotations + 6 * (j - 1), 6);
    }
    mark(l.velocities + 3 * j, 3);
    for (size_t c = 0; c < contact_joints.size(); ++c)
      if (contact_joints[c] == j) mark(l.contacts + static_cast<int>(c), 1);
  }
  return mask;
}

}  // namespace flowmotion
