#include "flowmotion/motion/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace flowmotion {

namespace {

// The reference smooths with scipy's gaussian_filter1d(sigma=20, truncate=4, mode='nearest').
constexpr double kFacingSigmaFrames = 20.0;
constexpr double kFacingTruncateSigmas = 4.0;

const Vec3 kUp{0.0, 1.0, 0.0};
const Vec3 kForward{0.0, 0.0, 1.0};

// Gaussian weights for offsets -radius..radius, normalised to sum 1.
std::vector<double> gaussian_kernel(double sigma, int radius) {
  std::vector<double> weights(static_cast<size_t>(2 * radius + 1));
  double total = 0.0;
  for (int k = -radius; k <= radius; ++k) {
    const double w = std::exp(-0.5 * k * k / (sigma * sigma));
    weights[static_cast<size_t>(k + radius)] = w;
    total += w;
  }
  for (double& w : weights) w /= total;
  return weights;
}

// Filters each component along time; beyond the ends the edge values repeat.
std::vector<Vec3> gaussian_smooth(const std::vector<Vec3>& signal) {
  const int radius = static_cast<int>(kFacingTruncateSigmas * kFacingSigmaFrames + 0.5);
  const std::vector<double> weights = gaussian_kernel(kFacingSigmaFrames, radius);
  const int64_t last = static_cast<int64_t>(signal.size()) - 1;
  std::vector<Vec3> out(signal.size());
  for (int64_t f = 0; f <= last; ++f) {
    Vec3 sum;
    for (int k = -radius; k <= radius; ++k)
      sum += weights[static_cast<size_t>(k + radius)] * signal[static_cast<size_t>(std::clamp<int64_t>(f + k, 0, last))];
    out[static_cast<size_t>(f)] = sum;
  }
  return out;
}

void require_matching_joints(int64_t joints, const Skeleton& skeleton, const std::string& what) {
  if (joints != skeleton.joint_count())
    throw std::invalid_argument(what + " has " + std::to_string(joints) + " joints but the '" + skeleton.name +
                                "' skeleton has " + std::to_string(skeleton.joint_count()));
}

}  // namespace

std::vector<Vec3> facing_directions(const Positions& positions, const Skeleton& skeleton, bool smooth) {
  // The reference unpacks the face joints as (l_hip, r_hip, sdr_r, sdr_l) here, so the hip term is
  // face[1] - face[0] while the shoulder term is face[2] - face[3]. Kept: it is part of the format.
  const auto& face = skeleton.face_joints;
  std::vector<Vec3> forward(static_cast<size_t>(positions.frames));
  for (int64_t f = 0; f < positions.frames; ++f) {
    const Vec3 across =
        (positions.at(f, face[1]) - positions.at(f, face[0])) + (positions.at(f, face[2]) - positions.at(f, face[3]));
    forward[static_cast<size_t>(f)] = cross(kUp, normalized(across));
  }
  if (smooth) forward = gaussian_smooth(forward);
  for (Vec3& v : forward) v = normalized(v);
  return forward;
}

Rotations inverse_kinematics(const Positions& positions, const Skeleton& skeleton, bool smooth) {
  require_matching_joints(positions.joints, skeleton, "positions");
  const std::vector<Vec3> forward = facing_directions(positions, skeleton, smooth);
  Rotations local(positions.frames, positions.joints);
  for (int64_t f = 0; f < positions.frames; ++f) {
    // Frame 0's root rotation is overwritten with the identity, as the reference does.
    const Quat root = f == 0 ? Quat::identity() : between(forward[static_cast<size_t>(f)], kForward);
    local.at(f, 0) = root;
    // Quirk: every chain, the arm chains starting at spine3 included, restarts from the root rotation.
    for (const auto& chain : skeleton.chains) {
      Quat accumulated = root;
      for (size_t i = 0; i + 1 < chain.size(); ++i) {
        const int a = chain[i], b = chain[i + 1];
        const Vec3 bone = normalized(positions.at(f, b) - positions.at(f, a));
        const Quat local_b = inverse(accumulated) * between(skeleton.raw_offsets[static_cast<size_t>(b)], bone);
        local.at(f, b) = local_b;
        accumulated = accumulated * local_b;
      }
    }
  }
  return local;
}

Positions forward_kinematics(const Rotations& local, const std::vector<Vec3>& root_positions, const Skeleton& skeleton,
                             const std::vector<Vec3>& offsets) {
  require_matching_joints(local.joints, skeleton, "local rotations");
  if (static_cast<int64_t>(root_positions.size()) != local.frames)
    throw std::invalid_argument("root positions have " + std::to_string(root_positions.size()) +
                                " frames but the local rotations have " + std::to_string(local.frames));
  if (static_cast<int64_t>(offsets.size()) != local.joints)
    throw std::invalid_argument("offsets must give one vector per joint (" + std::to_string(local.joints) + "), got " +
                                std::to_string(offsets.size()));
  Positions positions(local.frames, local.joints);
  for (int64_t f = 0; f < local.frames; ++f) {
    positions.at(f, 0) = root_positions[static_cast<size_t>(f)];
    for (const auto& chain : skeleton.chains) {
      Quat accumulated = local.at(f, 0);
      for (size_t i = 1; i < chain.size(); ++i) {
        const int joint = chain[i];
        accumulated = accumulated * local.at(f, joint);
        positions.at(f, joint) = rotate(accumulated, offsets[static_cast<size_t>(joint)]) + positions.at(f, chain[i - 1]);
      }
    }
  }
  return positions;
}

FloatArray inverse_kinematics(const FloatArray& joints, const Skeleton& skeleton, bool smooth) {
  return to_array(inverse_kinematics(positions_from_array(joints, skeleton.joint_count(), 1, "joints"), skeleton, smooth));
}

FloatArray forward_kinematics(const FloatArray& local, const FloatArray& root_positions, const Skeleton& skeleton,
                              const std::vector<Vec3>& offsets) {
  const Rotations rotations = rotations_from_array(local, skeleton.joint_count(), "local rotations");
  return to_array(forward_kinematics(rotations, points_from_array(root_positions, "root positions"), skeleton,
                                     offsets.empty() ? skeleton.target_offsets : offsets));
}

}  // namespace flowmotion
