#include "flowmotion/motion/temporal_filter.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace flowmotion {

FloatArray gaussian_over_time(const FloatArray& motion, double sigma, int64_t channels) {
  if (motion.ndim() != 2 && motion.ndim() != 3)
    throw std::invalid_argument("gaussian_over_time: motion must be [F, D] or [N, F, D], got " + motion.shape_string());
  if (!std::isfinite(sigma) || sigma < 0)
    throw std::invalid_argument("smoothing must be a finite number of frames >= 0, got " + std::to_string(sigma));
  const int64_t N = motion.ndim() == 3 ? motion.dim(0) : 1, F = motion.dim(motion.ndim() - 2), D = motion.dim(motion.ndim() - 1);
  if (channels < 0 || channels > D)
    throw std::invalid_argument("gaussian_over_time: channels must be in 0.." + std::to_string(D) + ", got " +
                                std::to_string(channels));
  if (sigma == 0 || F < 2) return motion;
  const int64_t radius = static_cast<int64_t>(std::ceil(3 * sigma));
  std::vector<double> kernel;
  double total = 0;
  for (int64_t k = -radius; k <= radius; ++k) {
    kernel.push_back(std::exp(-0.5 * static_cast<double>(k * k) / (sigma * sigma)));
    total += kernel.back();
  }
  for (double& g : kernel) g /= total;

  FloatArray out = motion;
  std::vector<double> column(static_cast<size_t>(F));
  for (int64_t n = 0; n < N; ++n)
    for (int64_t d = 0; d < channels; ++d) {
      const auto at = [&](int64_t f) { return static_cast<size_t>((n * F + f) * D + d); };
      for (int64_t f = 0; f < F; ++f) column[size_t(f)] = motion.data[at(f)];
      // x at any frame, reflected oddly about the first and last (repeatedly, for short motions).
      const auto value = [&](int64_t f) {
        double sign_offset = 0, sign = 1;
        while (f < 0 || f >= F) {
          if (f < 0) {
            sign_offset += sign * 2 * column[0], sign = -sign, f = -f;
          } else {
            sign_offset += sign * 2 * column[size_t(F - 1)], sign = -sign, f = 2 * (F - 1) - f;
          }
        }
        return sign_offset + sign * column[size_t(f)];
      };
      for (int64_t f = 0; f < F; ++f) {
        double y = 0;
        for (int64_t k = -radius; k <= radius; ++k) y += kernel[size_t(k + radius)] * value(f + k);
        out.data[at(f)] = static_cast<float>(y);
      }
    }
  return out;
}

}  // namespace flowmotion
