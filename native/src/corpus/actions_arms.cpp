#include "flowmotion/corpus/actions_arms.hpp"

namespace flowmotion::corpus::families {

namespace {

// Which arm moves: 0 left, 1 right, 2 both.
constexpr int kBothArms = 2;
const char* arms_name(int which) { return which == 0 ? "left" : which == 1 ? "right" : "both"; }

// Waving: the hand raised beside the head (out, up drawn; forward fixed) with the elbow bent,
// swinging out and in `width` metres about the raised position; the head tilts towards it.
constexpr Range kWaveHalfSwing = {0.17, 0.25};  // seconds at tempo 1
constexpr Range kWaveHandUp = {0.22, 0.38}, kWaveHandOut = {0.18, 0.28}, kWaveWidth = {0.06, 0.12};
constexpr double kWaveHandForward = 0.12;
constexpr double kWaveElbowOut = 1.3;
constexpr double kWaveNeckRoll = 0.05;

BuiltAction wave(Context& c) {
  ActionLabel label;
  label.family = "wave";
  const int which = uniform_int(c.rng, 0, 2);
  label.side = arms_name(which);
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, kStillBefore);
  const double raised = lead + 0.55 * s;
  const int swings = uniform_int(c.rng, 3, 7);
  const double half = uniform(c.rng, kWaveHalfSwing) * s;
  const double high = uniform(c.rng, kWaveHandUp), out = uniform(c.rng, kWaveHandOut);
  const double width = uniform(c.rng, kWaveWidth) * c.amp();
  for (int side : {kLeft, kRight}) {
    if (which != kBothArms && side != which) continue;
    k.hand(side, raised, {out, high, kWaveHandForward});
    k.elbow(side, raised, kWaveElbowOut);
    double t = raised;
    for (int i = 0; i < swings; ++i) {
      t += half;
      k.hand(side, t, {out + ((i % 2) ? -width : width), high, kWaveHandForward});
    }
    t += half;
    k.hand(side, t, {out, high, kWaveHandForward});
    k.elbow(side, t, kWaveElbowOut);
    k.hand_rest(side, t + 0.6 * s);
    k.elbow(side, t + 0.6 * s, c.style.elbow_out[side]);
  }
  const double neck_roll = which == 0 ? -kWaveNeckRoll : which == 1 ? kWaveNeckRoll : 0.0;
  k.offset(kNeckRoll, raised, neck_roll);
  const double end = raised + (swings + 1) * half + 0.6 * s;
  k.offset(kNeckRoll, end - 0.6 * s, neck_roll);
  return keyframed(c, label, k, end + uniform(c.rng, kStillAfter));
}

// Raising the arms: each hand straight up above its shoulder (out, up, forward drawn), held.
constexpr Range kRaiseSeconds = {0.6, 0.9};  // up, and down again, at tempo 1
constexpr Range kRaisedSeconds = {0.5, 1.3};
constexpr Range kRaisedHandOut = {0.05, 0.14}, kRaisedHandUp = {0.47, 0.5}, kRaisedHandForward = {0.0, 0.1};

BuiltAction raise_arms(Context& c) {
  ActionLabel label;
  label.family = "raise_arms";
  const int which = uniform_int(c.rng, 0, 2);
  label.side = arms_name(which);
  label.direction = "up";
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, kStillBefore);
  const double up = lead + uniform(c.rng, kRaiseSeconds) * s, hold = up + uniform(c.rng, kRaisedSeconds),
               down = hold + uniform(c.rng, kRaiseSeconds) * s;
  for (int side : {kLeft, kRight}) {
    if (which != kBothArms && side != which) continue;
    const Vec3 top = {uniform(c.rng, kRaisedHandOut), uniform(c.rng, kRaisedHandUp), uniform(c.rng, kRaisedHandForward)};
    k.hand(side, up, top);
    k.hand(side, hold, top);
    k.hand_rest(side, down);
  }
  return keyframed(c, label, k, down + uniform(c.rng, kStillAfter));
}

// Clapping in front of the chest: hands apart, then meeting at the midline (out -0.165 m from
// each shoulder), at a drawn height and distance in front.
constexpr Range kClapPeriod = {0.35, 0.5};  // seconds at tempo 1
constexpr Range kClapHandsUp = {-0.2, -0.05}, kClapHandsForward = {0.28, 0.36};
constexpr double kClapHandsApart = -0.04, kClapHandsTogether = -0.165;
constexpr double kClapElbowOut = 0.7;

BuiltAction clap(Context& c) {
  ActionLabel label;
  label.family = "clap";
  label.side = "both";
  label.count = uniform_int(c.rng, 2, 6);
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, kStillBefore);
  const double ready = lead + 0.5 * s;
  const double period = uniform(c.rng, kClapPeriod) * s;
  const double up = uniform(c.rng, kClapHandsUp), forward = uniform(c.rng, kClapHandsForward);
  double t = ready;
  for (int side : {kLeft, kRight}) {
    k.hand(side, ready, {kClapHandsApart, up, forward});
    k.elbow(side, ready, kClapElbowOut);
  }
  for (int i = 0; i < label.count; ++i) {
    for (int side : {kLeft, kRight}) {
      k.hand(side, t + 0.5 * period, {kClapHandsTogether, up, forward});
      k.hand(side, t + period, {kClapHandsApart, up, forward});
    }
    t += period;
  }
  const double end = t + 0.5 * s;
  for (int side : {kLeft, kRight}) k.elbow(side, t, kClapElbowOut);
  return keyframed(c, label, k, end + uniform(c.rng, kStillAfter));
}

// Punching from a guard (fists in front of the chin): the fist drives forward across the midline
// while the spine and, less, the pelvis turn into it.
constexpr Vec3 kGuardFists = {-0.05, -0.14, 0.2};
constexpr Vec3 kPunchFist = {-0.12, -0.04, 0.52};
constexpr Range kPunchPeriod = {0.45, 0.6};  // seconds at tempo 1
constexpr Range kPunchSpineTwist = {0.25, 0.4};
constexpr double kPunchPelvisShare = 0.3;  // of the spine's twist

BuiltAction punch(Context& c) {
  ActionLabel label;
  label.family = "punch";
  const int hand = chance(c.rng, 0.5) ? kLeft : kRight;
  label.side = side_name(hand);
  label.direction = "forward";
  label.count = uniform_int(c.rng, 1, 4);
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, kStillBefore);
  const double guard = lead + 0.45 * s;
  const Vec3 guard_pose = kGuardFists;
  for (int side : {kLeft, kRight}) k.hand(side, guard, guard_pose);
  const double period = uniform(c.rng, kPunchPeriod) * s;
  const double twist = -side_sign(hand) * uniform(c.rng, kPunchSpineTwist);
  double t = guard;
  for (int i = 0; i < label.count; ++i, t += period) {
    k.hand(hand, t + 0.18 * s, kPunchFist);
    k.offset(kSpineYaw, t + 0.18 * s, twist);
    k.offset(kPelvisYaw, t + 0.18 * s, kPunchPelvisShare * twist);
    k.hand(hand, t + period, guard_pose);
    k.offset(kSpineYaw, t + period, 0.0);
    k.offset(kPelvisYaw, t + period, 0.0);
  }
  for (int side : {kLeft, kRight}) k.hand(side, t + 0.05 * s, guard_pose);
  const double end = t + 0.5 * s;
  return keyframed(c, label, k, end + uniform(c.rng, kStillAfter));
}

// Throwing overarm: wind up (throwing hand up and behind, the other arm pointing forward, trunk
// turned away and leaning back), release above the shoulder in front, follow through down across
// the body with the trunk turned and bent forward and the throwing side's heel up.
constexpr Vec3 kWindUpHand = {0.2, 0.2, -0.22}, kReleaseHand = {0.05, 0.15, 0.45}, kFollowThroughHand = {-0.1, -0.35, 0.3};
constexpr Vec3 kWindUpOtherHand = {0.1, -0.2, 0.3}, kFollowThroughOtherHand = {0.15, -0.42, -0.05};
// Spine yaw (radians, towards the throwing side positive) at wind-up, release and follow-through.
constexpr double kWindUpSpineYaw = 0.5, kReleaseSpineYaw = -0.35, kFollowThroughSpineYaw = -0.4;
constexpr double kThrowPelvisYaw = 0.15;
constexpr double kWindUpSpinePitch = -0.1, kReleaseSpinePitch = 0.15, kFollowThroughSpinePitch = 0.3;
constexpr double kWindUpRootForward = -0.04, kFollowThroughRootForward = 0.06;
constexpr double kFollowThroughHeel = 0.35;

BuiltAction throw_ball(Context& c) {
  ActionLabel label;
  label.family = "throw";
  const int hand = chance(c.rng, 0.5) ? kLeft : kRight;
  const int other = 1 - hand;
  label.side = side_name(hand);
  label.direction = "forward";
  label.count = 1;
  const double s = c.slow();
  const double hs = side_sign(hand);
  Keyframer k(c.style);
  const double lead = uniform(c.rng, kStillBefore);
  const double wind = lead + 0.6 * s, release = wind + 0.25 * s, follow = release + 0.25 * s, end = follow + 0.7 * s;
  k.hand(hand, wind, kWindUpHand);
  k.hand(hand, release, kReleaseHand);
  k.hand(hand, follow, kFollowThroughHand);
  k.hand(other, wind, kWindUpOtherHand);
  k.hand(other, follow, kFollowThroughOtherHand);
  k.offset(kSpineYaw, wind, hs * kWindUpSpineYaw);
  k.offset(kSpineYaw, release, hs * kReleaseSpineYaw);
  k.offset(kSpineYaw, follow, hs * kFollowThroughSpineYaw);
  k.offset(kPelvisYaw, wind, hs * kThrowPelvisYaw);
  k.offset(kPelvisYaw, follow, -hs * kThrowPelvisYaw);
  k.offset(kSpinePitch, wind, kWindUpSpinePitch);
  k.offset(kSpinePitch, release, kReleaseSpinePitch);
  k.offset(kSpinePitch, follow, kFollowThroughSpinePitch);
  k.offset(kRootZ, wind, kWindUpRootForward);
  k.offset(kRootZ, follow, kFollowThroughRootForward);
  k.foot_pitch(hand, follow, kFollowThroughHeel);
  k.foot_pitch(hand, end, 0.0);
  return keyframed(c, label, k, end + uniform(c.rng, kStillAfter));
}

// Stretching: both arms overhead with the trunk and head leaning back, held; then out wide at
// shoulder height, held; then down.
constexpr Range kStretchedSeconds = {0.5, 1.0}, kWideSeconds = {0.3, 0.7};
constexpr Vec3 kOverheadHands = {0.12, 0.49, 0.02}, kOverheadHeldHands = {0.14, 0.49, 0.0};
constexpr Vec3 kWideHands = {0.5, 0.04, 0.0}, kWideHeldHands = {0.5, 0.02, 0.0};
constexpr double kStretchSpinePitch = -0.15, kStretchNeckPitch = -0.25;

BuiltAction stretch(Context& c) {
  ActionLabel label;
  label.family = "stretch";
  label.side = "both";
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, kStillBefore);
  const double up = lead + 1.0 * s, hold = up + uniform(c.rng, kStretchedSeconds), wide = hold + 0.9 * s,
               wide_hold = wide + uniform(c.rng, kWideSeconds), down = wide_hold + 0.9 * s;
  for (int side : {kLeft, kRight}) {
    k.hand(side, up, kOverheadHands);
    k.hand(side, hold, kOverheadHeldHands);
    k.hand(side, wide, kWideHands);
    k.hand(side, wide_hold, kWideHeldHands);
    k.hand_rest(side, down);
  }
  k.offset(kSpinePitch, up, kStretchSpinePitch);
  k.offset(kSpinePitch, hold, kStretchSpinePitch);
  k.offset(kSpinePitch, wide, 0.0);
  k.offset(kNeckPitch, up, kStretchNeckPitch);
  k.offset(kNeckPitch, hold, kStretchNeckPitch);
  k.offset(kNeckPitch, wide, 0.0);
  return keyframed(c, label, k, down + uniform(c.rng, kStillAfter));
}

}  // namespace

const std::vector<Family>& arm_families() {
  static const std::vector<Family> group = {{"wave", wave},   {"raise_arms", raise_arms}, {"clap", clap},
                                            {"punch", punch}, {"throw", throw_ball},      {"stretch", stretch}};
  return group;
}

}  // namespace flowmotion::corpus::families
