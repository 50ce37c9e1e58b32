#include "flowmotion/corpus/actions_jumps.hpp"

namespace flowmotion::corpus::families {

namespace {

// A two-footed jump, its phases in seconds after its start at tempo 1.
constexpr double kJumpCrouchAt = 0.3, kJumpPushAt = 0.45, kJumpApexAt = 0.62, kJumpTouchAt = 0.79, kJumpLandAt = 0.92;
constexpr double kJumpCrouchRoot = -0.14;   // pelvis drop before take-off, times the amplitude
constexpr double kJumpLandRoot = -0.12;     // pelvis drop absorbing the landing, times the amplitude
constexpr double kJumpLegsStraight = 0.03;  // pelvis rise while the feet push off and touch down
constexpr double kJumpCrouchBack = 0.03;    // the pelvis settles back over the heels to crouch
// Share of the jump's distance the pelvis has covered at crouch (backwards), push-off, apex and
// touch-down; the feet at lift-off and just before touch-down.
constexpr double kCrouchShare = 0.05, kPushShare = 0.1, kApexShare = 0.5, kTouchShare = 0.92;
constexpr double kFootLiftShare = 0.04, kFootDescentShare = 0.96;
constexpr double kJumpCrouchPelvisPitch = 0.3, kJumpPelvisPitchPerMetre = 0.2;  // a longer jump leans further
constexpr double kJumpPushPelvisPitch = 0.05, kJumpLandPelvisPitch = 0.25;
constexpr double kJumpCrouchSpinePitch = 0.15, kJumpApexSpinePitch = -0.03, kJumpLandSpinePitch = 0.12;
// Foot pitch (heel up) at push-off, just after it, at the apex and at touch-down.
constexpr double kPushFootPitch = 0.6, kLiftFootPitch = 0.5, kApexFootPitch = 0.35, kTouchFootPitch = 0.45;
constexpr double kFootClearSeconds = 0.05;  // the foot rises this long before it travels
constexpr double kFootClearHeight = 0.05;
// Arm swing: back (up and behind the rest) at the crouch, forward through push-off and apex.
constexpr double kCrouchHandsUp = 0.06, kCrouchHandsBack = 0.22;
constexpr Vec3 kPushHands = {0.1, -0.15, 0.35}, kApexHands = {0.15, 0.05, 0.3}, kLandHands = {0.1, -0.3, 0.25};

// One jump starting at time r, landing `forward` ahead of `base` (metres along the start heading).
void jump_keys(Keyframer& k, const Context& c, double r, double height, double base, double forward, bool swing_arms) {
  const double s = c.slow();
  const double a = c.amp();
  const double crouch = r + kJumpCrouchAt * s, push = r + kJumpPushAt * s, apex = r + kJumpApexAt * s,
               touch = r + kJumpTouchAt * s, land = r + kJumpLandAt * s;
  k.offset(kRootY, crouch, kJumpCrouchRoot * a);
  k.offset(kRootY, push, kJumpLegsStraight);
  k.offset(kRootY, apex, kJumpLegsStraight + height);
  k.offset(kRootY, touch, kJumpLegsStraight);
  k.offset(kRootY, land, kJumpLandRoot * a);
  k.offset(kRootZ, r, base);
  k.offset(kRootZ, crouch, base - kJumpCrouchBack - kCrouchShare * forward);
  k.offset(kRootZ, push, base + kPushShare * forward);
  k.offset(kRootZ, apex, base + kApexShare * forward);
  k.offset(kRootZ, touch, base + kTouchShare * forward);
  k.offset(kRootZ, land, base + forward);
  k.offset(kPelvisPitch, crouch, kJumpCrouchPelvisPitch + kJumpPelvisPitchPerMetre * forward);
  k.offset(kPelvisPitch, push, kJumpPushPelvisPitch);
  k.offset(kPelvisPitch, land, kJumpLandPelvisPitch);
  k.offset(kSpinePitch, crouch, kJumpCrouchSpinePitch);
  k.offset(kSpinePitch, apex, kJumpApexSpinePitch);
  k.offset(kSpinePitch, land, kJumpLandSpinePitch);
  for (int side : {kLeft, kRight}) {
    k.foot(side, r, {0, 0, base}, 0.0);
    k.foot(side, crouch, {0, 0, base}, 0.0);
    // Feet leave the floor straight up and come down straight, travelling while in the air.
    k.foot(side, push, {0, 0, base}, kPushFootPitch);
    k.foot(side, push + kFootClearSeconds * s, {0, kFootClearHeight, base + kFootLiftShare * forward}, kLiftFootPitch);
    k.foot(side, apex, {0, height, base + kApexShare * forward}, kApexFootPitch);
    k.foot(side, touch - kFootClearSeconds * s, {0, kFootClearHeight, base + kFootDescentShare * forward}, kTouchFootPitch);
    k.foot(side, touch, {0, 0, base + forward}, kTouchFootPitch);
    k.foot(side, land, {0, 0, base + forward}, 0.0);
    if (swing_arms) {
      const Vec3& rest = c.style.hand_rest[side];
      k.hand(side, crouch, {rest.x, rest.y + kCrouchHandsUp, rest.z - kCrouchHandsBack * a});
      k.hand(side, push, kPushHands);
      k.hand(side, apex, kApexHands);
      k.hand(side, land, kLandHands);
    }
  }
}

constexpr double kJumpPeriod = 1.2;          // seconds per jump at tempo 1
constexpr Range kJumpDistance = {0.4, 0.8};  // metres, jumping forward
constexpr Range kJumpHeight = {0.1, 0.2};    // metres, times the amplitude
constexpr double kSwingArmsChance = 0.85;
constexpr Range kStillAfterLanding = {0.3, 0.5};  // seconds

BuiltAction build_jump(Context& c, bool forward) {
  ActionLabel label;
  label.family = forward ? "jump_forward" : "jump_in_place";
  label.direction = forward ? "forward" : "none";
  label.count = uniform_int(c.rng, 1, forward ? 2 : 3);
  const double s = c.slow();
  const double period = kJumpPeriod * s;
  const double lead = uniform(c.rng, kStillBefore);
  Keyframer k(c.style);
  const double distance = forward ? uniform(c.rng, kJumpDistance) : 0.0;
  const double height = uniform(c.rng, kJumpHeight) * c.amp();
  const bool arms = chance(c.rng, kSwingArmsChance);
  double r = lead;
  for (int i = 0; i < label.count; ++i, r += period) jump_keys(k, c, r, height, i * distance, distance, arms);
  // Stay where the last jump landed.
  const double end = r + uniform(c.rng, kStillAfterLanding);
  const double total = label.count * distance;
  k.offset(kRootZ, end, total);
  for (int side : {kLeft, kRight}) k.foot(side, end, {0, 0, total}, 0.0);
  return keyframed(c, label, k, end);
}
BuiltAction jump_in_place(Context& c) { return build_jump(c, false); }
BuiltAction jump_forward(Context& c) { return build_jump(c, true); }

// Hopping: the pelvis shifts over the standing foot, the free foot tucks up behind, and each hop
// crouches, pushes off the standing foot's toes and lands (times in seconds at tempo 1).
constexpr double kHopShiftShare = 0.9;  // of the stance half-width: the pelvis over the standing foot
constexpr double kHopPelvisRoll = 0.05;
constexpr double kHopLiftAt = 0.45, kHopPeriod = 0.55;
constexpr Vec3 kTuckedFoot = {0, 0.2, -0.15};
constexpr Vec3 kFreeFootClearing = {0, 0.06, -0.01};  // the free foot's way between floor and tuck
constexpr double kFreeFootClearingPitch = 0.2, kTuckedFootPitch = 0.5;
constexpr Range kHopHeight = {0.05, 0.1};
constexpr double kHopCrouchRoot = -0.07, kHopLegStraightRoot = 0.02, kHopLandRoot = -0.05;
constexpr double kHopPushFootPitch = 0.5, kHopApexFootPitch = 0.3, kHopTouchFootPitch = 0.4;
constexpr double kHopFootBelowPelvis = 0.02;     // the standing foot rises a little less than the pelvis
constexpr Vec3 kHopHands = {0.22, -0.38, 0.08};  // out to the sides, for balance

BuiltAction hop(Context& c) {
  ActionLabel label;
  label.family = "hop";
  const int stand = chance(c.rng, 0.5) ? kLeft : kRight;
  const int free = 1 - stand;
  label.side = side_name(stand);
  label.count = uniform_int(c.rng, 2, 4);
  const double s = c.slow();
  Keyframer k(c.style);
  const double shift = side_sign(stand) * c.style.stance_half_width * kHopShiftShare;
  const double lift_time = kHopLiftAt * s;
  k.offset(kRootX, lift_time, shift);
  k.offset(kPelvisRoll, lift_time, -side_sign(stand) * kHopPelvisRoll);
  const Vec3 tucked = kTuckedFoot;
  k.foot(free, 0.25 * s, {0, 0, 0}, 0.0);
  k.foot(free, 0.35 * s, kFreeFootClearing, kFreeFootClearingPitch);  // up first, then back
  k.foot(free, lift_time, tucked, kTuckedFootPitch);
  double r = lift_time + 0.1 * s;
  const double period = kHopPeriod * s;
  const double height = uniform(c.rng, kHopHeight);
  for (int i = 0; i < label.count; ++i, r += period) {
    k.offset(kRootY, r + 0.15 * s, kHopCrouchRoot);
    k.offset(kRootY, r + 0.25 * s, kHopLegStraightRoot);
    k.offset(kRootY, r + 0.35 * s, kHopLegStraightRoot + height);
    k.offset(kRootY, r + 0.45 * s, kHopLegStraightRoot);
    k.offset(kRootY, r + period, kHopLandRoot);
    k.foot(stand, r + 0.15 * s, {0, 0, 0}, 0.0);
    k.foot(stand, r + 0.25 * s, {0, 0, 0}, kHopPushFootPitch);
    k.foot(stand, r + 0.35 * s, {0, height - kHopFootBelowPelvis, 0}, kHopApexFootPitch);
    k.foot(stand, r + 0.45 * s, {0, 0, 0}, kHopTouchFootPitch);
    k.foot(stand, r + period, {0, 0, 0}, 0.0);
    k.foot(free, r + 0.35 * s, {tucked.x, tucked.y + height, tucked.z}, kTuckedFootPitch);
    k.foot(free, r + period, tucked, kTuckedFootPitch);
  }
  for (int side : {kLeft, kRight}) {
    k.hand(side, lift_time, kHopHands);
    k.hand(side, r, kHopHands);
  }
  const double down = r + 0.35 * s, end = down + 0.4 * s;
  k.offset(kRootY, r + 0.1 * s, 0.0);
  k.foot(free, down - 0.12 * s, kFreeFootClearing, kFreeFootClearingPitch);  // forward first, then down
  k.foot(free, down, {0, 0, 0}, 0.0);
  k.offset(kRootX, down, shift);
  k.offset(kPelvisRoll, down, -side_sign(stand) * kHopPelvisRoll);
  return keyframed(c, label, k, end);
}

// One jumping jack in 8 keys: push, lift, air, land (feet apart), push, lift, air, land (feet
// together); times in seconds at tempo 1, the spread as a share of the drawn foot spread.
constexpr double kJackPeriod = 0.8;
constexpr Range kJackFootSpread = {0.18, 0.26};  // metres each foot moves out
constexpr double kJackAt[8] = {0.12, 0.16, 0.27, 0.4, 0.52, 0.56, 0.67, 0.8};
constexpr double kJackRoot[8] = {-0.06, 0.0, 0.08, -0.05, -0.02, 0.02, 0.08, -0.04};
constexpr double kJackSpread[8] = {0.0, 0.08, 0.92, 1.0, 1.0, 0.92, 0.08, 0.0};
constexpr double kJackFootLift[8] = {0.0, 0.04, 0.06, 0.0, 0.0, 0.04, 0.06, 0.0};
constexpr double kJackFootPitch[8] = {0.4, 0.4, 0.3, 0.0, 0.4, 0.4, 0.3, 0.0};
constexpr Vec3 kJackHandsOut = {0.4, 0.15, 0.05};  // passing shoulder height
constexpr Vec3 kJackHandsUp = {0.12, 0.47, 0.05};  // overhead

BuiltAction jumping_jacks(Context& c) {
  ActionLabel label;
  label.family = "jumping_jacks";
  label.count = uniform_int(c.rng, 2, 5);
  const double s = c.slow();
  const double period = kJackPeriod * s;
  Keyframer k(c.style);
  double r = uniform(c.rng, kStillBefore);
  const double open = uniform(c.rng, kJackFootSpread);
  for (int i = 0; i < label.count; ++i, r += period) {
    for (int j = 0; j < 8; ++j) {
      k.offset(kRootY, r + kJackAt[j] * s, kJackRoot[j]);
      for (int side : {kLeft, kRight})
        k.foot(side, r + kJackAt[j] * s, {side_sign(side) * open * kJackSpread[j], kJackFootLift[j], 0}, kJackFootPitch[j]);
    }
    for (int side : {kLeft, kRight}) {
      k.hand(side, r + kJackAt[2] * s, kJackHandsOut);
      k.hand(side, r + kJackAt[3] * s, kJackHandsUp);
      k.hand(side, r + kJackAt[6] * s, kJackHandsOut);
      k.hand(side, r + kJackAt[7] * s, c.style.hand_rest[side]);
    }
  }
  return keyframed(c, label, k, r + uniform(c.rng, kStillAfterLanding));
}

}  // namespace

const std::vector<Family>& jump_families() {
  static const std::vector<Family> group = {
      {"jump_in_place", jump_in_place}, {"jump_forward", jump_forward}, {"hop", hop}, {"jumping_jacks", jumping_jacks}};
  return group;
}

}  // namespace flowmotion::corpus::families
