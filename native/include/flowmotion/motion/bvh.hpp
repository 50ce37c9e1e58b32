// Biovision BVH motion files: a general reader (any hierarchy, any channel count and order), forward
// kinematics to world positions, a general writer, and the conversion of a joint-position motion of
// one of our skeletons into a BVH rig whose forward kinematics reproduces those positions.
//
// Conventions of the reader, as Blender's importer (and exporter) read BVH: a joint's local transform is
// a translation, then its rotation channels applied in the order listed (channels "Zrotation Xrotation
// Yrotation" mean R = Rz * Rx * Ry, column vectors); angles in degrees. The translation is its OFFSET,
// except that each position channel gives that coordinate in place of the OFFSET's: position channels
// hold the joint's whole position in its parent's frame (some readers add them to OFFSET instead, which
// is the same for the usual root at OFFSET 0 0 0). Units are whatever the file uses.
#pragma once

#include <string>
#include <vector>

#include "flowmotion/motion/array.hpp"
#include "flowmotion/motion/quaternion.hpp"

namespace flowmotion {

enum class BvhChannel { x_position, y_position, z_position, x_rotation, y_rotation, z_rotation };

struct BvhJoint {
  std::string name;
  int parent = -1;  // index into BvhMotion::joints, -1 for a root; parents precede their children
  Vec3 offset;
  std::vector<BvhChannel> channels;
  bool has_end_site = false;  // an "End Site" closes this joint (a leaf)
  Vec3 end_site;              // its offset, when there is one
};

struct BvhMotion {
  std::vector<BvhJoint> joints;  // in file order
  double frame_time = 0.0;       // seconds per frame
  FloatArray channel_values;     // [F, C], C = total channel count, file order
  // Non-empty lines after the declared frame count, which are ignored: some exporters write one
  // frame more than they declare (assimp's Boxing_Toes.bvh does).
  int64_t ignored_frame_lines = 0;

  int frame_count() const { return channel_values.shape.empty() ? 0 : static_cast<int>(channel_values.dim(0)); }
  int channel_count() const;
  // Index of the joint called `name`, -1 when there is none.
  int find_joint(const std::string& name) const;
};

// Throws FormatError "SOURCE:LINE: reason" for malformed text.
BvhMotion parse_bvh(const std::string& text, const std::string& source);
// Also throws IoError when the file cannot be read.
BvhMotion read_bvh(const std::string& path);

// World positions of every joint (End Sites excluded) on every frame: [F, N, 3].
FloatArray bvh_world_positions(const BvhMotion& motion);

// The text of a BVH file (6 decimals: micrometres for metre files, micro-degrees for angles).
std::string encode_bvh(const BvhMotion& motion);
// Throws IoError naming `path` when it cannot be written.
void write_bvh(const std::string& path, const BvhMotion& motion);

// A BVH rig reproducing joints [F, J, 3] of the named skeleton (Y up, the skeleton's units: metres
// for HumanML3D).
// - Offsets: the skeleton's rest directions times each bone's mean length over the frames.
// - The root (named like the skeleton's joint 0) has position and rotation channels. A bone is rigid when
//   its length on every frame is within 0.1% of its mean; the child joint of a rigid bone has rotation
//   channels only, so a motion of a fixed skeleton (as HumanML3D's reference data) gives an ordinary
//   rig for retargeting tools. The child joint of a bone that stretches (as in motions recovered from
//   generated features, whose joints come from per-frame positions, not a fixed skeleton) also has
//   position channels "Xposition Yposition Zposition" before its rotation channels: its position in
//   its parent's frame on each frame, which lies along the bone's rest direction (a pure stretch).
// - A branching joint aims its most upward-pointing child (the spine); each other child hangs from a
//   zero-length joint "PARENT_to_CHILD" at the branching joint with its own rotation, because one
//   rotation cannot aim several children whose directions move independently.
// - Each rotation is the smallest one taking the child's rest direction to its direction in the parent's
//   frame (no twist); the root also turns about Y with the body's facing direction. Leaves keep their
//   parent's orientation.
// - Each child is aimed from its parent's reproduced position and stretching bones are placed exactly,
//   so each frame's error at a joint is at most the sum, along its chain, of |length on that frame -
//   mean length| over its rigid bones: at most 0.1% of the chain's length (plus the file's rounding).
// Throws std::invalid_argument for a wrong shape, fewer than 1 frame, non-finite values or fps <= 0.
BvhMotion bvh_from_joints(const FloatArray& joints, double fps, const std::string& skeleton_name);

}  // namespace flowmotion
