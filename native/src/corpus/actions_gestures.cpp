#include "flowmotion/corpus/actions_gestures.hpp"

#include <algorithm>

namespace flowmotion::corpus::families {

namespace {

constexpr int kRepertoire = 2;
// The right hand salutes and holds the phone most often.
constexpr double kRightHandChance = 0.7;

int drawn_hand(Context& c) { return chance(c.rng, kRightHandChance) ? kRight : kLeft; }

// A hand on its way between the rest and the head passes in front of the chest, never by the
// shoulder, where the elbow would fold completely.
constexpr Vec3 kInFrontOfChest = {0.02, -0.15, 0.3};

// Saluting: the hand comes up to the brow (the wrist by the temple, the elbow raised out to the
// side), held, then down; the chin lifts a little.
constexpr Vec3 kSaluteHand = {-0.08, 0.19, 0.1};
constexpr double kSaluteElbowOut = 1.2, kSaluteNeckPitch = -0.08;
constexpr Range kSaluteHeld = {0.8, 1.6};

BuiltAction salute(Context& c) {
  const int hand = drawn_hand(c);
  const ActionLabel label{"salute", side_name(hand)};
  const double s = c.slow();
  Keyframer k(c.style);
  const double up = uniform(c.rng, kStillBefore) + 0.5 * s, held = up + uniform(c.rng, kSaluteHeld), down = held + 0.6 * s;
  k.hand(hand, up - 0.25 * s, kInFrontOfChest);
  for (double t : {up, held}) {
    k.hand(hand, t, kSaluteHand);
    k.elbow(hand, t, kSaluteElbowOut);
    k.offset(kNeckPitch, t, kSaluteNeckPitch);
  }
  k.hand(hand, held + 0.3 * s, kInFrontOfChest);
  k.hand_rest(hand, down);
  k.elbow(hand, down, c.style.elbow_out[hand]);
  return keyframed(c, label, k, down + uniform(c.rng, kStillAfter));
}

// Pointing: the arm straightens (to a share of its length) forward or out to its side at about
// shoulder height, held, the head turned the same way.
constexpr double kPointReach = 0.93;  // of the arm's length
constexpr Range kPointUp = {-0.05, 0.08};
constexpr Range kPointHeld = {0.8, 1.5};
constexpr double kPointNeckYaw = 0.45;

BuiltAction point(Context& c) {
  const int hand = chance(c.rng, 0.5) ? kLeft : kRight;
  const bool sideways = chance(c.rng, 0.4);
  const ActionLabel label{"point", side_name(hand), sideways ? side_name(hand) : "forward"};
  const double s = c.slow();
  const double reach = kPointReach * c.body.arm_length(hand);
  const double up = uniform(c.rng, kPointUp);
  const double along = std::sqrt(std::max(0.0, reach * reach - up * up));
  const Vec3 target = sideways ? Vec3{along, up, 0.1} : Vec3{0.0, up, along};
  Keyframer k(c.style);
  const double raised = uniform(c.rng, kStillBefore) + 0.6 * s, held = raised + uniform(c.rng, kPointHeld), down = held + 0.7 * s;
  for (double t : {raised, held}) {
    k.hand(hand, t, target);
    k.elbow(hand, t, 0.2);
    if (sideways) k.offset(kNeckYaw, t, side_sign(hand) * kPointNeckYaw);
  }
  k.hand_rest(hand, down);
  k.elbow(hand, down, c.style.elbow_out[hand]);
  return keyframed(c, label, k, down + uniform(c.rng, kStillAfter));
}

// Drinking: the hand brings a cup up in front of the chest, then to the mouth with the head
// tipped back for each sip, lowering it to the chest between sips.
constexpr Vec3 kCupAtChest = {-0.08, -0.2, 0.3}, kCupAtMouth = {-0.11, 0.1, 0.17};
constexpr double kSipNeckPitch = -0.3, kDrinkElbowOut = 0.5;
constexpr Range kSipSeconds = {0.6, 1.1};

BuiltAction drink(Context& c) {
  const int hand = drawn_hand(c);
  const int sips = uniform_int(c.rng, 1, 2);
  const ActionLabel label{"drink", side_name(hand), "none", "none", sips};
  const double s = c.slow();
  Keyframer k(c.style);
  double t = uniform(c.rng, kStillBefore) + 0.6 * s;
  k.hand(hand, t, kCupAtChest);
  k.elbow(hand, t, kDrinkElbowOut);
  for (int i = 0; i < label.count; ++i) {
    t += 0.5 * s;
    k.hand(hand, t, kCupAtMouth);
    k.offset(kNeckPitch, t, kSipNeckPitch);
    t += uniform(c.rng, kSipSeconds);
    k.hand(hand, t, kCupAtMouth);
    k.offset(kNeckPitch, t, kSipNeckPitch);
    t += 0.5 * s;
    k.hand(hand, t, kCupAtChest);
    k.offset(kNeckPitch, t, 0.0);
  }
  k.elbow(hand, t, kDrinkElbowOut);
  const double down = t + 0.6 * s;
  k.hand_rest(hand, down);
  k.elbow(hand, down, c.style.elbow_out[hand]);
  return keyframed(c, label, k, down + uniform(c.rng, kStillAfter));
}

// Talking on the phone: the hand holds the phone at the ear, the head tilted towards it, with a
// few small nods while talking; then down.
constexpr Vec3 kPhoneAtEar = {-0.03, 0.17, 0.04};
constexpr double kPhoneElbowOut = 0.35, kPhoneNeckRoll = 0.12;
constexpr Range kTalkSeconds = {2.0, 3.5};
constexpr double kTalkNod = 0.1;

BuiltAction talk_on_phone(Context& c) {
  const int hand = drawn_hand(c);
  const ActionLabel label{"talk_on_phone", side_name(hand)};
  const double s = c.slow();
  Keyframer k(c.style);
  const double at_ear = uniform(c.rng, kStillBefore) + 0.7 * s, done = at_ear + uniform(c.rng, kTalkSeconds);
  const double roll = hand == kLeft ? -kPhoneNeckRoll : kPhoneNeckRoll;  // > 0 leans right
  k.hand(hand, at_ear - 0.35 * s, kInFrontOfChest);
  k.hand(hand, done + 0.35 * s, kInFrontOfChest);
  for (double t : {at_ear, done}) {
    k.hand(hand, t, kPhoneAtEar);
    k.elbow(hand, t, kPhoneElbowOut);
    k.offset(kNeckRoll, t, roll);
  }
  for (double t = at_ear + 0.3; t + 0.6 < done; t += uniform(c.rng, 0.9, 1.3)) {
    k.offset(kNeckPitch, t, 0.0);
    k.offset(kNeckPitch, t + 0.3, kTalkNod);
    k.offset(kNeckPitch, t + 0.6, 0.0);
  }
  const double down = done + 0.7 * s;
  k.hand_rest(hand, down);
  k.elbow(hand, down, c.style.elbow_out[hand]);
  return keyframed(c, label, k, down + uniform(c.rng, kStillAfter));
}

// Clapping above the head: both arms up, the hands meeting at the midline over the head.
constexpr Range kOverheadClapPeriod = {0.4, 0.55};  // seconds at tempo 1
constexpr Range kOverheadHandsUp = {0.38, 0.45}, kOverheadHandsForward = {0.02, 0.12};
constexpr double kOverheadApart = 0.02, kOverheadTogether = -0.165, kOverheadElbowOut = 0.5;
constexpr Vec3 kArmsOutOnTheWayUp = {0.4, 0.0, 0.12};  // the arms rise and come down out to the sides

BuiltAction clap_overhead(Context& c) {
  const ActionLabel label{"clap_overhead", "both", "none", "none", uniform_int(c.rng, 2, 5)};
  const double s = c.slow();
  Keyframer k(c.style);
  const double ready = uniform(c.rng, kStillBefore) + 0.7 * s;
  const double period = uniform(c.rng, kOverheadClapPeriod) * s;
  const double up = uniform(c.rng, kOverheadHandsUp), forward = uniform(c.rng, kOverheadHandsForward);
  double t = ready;
  for (int side : {kLeft, kRight}) {
    k.hand(side, ready - 0.35 * s, kArmsOutOnTheWayUp);
    k.hand(side, ready, {kOverheadApart, up, forward});
    k.elbow(side, ready, kOverheadElbowOut);
  }
  for (int i = 0; i < label.count; ++i, t += period)
    for (int side : {kLeft, kRight}) {
      k.hand(side, t + 0.5 * period, {kOverheadTogether, up, forward});
      k.hand(side, t + period, {kOverheadApart, up, forward});
    }
  const double down = t + 0.7 * s;
  for (int side : {kLeft, kRight}) {
    k.hand(side, t + 0.35 * s, kArmsOutOnTheWayUp);
    k.elbow(side, t, kOverheadElbowOut);
    k.hand_rest(side, down);
    k.elbow(side, down, c.style.elbow_out[side]);
  }
  return keyframed(c, label, k, down + uniform(c.rng, kStillAfter));
}

// Nodding: the head tips forward and back `count` times.
constexpr Range kNodPitch = {0.35, 0.5};
constexpr Range kNodPeriod = {0.5, 0.7};  // seconds at tempo 1

BuiltAction nod(Context& c) {
  const ActionLabel label{"nod", "none", "none", "none", uniform_int(c.rng, 1, 4)};
  const double s = c.slow();
  Keyframer k(c.style);
  double t = uniform(c.rng, kStillBefore);
  const double period = uniform(c.rng, kNodPeriod) * s, pitch = uniform(c.rng, kNodPitch);
  k.offset(kNeckPitch, t, 0.0);
  for (int i = 0; i < label.count; ++i, t += period) {
    k.offset(kNeckPitch, t + 0.45 * period, pitch);
    k.offset(kNeckPitch, t + period, 0.0);
  }
  return keyframed(c, label, k, t + uniform(c.rng, kStillAfter));
}

// Boxing: a guard with the fists by the chin and the knees soft, then punches alternating the
// lead hand's jab and the rear hand's cross (turning the trunk into it), back to the guard each time.
constexpr Vec3 kBoxingGuard = {-0.06, -0.1, 0.22};
constexpr Vec3 kJabFist = {-0.07, -0.05, 0.5}, kCrossFist = {-0.15, -0.05, 0.5};
constexpr Range kBoxingPunchPeriod = {0.4, 0.55};  // seconds at tempo 1
constexpr double kCrossSpineYaw = 0.35, kJabSpineYaw = 0.1, kBoxingKnees = -0.04;

BuiltAction box(Context& c) {
  const ActionLabel label{"box", "both", "none", "none", uniform_int(c.rng, 2, 6)};
  const int lead = chance(c.rng, 0.75) ? kLeft : kRight;  // most box orthodox: the left leads
  const double s = c.slow();
  Keyframer k(c.style);
  const double guard = uniform(c.rng, kStillBefore) + 0.5 * s;
  const double period = uniform(c.rng, kBoxingPunchPeriod) * s;
  for (int side : {kLeft, kRight}) k.hand(side, guard, kBoxingGuard);
  k.offset(kRootY, guard, kBoxingKnees);
  double t = guard;
  for (int i = 0; i < label.count; ++i, t += period) {
    const int hand = i % 2 == 0 ? lead : 1 - lead;
    const double twist = -side_sign(hand) * (hand == lead ? kJabSpineYaw : kCrossSpineYaw);
    k.hand(hand, t + 0.4 * period, hand == lead ? kJabFist : kCrossFist);
    k.offset(kSpineYaw, t + 0.4 * period, twist);
    k.offset(kPelvisYaw, t + 0.4 * period, 0.3 * twist);
    k.hand(hand, t + period, kBoxingGuard);
    k.offset(kSpineYaw, t + period, 0.0);
    k.offset(kPelvisYaw, t + period, 0.0);
  }
  k.offset(kRootY, t, kBoxingKnees);
  for (int side : {kLeft, kRight}) k.hand(side, t, kBoxingGuard);
  return keyframed(c, label, k, t + 0.6 * s + uniform(c.rng, kStillAfter));
}

}  // namespace

const std::vector<Family>& gesture_families() {
  static const std::vector<Family> group = {{"salute", salute, false, kRepertoire},
                                            {"point", point, false, kRepertoire},
                                            {"drink", drink, false, kRepertoire},
                                            {"talk_on_phone", talk_on_phone, false, kRepertoire},
                                            {"clap_overhead", clap_overhead, false, kRepertoire},
                                            {"nod", nod, false, kRepertoire},
                                            {"box", box, false, kRepertoire}};
  return group;
}

}  // namespace flowmotion::corpus::families
