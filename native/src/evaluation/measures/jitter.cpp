#include "flowmotion/evaluation/measures/jitter.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "flowmotion/motion/motion_arrays.hpp"

namespace flowmotion {

namespace {
// A third difference spans four frames.
constexpr int64_t kMinJitterFrames = 4;
}  // namespace

double mean_jitter(const FloatArray& joints, double fps) {
  if (!std::isfinite(fps) || fps <= 0.0) throw std::invalid_argument("fps must be a positive number, got " + std::to_string(fps));
  const Positions p = positions_from_array(joints, -1, kMinJitterFrames, "joints");
  if (p.joints == 0) throw std::invalid_argument("joints must hold at least one joint, got shape " + joints.shape_string());
  const double fps_cubed = fps * fps * fps;
  double total = 0.0;
  for (int64_t f = 0; f + 3 < p.frames; ++f)
    for (int64_t j = 0; j < p.joints; ++j) {
      const Vec3 third = p.at(f + 3, j) - 3.0 * p.at(f + 2, j) + 3.0 * p.at(f + 1, j) - p.at(f, j);
      total += norm(third) * fps_cubed;
    }
  const double samples = static_cast<double>(p.frames - 3) * static_cast<double>(p.joints);
  return total / samples;
}

}  // namespace flowmotion
