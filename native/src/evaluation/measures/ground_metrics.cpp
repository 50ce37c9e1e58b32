#include "flowmotion/evaluation/measures/ground_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace flowmotion::metrics {
namespace {

void require_joints(const FloatArray& joints, const Skeleton& skeleton, int64_t min_frames, const char* what) {
  if (joints.ndim() != 3 || joints.dim(1) != skeleton.joint_count() || joints.dim(2) != 3)
    throw std::invalid_argument(std::string(what) + ": joints must be [F, " + std::to_string(skeleton.joint_count()) +
                                ", 3] for the " + skeleton.name + " skeleton, got " + joints.shape_string());
  if (joints.dim(0) < min_frames)
    throw std::invalid_argument(std::string(what) + ": needs at least " + std::to_string(min_frames) + " frames, got " +
                                std::to_string(joints.dim(0)));
  if (!std::all_of(joints.data.begin(), joints.data.end(), [](float v) { return std::isfinite(v); }))
    throw std::invalid_argument(std::string(what) + ": joints hold NaN or infinite values");
}

// Coordinate `axis` of joint j at frame f of a [F, J, 3] array.
float coordinate(const FloatArray& joints, int64_t f, int64_t j, int axis) {
  return joints.data[static_cast<size_t>((f * joints.dim(1) + j) * 3 + axis)];
}

}  // namespace

double foot_skating_ratio(const FloatArray& joints, const Skeleton& skeleton) {
  require_joints(joints, skeleton, 2, "foot_skating_ratio");
  const double step_limit = kSkatingSpeed / skeleton.fps;
  const int64_t steps = joints.dim(0) - 1;
  int64_t skating_steps = 0;
  for (int64_t f = 0; f < steps; ++f) {
    bool skating = false;
    for (int j : skeleton.contact_joints()) {
      const bool in_contact =
          coordinate(joints, f, j, 1) < kSkatingContactHeight && coordinate(joints, f + 1, j, 1) < kSkatingContactHeight;
      const double dx = coordinate(joints, f + 1, j, 0) - coordinate(joints, f, j, 0);
      const double dz = coordinate(joints, f + 1, j, 2) - coordinate(joints, f, j, 2);
      skating = skating || (in_contact && std::hypot(dx, dz) > step_limit);
    }
    skating_steps += skating ? 1 : 0;
  }
  return static_cast<double>(skating_steps) / static_cast<double>(steps);
}

FloorPenetration floor_penetration(const FloatArray& joints, const Skeleton& skeleton) {
  require_joints(joints, skeleton, 1, "floor_penetration");
  FloorPenetration result;
  for (int64_t f = 0; f < joints.dim(0); ++f) {
    double lowest = coordinate(joints, f, 0, 1);
    for (int64_t j = 1; j < joints.dim(1); ++j) lowest = std::min<double>(lowest, coordinate(joints, f, j, 1));
    const double depth = std::max(0.0, -lowest);
    result.mean_depth += depth;
    result.max_depth = std::max(result.max_depth, depth);
  }
  result.mean_depth /= static_cast<double>(joints.dim(0));
  return result;
}

}  // namespace flowmotion::metrics
