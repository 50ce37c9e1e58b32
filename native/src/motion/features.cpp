#include "flowmotion/motion/features.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "flowmotion/motion/kinematics.hpp"
#include "flowmotion/motion/motion_arrays.hpp"

namespace flowmotion {

namespace {

// Velocities need two frames: F frames give F-1 feature vectors.
constexpr int64_t kMinExtractFrames = 2;

const Vec3 kUp{0.0, 1.0, 0.0};
const Vec3 kForward{0.0, 0.0, 1.0};

double bone_length(const Positions& p, const Skeleton& s, int joint) {
  return norm(p.at(0, joint) - p.at(0, s.parents[static_cast<size_t>(joint)]));
}

// Step 1: retarget onto the skeleton's target offsets, scaling the root path by the leg ratio.
Positions uniform_skeleton(const Positions& p, const Skeleton& s) {
  const auto& legs = s.leg_joints;
  const double source_leg = bone_length(p, s, legs[0]) + bone_length(p, s, legs[1]);
  if (!(source_leg > 0.0))
    throw std::invalid_argument("joints: the leg bones (to joints " + std::to_string(legs[0]) + " and " +
                                std::to_string(legs[1]) +
                                ") have zero length in frame 0, so the motion cannot be scaled to the '" + s.name + "' skeleton");
  const double target_leg =
      norm(s.target_offsets[static_cast<size_t>(legs[0])]) + norm(s.target_offsets[static_cast<size_t>(legs[1])]);
  const double scale = target_leg / source_leg;
  std::vector<Vec3> root(static_cast<size_t>(p.frames));
  for (int64_t f = 0; f < p.frames; ++f) root[static_cast<size_t>(f)] = p.at(f, 0) * scale;
  return forward_kinematics(inverse_kinematics(p, s, false), root, s, s.target_offsets);
}

// Steps 2-4: lowest point on y = 0, frame 0's root above the origin, frame 0 facing +Z.
void normalise_placement(Positions& p, const Skeleton& s) {
  double floor = std::numeric_limits<double>::infinity();
  for (const Vec3& v : p.values) floor = std::min(floor, v.y);
  const Vec3 start{p.at(0, 0).x, floor, p.at(0, 0).z};
  for (Vec3& v : p.values) v -= start;
  // Here the reference takes both terms as right minus left (face[0] - face[1], face[2] - face[3]).
  const auto& face = s.face_joints;
  const Vec3 across = (p.at(0, face[0]) - p.at(0, face[1])) + (p.at(0, face[2]) - p.at(0, face[3]));
  const Quat to_front = between(normalized(cross(kUp, normalized(across))), kForward);
  for (Vec3& v : p.values) v = rotate(to_front, v);
}

// Feature frame f, joint j: the frame's root x and z removed, then turned by the root rotation.
Vec3 rotation_invariant(const Positions& p, const Quat& root, int64_t f, int64_t j) {
  const Vec3& pelvis = p.at(f, 0);
  return rotate(root, p.at(f, j) - Vec3{pelvis.x, 0.0, pelvis.z});
}

void store(const Vec3& v, float* out) {
  out[0] = static_cast<float>(v.x);
  out[1] = static_cast<float>(v.y);
  out[2] = static_cast<float>(v.z);
}

void require_features(const FloatArray& features, const Skeleton& s) {
  if (features.ndim() != 2 || features.dim(1) != s.feature_dim())
    throw std::invalid_argument("features must have shape (frames, " + std::to_string(s.feature_dim()) + ") for the '" + s.name +
                                "' skeleton, got " + features.shape_string());
  if (features.dim(0) < 1) throw std::invalid_argument("features hold no frame (shape " + features.shape_string() + ")");
  require_finite(features, "features");
}

struct RootTrack {
  std::vector<Quat> rotations;  // r[t] = (cos a, 0, sin a, 0)
  std::vector<Vec3> positions;
};

// features: [T, dim], checked -> root rotation and position per frame (spec: recovery steps 1, 2).
RootTrack recover_root(const FloatArray& features, const Skeleton& s) {
  require_features(features, s);
  const int64_t frames = features.dim(0), dim = features.dim(1);
  const FeatureLayout& l = s.layout;
  RootTrack track;
  track.rotations.resize(static_cast<size_t>(frames));
  track.positions.resize(static_cast<size_t>(frames));
  double angle = 0.0;
  Vec3 position;
  Quat r = Quat::identity();
  for (int64_t t = 0; t < frames; ++t) {
    const float* row = &features.data[static_cast<size_t>(t * dim)];
    if (t > 0) {
      const float* previous = row - dim;
      angle += previous[l.angular_velocity];
      r = {std::cos(angle), 0.0, std::sin(angle), 0.0};
      position += rotate(inverse(r), Vec3{previous[l.linear_velocity], 0.0, previous[l.linear_velocity + 1]});
    }
    track.rotations[static_cast<size_t>(t)] = r;
    track.positions[static_cast<size_t>(t)] = {position.x, row[l.root_height], position.z};
  }
  return track;
}

}  // namespace

FloatArray extract_features(const FloatArray& joints, const Skeleton& s) {
  Positions p = uniform_skeleton(positions_from_array(joints, s.joint_count(), kMinExtractFrames, "joints"), s);
  normalise_placement(p, s);
  const Rotations local = inverse_kinematics(p, s, true);
  const FeatureLayout& l = s.layout;
  const int64_t frames = p.frames - 1, joint_count = p.joints;
  const std::array<int, 4> contact_joints = s.contact_joints();
  FloatArray out({frames, static_cast<int64_t>(l.dim)});
  for (int64_t f = 0; f < frames; ++f) {
    float* row = &out.data[static_cast<size_t>(f * l.dim)];
    const Quat& r = local.at(f, 0);
    const Quat& r_next = local.at(f + 1, 0);
    const Quat turn = r_next * inverse(r);
    // As in the reference, no sign fix: where the facing crosses -Z, between() flips r's sign, turn.w
    // goes negative and this entry (and hence the recovered heading) is off; part of the format.
    row[l.angular_velocity] = static_cast<float>(std::asin(std::clamp(turn.y, -1.0, 1.0)));
    // Quirk: the root velocity is turned by r[f+1], the joint velocities below by r[f].
    const Vec3 root_velocity = rotate(r_next, p.at(f + 1, 0) - p.at(f, 0));
    row[l.linear_velocity] = static_cast<float>(root_velocity.x);
    row[l.linear_velocity + 1] = static_cast<float>(root_velocity.z);
    row[l.root_height] = static_cast<float>(p.at(f, 0).y);
    for (int64_t j = 1; j < joint_count; ++j) {
      store(rotation_invariant(p, r, f, j), row + l.ric + 3 * (j - 1));
      const SixD six = to_6d(local.at(f, j));
      std::transform(six.begin(), six.end(), row + l.rotations + 6 * (j - 1), [](double v) { return static_cast<float>(v); });
    }
    for (int64_t j = 0; j < joint_count; ++j) store(rotate(r, p.at(f + 1, j) - p.at(f, j)), row + l.velocities + 3 * j);
    for (size_t c = 0; c < contact_joints.size(); ++c) {
      const Vec3 step = p.at(f + 1, contact_joints[c]) - p.at(f, contact_joints[c]);
      row[l.contacts + static_cast<int>(c)] = dot(step, step) < s.contact_threshold ? 1.0f : 0.0f;
    }
  }
  return out;
}

FloatArray recover_joints(const FloatArray& features, const Skeleton& s) {
  const RootTrack root = recover_root(features, s);
  const int64_t frames = features.dim(0), dim = features.dim(1);
  Positions p(frames, s.joint_count());
  for (int64_t t = 0; t < frames; ++t) {
    const float* ric = &features.data[static_cast<size_t>(t * dim + s.layout.ric)];
    const Vec3& root_position = root.positions[static_cast<size_t>(t)];
    const Quat unturn = inverse(root.rotations[static_cast<size_t>(t)]);
    p.at(t, 0) = root_position;
    for (int64_t j = 1; j < p.joints; ++j) {
      const float* v = ric + 3 * (j - 1);
      p.at(t, j) = rotate(unturn, Vec3{v[0], v[1], v[2]}) + Vec3{root_position.x, 0.0, root_position.z};
    }
  }
  return to_array(p);
}

RecoveredRotations recover_rotations(const FloatArray& features, const Skeleton& s) {
  const RootTrack root = recover_root(features, s);
  const int64_t frames = features.dim(0), dim = features.dim(1);
  Rotations local(frames, s.joint_count());
  for (int64_t t = 0; t < frames; ++t) {
    local.at(t, 0) = root.rotations[static_cast<size_t>(t)];
    const float* rotations = &features.data[static_cast<size_t>(t * dim + s.layout.rotations)];
    for (int64_t j = 1; j < local.joints; ++j) {
      const float* v = rotations + 6 * (j - 1);
      try {
        local.at(t, j) = from_6d({v[0], v[1], v[2], v[3], v[4], v[5]});
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("features: frame " + std::to_string(t) + ", joint " + std::to_string(j) + " (" +
                                    s.joint_names[static_cast<size_t>(j)] + "): " + e.what());
      }
    }
  }
  return {to_array(local), to_array(root.positions), to_array(forward_kinematics(local, root.positions, s, s.target_offsets))};
}

}  // namespace flowmotion
