#include "flowmotion/corpus/bvh_import.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "flowmotion/common/error.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion::corpus {

namespace {

constexpr int kJoints = 22;

MappedPoint at(const std::string& joint) { return {joint, "", 0.0}; }
MappedPoint between(const std::string& from, const std::string& to, double t) { return {from, to, t}; }

// Shares below place the in-between joints where the HumanML3D template has them relative to the
// source skeleton's joints (spine and collar proportions of SMPL).
const std::map<std::string, JointMapping>& presets() {
  static const std::map<std::string, JointMapping> table = {
      {"cmu",
       {at("Hips"),
        at("LeftUpLeg"),
        at("RightUpLeg"),
        at("Spine"),
        at("LeftLeg"),
        at("RightLeg"),
        at("Spine1"),
        at("LeftFoot"),
        at("RightFoot"),
        between("Spine1", "Neck1", 0.5),
        at("LeftToeBase"),
        at("RightToeBase"),
        between("Neck1", "Head", 0.6),
        between("LeftShoulder", "LeftArm", 0.45),
        between("RightShoulder", "RightArm", 0.45),
        at("Head"),
        at("LeftArm"),
        at("RightArm"),
        at("LeftForeArm"),
        at("RightForeArm"),
        at("LeftHand"),
        at("RightHand")}},
      {"mixamo",
       {at("Hips"),        at("LeftUpLeg"),    at("RightUpLeg"),    at("Spine"),    at("LeftLeg"),     at("RightLeg"),
        at("Spine1"),      at("LeftFoot"),     at("RightFoot"),     at("Spine2"),   at("LeftToeBase"), at("RightToeBase"),
        at("Neck"),        at("LeftShoulder"), at("RightShoulder"), at("Head"),     at("LeftArm"),     at("RightArm"),
        at("LeftForeArm"), at("RightForeArm"), at("LeftHand"),      at("RightHand")}},
      {"biovision",
       {at("Hips"),
        at("LeftHip"),
        at("RightHip"),
        between("Ab", "Chest", 0.2),
        at("LeftKnee"),
        at("RightKnee"),
        between("Ab", "Chest", 0.8),
        at("LeftAnkle"),
        at("RightAnkle"),
        at("Chest"),
        at("LeftToes"),
        at("RightToes"),
        at("Neck"),
        between("LeftCollar", "LeftShoulder", 0.5),
        between("RightCollar", "RightShoulder", 0.5),
        at("Head"),
        at("LeftShoulder"),
        at("RightShoulder"),
        at("LeftElbow"),
        at("RightElbow"),
        at("LeftWrist"),
        at("RightWrist")}},
  };
  return table;
}

// Exact name, or the name after a "namespace:" prefix.
int find_loose(const BvhMotion& motion, const std::string& name) {
  const int exact = motion.find_joint(name);
  if (exact >= 0) return exact;
  for (size_t i = 0; i < motion.joints.size(); ++i) {
    const std::string& candidate = motion.joints[i].name;
    const auto colon = candidate.rfind(':');
    if (colon != std::string::npos && candidate.substr(colon + 1) == name) return static_cast<int>(i);
  }
  return -1;
}

std::vector<std::string> missing_joints(const BvhMotion& motion, const JointMapping& mapping) {
  std::vector<std::string> missing;
  for (const MappedPoint& p : mapping)
    for (const std::string* name : {&p.from, &p.to})
      if (!name->empty() && find_loose(motion, *name) < 0 && std::find(missing.begin(), missing.end(), *name) == missing.end())
        missing.push_back(*name);
  return missing;
}

}  // namespace

std::vector<std::string> mapping_preset_names() {
  std::vector<std::string> names;
  for (const auto& entry : presets()) names.push_back(entry.first);
  return names;
}

JointMapping mapping_preset(const std::string& name) {
  const auto it = presets().find(name);
  if (it != presets().end()) return it->second;
  std::string known;
  for (const std::string& n : mapping_preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown joint mapping preset '" + name + "' (known: " + known + ")");
}

std::string detect_mapping_preset(const BvhMotion& motion, const std::string& source) {
  std::string report;
  for (const std::string& name : {std::string("cmu"), std::string("mixamo"), std::string("biovision")}) {
    const auto missing = missing_joints(motion, presets().at(name));
    if (missing.empty()) return name;
    report += "; " + name + " lacks";
    for (const std::string& m : missing) report += " " + m;
  }
  throw FormatError(source + ": no joint mapping preset fits this skeleton" + report + " (give a mapping file)");
}

JointMapping parse_mapping(const std::string& text, const std::string& source) {
  const Skeleton& skeleton = humanml3d_skeleton();
  JointMapping mapping;
  std::array<bool, kJoints> given{};
  std::istringstream lines(text);
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    const auto where = source + ":" + std::to_string(number) + ": ";
    line = line.substr(0, line.find('#'));
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto equals = line.find('=');
    if (equals == std::string::npos) throw FormatError(where + "expected 'TARGET = BVH_JOINT'");
    std::istringstream left(line.substr(0, equals)), right(line.substr(equals + 1));
    std::string target, from, to, share, extra;
    left >> target;
    right >> from >> to >> share >> extra;
    const auto name = std::find(skeleton.joint_names.begin(), skeleton.joint_names.end(), target);
    if (name == skeleton.joint_names.end()) throw FormatError(where + "'" + target + "' is not a HumanML3D joint name");
    const size_t index = static_cast<size_t>(name - skeleton.joint_names.begin());
    if (given[index]) throw FormatError(where + "'" + target + "' is mapped twice");
    if (from.empty() || !extra.empty() || (!to.empty() && share.empty()))
      throw FormatError(where + "expected one BVH joint, or FROM TO SHARE");
    MappedPoint point = at(from);
    if (!to.empty()) {
      char* end = nullptr;
      const double t = std::strtod(share.c_str(), &end);
      if (*end != '\0' || !(t >= 0.0 && t <= 1.0)) throw FormatError(where + "share '" + share + "' must be a number in [0, 1]");
      point = between(from, to, t);
    }
    mapping[index] = point;
    given[index] = true;
  }
  for (int j = 0; j < kJoints; ++j)
    if (!given[j]) throw FormatError(source + ": joint '" + skeleton.joint_names[j] + "' is not mapped");
  return mapping;
}

JointMapping read_mapping(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open mapping file " + path);
  std::stringstream text;
  text << in.rdbuf();
  return parse_mapping(text.str(), path);
}

FloatArray import_bvh_joints(const BvhMotion& motion, const JointMapping& mapping, double fps, const std::string& source) {
  if (!(fps > 0.0)) throw std::invalid_argument("import_bvh_joints: fps must be > 0");
  const auto missing = missing_joints(motion, mapping);
  if (!missing.empty()) throw FormatError(source + ": the mapping names joint '" + missing.front() + "', which the file lacks");
  const int frames = motion.frame_count();
  if (frames < 1 || !(motion.frame_time > 0.0)) throw FormatError(source + ": no motion frames");
  const FloatArray world = bvh_world_positions(motion);  // [frames, N, 3]
  const int64_t n = world.dim(1);
  auto position = [&](int f, int joint) {
    const float* p = &world.data[static_cast<size_t>((f * n + joint) * 3)];
    return Vec3{p[0], p[1], p[2]};
  };
  auto mapped = [&](int f, const MappedPoint& point) {
    const Vec3 a = position(f, find_loose(motion, point.from));
    if (point.to.empty()) return a;
    return a + (position(f, find_loose(motion, point.to)) - a) * point.t;
  };
  // Resample: output frame k at time k / fps, linear between the take's frames.
  const double duration = (frames - 1) * motion.frame_time;
  const int out_frames = static_cast<int>(std::floor(duration * fps + 1e-9)) + 1;
  std::vector<Vec3> joints(static_cast<size_t>(out_frames) * kJoints);
  for (int k = 0; k < out_frames; ++k) {
    const double at_frame = std::min<double>(k / fps / motion.frame_time, frames - 1);
    const int f0 = std::min(static_cast<int>(at_frame), frames - 1), f1 = std::min(f0 + 1, frames - 1);
    const double w = at_frame - f0;
    for (int j = 0; j < kJoints; ++j)
      joints[static_cast<size_t>(k) * kJoints + j] = mapped(f0, mapping[j]) * (1 - w) + mapped(f1, mapping[j]) * w;
  }
  // Metres: the legs (bones of joints 5 and 8, as the feature extraction scales) take the uniform
  // skeleton's length; then the lowest joint of the take rests on the floor.
  const Skeleton& skeleton = humanml3d_skeleton();
  const auto leg = [&](int f) {
    const Vec3* p = &joints[static_cast<size_t>(f) * kJoints];
    double sum = 0.0;
    for (int j : skeleton.leg_joints) sum += norm(p[j] - p[skeleton.parents[j]]);
    return sum;
  };
  const double target_leg =
      norm(skeleton.target_offsets[skeleton.leg_joints[0]]) + norm(skeleton.target_offsets[skeleton.leg_joints[1]]);
  const double source_leg = leg(0);
  if (!(source_leg > 0.0)) throw FormatError(source + ": the mapped legs have zero length");
  const double scale = target_leg / source_leg;
  double floor = 1e300;
  for (Vec3& p : joints) {
    p = p * scale;
    floor = std::min(floor, p.y);
  }
  FloatArray out({out_frames, kJoints, 3});
  for (size_t i = 0; i < joints.size(); ++i) {
    out.data[3 * i + 0] = static_cast<float>(joints[i].x);
    out.data[3 * i + 1] = static_cast<float>(joints[i].y - floor);
    out.data[3 * i + 2] = static_cast<float>(joints[i].z);
  }
  return out;
}

}  // namespace flowmotion::corpus
