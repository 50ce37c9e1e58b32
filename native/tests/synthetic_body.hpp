// Hand-made joint motions for the evaluation tests: a standing body on the HumanML3D skeleton,
// placed and posed frame by frame.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>

#include "flowmotion/common/numbers.hpp"
#include "flowmotion/motion/array.hpp"
#include "flowmotion/motion/quaternion.hpp"

namespace flowmotion::testing {

// HumanML3D joint indices (the spec's skeleton table).
constexpr int kPelvis = 0, kLeftKnee = 4, kRightKnee = 5, kLeftAnkle = 7, kRightAnkle = 8, kLeftToe = 10, kRightToe = 11,
              kHead = 15, kLeftWrist = 20, kRightWrist = 21;

// A standing body in its own frame (x to its left, y up, z forward), HumanML3D joint order.
using Pose = std::array<Vec3, 22>;
inline Pose standing() {
  return {{{0, .95, 0},  {.1, .9, 0},    {-.1, .9, 0},    {0, 1.05, 0},   {.1, .5, 0},    {-.1, .5, 0},
           {0, 1.2, 0},  {.1, .08, 0},   {-.1, .08, 0},   {0, 1.3, 0},    {.1, .02, .12}, {-.1, .02, .12},
           {0, 1.5, 0},  {.08, 1.42, 0}, {-.08, 1.42, 0}, {0, 1.65, .02}, {.18, 1.4, 0},  {-.18, 1.4, 0},
           {.2, 1.1, 0}, {-.2, 1.1, 0},  {.2, .85, 0},    {-.2, .85, 0}}};
}

struct Placement {
  Vec3 root;             // position of the body frame's origin (y lifts the whole body)
  double heading = 0.0;  // radians, > 0 turned to the left
  Pose pose = standing();
};

// [frames, 22, 3]: world = root + R_y(heading) * body position of placement(f).
inline FloatArray motion(int64_t frames, const std::function<Placement(int64_t)>& placement) {
  FloatArray joints({frames, 22, 3});
  for (int64_t f = 0; f < frames; ++f) {
    const Placement p = placement(f);
    const double c = std::cos(p.heading), s = std::sin(p.heading);
    for (int j = 0; j < 22; ++j) {
      const Vec3& b = p.pose[static_cast<size_t>(j)];
      float* out = &joints.data[static_cast<size_t>((f * 22 + j) * 3)];
      out[0] = static_cast<float>(p.root.x + b.x * c + b.z * s);
      out[1] = static_cast<float>(p.root.y + b.y);
      out[2] = static_cast<float>(p.root.z - b.x * s + b.z * c);
    }
  }
  return joints;
}

// 0 for the first `hold` frames, 1 for the last `hold`, linear between.
inline double ramp(int64_t f, int64_t frames, int64_t hold) {
  return std::clamp(static_cast<double>(f - hold) / static_cast<double>(frames - 1 - 2 * hold), 0.0, 1.0);
}

// `count` smooth bumps 0 -> 1 -> 0 over frames [0, frames): (1 - cos) / 2 of count periods.
inline double bumps(int64_t f, int64_t frames, int count) {
  return 0.5 * (1.0 - std::cos(2.0 * kPi * count * static_cast<double>(f) / static_cast<double>(frames - 1)));
}

}  // namespace flowmotion::testing
