#include "flowmotion/motion/normalization.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "flowmotion/motion/motion_arrays.hpp"

namespace flowmotion {

namespace {

// Throws unless mean and std are finite [D] vectors, std > 0, and features is [..., D].
void require_statistics_fit(const FloatArray& features, const FloatArray& mean, const FloatArray& std, const std::string& what) {
  require_rank(mean, 1, "mean");
  require_rank(std, 1, "std");
  if (mean.numel() != std.numel())
    throw std::invalid_argument("mean and std must have the same length, got " + mean.shape_string() + " and " +
                                std.shape_string());
  require_finite(mean, "mean");
  require_finite(std, "std");
  for (size_t i = 0; i < std.data.size(); ++i)
    if (!(std.data[i] > 0.0f))
      throw std::invalid_argument("std must be positive everywhere, entry " + std::to_string(i) + " is " +
                                  std::to_string(std.data[i]));
  if (features.ndim() < 1 || features.shape.back() != mean.numel())
    throw std::invalid_argument(what + " must have shape (..., " + std::to_string(mean.numel()) +
                                ") to match mean and std, got " + features.shape_string());
  require_finite(features, what);
}

bool all_finite(const FloatArray& array) {
  for (float v : array.data)
    if (!std::isfinite(v)) return false;
  return true;
}

}  // namespace

FloatArray normalize(const FloatArray& features, const FloatArray& mean, const FloatArray& std) {
  require_statistics_fit(features, mean, std, "features");
  FloatArray out = features;
  const size_t dim = mean.data.size();
  for (size_t i = 0; i < out.data.size(); ++i) out.data[i] = (out.data[i] - mean.data[i % dim]) / std.data[i % dim];
  return out;
}

FloatArray denormalize(const FloatArray& normalized, const FloatArray& mean, const FloatArray& std) {
  require_statistics_fit(normalized, mean, std, "normalized features");
  FloatArray out = normalized;
  const size_t dim = mean.data.size();
  for (size_t i = 0; i < out.data.size(); ++i) out.data[i] = out.data[i] * std.data[i % dim] + mean.data[i % dim];
  return out;
}

FeatureStatistics compute_statistics(const std::vector<FloatArray>& clips, const Skeleton& skeleton) {
  const int64_t dim = skeleton.feature_dim();
  std::vector<const FloatArray*> kept;
  for (size_t c = 0; c < clips.size(); ++c) {
    const FloatArray& clip = clips[c];
    if (clip.ndim() != 2 || clip.dim(1) != dim)
      throw std::invalid_argument("clip " + std::to_string(c) + " must have shape (frames, " + std::to_string(dim) +
                                  ") for the '" + skeleton.name + "' skeleton, got " + clip.shape_string());
    if (clip.dim(0) > 0 && all_finite(clip)) kept.push_back(&clip);
  }
  if (kept.empty())
    throw std::invalid_argument("no clip to compute statistics from: " + std::to_string(clips.size()) +
                                " given, none with frames and without NaN or infinite values");
  // Two passes in double precision: mean first, then squared deviations from it.
  std::vector<double> sum(static_cast<size_t>(dim), 0.0), squares(static_cast<size_t>(dim), 0.0);
  double frames = 0.0;
  for (const FloatArray* clip : kept) {
    for (size_t i = 0; i < clip->data.size(); ++i) sum[i % dim] += clip->data[i];
    frames += static_cast<double>(clip->dim(0));
  }
  for (double& s : sum) s /= frames;
  for (const FloatArray* clip : kept)
    for (size_t i = 0; i < clip->data.size(); ++i) {
      const double d = clip->data[i] - sum[i % dim];
      squares[i % dim] += d * d;
    }
  FeatureStatistics out{FloatArray({dim}), FloatArray({dim})};
  for (int64_t i = 0; i < dim; ++i) out.mean.data[static_cast<size_t>(i)] = static_cast<float>(sum[static_cast<size_t>(i)]);
  for (const auto& [begin, end] : skeleton.std_groups) {
    double group = 0.0;
    for (int i = begin; i < end; ++i) group += std::sqrt(squares[static_cast<size_t>(i)] / frames);
    group /= (end - begin);
    for (int i = begin; i < end; ++i) out.std.data[static_cast<size_t>(i)] = static_cast<float>(group);
  }
  return out;
}

}  // namespace flowmotion
