#include "flowmotion/corpus/actions_standing.hpp"

#include <algorithm>

namespace flowmotion::corpus::families {

namespace {

// Bowing: the spine bends `depth` radians, the pelvis a share of it, the head stays a little
// down, the pelvis moves back to keep the weight over the feet; held, then up.
constexpr Range kBowDepth = {0.5, 0.85};
constexpr double kBowPeriod = 2.1;  // seconds at tempo 1
constexpr double kBowPelvisShare = 0.3, kBowNeckPitch = 0.2, kBowRootBack = -0.05;

BuiltAction bow(Context& c) {
  ActionLabel label;
  label.family = "bow";
  label.count = uniform_int(c.rng, 1, 2);
  const double s = c.slow();
  Keyframer k(c.style);
  double r = uniform(c.rng, kStillBefore);
  const double depth = uniform(c.rng, kBowDepth) * std::min(kMostPoseAmplitude, c.amp());
  const double period = kBowPeriod * s;
  for (int i = 0; i < label.count; ++i, r += period) {
    for (double t : {r + 0.8 * s, r + 1.2 * s}) {
      k.offset(kSpinePitch, t, depth);
      k.offset(kPelvisPitch, t, kBowPelvisShare * depth);
      k.offset(kNeckPitch, t, kBowNeckPitch);
      k.offset(kRootZ, t, kBowRootBack);
    }
    for (int ch : {kSpinePitch, kPelvisPitch, kNeckPitch, kRootZ}) k.offset(ch, r + period, 0.0);
  }
  return keyframed(c, label, k, r + uniform(c.rng, kStillAfter));
}

// Looking around: the head turns to alternate sides (the spine following a share), tilting up or
// down a little, and holds there nearly still (it drifts back 5%).
constexpr Range kTurnHeadSeconds = {0.7, 1.0};  // at tempo 1
constexpr Range kLookingSeconds = {0.3, 0.6};
constexpr Range kLookYaw = {0.6, 1.0}, kLookPitch = {-0.15, 0.15};  // radians
constexpr double kLookSpineShare = 0.3, kLookHeldShare = 0.95;

BuiltAction look_around(Context& c) {
  ActionLabel label;
  label.family = "look_around";
  const double s = c.slow();
  Keyframer k(c.style);
  double t = uniform(c.rng, kStillBefore);
  const int looks = uniform_int(c.rng, 2, 4);
  double sign = chance(c.rng, 0.5) ? 1 : -1;
  for (int i = 0; i < looks; ++i, sign = -sign) {
    t += uniform(c.rng, kTurnHeadSeconds) * s;
    const double yaw = sign * uniform(c.rng, kLookYaw);
    k.offset(kNeckYaw, t, yaw);
    k.offset(kSpineYaw, t, kLookSpineShare * yaw);
    k.offset(kNeckPitch, t, uniform(c.rng, kLookPitch));
    t += uniform(c.rng, kLookingSeconds);
    k.offset(kNeckYaw, t, kLookHeldShare * yaw);
    k.offset(kSpineYaw, t, kLookSpineShare * yaw);
  }
  t += 0.8 * s;
  for (int ch : {kNeckYaw, kSpineYaw, kNeckPitch}) k.offset(ch, t, 0.0);
  return keyframed(c, label, k, t + uniform(c.rng, kStillAfter));
}

constexpr Range kStandStillSeconds = {2.0, 4.0};

BuiltAction stand_still(Context& c) {
  ActionLabel label;
  label.family = "stand_still";
  Keyframer k(c.style);
  return keyframed(c, label, k, std::min(c.max_seconds, uniform(c.rng, kStandStillSeconds)));
}

// Shifting the weight: the pelvis moves over one foot (a share of the stance half-width) and
// rolls, the spine rolls back upright over it, and the unweighted heel lifts; held, then across.
constexpr Range kShiftSeconds = {0.9, 1.4};  // at tempo 1
constexpr Range kShiftedSeconds = {0.3, 0.8};
constexpr Range kShiftShare = {0.4, 0.7};
constexpr double kShiftPelvisRoll = 0.06, kShiftSpineRoll = 0.04, kUnweightedHeel = 0.15;

BuiltAction idle_shift(Context& c) {
  ActionLabel label;
  label.family = "idle_shift";
  const double s = c.slow();
  Keyframer k(c.style);
  double t = uniform(c.rng, kStillBefore);
  int toward = chance(c.rng, 0.5) ? kLeft : kRight;
  const int shifts = uniform_int(c.rng, 2, 3);
  for (int i = 0; i < shifts; ++i, toward = 1 - toward) {
    t += uniform(c.rng, kShiftSeconds) * s;
    const double x = side_sign(toward) * c.style.stance_half_width * uniform(c.rng, kShiftShare);
    k.offset(kRootX, t, x);
    k.offset(kPelvisRoll, t, -side_sign(toward) * kShiftPelvisRoll);
    k.offset(kSpineRoll, t, side_sign(toward) * kShiftSpineRoll);
    k.foot_pitch(1 - toward, t, kUnweightedHeel);
    k.foot_pitch(toward, t, 0.0);
    t += uniform(c.rng, kShiftedSeconds);
    k.offset(kRootX, t, x);
    k.offset(kPelvisRoll, t, -side_sign(toward) * kShiftPelvisRoll);
  }
  t += 1.0 * s;
  for (int ch : {kRootX, kPelvisRoll, kSpineRoll}) k.offset(ch, t, 0.0);
  for (int side : {kLeft, kRight}) k.foot_pitch(side, t, 0.0);
  return keyframed(c, label, k, t + uniform(c.rng, kStillAfter));
}

}  // namespace

const std::vector<Family>& standing_families() {
  static const std::vector<Family> group = {
      {"bow", bow}, {"look_around", look_around}, {"stand_still", stand_still}, {"idle_shift", idle_shift}};
  return group;
}

}  // namespace flowmotion::corpus::families
