#include "flowmotion/motion/bvh.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <stdexcept>

#include "file_bytes.hpp"
#include "flowmotion/common/error.hpp"
#include "flowmotion/common/numbers.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion {

namespace {

constexpr double kRadiansPerDegree = kPi / 180.0;
constexpr int kMaxChannelsPerJoint = 6;
// End Sites of written rigs: a stub along the leaf's bone, this fraction of its length, so importers
// draw leaf bones with a sensible size.
constexpr double kEndSiteFraction = 0.5;
// A bone whose length on every frame is within this fraction of its mean length is rigid in the written
// rig (rotations only): far above float noise (about 1e-5 on the reference data), and small enough that
// the error it leaves, at most this fraction of the chain's length, stays near a millimetre for a person.
constexpr double kRigidBoneTolerance = 1e-3;

const std::array<const char*, 6> kChannelNames = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};

bool is_rotation(BvhChannel channel) { return channel >= BvhChannel::x_rotation; }
int axis_of(BvhChannel channel) { return static_cast<int>(channel) % 3; }

Vec3 unit_axis(int axis) { return {axis == 0 ? 1.0 : 0.0, axis == 1 ? 1.0 : 0.0, axis == 2 ? 1.0 : 0.0}; }

void set_axis(Vec3& v, int axis, double value) { (axis == 0 ? v.x : axis == 1 ? v.y : v.z) = value; }

// ---- parsing ---------------------------------------------------------------------------------

struct Token {
  std::string text;
  int line = 0;
};

class BvhParser {
 public:
  BvhParser(const std::string& text, const std::string& source) : source_(source) {
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream words(line);
      std::vector<std::string> tokens;
      for (std::string word; words >> word;) tokens.push_back(word);
      lines_.push_back(std::move(tokens));
    }
  }

  BvhMotion parse() {
    BvhMotion motion;
    expect("HIERARCHY");
    while (peek_is("ROOT")) parse_joint(motion, -1, next());
    if (motion.joints.empty()) fail(current_line(), "expected ROOT after HIERARCHY");
    expect("MOTION");
    expect("Frames:");
    const Token frames_token = next();
    char* end = nullptr;
    errno = 0;
    const long frames = std::strtol(frames_token.text.c_str(), &end, 10);
    if (*end != '\0' || frames < 0 || errno == ERANGE)
      fail(frames_token.line, "'" + frames_token.text + "' is not a frame count");
    // A frame count the file cannot possibly hold is an error, not a huge allocation.
    if (frames > static_cast<long>(lines_.size()))
      fail(frames_token.line,
           "Frames: " + std::to_string(frames) + " but the file has only " + std::to_string(lines_.size()) + " lines");
    expect("Frame");
    expect("Time:");
    const Token time_token = next();
    motion.frame_time = number(time_token);
    if (!(motion.frame_time > 0.0)) fail(time_token.line, "frame time must be positive");
    parse_frames(motion, static_cast<int64_t>(frames), time_token.line);
    return motion;
  }

 private:
  [[noreturn]] void fail(int line, const std::string& reason) const {
    throw FormatError(source_ + ":" + std::to_string(line) + ": " + reason);
  }

  void skip_empty() {
    while (line_ < lines_.size() && word_ >= lines_[line_].size()) {
      ++line_;
      word_ = 0;
    }
  }

  int current_line() {
    skip_empty();
    return static_cast<int>(line_ < lines_.size() ? line_ + 1 : lines_.size());
  }

  bool peek_is(const std::string& word) {
    skip_empty();
    return line_ < lines_.size() && lines_[line_][word_] == word;
  }

  Token next() {
    skip_empty();
    if (line_ >= lines_.size()) fail(static_cast<int>(lines_.size()), "unexpected end of file");
    return {lines_[line_][word_++], static_cast<int>(line_) + 1};
  }

  void expect(const std::string& word) {
    const Token token = next();
    if (token.text != word) fail(token.line, "expected '" + word + "', found '" + token.text + "'");
  }

  // The rest of the current line as a name ("JOINT Left Arm" names "Left Arm"); a trailing "{" on
  // the same line is left for the caller.
  std::string name_after(const Token& keyword) {
    std::string name;
    if (line_ < lines_.size() && static_cast<int>(line_) + 1 == keyword.line) {
      auto& tokens = lines_[line_];
      while (word_ < tokens.size() && !(word_ + 1 == tokens.size() && tokens[word_] == "{")) {
        if (!name.empty()) name += ' ';
        name += tokens[word_++];
      }
    }
    if (name.empty()) fail(keyword.line, keyword.text + " without a name");
    return name;
  }

  double number(const Token& token) const {
    char* end = nullptr;
    const double value = std::strtod(token.text.c_str(), &end);
    if (end == token.text.c_str() || *end != '\0') fail(token.line, "'" + token.text + "' is not a number");
    if (!std::isfinite(value)) fail(token.line, "'" + token.text + "' is not a finite number");
    return value;
  }

  Vec3 offset() {
    expect("OFFSET");
    Vec3 v;
    v.x = number(next());
    v.y = number(next());
    v.z = number(next());
    return v;
  }

  // `keyword` is the ROOT or JOINT token just read.
  void parse_joint(BvhMotion& motion, int parent, const Token& keyword) {
    BvhJoint joint;
    joint.name = name_after(keyword);
    joint.parent = parent;
    if (!names_.emplace(joint.name, static_cast<int>(motion.joints.size())).second)
      fail(keyword.line, "joint name '" + joint.name + "' is used twice");
    expect("{");
    joint.offset = offset();
    const Token channels_keyword = next();
    if (channels_keyword.text != "CHANNELS")
      fail(channels_keyword.line, "expected 'CHANNELS' in joint '" + joint.name + "', found '" + channels_keyword.text + "'");
    const Token count_token = next();
    const double count = number(count_token);
    if (count != std::floor(count) || count < 0 || count > kMaxChannelsPerJoint)
      fail(count_token.line, "channel count must be a whole number from 0 to 6, got '" + count_token.text + "'");
    for (int c = 0; c < static_cast<int>(count); ++c) {
      const Token name = next();
      int found = -1;
      for (size_t k = 0; k < kChannelNames.size(); ++k)
        if (name.text == kChannelNames[k]) found = static_cast<int>(k);
      if (found < 0) fail(name.line, "unknown channel '" + name.text + "' (expected X/Y/Z position or rotation)");
      const auto channel = static_cast<BvhChannel>(found);
      for (BvhChannel seen : joint.channels)
        if (seen == channel) fail(name.line, "channel '" + name.text + "' listed twice in joint '" + joint.name + "'");
      joint.channels.push_back(channel);
    }
    const int index = static_cast<int>(motion.joints.size());
    motion.joints.push_back(joint);
    while (true) {
      const Token token = next();
      if (token.text == "}") return;
      if (token.text == "JOINT") {
        parse_joint(motion, index, token);
      } else if (token.text == "End") {
        expect("Site");
        if (motion.joints[index].has_end_site) fail(token.line, "joint '" + joint.name + "' has two End Sites");
        expect("{");
        motion.joints[index].end_site = offset();
        motion.joints[index].has_end_site = true;
        expect("}");
      } else {
        fail(token.line, "expected JOINT, End Site or '}' in joint '" + joint.name + "', found '" + token.text + "'");
      }
    }
  }

  void parse_frames(BvhMotion& motion, int64_t frames, int time_line) {
    const int64_t channels = motion.channel_count();
    // Values are appended as lines prove valid, so a bogus frame count cannot cause a huge allocation.
    std::vector<float> values;
    if (word_ < lines_[line_].size()) fail(time_line, "unexpected text after the frame time");
    ++line_;  // frame data starts on the line after "Frame Time:"
    word_ = 0;
    int64_t frame = 0;
    for (; line_ < lines_.size(); ++line_) {
      const auto& tokens = lines_[line_];
      if (tokens.empty()) continue;
      const int line_number = static_cast<int>(line_) + 1;
      if (frame == frames) {
        ++motion.ignored_frame_lines;
        continue;
      }
      if (static_cast<int64_t>(tokens.size()) != channels)
        fail(line_number, "frame " + std::to_string(frame) + " has " + std::to_string(tokens.size()) +
                              " values, the hierarchy has " + std::to_string(channels) + " channels");
      for (int64_t c = 0; c < channels; ++c) {
        const Token token{tokens[static_cast<size_t>(c)], line_number};
        const auto value = static_cast<float>(number(token));
        if (!std::isfinite(value)) fail(line_number, "'" + token.text + "' is too large for a channel value");
        values.push_back(value);
      }
      ++frame;
    }
    if (frame < frames && channels > 0)
      fail(static_cast<int>(lines_.size()),
           "file ends after " + std::to_string(frame) + " of " + std::to_string(frames) + " frames");
    motion.channel_values = FloatArray({frames, channels}, std::move(values));
  }

  const std::string& source_;
  std::vector<std::vector<std::string>> lines_;
  size_t line_ = 0, word_ = 0;
  std::map<std::string, int> names_;
};

// ---- writing ---------------------------------------------------------------------------------

std::string format_number(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6f", value);
  return buffer;
}

std::string format_vec3(const Vec3& v) { return format_number(v.x) + " " + format_number(v.y) + " " + format_number(v.z); }

void write_joint(std::ostringstream& out, const BvhMotion& motion, const std::vector<std::vector<int>>& children, int index,
                 int depth) {
  const BvhJoint& joint = motion.joints[static_cast<size_t>(index)];
  const std::string indent(static_cast<size_t>(depth), '\t');
  out << indent << (joint.parent < 0 ? "ROOT " : "JOINT ") << joint.name << "\n" << indent << "{\n";
  out << indent << "\tOFFSET " << format_vec3(joint.offset) << "\n";
  out << indent << "\tCHANNELS " << joint.channels.size();
  for (BvhChannel channel : joint.channels) out << ' ' << kChannelNames[static_cast<size_t>(channel)];
  out << "\n";
  for (int child : children[static_cast<size_t>(index)]) write_joint(out, motion, children, child, depth + 1);
  if (joint.has_end_site)
    out << indent << "\tEnd Site\n"
        << indent << "\t{\n"
        << indent << "\t\tOFFSET " << format_vec3(joint.end_site) << "\n"
        << indent << "\t}\n";
  out << indent << "}\n";
}

// ---- joint positions -> rig ------------------------------------------------------------------

// Euler order of a joint whose rotation aims along `bone` at rest: the bone's own axis in the middle,
// so the angles stay far from gimbal lock for the twist-free rotations written here.
std::string euler_order_around(const Vec3& bone) {
  const double ax = std::abs(bone.x), ay = std::abs(bone.y), az = std::abs(bone.z);
  if (ax >= ay && ax >= az) return "ZXY";
  if (ay >= az) return "ZYX";
  return "YZX";
}

std::vector<BvhChannel> rotation_channels(const std::string& order) {
  std::vector<BvhChannel> channels;
  for (char axis : order) channels.push_back(static_cast<BvhChannel>(static_cast<int>(BvhChannel::x_rotation) + (axis - 'X')));
  return channels;
}

// One joint of the rig being built, with what it needs to pose itself on each frame.
struct RigJoint {
  int skeleton_joint = -1;  // -1 for a zero-length branch joint
  int aimed = -1;           // the skeleton joint this joint's rotation points at, -1 for a leaf
  bool translates = false;  // has position channels: the root, and the child end of a stretching bone
  std::string euler_order;
};

class RigBuilder {
 public:
  RigBuilder(const Skeleton& skeleton, const FloatArray& joints) : skeleton_(skeleton), joints_(joints) {
    const int count = skeleton.joint_count();
    children_.resize(static_cast<size_t>(count));
    for (int j = 0; j < count; ++j)
      if (skeleton.parents[static_cast<size_t>(j)] >= 0)
        children_[static_cast<size_t>(skeleton.parents[static_cast<size_t>(j)])].push_back(j);
    mean_lengths_.assign(static_cast<size_t>(count), 0.0);
    stretches_.assign(static_cast<size_t>(count), false);
    const int64_t frames = joints.dim(0);
    for (int j = 0; j < count; ++j) {
      const int parent = skeleton.parents[static_cast<size_t>(j)];
      if (parent < 0) continue;
      std::vector<double> lengths(static_cast<size_t>(frames));
      double sum = 0.0;
      for (int64_t f = 0; f < frames; ++f) sum += lengths[static_cast<size_t>(f)] = norm(position(f, j) - position(f, parent));
      const double mean = sum / static_cast<double>(frames);
      mean_lengths_[static_cast<size_t>(j)] = mean;
      for (double length : lengths)
        if (std::abs(length - mean) > kRigidBoneTolerance * mean) stretches_[static_cast<size_t>(j)] = true;
    }
  }

  BvhMotion build(double fps) {
    const int root = 0;
    emit(root, -1, {});
    motion_.frame_time = 1.0 / fps;
    pose_all_frames();
    return std::move(motion_);
  }

 private:
  Vec3 position(int64_t frame, int joint) const {
    const float* p = &joints_.data[static_cast<size_t>((frame * skeleton_.joint_count() + joint) * 3)];
    return {p[0], p[1], p[2]};
  }

  Vec3 rest_offset(int joint) const {
    return skeleton_.raw_offsets[static_cast<size_t>(joint)] * mean_lengths_[static_cast<size_t>(joint)];
  }

  // Adds a joint of the rig; returns its index.
  int add(const std::string& name, int parent, const Vec3& offset, int skeleton_joint, int aimed) {
    BvhJoint joint;
    joint.name = name;
    joint.parent = parent;
    joint.offset = offset;
    RigJoint rig;
    rig.skeleton_joint = skeleton_joint;
    rig.aimed = aimed;
    rig.translates = parent < 0 || (skeleton_joint >= 0 && stretches_[static_cast<size_t>(skeleton_joint)]);
    if (rig.translates) joint.channels = {BvhChannel::x_position, BvhChannel::y_position, BvhChannel::z_position};
    if (parent < 0) {
      rig.euler_order = "YXZ";  // heading first: the root turns freely about Y
    } else {
      rig.euler_order = euler_order_around(aimed >= 0 ? skeleton_.raw_offsets[static_cast<size_t>(aimed)] : offset);
    }
    for (BvhChannel channel : rotation_channels(rig.euler_order)) joint.channels.push_back(channel);
    if (aimed < 0) {
      joint.has_end_site = true;
      joint.end_site = offset * kEndSiteFraction;
    }
    motion_.joints.push_back(joint);
    rig_.push_back(rig);
    return static_cast<int>(motion_.joints.size()) - 1;
  }

  // Adds skeleton joint `joint` under rig joint `parent`, then its subtree, in depth-first order (the
  // order BVH files list joints and their channels).
  void emit(int joint, int parent, const Vec3& offset) {
    const auto& kids = children_[static_cast<size_t>(joint)];
    int primary = -1;
    for (int child : kids)
      if (primary < 0 ||
          skeleton_.raw_offsets[static_cast<size_t>(child)].y > skeleton_.raw_offsets[static_cast<size_t>(primary)].y)
        primary = child;
    const std::string& name = skeleton_.joint_names[static_cast<size_t>(joint)];
    const int self = add(name, parent, offset, joint, primary);
    for (int child : kids) {
      if (child == primary) {
        emit(child, self, rest_offset(child));
      } else {
        const int branch = add(name + "_to_" + skeleton_.joint_names[static_cast<size_t>(child)], self, {}, -1, child);
        emit(child, branch, rest_offset(child));
      }
    }
  }

  // Heading of the body on a frame: rotation about Y taking +Z to the facing direction, which is
  // up x (right - left) over hips and shoulders (the format's facing rule, consistent signs).
  Quat heading(int64_t frame) const {
    const auto& face = skeleton_.face_joints;  // right hip, left hip, right shoulder, left shoulder
    const Vec3 across =
        (position(frame, face[0]) - position(frame, face[1])) + (position(frame, face[2]) - position(frame, face[3]));
    const double angle = std::atan2(across.z, -across.x);
    return from_axis_angle({0.0, 1.0, 0.0}, angle);
  }

  void pose_all_frames() {
    const int64_t frames = joints_.dim(0);
    const int64_t channels = motion_.channel_count();
    motion_.channel_values = FloatArray({frames, channels});
    std::vector<Quat> world(rig_.size());
    std::vector<Vec3> placed(rig_.size());
    for (int64_t f = 0; f < frames; ++f) {
      float* row = &motion_.channel_values.data[static_cast<size_t>(f * channels)];
      int column = 0;
      for (size_t r = 0; r < rig_.size(); ++r) {
        const BvhJoint& joint = motion_.joints[r];
        const RigJoint& rig = rig_[r];
        const bool is_root = joint.parent < 0;
        const Quat parent_world = is_root ? heading(f) : world[static_cast<size_t>(joint.parent)];
        const Vec3 parent_placed = is_root ? Vec3{} : placed[static_cast<size_t>(joint.parent)];
        // A translating joint goes exactly to its position (in the parent's frame, along the bone's rest
        // direction since the parent aims it); the others sit at their OFFSET.
        const Vec3 translation = !rig.translates ? joint.offset
                                 : is_root       ? position(f, rig.skeleton_joint)
                                                 : rotate(inverse(parent_world), position(f, rig.skeleton_joint) - parent_placed);
        placed[r] = is_root ? translation : parent_placed + rotate(parent_world, translation);
        Quat local = Quat::identity();
        if (rig.aimed >= 0) {
          // The smallest rotation, in the parent's frame, taking the rest direction onto the target.
          const Vec3 target = rotate(inverse(parent_world), position(f, rig.aimed) - placed[r]);
          local = between(skeleton_.raw_offsets[static_cast<size_t>(rig.aimed)], target);
        }
        if (is_root) local = parent_world * local;  // the heading is part of the root's own rotation
        world[r] = is_root ? local : parent_world * local;
        if (rig.translates)
          for (double value : {translation.x, translation.y, translation.z}) row[column++] = static_cast<float>(value);
        for (double angle : to_euler(local, rig.euler_order)) row[column++] = static_cast<float>(angle);
      }
    }
  }

  const Skeleton& skeleton_;
  const FloatArray& joints_;
  std::vector<std::vector<int>> children_;
  std::vector<double> mean_lengths_;
  std::vector<bool> stretches_;  // per skeleton joint: its bone's length varies beyond kRigidBoneTolerance
  BvhMotion motion_;
  std::vector<RigJoint> rig_;
};

}  // namespace

int BvhMotion::channel_count() const {
  int count = 0;
  for (const BvhJoint& joint : joints) count += static_cast<int>(joint.channels.size());
  return count;
}

int BvhMotion::find_joint(const std::string& name) const {
  for (size_t j = 0; j < joints.size(); ++j)
    if (joints[j].name == name) return static_cast<int>(j);
  return -1;
}

BvhMotion parse_bvh(const std::string& text, const std::string& source) { return BvhParser(text, source).parse(); }

BvhMotion read_bvh(const std::string& path) { return parse_bvh(detail::read_file_bytes(path, "BVH"), path); }

FloatArray bvh_world_positions(const BvhMotion& motion) {
  const int64_t frames = motion.frame_count();
  const auto joint_count = static_cast<int64_t>(motion.joints.size());
  const int64_t channels = motion.channel_count();
  FloatArray out({frames, joint_count, 3});
  std::vector<Quat> world(motion.joints.size());
  std::vector<Vec3> placed(motion.joints.size());
  for (int64_t f = 0; f < frames; ++f) {
    const float* row = &motion.channel_values.data[static_cast<size_t>(f * channels)];
    for (size_t j = 0; j < motion.joints.size(); ++j) {
      const BvhJoint& joint = motion.joints[j];
      Vec3 translation = joint.offset;
      Quat local = Quat::identity();
      for (BvhChannel channel : joint.channels) {
        const double value = *row++;
        if (is_rotation(channel)) local = local * from_axis_angle(unit_axis(axis_of(channel)), value * kRadiansPerDegree);
        else set_axis(translation, axis_of(channel), value);
      }
      if (joint.parent < 0) {
        placed[j] = translation;
        world[j] = local;
      } else {
        const auto parent = static_cast<size_t>(joint.parent);
        placed[j] = placed[parent] + rotate(world[parent], translation);
        world[j] = world[parent] * local;
      }
      float* p = &out.data[static_cast<size_t>((f * joint_count + static_cast<int64_t>(j)) * 3)];
      p[0] = static_cast<float>(placed[j].x);
      p[1] = static_cast<float>(placed[j].y);
      p[2] = static_cast<float>(placed[j].z);
    }
  }
  return out;
}

std::string encode_bvh(const BvhMotion& motion) {
  if (motion.joints.empty()) throw std::invalid_argument("a BVH motion needs at least one joint");
  if (!(motion.frame_time > 0.0)) throw std::invalid_argument("BVH frame time must be positive");
  const int64_t channels = motion.channel_count();
  if (motion.channel_values.shape != std::vector<int64_t>{motion.frame_count(), channels})
    throw std::invalid_argument("BVH channel values must have shape (frames, " + std::to_string(channels) + "), got " +
                                motion.channel_values.shape_string());
  // Channel columns follow the file's depth-first joint order, so the joints must be in that order.
  std::vector<std::vector<int>> children(motion.joints.size());
  std::vector<int> roots;
  for (size_t j = 0; j < motion.joints.size(); ++j) {
    const int parent = motion.joints[j].parent;
    if (parent >= static_cast<int>(j)) throw std::invalid_argument("BVH joints must list parents before children");
    (parent < 0 ? roots : children[static_cast<size_t>(parent)]).push_back(static_cast<int>(j));
  }
  std::vector<int> order;
  std::vector<int> stack(roots.rbegin(), roots.rend());
  while (!stack.empty()) {
    const int j = stack.back();
    stack.pop_back();
    order.push_back(j);
    stack.insert(stack.end(), children[static_cast<size_t>(j)].rbegin(), children[static_cast<size_t>(j)].rend());
  }
  for (size_t i = 0; i < order.size(); ++i)
    if (order[i] != static_cast<int>(i))
      throw std::invalid_argument("BVH joints must be listed depth-first, as the file lists them");

  std::ostringstream out;
  out << "HIERARCHY\n";
  for (int root : roots) write_joint(out, motion, children, root, 0);
  char frame_time[64];
  std::snprintf(frame_time, sizeof frame_time, "%.9g", motion.frame_time);
  out << "MOTION\nFrames: " << motion.frame_count() << "\nFrame Time: " << frame_time << "\n";
  for (int64_t f = 0; f < motion.frame_count(); ++f) {
    for (int64_t c = 0; c < channels; ++c) {
      if (c) out << ' ';
      out << format_number(motion.channel_values.data[static_cast<size_t>(f * channels + c)]);
    }
    out << "\n";
  }
  return out.str();
}

void write_bvh(const std::string& path, const BvhMotion& motion) { detail::write_file_bytes(path, encode_bvh(motion), "BVH"); }

BvhMotion bvh_from_joints(const FloatArray& joints, double fps, const std::string& skeleton_name) {
  const Skeleton& skeleton = skeleton_by_name(skeleton_name);
  if (joints.ndim() != 3 || joints.dim(1) != skeleton.joint_count() || joints.dim(2) != 3)
    throw std::invalid_argument("joints must have shape (frames, " + std::to_string(skeleton.joint_count()) +
                                ", 3) for skeleton '" + skeleton_name + "', got " + joints.shape_string());
  if (joints.dim(0) < 1) throw std::invalid_argument("joints must hold at least one frame");
  for (float value : joints.data)
    if (!std::isfinite(value)) throw std::invalid_argument("joints hold NaN or infinite values");
  if (!(fps > 0.0) || !std::isfinite(fps)) throw std::invalid_argument("fps must be a positive number");
  return RigBuilder(skeleton, joints).build(fps);
}

}  // namespace flowmotion
