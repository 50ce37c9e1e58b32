#include <gtest/gtest.h>

#include <cmath>

#include "flowmotion/corpus/curves.hpp"

namespace flowmotion::corpus {
namespace {

// Central finite differences of f at t.
template <class F>
double first(const F& f, double t, double h = 1e-4) {
  return (f(t + h) - f(t - h)) / (2 * h);
}
template <class F>
double second(const F& f, double t, double h = 1e-3) {
  return (f(t + h) - 2 * f(t) + f(t - h)) / (h * h);
}

TEST(Curves, SmootherstepHasClosedFormValuesAndFlatEnds) {
  EXPECT_DOUBLE_EQ(smootherstep(0.0), 0.0);
  EXPECT_DOUBLE_EQ(smootherstep(1.0), 1.0);
  EXPECT_DOUBLE_EQ(smootherstep(0.5), 0.5);
  EXPECT_DOUBLE_EQ(smootherstep(0.25), 6 * std::pow(0.25, 5) - 15 * std::pow(0.25, 4) + 10 * std::pow(0.25, 3));
  auto s = [](double u) { return smootherstep(u); };
  for (double end : {0.0, 1.0}) {
    EXPECT_NEAR(first(s, end), 0.0, 1e-6);
    EXPECT_NEAR(second(s, end), 0.0, 1e-2);
  }
  EXPECT_DOUBLE_EQ(smooth_bump(0.5), 1.0);
  EXPECT_DOUBLE_EQ(smooth_bump(0.0), 0.0);
  EXPECT_DOUBLE_EQ(smooth_bump(1.2), 0.0);
}

TEST(Curves, KeyCurveInterpolatesItsKeysAndHoldsOutside) {
  KeyCurve c;
  c.add(0.0, 1.0).add(0.5, 3.0).add(1.5, -2.0).add(2.0, 0.5);
  EXPECT_DOUBLE_EQ(c(0.0), 1.0);
  EXPECT_DOUBLE_EQ(c(0.5), 3.0);
  EXPECT_DOUBLE_EQ(c(1.5), -2.0);
  EXPECT_DOUBLE_EQ(c(2.0), 0.5);
  EXPECT_DOUBLE_EQ(c(-1.0), 1.0);
  EXPECT_DOUBLE_EQ(c(9.0), 0.5);
  EXPECT_THROW(c.add(2.0, 1.0), std::invalid_argument);
}

TEST(Curves, KeyCurveNeverOvershootsMonotoneOrFlatKeys) {
  // A foot keyed down onto the floor and held there must not dip below it.
  KeyCurve foot;
  foot.add(0.0, 0.0).add(0.2, 0.16).add(0.4, 0.0).add(0.45, 0.0).add(1.0, 0.3).add(1.05, 0.31);
  for (double t = 0.0; t <= 1.05; t += 1e-3) {
    EXPECT_GE(foot(t), -1e-12) << t;
    EXPECT_LE(foot(t), 0.31 + 1e-12) << t;
  }
  for (double t = 0.4; t <= 0.45; t += 1e-3) EXPECT_NEAR(foot(t), 0.0, 1e-12);
  for (double t = 0.45; t < 1.05; t += 1e-3) EXPECT_LE(foot(t), foot(t + 1e-3) + 1e-12);
}

TEST(Curves, KeyCurveIsC2AcrossKeys) {
  KeyCurve c;
  c.add(0.0, 0.0).add(0.3, 1.0).add(0.7, 1.5).add(1.2, -0.5).add(1.6, 0.0);
  auto f = [&](double t) { return c(t); };
  for (double key : {0.0, 0.3, 0.7, 1.2, 1.6}) {
    const double h = 1e-5;
    // One-sided accelerations on both sides of the key agree (and are zero there).
    const double left = (f(key) - 2 * f(key - h) + f(key - 2 * h)) / (h * h);
    const double right = (f(key + 2 * h) - 2 * f(key + h) + f(key)) / (h * h);
    EXPECT_NEAR(left, right, 0.02) << key;
    EXPECT_NEAR(first(f, key, 1e-6), first(f, key + 1e-5, 1e-6), 1e-3) << key;
  }
}

TEST(Curves, SmoothNoiseHasTheRequestedDeviationAndIsSlow) {
  std::mt19937_64 rng(3);
  const double amplitude = 0.02;
  SmoothNoise noise(rng, amplitude, 0.2, 1.0);
  double sum = 0.0, squares = 0.0, max_rate = 0.0;
  const int n = 200000;
  const double dt = 0.01;
  for (int i = 0; i < n; ++i) {
    const double v = noise(i * dt);
    sum += v;
    squares += v * v;
    max_rate = std::max(max_rate, std::fabs(noise(i * dt + 1e-5) - v) / 1e-5);
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 0.0, 0.1 * amplitude);
  EXPECT_NEAR(std::sqrt(squares / n - mean * mean), amplitude, 0.1 * amplitude);
  // Band-limited to 1 Hz: |dn/dt| <= 2 pi * 1 Hz * (sum of the term amplitudes <= sqrt(6) sigma).
  EXPECT_LE(max_rate, 2 * M_PI * 1.0 * std::sqrt(6.0) * amplitude);
}

}  // namespace
}  // namespace flowmotion::corpus
