// A Gaussian low-pass filter over the frames of a motion: the generator's output smoothing.
//   y[f] = sum_k g[k] x[f + k],  g[k] ∝ exp(-k² / (2 sigma²)),  |k| <= ceil(3 sigma),  sum g = 1,
// with the ends extended by odd reflection, x[-k] = 2 x[0] - x[k] (and likewise past the last
// frame), so that constant and linearly changing channels pass unchanged and the first and last
// frames stay as they are: a motion's start and end poses and steady velocities are kept.
#pragma once

#include <cstdint>

#include "flowmotion/motion/array.hpp"

namespace flowmotion {

// motion [F, D] or [N, F, D]: channels [0, channels) filtered over F, the rest copied (foot
// contacts, which are 0/1). sigma 0 returns the motion unchanged. Throws std::invalid_argument for
// another rank, a negative or non-finite sigma, or channels outside 0..D.
FloatArray gaussian_over_time(const FloatArray& motion, double sigma, int64_t channels);

}  // namespace flowmotion
