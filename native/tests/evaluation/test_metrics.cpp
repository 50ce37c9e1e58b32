#include <gtest/gtest.h>

#include <cmath>

#include "flowmotion/evaluation/metrics.hpp"

namespace mx = flowmotion::metrics;

namespace {

torch::Tensor randn(std::vector<int64_t> shape, uint64_t seed) {
  torch::manual_seed(seed);
  return torch::randn(shape, torch::kFloat64);
}

mx::GaussianStatistics statistics(std::vector<double> mean, torch::Tensor covariance) {
  return {torch::tensor(mean, torch::kFloat64), covariance.to(torch::kFloat64)};
}

torch::Tensor diagonal(std::vector<double> values) { return torch::diag(torch::tensor(values, torch::kFloat64)); }

// E|x - y| for independent x, y ~ N(0, sigma^2 I_D): sqrt(2) sigma E[chi_D], with
// E[chi_D] = sqrt(2) Gamma((D + 1) / 2) / Gamma(D / 2).
double expected_gaussian_distance(int dims, double sigma) {
  return 2.0 * sigma * std::exp(std::lgamma((dims + 1) / 2.0) - std::lgamma(dims / 2.0));
}

}  // namespace

TEST(Metrics, FrechetDistanceOfIdenticalSetsIsZeroEvenWhenCovarianceIsRankDeficient) {
  for (auto [n, d] : {std::pair<int64_t, int64_t>{200, 16}, {20, 64}}) {
    const auto x = randn({n, d}, 3) * 2.0 + 1.0;
    const double trace = mx::gaussian_statistics(x).covariance.trace().item<double>();
    EXPECT_LT(mx::frechet_distance(x, x), 1e-9 * trace) << n << " x " << d;
  }
}

TEST(Metrics, FrechetDistanceOfDiagonalGaussiansReducesToSums) {
  // Commuting covariances: |dmu|^2 + sum (sqrt a_i - sqrt b_i)^2.
  const std::vector<double> a{1.0, 2.0, 9.0, 0.25}, b{4.0, 2.0, 1.0, 1.0};
  double expected = 3.0 * 3.0 + 4.0 * 4.0;  // means differ by (3, 4, 0, 0)
  for (size_t i = 0; i < a.size(); ++i) expected += std::pow(std::sqrt(a[i]) - std::sqrt(b[i]), 2);
  EXPECT_NEAR(mx::frechet_distance(statistics({0, 0, 0, 0}, diagonal(a)), statistics({3, 4, 0, 0}, diagonal(b))), expected,
              1e-10);
  // Rotating both covariances by the same orthogonal matrix leaves the distance unchanged.
  const auto q = std::get<0>(torch::linalg_qr(randn({4, 4}, 5)));
  EXPECT_NEAR(mx::frechet_distance(statistics({0, 0, 0, 0}, q.matmul(diagonal(a)).matmul(q.t())),
                                   statistics({3, 4, 0, 0}, q.matmul(diagonal(b)).matmul(q.t()))),
              expected, 1e-9);
}

TEST(Metrics, FrechetDistanceOfNonCommutingCovariancesMatchesTheHandDerivedValue) {
  // S1 = diag(1, 4), S2 = [[2, 1], [1, 2]]: sqrt(S1) S2 sqrt(S1) = [[2, 2], [2, 8]] with trace 10
  // and determinant 12, so the trace of its square root is sqrt(10 + 2 sqrt(12)).
  const auto s2 = torch::tensor({2.0, 1.0, 1.0, 2.0}, torch::kFloat64).view({2, 2});
  const double expected = 25.0 + 5.0 + 4.0 - 2.0 * std::sqrt(10.0 + 2.0 * std::sqrt(12.0));
  EXPECT_NEAR(mx::frechet_distance(statistics({0, 0}, diagonal({1.0, 4.0})), statistics({3, 4}, s2)), expected, 1e-12);
}

TEST(Metrics, FrechetDistanceOfSampledGaussiansApproachesTheClosedForm) {
  const std::vector<double> a{1.0, 2.0, 3.0, 4.0}, b{4.0, 3.0, 2.0, 1.0};
  const int64_t n = 100000;  // sampling error of the estimate about 0.02
  const auto x = randn({n, 4}, 7) * torch::tensor(a, torch::kFloat64).sqrt();
  auto y = randn({n, 4}, 8) * torch::tensor(b, torch::kFloat64).sqrt();
  y.select(1, 0) += 1.0;
  double expected = 1.0;
  for (size_t i = 0; i < a.size(); ++i) expected += std::pow(std::sqrt(a[i]) - std::sqrt(b[i]), 2);
  EXPECT_NEAR(mx::frechet_distance(x.to(torch::kFloat32), y.to(torch::kFloat32)), expected, 0.1);
}

TEST(Metrics, FrechetDistanceRejectsMismatchedDimensions) {
  EXPECT_THROW(mx::frechet_distance(randn({10, 3}, 1), randn({10, 4}, 2)), std::invalid_argument);
  EXPECT_THROW(mx::frechet_distance(randn({1, 3}, 1), randn({10, 3}, 2)), std::invalid_argument);
}

TEST(Metrics, RPrecisionOfPerfectlyMatchedEmbeddingsIsOne) {
  const auto texts = randn({100, 16}, 11);
  const auto scores = mx::matching_scores(texts, texts + 1e-3 * randn({100, 16}, 12), 1);
  EXPECT_EQ(scores.pairs, 96);  // three full batches of 32; the rest is dropped
  for (double r : scores.r_precision) EXPECT_DOUBLE_EQ(r, 1.0);
  EXPECT_LT(scores.mm_dist, 1e-2);
}

TEST(Metrics, RPrecisionOfRandomEmbeddingsIsNearChance) {
  const int64_t n = 32 * 100;
  const auto scores = mx::matching_scores(randn({n, 8}, 21), randn({n, 8}, 22), 2);
  for (int k = 1; k <= 3; ++k) {
    const double chance = k / 32.0;
    const double sigma = std::sqrt(chance * (1 - chance) / n);
    EXPECT_NEAR(scores.r_precision[static_cast<size_t>(k - 1)], chance, 4 * sigma) << "top " << k;
  }
}

TEST(Metrics, MatchingScoresOfAHandMadeBatch) {
  // One batch of three 1-D pairs. Text 0 at 0 (own motion 1.2; motion 1 at 0.1 is nearer): rank 1.
  // Text 1 at 1 (own 0.1, distance 0.9; motion 0 at distance 0.2 is nearer): rank 1.
  // Text 2 at 2 (own 2.05, distance 0.05): rank 0.
  const auto texts = torch::tensor({0.0, 1.0, 2.0}, torch::kFloat64).view({3, 1});
  const auto motions = torch::tensor({1.2, 0.1, 2.05}, torch::kFloat64).view({3, 1});
  for (uint64_t seed : {1, 2, 3}) {  // one batch holds everything, whatever the shuffle
    const auto scores = mx::matching_scores(texts, motions, seed, 3);
    EXPECT_NEAR(scores.r_precision[0], 1.0 / 3.0, 1e-12);
    EXPECT_NEAR(scores.r_precision[1], 1.0, 1e-12);
    EXPECT_NEAR(scores.r_precision[2], 1.0, 1e-12);
    EXPECT_NEAR(scores.mm_dist, (1.2 + 0.9 + 0.05) / 3.0, 1e-12);
  }
}

TEST(Metrics, MultimodalDistanceOfAConstantOffsetIsItsLength) {
  const auto texts = randn({64, 3}, 31);
  const auto offset = torch::tensor({0.3, 0.0, 0.4}, torch::kFloat64);
  EXPECT_NEAR(mx::matching_scores(texts, texts + offset, 4).mm_dist, 0.5, 1e-12);
}

TEST(Metrics, MatchingScoresRejectTooFewOrMismatchedPairs) {
  EXPECT_THROW(mx::matching_scores(randn({31, 4}, 1), randn({31, 4}, 2), 1), std::invalid_argument);
  EXPECT_THROW(mx::matching_scores(randn({40, 4}, 1), randn({40, 5}, 2), 1), std::invalid_argument);
}

TEST(Metrics, DiversityOfGaussianEmbeddingsMatchesTheExpectedDistance) {
  // Independent index lists pick the same embedding with probability 1/N, adding a zero distance.
  const int64_t n = 1000, dims = 64;
  const double expected = (1.0 - 1.0 / n) * expected_gaussian_distance(dims, 1.5);
  const double measured = mx::diversity(1.5 * randn({n, dims}, 41), 5);
  EXPECT_NEAR(measured, expected, 0.3 * 1.5);  // about 5 standard errors of a 300-pair mean
  EXPECT_DOUBLE_EQ(mx::diversity(torch::ones({300, 4}), 5), 0.0);
  EXPECT_THROW(mx::diversity(randn({299, 4}, 1), 5), std::invalid_argument);
}

TEST(Metrics, MultimodalityMeasuresOnlyPairsWithinAPrompt) {
  // Prompts far apart but each generating one motion 30 times: no multimodality at all.
  auto same = torch::zeros({5, 30, 8}, torch::kFloat64);
  for (int64_t p = 0; p < 5; ++p) same[p] += 100.0 * p;
  EXPECT_DOUBLE_EQ(mx::multimodality(same, 6), 0.0);
  // Generations spread as N(0, I): the Gaussian pair distance, less the chance 1/G of a pair being
  // one generation twice.
  const int64_t prompts = 40, generations = 30, dims = 32;
  const auto spread = randn({prompts, generations, dims}, 51) + 100.0 * randn({prompts, 1, dims}, 52);
  const double expected = (1.0 - 1.0 / generations) * expected_gaussian_distance(dims, 1.0);
  EXPECT_NEAR(mx::multimodality(spread, 7), expected, 0.3);
  EXPECT_THROW(mx::multimodality(torch::zeros({2, 9, 4}), 7), std::invalid_argument);
}

TEST(Metrics, MeanAndIntervalUseThePopulationStandardDeviation) {
  const auto interval = mx::mean_and_interval({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(interval.mean, 2.5);
  EXPECT_NEAR(interval.half_width, 1.96 * std::sqrt(1.25) / 2.0, 1e-12);  // variance 5/4
  EXPECT_DOUBLE_EQ(mx::mean_and_interval({7.0}).half_width, 0.0);
  EXPECT_THROW(mx::mean_and_interval({}), std::invalid_argument);
}

TEST(Metrics, KitJitterIsScaledByThePapersAlpha) { EXPECT_NEAR(mx::scale_kit_jitter(1000.0), 0.73, 1e-12); }

TEST(Metrics, FidJOfFewMethodsDropsJitterOutliersByRobustZScore) {
  // Four inliers on a square: covariance (4/3) I. The fifth method's Jitter 100 lies far outside
  // (median 2, MAD 2: z = 98 / (1.4826 * 2) = 33).
  const std::vector<mx::FidJitterPoint> methods{{0, 0}, {2, 0}, {0, 2}, {2, 2}, {2, 100}};
  const auto scores = mx::fid_j(methods, {0, 0});
  EXPECT_EQ(scores.rule, mx::OutlierRule::robust_z);
  EXPECT_EQ(scores.outlier, (std::vector<bool>{false, false, false, false, true}));
  EXPECT_NEAR(scores.fid_j[0], 0.0, 1e-12);  // the reference's own row
  EXPECT_NEAR(scores.fid_j[1], std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(scores.fid_j[3], std::sqrt(6.0), 1e-12);
  EXPECT_NEAR(scores.fid_j[4], std::sqrt((4.0 + 10000.0) * 0.75), 1e-9);
}

TEST(Metrics, FidJOfManyMethodsDropsMahalanobisOutliers) {
  // A 3 x 3 grid (covariance 0.75 I) and one method far off in FID only: its squared Mahalanobis
  // distance among all ten is 8100 / (9006 / 9) = 8.09 > 7.38, while its Jitter is unremarkable.
  std::vector<mx::FidJitterPoint> methods;
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y) methods.push_back({static_cast<double>(x), static_cast<double>(y)});
  methods.push_back({100.0, 0.0});
  const auto scores = mx::fid_j(methods, {0, 0});
  EXPECT_EQ(scores.rule, mx::OutlierRule::mahalanobis);
  for (size_t i = 0; i < 9; ++i) EXPECT_FALSE(scores.outlier[i]) << i;
  EXPECT_TRUE(scores.outlier[9]);
  EXPECT_NEAR(scores.fid_j[0], std::sqrt(2.0 / 0.75), 1e-12);  // the grid point (-1, -1)
  EXPECT_NEAR(scores.fid_j[4], 0.0, 1e-12);                    // (0, 0), the reference
  EXPECT_NEAR(scores.fid_j[9], 100.0 / std::sqrt(0.75), 1e-9);
}

TEST(Metrics, FidJRejectsTooFewOrCollinearMethods) {
  EXPECT_THROW(mx::fid_j({{0, 0}, {1, 1}, {3, 0}}, {0, 0}), std::invalid_argument);          // 3 only
  EXPECT_THROW(mx::fid_j({{0, 0}, {1, 1}, {2, 2}, {3, 3}}, {0, 0}), std::invalid_argument);  // on a line
  // Four methods, but the last one's Jitter is an outlier (median 1, MAD 1: z = 99 / 1.48), leaving 3.
  EXPECT_THROW(mx::fid_j({{0, 0}, {2, 0}, {0, 2}, {2, 100}}, {0, 0}), std::invalid_argument);
}
