// Real motion capture into the 22-joint HumanML3D skeleton: a mapping from BVH joints to the 22
// joints (presets for CMU, Mixamo and Biovision-style names, or a user mapping file), the mapped
// joints' world positions from the BVH's own forward kinematics, resampled to the target frame
// rate, rescaled so that the legs match the dataset's uniform skeleton, and floored at y = 0.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "flowmotion/motion/array.hpp"
#include "flowmotion/motion/bvh.hpp"

namespace flowmotion::corpus {

// Where one of the 22 joints comes from: BVH joint `from`, or the point a share `t` of the way
// from `from` to `to` (for skeletons with fewer spine or collar joints than the 22).
struct MappedPoint {
  std::string from;
  std::string to;  // empty: the joint `from` itself
  double t = 0.0;
};
using JointMapping = std::array<MappedPoint, 22>;

// "cmu", "mixamo", "biovision"; others throw std::invalid_argument listing the names.
JointMapping mapping_preset(const std::string& name);
std::vector<std::string> mapping_preset_names();
// The first preset whose joints all exist in `motion`; throws FormatError naming `source` and
// the joints each preset misses when none fits.
std::string detect_mapping_preset(const BvhMotion& motion, const std::string& source);

// A mapping file: one line per joint, `TARGET = BVH_JOINT` or `TARGET = FROM TO SHARE`, TARGET
// being a HumanML3D joint name (pelvis, left_hip, ...); '#' starts a comment; every one of the 22
// joints must be given once. Throws FormatError "SOURCE:LINE: reason".
JointMapping parse_mapping(const std::string& text, const std::string& source);
JointMapping read_mapping(const std::string& path);

// joints: [F', 22, 3] at `fps` (linear resampling of the BVH's world positions; F' covers the
// take's duration), metres. Joint names match exactly or after a "prefix:" (mixamorig:Hips).
// Throws FormatError naming `source` and the joint when the mapping names a joint the file lacks.
FloatArray import_bvh_joints(const BvhMotion& motion, const JointMapping& mapping, double fps, const std::string& source);

}  // namespace flowmotion::corpus
