// Normalisation of feature vectors with a dataset's Mean/Std pair, and computing that pair.
#pragma once

#include <vector>

#include "flowmotion/motion/array.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion {

// features: [..., D]; mean, std: [D], std > 0 -> (features - mean) / std, same shape.
FloatArray normalize(const FloatArray& features, const FloatArray& mean, const FloatArray& std);
// The inverse: features * std + mean.
FloatArray denormalize(const FloatArray& normalized, const FloatArray& mean, const FloatArray& std);

struct FeatureStatistics {
  FloatArray mean;  // [dim]
  FloatArray std;   // [dim]
};

// clips: each [T, dim]. Mean is per entry over every frame of every clip; Std is the per-entry
// (population) standard deviation replaced by the mean over its skeleton.std_groups group. Clips
// holding NaN or infinite values are left out; throws std::invalid_argument when none is left.
FeatureStatistics compute_statistics(const std::vector<FloatArray>& clips, const Skeleton& skeleton);

}  // namespace flowmotion
