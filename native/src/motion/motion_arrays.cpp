#include "flowmotion/motion/motion_arrays.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <tuple>

namespace flowmotion {

namespace {

// Throws unless `array` is [F, joint_count, width] (joint_count < 0: any) with F >= min_frames.
void require_per_joint_shape(const FloatArray& array, int64_t joint_count, int64_t width, int64_t min_frames,
                             const std::string& what) {
  const std::string expected =
      "(frames, " + (joint_count < 0 ? std::string("joints") : std::to_string(joint_count)) + ", " + std::to_string(width) + ")";
  if (array.ndim() != 3 || array.dim(2) != width || (joint_count >= 0 && array.dim(1) != joint_count))
    throw std::invalid_argument(what + " must have shape " + expected + ", got " + array.shape_string());
  if (array.dim(0) < min_frames)
    throw std::invalid_argument(what + " needs at least " + std::to_string(min_frames) + " frame" + (min_frames == 1 ? "" : "s") +
                                ", got " + std::to_string(array.dim(0)));
  require_finite(array, what);
}

std::array<double, 3> components(const Vec3& v) { return {v.x, v.y, v.z}; }
std::array<double, 4> components(const Quat& q) { return {q.w, q.x, q.y, q.z}; }

// [F, J] values -> [F, J, components] float32.
template <class T>
FloatArray flatten(const PerJoint<T>& per_joint) {
  constexpr size_t width = std::tuple_size<decltype(components(T{}))>::value;
  FloatArray out({per_joint.frames, per_joint.joints, static_cast<int64_t>(width)});
  for (size_t i = 0; i < per_joint.values.size(); ++i) {
    const auto values = components(per_joint.values[i]);
    for (size_t k = 0; k < width; ++k) out.data[width * i + k] = static_cast<float>(values[k]);
  }
  return out;
}

}  // namespace

void require_rank(const FloatArray& array, int64_t rank, const std::string& what) {
  if (array.ndim() != rank)
    throw std::invalid_argument(what + " must have " + std::to_string(rank) + " dimension" + (rank == 1 ? "" : "s") +
                                ", got shape " + array.shape_string());
}

void require_finite(const FloatArray& array, const std::string& what) {
  for (size_t i = 0; i < array.data.size(); ++i)
    if (!std::isfinite(array.data[i]))
      throw std::invalid_argument(what + " holds a " + (std::isnan(array.data[i]) ? "NaN" : "infinite") + " value (flat index " +
                                  std::to_string(i) + " of shape " + array.shape_string() + ")");
}

Positions positions_from_array(const FloatArray& joints, int64_t joint_count, int64_t min_frames, const std::string& what) {
  require_per_joint_shape(joints, joint_count, 3, min_frames, what);
  Positions out(joints.dim(0), joints.dim(1));
  for (size_t i = 0; i < out.values.size(); ++i)
    out.values[i] = {joints.data[3 * i], joints.data[3 * i + 1], joints.data[3 * i + 2]};
  return out;
}

Rotations rotations_from_array(const FloatArray& rotations, int64_t joint_count, const std::string& what) {
  require_per_joint_shape(rotations, joint_count, 4, 1, what);
  Rotations out(rotations.dim(0), rotations.dim(1));
  for (size_t i = 0; i < out.values.size(); ++i) {
    const float* q = &rotations.data[4 * i];
    const Quat raw{q[0], q[1], q[2], q[3]};
    if (!(norm(raw) > 0.0))
      throw std::invalid_argument(what + " holds a zero quaternion at frame " +
                                  std::to_string(static_cast<int64_t>(i) / out.joints) + ", joint " +
                                  std::to_string(static_cast<int64_t>(i) % out.joints));
    out.values[i] = normalized(raw);
  }
  return out;
}

std::vector<Vec3> points_from_array(const FloatArray& points, const std::string& what) {
  if (points.ndim() != 2 || points.dim(1) != 3)
    throw std::invalid_argument(what + " must have shape (frames, 3), got " + points.shape_string());
  require_finite(points, what);
  std::vector<Vec3> out(static_cast<size_t>(points.dim(0)));
  for (size_t i = 0; i < out.size(); ++i) out[i] = {points.data[3 * i], points.data[3 * i + 1], points.data[3 * i + 2]};
  return out;
}

FloatArray to_array(const Positions& positions) { return flatten(positions); }

FloatArray to_array(const Rotations& rotations) { return flatten(rotations); }

FloatArray to_array(const std::vector<Vec3>& points) {
  Positions as_one_joint(static_cast<int64_t>(points.size()), 1);
  as_one_joint.values = points;
  FloatArray out = to_array(as_one_joint);
  out.shape = {static_cast<int64_t>(points.size()), 3};
  return out;
}

}  // namespace flowmotion
