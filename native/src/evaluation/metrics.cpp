#include "flowmotion/evaluation/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

namespace flowmotion::metrics {
namespace {

// torch::cdist's compute_mode that never uses the matrix-product route.
constexpr int64_t kCdistWithoutMatmul = 2;

torch::Tensor as_double(const torch::Tensor& t) { return t.to(torch::kFloat64).contiguous(); }

void require_embedding_set(const torch::Tensor& t, const std::string& what, int64_t min_rows) {
  if (!t.defined() || t.dim() != 2) throw std::invalid_argument(what + " must be an [N, D] embedding set");
  if (t.size(0) < min_rows)
    throw std::invalid_argument(what + " needs at least " + std::to_string(min_rows) + " embeddings, got " +
                                std::to_string(t.size(0)));
  if (!torch::isfinite(t).all().item<bool>()) throw std::invalid_argument(what + " holds NaN or infinite values");
}

// The first `count` entries of a random permutation of 0..n-1 (partial Fisher-Yates).
std::vector<int64_t> sample_without_replacement(int64_t n, int64_t count, std::mt19937_64& rng) {
  std::vector<int64_t> indices(static_cast<size_t>(n));
  std::iota(indices.begin(), indices.end(), 0);
  for (int64_t i = 0; i < count; ++i) {
    std::uniform_int_distribution<int64_t> pick(i, n - 1);
    std::swap(indices[static_cast<size_t>(i)], indices[static_cast<size_t>(pick(rng))]);
  }
  indices.resize(static_cast<size_t>(count));
  return indices;
}

torch::Tensor index_tensor(const std::vector<int64_t>& indices) { return torch::tensor(indices, torch::kLong); }

// Square root of a symmetric positive semi-definite matrix [D, D] through its eigen-decomposition.
torch::Tensor symmetric_sqrt(const torch::Tensor& m) {
  auto [values, vectors] = torch::linalg_eigh(m);
  return torch::matmul(vectors * values.clamp_min(0.0).sqrt().unsqueeze(0), vectors.t());
}

double median(std::vector<double> values) {
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + static_cast<long>(mid));
  return 0.5 * (lower + upper);
}

// Mean and sample covariance (denominator n - 1) of 2-D points.
struct PlaneStatistics {
  double mean_x = 0, mean_y = 0, xx = 0, xy = 0, yy = 0;

  // Squared Mahalanobis norm of (dx, dy); throws when the covariance is singular.
  double squared_norm(double dx, double dy) const {
    const double det = xx * yy - xy * xy;
    // Relative test: a zero variance or perfectly correlated points make the covariance singular.
    if (!(det > 1e-12 * xx * yy) || !(xx > 0) || !(yy > 0))
      throw std::invalid_argument(
          "fid_j: the (FID, Jitter) covariance of the compared methods is singular (points on a "
          "line or with a constant coordinate)");
    return (yy * dx * dx - 2 * xy * dx * dy + xx * dy * dy) / det;
  }
};

PlaneStatistics plane_statistics(const std::vector<FidJitterPoint>& points, const std::vector<bool>& excluded) {
  PlaneStatistics s;
  double n = 0;
  for (size_t i = 0; i < points.size(); ++i)
    if (!excluded[i]) {
      s.mean_x += points[i].fid;
      s.mean_y += points[i].jitter;
      ++n;
    }
  s.mean_x /= n;
  s.mean_y /= n;
  for (size_t i = 0; i < points.size(); ++i)
    if (!excluded[i]) {
      const double dx = points[i].fid - s.mean_x, dy = points[i].jitter - s.mean_y;
      s.xx += dx * dx;
      s.xy += dx * dy;
      s.yy += dy * dy;
    }
  s.xx /= n - 1;
  s.xy /= n - 1;
  s.yy /= n - 1;
  return s;
}

std::vector<bool> mahalanobis_outliers(const std::vector<FidJitterPoint>& methods) {
  const PlaneStatistics all = plane_statistics(methods, std::vector<bool>(methods.size(), false));
  const double limit = -2.0 * std::log(1.0 - kMahalanobisOutlierQuantile);
  std::vector<bool> outlier(methods.size());
  for (size_t i = 0; i < methods.size(); ++i)
    outlier[i] = all.squared_norm(methods[i].fid - all.mean_x, methods[i].jitter - all.mean_y) > limit;
  return outlier;
}

std::vector<bool> robust_z_outliers(const std::vector<FidJitterPoint>& methods) {
  std::vector<double> jitter;
  for (const auto& m : methods) jitter.push_back(m.jitter);
  const double centre = median(jitter);
  std::vector<double> deviations;
  for (double j : jitter) deviations.push_back(std::abs(j - centre));
  const double mad = median(deviations);
  std::vector<bool> outlier(methods.size(), false);
  if (mad <= 0) return outlier;
  for (size_t i = 0; i < methods.size(); ++i) outlier[i] = std::abs(jitter[i] - centre) / (kMadToSigma * mad) > kRobustZLimit;
  return outlier;
}

}  // namespace

GaussianStatistics gaussian_statistics(const torch::Tensor& embeddings) {
  require_embedding_set(embeddings, "gaussian_statistics: embeddings", 2);
  const torch::Tensor x = as_double(embeddings);
  const torch::Tensor mean = x.mean(0);
  const torch::Tensor centred = x - mean;
  return {mean, torch::matmul(centred.t(), centred) / static_cast<double>(x.size(0) - 1)};
}

double frechet_distance(const GaussianStatistics& a, const GaussianStatistics& b) {
  const auto check = [](const GaussianStatistics& s, const char* name) {
    if (!s.mean.defined() || !s.covariance.defined() || s.mean.dim() != 1 || s.covariance.dim() != 2 ||
        s.covariance.size(0) != s.mean.size(0) || s.covariance.size(1) != s.mean.size(0))
      throw std::invalid_argument(std::string("frechet_distance: statistics ") + name +
                                  " need a mean [D] and a covariance [D, D]");
  };
  check(a, "a");
  check(b, "b");
  if (a.mean.size(0) != b.mean.size(0))
    throw std::invalid_argument("frechet_distance: dimensions differ (" + std::to_string(a.mean.size(0)) + " and " +
                                std::to_string(b.mean.size(0)) + ")");
  const torch::Tensor s1 = as_double(a.covariance), s2 = as_double(b.covariance);
  const torch::Tensor root1 = symmetric_sqrt(0.5 * (s1 + s1.t()));
  torch::Tensor product = torch::matmul(torch::matmul(root1, 0.5 * (s2 + s2.t())), root1);
  product = 0.5 * (product + product.t());  // symmetric up to rounding; make it exactly so
  const double trace_root = torch::linalg_eigvalsh(product).clamp_min(0.0).sqrt().sum().item<double>();
  const double mean_term = (as_double(a.mean) - as_double(b.mean)).pow(2).sum().item<double>();
  const double value = mean_term + s1.trace().item<double>() + s2.trace().item<double>() - 2.0 * trace_root;
  return std::max(0.0, value);
}

double frechet_distance(const torch::Tensor& a, const torch::Tensor& b) {
  return frechet_distance(gaussian_statistics(a), gaussian_statistics(b));
}

MatchingScores matching_scores(const torch::Tensor& texts, const torch::Tensor& motions, uint64_t seed, int64_t batch_size) {
  if (batch_size < 1) throw std::invalid_argument("matching_scores: batch_size must be at least 1");
  require_embedding_set(texts, "matching_scores: texts", batch_size);
  require_embedding_set(motions, "matching_scores: motions", batch_size);
  if (texts.sizes() != motions.sizes())
    throw std::invalid_argument("matching_scores: texts and motions must have the same [N, D] shape");
  const int64_t n = texts.size(0);
  std::mt19937_64 rng(seed);
  const torch::Tensor order = index_tensor(sample_without_replacement(n, n, rng));
  const torch::Tensor t = as_double(texts).index_select(0, order);
  const torch::Tensor m = as_double(motions).index_select(0, order);

  MatchingScores scores;
  std::array<int64_t, kRPrecisionTopK> hits{};
  double matched_distance_sum = 0.0;
  for (int64_t start = 0; start + batch_size <= n; start += batch_size) {
    // Direct differences rather than the |a|^2 + |b|^2 - 2ab expansion, which loses small distances.
    const torch::Tensor distances = torch::cdist(t.narrow(0, start, batch_size), m.narrow(0, start, batch_size), 2.0,
                                                 kCdistWithoutMatmul);  // [B, B]
    const torch::Tensor own = distances.diagonal();                     // [B]
    // Rank of the text's own motion: how many of the batch's motions are strictly nearer.
    const torch::Tensor rank = (distances < own.unsqueeze(1)).sum(1);  // [B]
    for (int k = 0; k < kRPrecisionTopK; ++k) hits[static_cast<size_t>(k)] += (rank <= k).sum().item<int64_t>();
    matched_distance_sum += own.sum().item<double>();
    scores.pairs += batch_size;
  }
  for (int k = 0; k < kRPrecisionTopK; ++k)
    scores.r_precision[static_cast<size_t>(k)] =
        static_cast<double>(hits[static_cast<size_t>(k)]) / static_cast<double>(scores.pairs);
  scores.mm_dist = matched_distance_sum / static_cast<double>(scores.pairs);
  return scores;
}

double diversity(const torch::Tensor& embeddings, uint64_t seed, int64_t pairs) {
  if (pairs < 1) throw std::invalid_argument("diversity: pairs must be at least 1");
  require_embedding_set(embeddings, "diversity: embeddings", pairs);
  const torch::Tensor x = as_double(embeddings);
  std::mt19937_64 rng(seed);
  const torch::Tensor first = index_tensor(sample_without_replacement(x.size(0), pairs, rng));
  const torch::Tensor second = index_tensor(sample_without_replacement(x.size(0), pairs, rng));
  return (x.index_select(0, first) - x.index_select(0, second)).norm(2, 1).mean().item<double>();
}

double multimodality(const torch::Tensor& generations, uint64_t seed, int64_t pairs) {
  if (pairs < 1) throw std::invalid_argument("multimodality: pairs must be at least 1");
  if (!generations.defined() || generations.dim() != 3 || generations.size(0) < 1)
    throw std::invalid_argument("multimodality: generations must be a [P, G, D] tensor with P >= 1");
  if (generations.size(1) < pairs)
    throw std::invalid_argument("multimodality: needs at least " + std::to_string(pairs) + " generations per prompt, got " +
                                std::to_string(generations.size(1)));
  if (!torch::isfinite(generations).all().item<bool>())
    throw std::invalid_argument("multimodality: generations hold NaN or infinite values");
  const torch::Tensor x = as_double(generations);
  std::mt19937_64 rng(seed);
  double sum = 0.0;
  for (int64_t p = 0; p < x.size(0); ++p) {
    const torch::Tensor first = index_tensor(sample_without_replacement(x.size(1), pairs, rng));
    const torch::Tensor second = index_tensor(sample_without_replacement(x.size(1), pairs, rng));
    sum += (x[p].index_select(0, first) - x[p].index_select(0, second)).norm(2, 1).sum().item<double>();
  }
  return sum / static_cast<double>(x.size(0) * pairs);
}

Interval mean_and_interval(const std::vector<double>& values) {
  if (values.empty()) throw std::invalid_argument("mean_and_interval: no values");
  const double n = static_cast<double>(values.size());
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / n;
  double squares = 0.0;
  for (double v : values) squares += (v - mean) * (v - mean);
  return {mean, kIntervalZ * std::sqrt(squares / n) / std::sqrt(n)};
}

double scale_kit_jitter(double jitter_millimetres) { return kKitJitterScale * jitter_millimetres; }

FidJScores fid_j(const std::vector<FidJitterPoint>& methods, FidJitterPoint reference) {
  for (const auto& m : methods)
    if (!std::isfinite(m.fid) || !std::isfinite(m.jitter))
      throw std::invalid_argument("fid_j: a method's FID or Jitter is not finite");
  if (methods.size() < static_cast<size_t>(kMinFidJInliers))
    throw std::invalid_argument("fid_j: needs at least " + std::to_string(kMinFidJInliers) +
                                " methods to estimate a covariance, got " + std::to_string(methods.size()));
  FidJScores scores;
  if (static_cast<int>(methods.size()) >= kMinMethodsForMahalanobisOutliers) {
    scores.rule = OutlierRule::mahalanobis;
    scores.outlier = mahalanobis_outliers(methods);
  } else {
    scores.rule = OutlierRule::robust_z;
    scores.outlier = robust_z_outliers(methods);
  }
  const auto inliers = std::count(scores.outlier.begin(), scores.outlier.end(), false);
  if (inliers < kMinFidJInliers)
    throw std::invalid_argument("fid_j: only " + std::to_string(inliers) + " methods remain after outlier removal; " +
                                std::to_string(kMinFidJInliers) +
                                " are needed (3 points fix their own covariance: each would score exactly 2)");
  const PlaneStatistics inlier_statistics = plane_statistics(methods, scores.outlier);
  for (const auto& m : methods)
    scores.fid_j.push_back(std::sqrt(inlier_statistics.squared_norm(m.fid - reference.fid, m.jitter - reference.jitter)));
  return scores;
}

}  // namespace flowmotion::metrics
