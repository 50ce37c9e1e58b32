// Per-frame, per-joint values in double precision (positions, rotations) and the checks that turn a
// caller's float32 FloatArray into one, with messages that name the argument and what is wrong.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "flowmotion/motion/array.hpp"
#include "flowmotion/motion/quaternion.hpp"

namespace flowmotion {

// F frames x J joints, frame-major: at(f, j) is values[f * J + j].
template <class T>
struct PerJoint {
  int64_t frames = 0;
  int64_t joints = 0;
  std::vector<T> values;

  PerJoint() = default;
  PerJoint(int64_t frame_count, int64_t joint_count)
      : frames(frame_count), joints(joint_count), values(static_cast<size_t>(frame_count * joint_count)) {}
  T& at(int64_t f, int64_t j) { return values[static_cast<size_t>(f * joints + j)]; }
  const T& at(int64_t f, int64_t j) const { return values[static_cast<size_t>(f * joints + j)]; }
};

using Positions = PerJoint<Vec3>;  // [F, J] points
using Rotations = PerJoint<Quat>;  // [F, J] quaternions

// Throws std::invalid_argument naming `what` unless `array` has rank `rank`.
void require_rank(const FloatArray& array, int64_t rank, const std::string& what);
// Throws std::invalid_argument naming `what` and the first bad entry when a value is NaN or infinite.
void require_finite(const FloatArray& array, const std::string& what);

// joints: [F, joint_count, 3], finite, F >= min_frames (joint_count < 0 accepts any count).
Positions positions_from_array(const FloatArray& joints, int64_t joint_count, int64_t min_frames, const std::string& what);
// rotations: [F, joint_count, 4] (w, x, y, z), finite, non-zero; normalised on the way in.
Rotations rotations_from_array(const FloatArray& rotations, int64_t joint_count, const std::string& what);
// points: [F, 3] -> F points.
std::vector<Vec3> points_from_array(const FloatArray& points, const std::string& what);

FloatArray to_array(const Positions& positions);       // [F, J, 3]
FloatArray to_array(const Rotations& rotations);       // [F, J, 4]
FloatArray to_array(const std::vector<Vec3>& points);  // [F, 3]

}  // namespace flowmotion
