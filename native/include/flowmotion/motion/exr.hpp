// A motion as an OpenEXR float image: one row a frame (top row = frame 0), one column a joint.
// Channels (32-bit float, lossless ZIP compression):
//   R, G, B                 joint position x, y, z (metres) — so any viewer, Blender included,
//                           shows the motion as an ordinary RGB image
//   rotW, rotX, rotY, rotZ  optional local joint rotation quaternion (w, x, y, z); flat names on
//                           purpose: a dotted layer name ("rotation.W") makes Blender load the file
//                           as a multilayer image without plain pixels
// Header attributes: "fps" (float), "skeleton" (string), "jointNames" (string vector, one per
// column), "flowmotionLayout" (string, the line above for humans running exrheader) and one string
// attribute per caller-supplied free-text entry (e.g. "prompt").
#pragma once

#include <map>
#include <string>
#include <vector>

#include "flowmotion/motion/array.hpp"

namespace flowmotion {

struct ExrMotion {
  FloatArray joints;     // [F, N, 3]
  FloatArray rotations;  // [F, N, 4] (w, x, y, z), or empty (no shape) when absent
  float fps = 20.0f;
  std::string skeleton;                           // e.g. "humanml3d"; may be empty
  std::vector<std::string> joint_names;           // N names, or empty
  std::map<std::string, std::string> attributes;  // free text, e.g. {"prompt": "a person walks"}
};

// Throws std::invalid_argument for inconsistent shapes, non-finite values, a non-positive fps or an
// attribute name that collides with the format's own; IoError naming `path` when it cannot be written.
void write_exr(const std::string& path, const ExrMotion& motion);

// Throws IoError when `path` cannot be opened, FormatError (naming it) when it is not an OpenEXR file
// laid out as above.
ExrMotion read_exr(const std::string& path);

}  // namespace flowmotion
