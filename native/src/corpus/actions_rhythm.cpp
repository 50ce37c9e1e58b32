#include "flowmotion/corpus/actions_rhythm.hpp"

#include <cmath>

namespace flowmotion::corpus::families {

namespace {

constexpr int kRepertoire = 2;

// Dancing: `count` sways, each to one side and to the other, the pelvis over each foot in turn
// (a share of the stance half-width), dipping at each side and rolling into it, the chest rolling
// back; the hands wave overhead, out towards the side swayed to.
constexpr Range kSwayPeriod = {0.9, 1.2};  // seconds per sway to both sides at tempo 1
constexpr Range kSwayShare = {0.5, 0.8};
constexpr double kSwayDip = -0.04, kSwayPelvisRoll = 0.08, kSwaySpineRoll = 0.06;
constexpr Vec3 kDancingHands = {0.18, 0.36, 0.1};
constexpr double kDancingHandsSwing = 0.12;

BuiltAction dance(Context& c) {
  const ActionLabel label{"dance", "both", "none", "none", uniform_int(c.rng, 2, 4)};
  const double s = c.slow();
  Keyframer k(c.style);
  const double raised = uniform(c.rng, kStillBefore) + 0.6 * s;
  const double period = uniform(c.rng, kSwayPeriod) * s, shift = c.style.stance_half_width * uniform(c.rng, kSwayShare);
  double t = raised;
  for (int side : {kLeft, kRight}) k.hand(side, raised, kDancingHands);
  for (int i = 0; i < label.count; ++i, t += period)
    for (const int toward : {kLeft, kRight}) {
      const double at = t + (toward == kLeft ? 0.25 : 0.75) * period, sign = side_sign(toward);
      k.offset(kRootX, at, sign * shift);
      k.offset(kRootY, at, kSwayDip);
      k.offset(kPelvisRoll, at, -sign * kSwayPelvisRoll);
      k.offset(kSpineRoll, at, sign * kSwaySpineRoll);
      for (int side : {kLeft, kRight})  // both hands swing towards the side swayed to
        k.hand(side, at, {kDancingHands.x + sign * side_sign(side) * kDancingHandsSwing, kDancingHands.y, kDancingHands.z});
    }
  for (int ch : {kRootX, kRootY, kPelvisRoll, kSpineRoll}) k.offset(ch, t, 0.0);
  for (int side : {kLeft, kRight}) {
    k.hand(side, t, kDancingHands);
    k.hand_rest(side, t + 0.6 * s);
  }
  return keyframed(c, label, k, t + 0.6 * s + uniform(c.rng, kStillAfter));
}

// Jumping rope: `count` small jumps, each crouch, push off the toes, flight, touch down on the
// toes and land (times as shares of the period); the hands out by the hips turn small circles,
// one a jump.
constexpr Range kRopePeriod = {0.46, 0.56};  // seconds per jump at tempo 1
constexpr Range kRopeJumpHeight = {0.05, 0.08};
constexpr double kRopeAt[5] = {0.15, 0.35, 0.5, 0.65, 0.85};
constexpr double kRopeRoot[5] = {-0.04, 0.02, 0.02, 0.02, -0.04};  // plus the jump's height at the apex
constexpr double kRopeLift[5] = {0.0, 0.0, 1.0, 0.0, 0.0};         // shares of the jump's height
constexpr double kRopeFootPitch[5] = {0.0, 0.5, 0.3, 0.4, 0.0};
constexpr Vec3 kRopeHands = {0.2, -0.38, 0.12};
constexpr double kRopeCircle = 0.05;  // radius of the hands' circles, metres

BuiltAction jump_rope(Context& c) {
  const ActionLabel label{"jump_rope", "none", "none", "none", uniform_int(c.rng, 4, 10)};
  const double s = c.slow();
  Keyframer k(c.style);
  const double ready = uniform(c.rng, kStillBefore) + 0.5 * s;
  const double period = uniform(c.rng, kRopePeriod) * s, height = uniform(c.rng, kRopeJumpHeight);
  for (int side : {kLeft, kRight}) k.hand(side, ready, kRopeHands);
  double r = ready;
  for (int i = 0; i < label.count; ++i, r += period) {
    for (int j = 0; j < 5; ++j) {
      const double t = r + kRopeAt[j] * period;
      k.offset(kRootY, t, kRopeRoot[j] + kRopeLift[j] * height);
      for (int side : {kLeft, kRight}) k.foot(side, t, {0, kRopeLift[j] * height, 0}, kRopeFootPitch[j]);
    }
    for (int q = 1; q <= 4; ++q)  // the hands circle forward, down under the feet's flight
      for (int side : {kLeft, kRight}) {
        const double angle = 0.5 * kPi * q;
        k.hand(
            side, r + 0.25 * q * period,
            {kRopeHands.x, kRopeHands.y + kRopeCircle * std::sin(angle), kRopeHands.z + kRopeCircle * (1.0 - std::cos(angle))});
      }
  }
  for (int side : {kLeft, kRight}) k.hand_rest(side, r + 0.5 * s);
  return keyframed(c, label, k, r + 0.5 * s + uniform(c.rng, kStillAfter));
}

}  // namespace

const std::vector<Family>& rhythm_families() {
  static const std::vector<Family> group = {{"dance", dance, false, kRepertoire}, {"jump_rope", jump_rope, false, kRepertoire}};
  return group;
}

}  // namespace flowmotion::corpus::families
