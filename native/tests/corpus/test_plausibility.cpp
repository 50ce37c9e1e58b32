#include <gtest/gtest.h>

#include <cmath>

#include "flowmotion/corpus/plausibility.hpp"

namespace flowmotion::corpus {
namespace {

// A standing figure: 22 joints, each at its own height above the floor, toes on it.
FloatArray still_figure(int frames) {
  FloatArray joints({frames, 22, 3});
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < 22; ++j) {
      float* p = &joints.data[(f * 22 + j) * 3];
      p[0] = 0.01f * j;
      p[1] = (j == 10 || j == 11) ? 0.0f : 0.05f + 0.07f * j;
      p[2] = 0.0f;
    }
  return joints;
}

TEST(Plausibility, StillFigureIsClean) {
  PlausibilityAccumulator acc(20.0);
  acc.add(still_figure(30));
  const PlausibilityReport r = acc.report();
  EXPECT_EQ(r.clips, 1);
  EXPECT_EQ(r.frames, 30);
  EXPECT_EQ(r.max_floor_penetration, 0.0);
  EXPECT_EQ(r.stance_phases, 2);  // one per toe
  EXPECT_EQ(r.slide_max, 0.0);
  EXPECT_NEAR(r.jitter, 0.0, 1e-9);
}

TEST(Plausibility, MeasuresPenetrationSlideAndNaN) {
  FloatArray joints = still_figure(20);
  joints.data[(5 * 22 + 3) * 3 + 1] = -0.03f;                                    // spine1 below the floor in frame 5
  for (int f = 0; f < 20; ++f) joints.data[(f * 22 + 10) * 3 + 2] = 0.001f * f;  // left toe slides 19 mm
  PlausibilityAccumulator acc(20.0);
  acc.add(joints);
  FloatArray broken = still_figure(10);
  broken.data[7] = std::nanf("");
  acc.add(broken);
  const PlausibilityReport r = acc.report();
  EXPECT_EQ(r.clips_with_nan, 1);
  EXPECT_NEAR(r.max_floor_penetration, 0.03, 1e-6);
  EXPECT_NEAR(r.frames_below_floor, 1.0 / 30.0, 1e-9);
  EXPECT_NEAR(r.slide_max, 0.019, 1e-6);
  EXPECT_NEAR(r.slides_over_tolerance, 0.5, 1e-9);
}

TEST(Plausibility, JitterOfACubicIsItsThirdDerivative) {
  // x = c t^3 with t = f / fps: the third difference times fps^3 is exactly 6 c.
  FloatArray joints = still_figure(12);
  const double c = 0.5, fps = 20.0;
  for (int f = 0; f < 12; ++f)
    for (int j = 0; j < 22; ++j) joints.data[(f * 22 + j) * 3 + 0] += static_cast<float>(c * std::pow(f / fps, 3));
  PlausibilityAccumulator acc(fps);
  acc.add(joints);
  EXPECT_NEAR(acc.report().jitter, 6 * c, 0.05);
}

TEST(Plausibility, FlagsAKneeBentBackwards) {
  FloatArray joints = still_figure(4);
  for (int f = 0; f < 4; ++f) {
    auto set = [&](int j, float x, float y, float z) {
      float* p = &joints.data[(f * 22 + j) * 3];
      p[0] = x;
      p[1] = y;
      p[2] = z;
    };
    set(1, 0.1f, 0.9f, 0.0f);    // hip
    set(4, 0.1f, 0.5f, -0.1f);   // knee behind the hip-ankle line
    set(7, 0.1f, 0.08f, 0.0f);   // ankle
    set(10, 0.1f, 0.0f, 0.14f);  // toe forward
  }
  PlausibilityAccumulator acc(20.0);
  acc.add(joints);
  EXPECT_EQ(acc.report().frames_beyond_limits, 1.0);
}

}  // namespace
}  // namespace flowmotion::corpus
