// Statistics of the text-to-motion evaluation protocol (Guo et al. 2022, as MDM's and T2M-GPT's
// evaluation code run it), computed on evaluator embeddings in double precision, plus the FlowMotion
// paper's FID-J and the replication summary.
// Shapes: an embedding set is [N, D] (any floating dtype; converted to double); matched text and
// motion embeddings are two [N, D] sets whose row i belongs together; generations per prompt are
// [P, G, D] (prompts, generations of each prompt, dimensions).
#pragma once

#include <torch/torch.h>

#include <array>
#include <cstdint>
#include <vector>

namespace flowmotion::metrics {

// The protocol's constants.
constexpr int64_t kMatchingBatchSize = 32;  // R-precision and MM-Dist batches
constexpr int kRPrecisionTopK = 3;          // top 1, 2 and 3
constexpr int64_t kDiversityPairs = 300;
constexpr int64_t kMultimodalityPairs = 10;  // pairs per prompt
constexpr int64_t kMultimodalityPrompts = 100;
constexpr int64_t kMultimodalityGenerations = 30;
constexpr int kReplications = 20;
constexpr double kIntervalZ = 1.96;  // 95% normal interval
// The FlowMotion paper's scale for KIT-ML jitter (KIT-ML positions are in millimetres).
constexpr double kKitJitterScale = 0.00073;

// Mean [D] and sample covariance [D, D] (denominator N - 1, as numpy's np.cov), both double.
struct GaussianStatistics {
  torch::Tensor mean;
  torch::Tensor covariance;
};

// embeddings: [N, D] with N >= 2.
GaussianStatistics gaussian_statistics(const torch::Tensor& embeddings);

// Frechet distance between N(mu1, S1) and N(mu2, S2):
//   |mu1 - mu2|^2 + tr S1 + tr S2 - 2 tr sqrt(sqrt(S1) S2 sqrt(S1)).
// The square roots come from symmetric eigen-decompositions (sqrt(S1) S2 sqrt(S1) is symmetric
// positive semi-definite and has the same trace of square root as S1 S2), with eigenvalues that
// rounding makes slightly negative clamped to 0; the result is clamped at 0 likewise. Throws
// std::invalid_argument when the dimensions disagree or a covariance is not square.
double frechet_distance(const GaussianStatistics& a, const GaussianStatistics& b);
// FID between two embedding sets [N1, D] and [N2, D].
double frechet_distance(const torch::Tensor& a, const torch::Tensor& b);

// R-precision and multimodal distance over shuffled batches of `batch_size` matched pairs.
struct MatchingScores {
  // r_precision[k - 1]: fraction of texts whose own motion is among the k nearest (Euclidean) of
  // the batch's motions, i.e. ranked against the batch's other batch_size - 1 motions.
  std::array<double, kRPrecisionTopK> r_precision{};
  double mm_dist = 0.0;  // mean Euclidean distance between a text and its own motion
  int64_t pairs = 0;     // pairs scored: full batches only (a partial last batch is dropped)
};

// texts, motions: [N, D] matched by row, N >= batch_size. The order is shuffled with `seed` before
// cutting it into batches, as the protocol's shuffled data loader does. Ties in distance count in
// the text's favour.
MatchingScores matching_scores(const torch::Tensor& texts, const torch::Tensor& motions, uint64_t seed,
                               int64_t batch_size = kMatchingBatchSize);

// Mean Euclidean distance over `pairs` random pairs: two index lists, each drawn without
// replacement from the N embeddings (so a pair may be one embedding twice, as in the protocol).
// embeddings: [N, D], N >= pairs.
double diversity(const torch::Tensor& embeddings, uint64_t seed, int64_t pairs = kDiversityPairs);

// For each prompt, two index lists of `pairs` generations drawn without replacement from its G
// generations; the mean Euclidean distance over all prompts' pairs. (The protocol's code draws one
// pair of lists for all prompts; drawing per prompt has the same expectation.)
// generations: [P, G, D], G >= pairs.
double multimodality(const torch::Tensor& generations, uint64_t seed, int64_t pairs = kMultimodalityPairs);

// Mean and 95% interval half-width over replications: 1.96 std / sqrt(n) with the population
// standard deviation (denominator n), as the protocol's code reports it.
struct Interval {
  double mean = 0.0;
  double half_width = 0.0;
};
Interval mean_and_interval(const std::vector<double>& values);

// Jitter measured on KIT-ML motion (millimetres) on the paper's scale: kKitJitterScale * jitter.
double scale_kit_jitter(double jitter_millimetres);

// ---- FID-J -------------------------------------------------------------------------------------
// The paper's balance of fidelity and smoothness: the Mahalanobis distance of a method's
// (FID, Jitter) point from the real motion's point, sqrt(d^T C^-1 d), d = point - reference, C the
// sample covariance (denominator n - 1) of the compared methods' points once outliers are removed.
// Outliers: with at least kMinMethodsForMahalanobisOutliers methods, those whose squared
// Mahalanobis distance from the methods' mean (all methods' covariance) exceeds the chi-square 97.5%
// quantile with 2 degrees of freedom; with fewer methods (below 10 no point of a sample can exceed
// that quantile: the largest possible squared distance is (n - 1)^2 / n), those whose robust z-score
// of Jitter, (jitter - median) / (1.4826 MAD), exceeds kRobustZLimit in magnitude (no outlier when
// the MAD is 0). Outliers still get a FID-J; they only leave the covariance estimate.
struct FidJitterPoint {
  double fid = 0.0;
  double jitter = 0.0;
};

enum class OutlierRule { mahalanobis, robust_z };

struct FidJScores {
  std::vector<double> fid_j;  // one per method, in the given order
  std::vector<bool> outlier;  // left out of the covariance
  OutlierRule rule = OutlierRule::robust_z;
};

constexpr int kMinMethodsForMahalanobisOutliers = 10;
// Three points in the plane fix their own covariance: every one lies at Mahalanobis distance exactly 2
// from each other one (an affine map takes them to an equilateral triangle), so FID-J would say
// nothing. Four inliers is the least that carries information.
constexpr int kMinFidJInliers = 4;
constexpr double kRobustZLimit = 3.0;
constexpr double kMadToSigma = 1.4826;  // MAD of a normal distribution times this is its sigma
// The chi-square distribution with 2 degrees of freedom has quantile -2 ln(1 - p).
constexpr double kMahalanobisOutlierQuantile = 0.975;

// methods: the compared rows (the real motion's own row may be among them, scoring 0). Throws
// std::invalid_argument when fewer than kMinFidJInliers methods are given or remain after outlier
// removal, or their covariance is singular.
FidJScores fid_j(const std::vector<FidJitterPoint>& methods, FidJitterPoint reference);

}  // namespace flowmotion::metrics
