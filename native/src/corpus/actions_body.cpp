#include "flowmotion/corpus/actions_body.hpp"

#include <algorithm>
#include <array>
#include <tuple>

namespace flowmotion::corpus::families {

namespace {

// Squat: pelvis down (metres) and back, pelvis tipped forward so the trunk stays over the feet,
// knees out, head up; the arms reach forward for balance in most squats.
constexpr Range kSquatTempo = {0.9, 1.2};  // multiplies the durations
constexpr Range kSquatDepth = {0.3, 0.42};
constexpr double kSquatPeriod = 2.0;
constexpr double kSquatRootBack = -0.12, kSquatPelvisPitch = 0.6, kSquatSpinePitch = 0.1, kSquatNeckPitch = -0.35,
                 kSquatKneesOut = 0.15;
constexpr double kArmsForwardChance = 0.6;
constexpr Vec3 kSquatHandsForward = {0.02, -0.06, 0.48};

BuiltAction squat(Context& c) {
  ActionLabel label;
  label.family = "squat";
  label.count = uniform_int(c.rng, 1, 3);
  const double s = c.slow() * uniform(c.rng, kSquatTempo);
  const double depth = uniform(c.rng, kSquatDepth) * std::min(kMostPoseAmplitude, c.amp());
  const bool arms_forward = chance(c.rng, kArmsForwardChance);
  Keyframer k(c.style);
  double r = uniform(c.rng, kStillBefore);
  const double period = kSquatPeriod * s;
  for (int i = 0; i < label.count; ++i, r += period) {
    const double down = r + 0.8 * s, hold = r + 1.1 * s, up = r + period;
    for (double t : {down, hold}) {
      k.offset(kRootY, t, -depth);
      k.offset(kRootZ, t, kSquatRootBack);
      k.offset(kPelvisPitch, t, kSquatPelvisPitch);
      k.offset(kSpinePitch, t, kSquatSpinePitch);
      k.offset(kNeckPitch, t, kSquatNeckPitch);
      for (int side : {kLeft, kRight}) {
        k.offset(leg_channel(side, kKneeOut), t, kSquatKneesOut);
        if (arms_forward) k.hand(side, t, kSquatHandsForward);
      }
    }
    k.offset(kRootY, up, 0.0);
    k.offset(kRootZ, up, 0.0);
    k.offset(kPelvisPitch, up, 0.0);
    k.offset(kSpinePitch, up, 0.0);
    k.offset(kNeckPitch, up, 0.0);
    for (int side : {kLeft, kRight}) {
      k.offset(leg_channel(side, kKneeOut), up, 0.0);
      if (arms_forward) k.hand_rest(side, up);
    }
  }
  return keyframed(c, label, k, r + uniform(c.rng, kStillAfter));
}

// Lunge: the front foot steps out `length` metres and back; the back heel rises while the pelvis
// drops and travels forward. The front foot's path as (lift, share of the length, pitch) keys.
constexpr Range kLungeLength = {0.5, 0.68}, kLungeDepth = {0.25, 0.35};
constexpr double kLungePeriod = 2.8;
constexpr double kLungeStepHigh = 0.1, kLungeStepLow = 0.07;  // front foot lift on its way, metres
constexpr double kLungeStepStart = 0.2, kLungeStepEnd = 0.9;  // shares of the length at those lifts
constexpr double kLungeStepPitch = -0.1;                      // toes up while stepping out
constexpr double kLungeBackHeel = 0.7;                        // back foot pitch, heel up
// The pelvis at six keys: times at tempo 1, forward as a share of the length, down in metres
// (the lowest two are the drawn depth), and a slight shift over the front foot until the last.
constexpr double kLungeRootAt[6] = {0.45, 0.8, 1.3, 1.6, 2.1, 2.65};
constexpr double kLungeRootForward[6] = {0.15, 0.35, 0.45, 0.45, 0.35, 0.0};
constexpr double kLungeRootDownEarly = -0.02, kLungeRootDownLate = -0.05;
constexpr double kLungeRootOverFront = 0.02;

BuiltAction lunge(Context& c) {
  ActionLabel label;
  label.family = "lunge";
  const int front = chance(c.rng, 0.5) ? kLeft : kRight;
  const int back = 1 - front;
  label.side = side_name(front);
  label.direction = "forward";
  label.count = uniform_int(c.rng, 1, 2);
  const double s = c.slow();
  const double length = uniform(c.rng, kLungeLength);
  const double depth = uniform(c.rng, kLungeDepth);
  Keyframer k(c.style);
  double r = uniform(c.rng, kStillBefore);
  const double period = kLungePeriod * s;
  for (int i = 0; i < label.count; ++i, r += period) {
    k.foot(front, r, {0, 0, 0}, 0.0);
    k.foot(front, r + 0.3 * s, {0, kLungeStepHigh, kLungeStepStart * length}, kLungeStepPitch);
    k.foot(front, r + 0.6 * s, {0, kLungeStepLow, kLungeStepEnd * length}, kLungeStepPitch);
    k.foot(front, r + 0.8 * s, {0, 0, length}, 0.0);
    k.foot(front, r + 1.95 * s, {0, 0, length}, 0.0);
    k.foot(front, r + 2.15 * s, {0, kLungeStepLow, kLungeStepEnd * length}, 0.0);
    k.foot(front, r + 2.45 * s, {0, kLungeStepHigh, kLungeStepStart * length}, 0.0);
    k.foot(front, r + 2.65 * s, {0, 0, 0}, 0.0);
    k.foot_pitch(back, r + 0.5 * s, 0.0);
    k.foot_pitch(back, r + 1.0 * s, kLungeBackHeel);
    k.foot_pitch(back, r + 1.7 * s, kLungeBackHeel);
    k.foot_pitch(back, r + 2.3 * s, 0.0);
    const double down[6] = {kLungeRootDownEarly, kLungeRootDownLate, -depth, -depth, kLungeRootDownLate, 0.0};
    for (int j = 0; j < 6; ++j) {
      k.offset(kRootZ, r + kLungeRootAt[j] * s, kLungeRootForward[j] * length);
      k.offset(kRootY, r + kLungeRootAt[j] * s, down[j]);
      k.offset(kRootX, r + kLungeRootAt[j] * s, j < 5 ? side_sign(front) * kLungeRootOverFront : 0.0);
    }
    // The trunk straightens up (cancels the style's slouch) at the bottom.
    k.offset(kSpinePitch, r + 1.3 * s, -c.style.spine_pitch);
    k.offset(kSpinePitch, r + 1.6 * s, -c.style.spine_pitch);
    k.offset(kSpinePitch, r + 2.65 * s, 0.0);
  }
  return keyframed(c, label, k, r + uniform(c.rng, kStillAfter));
}

// Kick: the weight shifts over the standing foot, the kicking foot chambers (knee up), extends
// forward to `height` and `reach`, retracts and comes down; the pelvis tips back as the leg rises.
constexpr Range kKickHeight = {0.4, 0.7}, kKickReach = {0.5, 0.7};  // metres
constexpr double kKickShiftShare = 0.6;                             // of the stance half-width, towards the standing foot
constexpr double kKickPeriod = 1.0;
constexpr Vec3 kChamberedFoot = {0, 0.3, 0.08}, kRetractedFoot = {0, 0.3, 0.05}, kKickFootDown = {0, 0.02, 0};
constexpr double kChamberFootPitch = 0.6, kExtendFootPitch = 0.3, kRetractFootPitch = 0.5;
constexpr double kChamberPelvisPitch = -0.05, kExtendPelvisPitch = -0.2, kExtendSpinePitch = 0.08;
constexpr Vec3 kKickGuardHands = {0.2, -0.3, 0.12}, kKickRetractHands = {0.2, -0.32, 0.1}, kKickDownHands = {0.15, -0.4, 0.08};
// At full extension the arms counter the leg: the kicking side's hand goes back, the other forward.
constexpr double kKickHandsOut = 0.25, kKickHandsUp = -0.3, kKickingSideHand = -0.1, kOtherSideHand = 0.2;

BuiltAction kick(Context& c) {
  ActionLabel label;
  label.family = "kick";
  const int kicker = chance(c.rng, 0.5) ? kLeft : kRight;
  label.side = side_name(kicker);
  label.direction = "forward";
  label.count = uniform_int(c.rng, 1, 3);
  const double s = c.slow();
  const double height = uniform(c.rng, kKickHeight) * std::min(kMostPoseAmplitude, c.amp());
  const double reach = uniform(c.rng, kKickReach);
  Keyframer k(c.style);
  double r = uniform(c.rng, kStillBefore);
  const double shift = -side_sign(kicker) * c.style.stance_half_width * kKickShiftShare;
  k.offset(kRootX, r + 0.3 * s, shift);
  const double period = kKickPeriod * s;
  for (int i = 0; i < label.count; ++i, r += period) {
    const double chamber = r + 0.5 * s, extend = r + 0.68 * s, retract = r + 0.88 * s;
    k.foot(kicker, r + 0.3 * s, {0, 0, 0}, 0.0);
    k.foot(kicker, chamber, kChamberedFoot, kChamberFootPitch);
    k.foot(kicker, extend, {0, height, reach}, kExtendFootPitch);
    k.foot(kicker, retract, kRetractedFoot, kRetractFootPitch);
    k.foot(kicker, r + 1.05 * s, kKickFootDown, 0.0);
    k.offset(kPelvisPitch, chamber, kChamberPelvisPitch);
    k.offset(kPelvisPitch, extend, kExtendPelvisPitch);
    k.offset(kPelvisPitch, retract, kChamberPelvisPitch);
    k.offset(kSpinePitch, extend, kExtendSpinePitch);
    for (int side : {kLeft, kRight}) {
      k.hand(side, chamber, kKickGuardHands);
      k.hand(side, extend, {kKickHandsOut, kKickHandsUp, side == kicker ? kKickingSideHand : kOtherSideHand});
      k.hand(side, retract, kKickRetractHands);
    }
  }
  const double down = r + 0.1 * s;
  k.foot(kicker, down, {0, 0, 0}, 0.0);
  k.offset(kRootX, down, shift);
  for (int side : {kLeft, kRight}) k.hand(side, down, kKickDownHands);
  const double end = down + 0.5 * s;
  k.offset(kRootX, end, 0.0);
  return keyframed(c, label, k, end);
}

// Sitting down on the floor: through a squat (pelvis down and back, trunk tipped forward, hands
// forward) to sitting, leaning back on the hands behind; and up the same way.
constexpr double kSeatedPelvisHeight = 0.17;  // metres above the floor
constexpr double kSitSquatRoot = -0.45, kSitSquatBack = -0.14, kSitSquatPelvisPitch = 0.65, kSitSquatSpinePitch = 0.2,
                 kSitSquatNeckPitch = -0.3;
constexpr Vec3 kSitSquatHands = {0.1, -0.25, 0.35};
constexpr double kSeatedBack = -0.45, kSeatedPelvisPitch = -0.35, kSeatedSpinePitch = 0.3, kSeatedKneesOut = 0.2;
constexpr Vec3 kSeatedHands = {0.12, -0.48, -0.12};
constexpr Range kSeatedSeconds = {1.0, 2.0};

// The squat on the way down to the floor (and up from it), and sitting there, at time t.
void sitting_squat_keys(Keyframer& k, double t) {
  k.offset(kRootY, t, kSitSquatRoot);
  k.offset(kRootZ, t, kSitSquatBack);
  k.offset(kPelvisPitch, t, kSitSquatPelvisPitch);
  k.offset(kSpinePitch, t, kSitSquatSpinePitch);
  k.offset(kNeckPitch, t, kSitSquatNeckPitch);
  for (int side : {kLeft, kRight}) k.hand(side, t, kSitSquatHands);
}
void seated_keys(Keyframer& k, const Style& style, double t) {
  k.offset(kRootY, t, kSeatedPelvisHeight - style.pelvis_height);
  k.offset(kRootZ, t, kSeatedBack);
  k.offset(kPelvisPitch, t, kSeatedPelvisPitch);
  k.offset(kSpinePitch, t, kSeatedSpinePitch);
  k.offset(kNeckPitch, t, 0.0);
  for (int side : {kLeft, kRight}) {
    k.hand(side, t, kSeatedHands);
    k.offset(leg_channel(side, kKneeOut), t, kSeatedKneesOut);
  }
}

BuiltAction sit_down(Context& c) {
  ActionLabel label;
  label.family = "sit_down";
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, kStillBefore);
  const double squat = lead + 0.9 * s, sit = squat + 0.8 * s;
  const double hold = sit + uniform(c.rng, kSeatedSeconds);
  const double rise = hold + 0.9 * s, up = rise + 0.9 * s;
  for (double t : {squat, rise}) sitting_squat_keys(k, t);
  for (double t : {sit, hold}) seated_keys(k, c.style, t);
  k.offset(kRootY, up, 0.0);
  return keyframed(c, label, k, up + uniform(c.rng, kStillAfter));
}

// Kneeling on one knee: the kneeling foot lifts, travels back and sets down, tipping onto its toes
// as the knee reaches the floor, while the pelvis lowers; the way up mirrors the way down.
constexpr double kKneelingPelvisHeight = 0.5;  // metres above the floor
constexpr Range kKneelingSeconds = {0.8, 1.6};
constexpr Vec3 kKneelFootLifting = {0, 0.05, -0.02}, kKneelFootHigh = {0, 0.1, -0.25}, kKneelFootBack = {0, 0.04, -0.41},
               kKneelFootDown = {0, 0, -0.42};
constexpr double kLiftingPitch = 0.15, kHighPitch = 0.3, kBackPitch = 0.7, kLoweringPitch = 0.9, kKneelingPitch = 1.1;
constexpr double kKneelHalfwayRoot = -0.12, kKneelHalfwayBack = -0.1, kKneelingBack = -0.18, kKneelingSpinePitch = 0.15;
constexpr Range kStillAfterKneeling = {0.1, 0.3};

// The kneeling foot lifts before it travels back, and comes down after it has come forward: its
// way down to the knee, from `step` to `down`, and up again, from `raise` to `end`, reaching
// `further` metres further back than kneeling on one knee does (its high point half as much).
Vec3 shifted_back(const Vec3& shift, double further) { return {shift.x, shift.y, shift.z - further}; }
void kneeling_foot_down(Keyframer& k, int knee, double s, double step, double lower, double down, double further = 0.0) {
  k.foot(knee, step - 0.25 * s, kKneelFootLifting, kLiftingPitch);
  k.foot(knee, step, shifted_back(kKneelFootHigh, 0.5 * further), kHighPitch);
  k.foot(knee, step + 0.3 * s, shifted_back(kKneelFootBack, further), kBackPitch);
  k.foot(knee, lower, shifted_back(kKneelFootDown, further), kLoweringPitch);
  k.foot(knee, down, shifted_back(kKneelFootDown, further), kKneelingPitch);
}
void kneeling_foot_up(Keyframer& k, int knee, double s, double raise, double back, double end, double further = 0.0) {
  k.foot(knee, raise, shifted_back(kKneelFootDown, further), kLoweringPitch);
  k.foot(knee, raise + 0.2 * s, shifted_back(kKneelFootBack, further), kBackPitch);
  k.foot(knee, back, shifted_back(kKneelFootHigh, 0.5 * further), kHighPitch);
  k.foot(knee, back + 0.25 * s, kKneelFootLifting, kLiftingPitch);
  k.foot(knee, end, {0, 0, 0}, 0.0);
}

BuiltAction kneel(Context& c) {
  ActionLabel label;
  label.family = "kneel";
  const int knee = chance(c.rng, 0.5) ? kLeft : kRight;
  label.side = side_name(knee);
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, kStillBefore);
  const double step = lead + 0.5 * s, lower = step + 0.5 * s, down = lower + 0.7 * s;
  const double hold = down + uniform(c.rng, kKneelingSeconds);
  const double raise = hold + 0.7 * s, back = raise + 0.5 * s, end = back + 0.5 * s;
  const double kneeling_root = kKneelingPelvisHeight - c.style.pelvis_height;
  kneeling_foot_down(k, knee, s, step, lower, down);
  k.foot(knee, hold, kKneelFootDown, kKneelingPitch);
  kneeling_foot_up(k, knee, s, raise, back, end);
  k.offset(kRootY, lower, kKneelHalfwayRoot);
  k.offset(kRootZ, lower, kKneelHalfwayBack);
  k.offset(kRootY, down, kneeling_root);
  k.offset(kRootZ, down, kKneelingBack);
  k.offset(kRootY, hold, kneeling_root);
  k.offset(kRootZ, hold, kKneelingBack);
  k.offset(kRootY, raise, kKneelHalfwayRoot);
  k.offset(kRootZ, raise, kKneelHalfwayBack);
  k.offset(kRootY, end, 0.0);
  k.offset(kRootZ, end, 0.0);
  k.offset(kSpinePitch, down, kKneelingSpinePitch);
  k.offset(kSpinePitch, hold, kKneelingSpinePitch);
  return keyframed(c, label, k, end + uniform(c.rng, kStillAfterKneeling));
}

// Picking up: bending at the hips more the less the knees bend, the hand (or both, closer
// together) reaching to the floor in front, then lifting the object to the chest.
constexpr Range kPickUpKneeBend = {0.12, 0.3};  // pelvis drop, metres
constexpr Range kHoldingSeconds = {0.3, 0.8};
constexpr double kPickUpBack = -0.1, kPickUpPelvisPitch = 0.85, kPickUpSpinePitch = 0.5, kPickUpNeckPitch = -0.1;
constexpr double kFloorReachUp = -0.49, kFloorReachForward = 0.18;          // the hand at the floor
constexpr double kBothHandsInAtReach = -0.02, kBothHandsInAtGrasp = -0.04;  // both hands close in
constexpr Vec3 kCarriedHand = {-0.04, -0.3, 0.3};
constexpr double kBothHandsInCarrying = -0.12;

BuiltAction pick_up(Context& c) {
  ActionLabel label;
  label.family = "pick_up";
  const int which = uniform_int(c.rng, 0, 2);
  label.side = which == 0 ? "left" : which == 1 ? "right" : "both";
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, kStillBefore);
  const double down = lead + 1.0 * s, grasp = down + 0.3 * s, up = grasp + 0.9 * s, hold = up + uniform(c.rng, kHoldingSeconds),
               end = hold + 0.7 * s;
  const double knees = uniform(c.rng, kPickUpKneeBend);
  for (double t : {down, grasp}) {
    k.offset(kRootY, t, -knees);
    k.offset(kRootZ, t, kPickUpBack);
    k.offset(kPelvisPitch, t, kPickUpPelvisPitch - knees);
    k.offset(kSpinePitch, t, kPickUpSpinePitch);
    k.offset(kNeckPitch, t, kPickUpNeckPitch);
  }
  const double carried_out = which == 2 ? kBothHandsInCarrying : kCarriedHand.x;
  for (int side : {kLeft, kRight}) {
    if (which != 2 && side != which) continue;
    k.hand(side, down, {which == 2 ? kBothHandsInAtReach : 0.0, kFloorReachUp, kFloorReachForward});
    k.hand(side, grasp, {which == 2 ? kBothHandsInAtGrasp : 0.0, kFloorReachUp, kFloorReachForward});
    k.hand(side, up, {carried_out, kCarriedHand.y, kCarriedHand.z});
    k.hand(side, hold, {carried_out, kCarriedHand.y, kCarriedHand.z});
  }
  return keyframed(c, label, k, end);
}

constexpr int kRepertoire = 2;  // the first repertoire of the families below

// Kneeling on both knees: down on one knee as above, then the other foot goes back beside it, the
// pelvis staying over the knees, the trunk upright; up again the other foot first.
constexpr double kKneelingUprightSpine = 0.05;
// Both shins lie on the floor behind knees under the hips: the feet reach further back (metres).
constexpr double kBothKneesBack = 0.15;

BuiltAction kneel_both(Context& c) {
  const int first = chance(c.rng, 0.5) ? kLeft : kRight, second = 1 - first;
  const ActionLabel label{"kneel_both", "both"};
  const double s = c.slow();
  Keyframer k(c.style);
  const double step = uniform(c.rng, kStillBefore) + 0.5 * s, lower = step + 0.5 * s, down = lower + 0.7 * s;
  const double second_step = down + 0.5 * s, second_lower = second_step + 0.5 * s, second_down = second_lower + 0.6 * s;
  const double hold = second_down + uniform(c.rng, kKneelingSeconds);
  const double second_raise = hold + 0.4 * s, second_back = second_raise + 0.5 * s, second_end = second_back + 0.5 * s;
  const double raise = second_end + 0.7 * s, back = raise + 0.5 * s, end = back + 0.5 * s;
  const double kneeling_root = kKneelingPelvisHeight - c.style.pelvis_height;
  kneeling_foot_down(k, first, s, step, lower, down, kBothKneesBack);
  k.foot(first, second_end, shifted_back(kKneelFootDown, kBothKneesBack), kKneelingPitch);
  kneeling_foot_up(k, first, s, raise, back, end, kBothKneesBack);
  k.foot(second, second_step - 0.25 * s, {0, 0, 0}, 0.0);
  kneeling_foot_down(k, second, s, second_step, second_lower, second_down, kBothKneesBack);
  k.foot(second, hold, shifted_back(kKneelFootDown, kBothKneesBack), kKneelingPitch);
  kneeling_foot_up(k, second, s, second_raise, second_back, second_end, kBothKneesBack);
  for (double t : {lower, raise}) {
    k.offset(kRootY, t, kKneelHalfwayRoot);
    k.offset(kRootZ, t, kKneelHalfwayBack);
  }
  for (double t : {down, second_end}) {
    k.offset(kRootY, t, kneeling_root);
    k.offset(kRootZ, t, kKneelingBack);
  }
  for (double t : {second_down, hold}) k.offset(kSpinePitch, t, kKneelingUprightSpine);
  for (const auto& [side, from, to] : {std::tuple{first, step, raise}, std::tuple{second, second_step, second_raise}}) {
    k.offset(leg_channel(side, kKneeDown), from, 0.0);
    k.offset(leg_channel(side, kKneeOut), from, 0.0);
    for (double t : {from + 0.5 * s, to + 0.3 * s}) {
      k.offset(leg_channel(side, kKneeDown), t, 1.0);
      k.offset(leg_channel(side, kKneeOut), t, -c.style.knee_out - c.style.toe_out);  // knees straight ahead
    }
  }
  for (int side : {kLeft, kRight})
    for (int channel : {kKneeDown, kKneeOut}) k.offset(leg_channel(side, static_cast<LegChannel>(channel)), end, 0.0);
  k.offset(kRootY, end, 0.0);
  k.offset(kRootZ, end, 0.0);
  return keyframed(c, label, k, end + uniform(c.rng, kStillAfterKneeling));
}

// The tree pose of yoga: the weight over the standing foot, the other foot lifted and turned out
// with its sole against the standing leg's calf or knee, the hands together at the chest and then
// overhead, held; and back.
constexpr double kTreeShiftShare = 0.9;         // of the stance half-width: the pelvis over the standing foot
constexpr Range kTreeFootHeight = {0.25, 0.4};  // the lifted ankle, metres above the floor
constexpr double kTreeFootAcross = 0.07;        // metres the lifted ankle stays from the standing one
constexpr double kTreeFootPitch = 0.7, kTreeKneeOut = 0.9, kTreeHeelUp = 0.4;
constexpr Vec3 kPrayerHands = {-0.15, -0.18, 0.2}, kOverheadPalms = {-0.13, 0.45, 0.04};
constexpr Range kTreeHeld = {1.5, 3.0};

BuiltAction tree_pose(Context& c) {
  const int stand = chance(c.rng, 0.5) ? kLeft : kRight, free = 1 - stand;
  const ActionLabel label{"tree_pose", side_name(stand)};
  const double s = c.slow();
  Keyframer k(c.style);
  const double shifted = uniform(c.rng, kStillBefore) + 0.6 * s, lifted = shifted + 0.8 * s, hands_up = lifted + 0.7 * s;
  const double held = hands_up + uniform(c.rng, kTreeHeld), hands_down = held + 0.7 * s, lowered = hands_down + 0.7 * s,
               back = lowered + 0.6 * s;
  const double across = side_sign(stand) * (2.0 * c.style.stance_half_width - kTreeFootAcross);
  const Vec3 raised = {across, uniform(c.rng, kTreeFootHeight), 0.02};
  for (double t : {shifted, lowered}) {
    k.offset(kRootX, t, side_sign(stand) * c.style.stance_half_width * kTreeShiftShare);
    k.foot(free, t, {0, 0, 0}, 0.0);
  }
  // The heel first, rolling over the toe, then the foot up, and only then across; and back.
  for (double t : {shifted + 0.15 * s, lowered - 0.15 * s}) k.foot(free, t, {0, 0, 0}, kTreeHeelUp);
  for (double t : {shifted + 0.3 * s, lowered - 0.3 * s}) k.foot(free, t, {0, 0.06, 0}, kTreeHeelUp);
  for (double t : {shifted + 0.45 * s, lowered - 0.45 * s}) k.foot(free, t, {0.3 * across, 0.12, 0.02}, kTreeHeelUp);
  for (double t : {lifted, hands_down}) {
    k.foot(free, t, raised, kTreeFootPitch);
    k.offset(leg_channel(free, kKneeOut), t, kTreeKneeOut);
  }
  k.offset(leg_channel(free, kKneeOut), lowered, 0.0);
  for (int side : {kLeft, kRight}) {
    for (double t : {lifted, hands_down}) k.hand(side, t, kPrayerHands);
    for (double t : {hands_up, held}) k.hand(side, t, kOverheadPalms);
    k.hand_rest(side, lowered);
  }
  k.offset(kRootX, back, 0.0);
  return keyframed(c, label, k, back + uniform(c.rng, kStillAfter));
}

// Lying down on the back and getting up: down to sitting as above, then the trunk lies back
// (the pelvis tipping back, the knees up, the feet where they stood, the hands by the sides),
// held, and up the same way.
constexpr double kLyingPelvisHeight = 0.13, kLyingBack = -0.5, kLyingPelvisPitch = -1.45, kLyingNeckPitch = 0.2;
constexpr Vec3 kLyingHands = {0.1, -0.4, 0.12};      // on the belly's sides, off the floor
constexpr Vec3 kRecliningHands = {0.1, -0.35, 0.2};  // lifted off the floor while the trunk lies back
constexpr double kLyingElbowOut = 1.1;               // the elbows out to the sides, above the floor
constexpr Range kLyingSeconds = {1.0, 2.0};

BuiltAction lie_down(Context& c) {
  const ActionLabel label{"lie_down"};
  const double s = c.slow();
  Keyframer k(c.style);
  const double squat = uniform(c.rng, kStillBefore) + 0.9 * s, sit = squat + 0.8 * s, lying = sit + 1.1 * s;
  const double held = lying + uniform(c.rng, kLyingSeconds), sit_up = held + 1.1 * s, rise = sit_up + 0.9 * s,
               up = rise + 0.9 * s;
  for (double t : {squat, rise}) sitting_squat_keys(k, t);
  for (double t : {sit, sit_up}) seated_keys(k, c.style, t);
  for (double t : {sit + 0.4 * s, held + 0.7 * s})
    for (int side : {kLeft, kRight}) k.hand(side, t, kRecliningHands);
  for (double t : {sit + 0.4 * s, held + 0.7 * s, lying, held})
    for (int side : {kLeft, kRight}) k.elbow(side, t, kLyingElbowOut);
  for (int side : {kLeft, kRight})
    for (double t : {sit, sit_up}) k.elbow(side, t, c.style.elbow_out[side]);
  for (double t : {lying, held}) {
    k.offset(kRootY, t, kLyingPelvisHeight - c.style.pelvis_height);
    k.offset(kRootZ, t, kLyingBack);
    k.offset(kPelvisPitch, t, kLyingPelvisPitch);
    k.offset(kSpinePitch, t, 0.0);
    k.offset(kNeckPitch, t, kLyingNeckPitch);
    for (int side : {kLeft, kRight}) {
      k.hand(side, t, kLyingHands);
      k.offset(leg_channel(side, kKneeOut), t, kSeatedKneesOut);
    }
  }
  k.offset(kRootY, up, 0.0);
  return keyframed(c, label, k, up + uniform(c.rng, kStillAfter));
}

// Falling down and getting up: the knees give way and the body drops onto the seat in a fraction
// of a second, whatever the tempo (gravity sets it), the hands thrown forward; it sits on the floor a
// moment, then gets up at its own pace the way sit_down does.
constexpr double kBuckleSeconds = 0.35, kDropSeconds = 0.3;
constexpr Vec3 kFallingHands = {0.2, -0.1, 0.4};  // thrown forward and out
constexpr Range kFallenSeconds = {0.6, 1.4};

BuiltAction fall_down(Context& c) {
  const ActionLabel label{"fall_down"};
  const double s = c.slow();
  Keyframer k(c.style);
  const double buckle = uniform(c.rng, kStillBefore) + kBuckleSeconds, floor = buckle + kDropSeconds;
  const double sat = floor + uniform(c.rng, kFallenSeconds), rise = sat + 0.9 * s, up = rise + 0.9 * s;
  sitting_squat_keys(k, buckle);
  for (double t : {floor, sat}) seated_keys(k, c.style, t);
  sitting_squat_keys(k, rise);
  for (int side : {kLeft, kRight}) k.hand(side, buckle, kFallingHands);
  k.offset(kRootY, up, 0.0);
  return keyframed(c, label, k, up + uniform(c.rng, kStillAfter));
}

// Stepping up onto a box and back down: the leading foot lifts over the box's edge onto it, the
// pelvis rises and comes forward over it as the other foot joins it; standing up there a moment,
// the other foot steps back down first, then the leading one.
constexpr Range kBoxHeight = {0.15, 0.3}, kBoxDistance = {0.3, 0.4};  // metres
constexpr double kOverTheEdge = 0.08;                                 // the foot's clearance above the box
constexpr Range kOnTheBoxSeconds = {0.6, 1.4};

BuiltAction step_up(Context& c) {
  const int lead = chance(c.rng, 0.5) ? kLeft : kRight, other = 1 - lead;
  const ActionLabel label{"step_up", side_name(lead)};
  const double s = c.slow();
  const double height = uniform(c.rng, kBoxHeight), distance = uniform(c.rng, kBoxDistance);
  Keyframer k(c.style);
  const double lift = uniform(c.rng, kStillBefore) + 0.2 * s, on_box = lift + 0.5 * s, joined = on_box + 0.9 * s;
  const double leave = joined + uniform(c.rng, kOnTheBoxSeconds), down = leave + 0.9 * s, both_down = down + 0.8 * s;
  const Vec3 on_top = {0, height, distance}, over_edge = {0, height + kOverTheEdge, 0.5 * distance};
  // Each foot: up over the edge and onto the box, later back over the edge and down where it stood.
  for (const auto& [side, up_at, down_at] : {std::tuple{lead, lift, down}, std::tuple{other, on_box + 0.3 * s, leave}}) {
    k.foot(side, up_at, {0, 0, 0}, 0.0);
    k.foot(side, up_at + 0.25 * s, over_edge, 0.2);
    k.foot(side, up_at + 0.5 * s, on_top, 0.0);
    k.foot(side, down_at, on_top, 0.0);
    k.foot(side, down_at + 0.3 * s, over_edge, 0.0);
    k.foot(side, down_at + 0.55 * s, {0, 0, 0}, 0.0);
  }
  // The pelvis: halfway up and forward with one foot up, over the box with both.
  for (double t : {on_box, down + 0.1 * s}) {
    k.offset(kRootY, t, 0.4 * height);
    k.offset(kRootZ, t, 0.55 * distance);
    k.offset(kRootX, t, side_sign(lead) * 0.3 * c.style.stance_half_width);
  }
  for (double t : {joined, leave}) {
    k.offset(kRootY, t, height);
    k.offset(kRootZ, t, distance);
    k.offset(kRootX, t, 0.0);
  }
  for (int ch : {kRootX, kRootY, kRootZ}) k.offset(ch, both_down, 0.0);
  k.offset(kSpinePitch, on_box, 0.15);  // leaning into the step up
  k.offset(kSpinePitch, joined, 0.0);
  return keyframed(c, label, k, both_down + uniform(c.rng, kStillAfter));
}

// Climbing stairs: `count` stairs of a drawn rise and depth, the first starting a little ahead;
// the feet take one stair each in turn (the last foot joins the other on the top stair), each
// lifting over the next stair's edge, the pelvis rising and coming forward over the feet. It ends
// up on the top stair, so it makes a clip on its own.
constexpr Range kStairRise = {0.14, 0.18}, kStairDepth = {0.26, 0.32};  // metres
constexpr double kFirstStairAhead = 0.15, kStairClearance = 0.07;
constexpr Range kStairStepSeconds = {0.55, 0.7};  // per step at tempo 1
constexpr double kClimbingLean = 0.12;
// Between two stairs the pelvis is this share of a rise above the lower one, the knees bent.
constexpr double kClimbingPelvisRise = 0.25, kClimbingCrouch = 0.03;

BuiltAction climb_stairs(Context& c) {
  const int lead = chance(c.rng, 0.5) ? kLeft : kRight;
  const ActionLabel label{"climb_stairs", side_name(lead), "forward", "normal", uniform_int(c.rng, 3, 6)};
  const double s = c.slow();
  const double rise = uniform(c.rng, kStairRise), depth = uniform(c.rng, kStairDepth);
  const double period = uniform(c.rng, kStairStepSeconds) * s;
  Keyframer k(c.style);
  const double begin = uniform(c.rng, kStillBefore);
  // Stair i (1-based): its top at i * rise, its middle kFirstStairAhead + (i - 0.5) * depth ahead.
  const auto stair = [&](int i) { return Vec3{0, i * rise, i == 0 ? 0.0 : kFirstStairAhead + (i - 0.5) * depth}; };
  std::array<int, 2> on = {0, 0};  // the stair each foot stands on
  double t = begin;
  for (int step = 0; step <= label.count; ++step, t += period) {
    const int side = step % 2 == 0 ? lead : 1 - lead;
    const int to = std::min(step + 1, label.count);
    const Vec3 from = stair(on[side]), target = stair(to);
    k.foot(side, t, from, 0.0);
    k.foot(side, t + 0.25 * period, {0, target.y + kStairClearance, 0.5 * (from.z + target.z)}, 0.15);
    k.foot(side, t + 0.5 * period, target, 0.0);
    k.ground(side, t, from.y);  // the foot stands on its stair (the height it leaves and lands on)
    k.ground(side, t + 0.5 * period, target.y);
    on[side] = to;
    // The pelvis over the middle of the feet, a little above the lower foot's stair.
    const Vec3 a = stair(on[0]), b = stair(on[1]);
    k.offset(kRootY, t + 0.6 * period, std::min(a.y, b.y) + (a.y == b.y ? 0.0 : kClimbingPelvisRise * rise - kClimbingCrouch));
    k.offset(kRootZ, t + 0.6 * period, 0.5 * (a.z + b.z));
    k.offset(kSpinePitch, t + 0.6 * period, step < label.count ? kClimbingLean : 0.0);
  }
  const Vec3 top = stair(label.count);
  for (int side : {kLeft, kRight}) k.foot(side, t + 0.3 * period, top, 0.0);
  k.offset(kRootY, t + 0.3 * period, top.y);
  k.offset(kRootZ, t + 0.3 * period, top.z);
  k.offset(kSpinePitch, t, 0.0);
  const double end = t + 0.3 * period + uniform(c.rng, kStillAfter);
  // Standing on the top stair at the end: the keys hold there (the end state is up the stairs).
  for (int side : {kLeft, kRight}) {
    k.foot(side, end, top, 0.0);
    k.ground(side, end, top.y);
  }
  k.offset(kRootY, end, top.y);
  k.offset(kRootZ, end, top.z);
  return keyframed(c, label, k, end);
}

}  // namespace

const std::vector<Family>& added_body_families() {
  static const std::vector<Family> group = {
      {"kneel_both", kneel_both, false, kRepertoire}, {"tree_pose", tree_pose, false, kRepertoire},
      {"step_up", step_up, false, kRepertoire},       {"lie_down", lie_down, false, kRepertoire},
      {"fall_down", fall_down, false, kRepertoire},   {"climb_stairs", climb_stairs, true, kRepertoire}};
  return group;
}

const std::vector<Family>& body_families() {
  static const std::vector<Family> group = {{"squat", squat},       {"lunge", lunge}, {"kick", kick},
                                            {"sit_down", sit_down}, {"kneel", kneel}, {"pick_up", pick_up}};
  return group;
}

}  // namespace flowmotion::corpus::families
