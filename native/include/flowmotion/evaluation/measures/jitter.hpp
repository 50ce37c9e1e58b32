// Jitter of a motion: how much its joints' jerk (third time derivative) moves, in m/s^3.
#pragma once

#include "flowmotion/motion/array.hpp"

namespace flowmotion {

// joints: [F, J, 3], F >= 4, fps > 0. The third finite difference of every joint position times
// fps^3, its Euclidean norm averaged over joints and the F-3 frames.
double mean_jitter(const FloatArray& joints, double fps);

}  // namespace flowmotion
