#include "flowmotion/corpus/actions_sport.hpp"

#include <initializer_list>
#include <utility>

namespace flowmotion::corpus::families {

namespace {

constexpr int kRepertoire = 2;
constexpr double kRightHandedChance = 0.75;

// Golf: hand targets for a right-handed golfer (a left-handed one mirrors them): each hand's
// (out, up, forward) from its shoulder, the hands meeting on the club. The trunk bends over the
// ball and turns away on the backswing, through and beyond on the follow-through, where the
// trailing heel comes up. Times in seconds at tempo 1.
constexpr Vec3 kAddressHands = {-0.19, -0.42, 0.25};                                   // both hands low in front, at the midline
constexpr Vec3 kTopLeadHand = {-0.34, 0.06, 0.14}, kTopTrailHand = {0.14, 0.1, 0.14};  // lead: left
constexpr Vec3 kFinishLeadHand = {0.14, 0.12, 0.12}, kFinishTrailHand = {-0.34, 0.1, 0.14};
constexpr double kAddressSpinePitch = 0.35, kAddressNeckPitch = 0.3, kAddressKnees = -0.05;
constexpr double kTopSpineYaw = 0.65, kTopPelvisYaw = 0.25, kFinishSpineYaw = 0.75, kFinishPelvisYaw = 0.45;
constexpr double kFinishSpinePitch = 0.05, kFinishHeel = 0.5;
constexpr Range kAddressSeconds = {0.4, 0.8}, kFinishSeconds = {0.6, 1.0};

BuiltAction golf_swing(Context& c) {
  const bool right_handed = chance(c.rng, kRightHandedChance);
  const ActionLabel label{"golf_swing", right_handed ? "right" : "left"};
  const int lead = right_handed ? kLeft : kRight, trail = 1 - lead;
  const double towards_trail = right_handed ? -1.0 : 1.0;  // yaw sign turning to the trailing side
  const double s = c.slow();
  Keyframer k(c.style);
  const double address = uniform(c.rng, kStillBefore) + 0.8 * s, ready = address + uniform(c.rng, kAddressSeconds);
  const double top = ready + 0.9 * s, impact = top + 0.25 * s, finish = impact + 0.35 * s;
  const double held = finish + uniform(c.rng, kFinishSeconds), back = held + 0.9 * s;
  using ChannelValue = std::pair<int, double>;
  const std::initializer_list<ChannelValue> at_address = {{kSpinePitch, kAddressSpinePitch},
                                                          {kNeckPitch, kAddressNeckPitch},
                                                          {kRootY, kAddressKnees},
                                                          {kSpineYaw, 0.0},
                                                          {kPelvisYaw, 0.0}};
  for (double t : {address, ready, impact}) {
    for (int side : {kLeft, kRight}) k.hand(side, t, kAddressHands);
    for (const auto& [channel, value] : at_address) k.offset(channel, t, value);
  }
  k.hand(lead, top, kTopLeadHand);
  k.hand(trail, top, kTopTrailHand);
  k.offset(kSpineYaw, top, towards_trail * kTopSpineYaw);
  k.offset(kPelvisYaw, top, towards_trail * kTopPelvisYaw);
  for (double t : {finish, held}) {
    k.hand(lead, t, kFinishLeadHand);
    k.hand(trail, t, kFinishTrailHand);
    k.offset(kSpineYaw, t, -towards_trail * kFinishSpineYaw);
    k.offset(kPelvisYaw, t, -towards_trail * kFinishPelvisYaw);
    k.offset(kSpinePitch, t, kFinishSpinePitch);
    k.offset(kNeckPitch, t, 0.0);
    k.foot_pitch(trail, t, kFinishHeel);
  }
  k.foot_pitch(trail, impact, 0.0);
  for (int side : {kLeft, kRight}) k.hand_rest(side, back);
  return keyframed(c, label, k, back + uniform(c.rng, kStillAfter));
}

// A tennis forehand, `count` times: from a ready stance (the racket hand in front) the racket hand goes
// back and out at waist height with the trunk turned away, the other hand staying in front, then
// swings forward across the body and finishes over the other shoulder, the trunk turned through.
constexpr Vec3 kReadyHand = {-0.05, -0.3, 0.12}, kFreeHand = {0.02, -0.4, 0.15};  // racket hand, other hand
constexpr Vec3 kBackswingHand = {0.35, -0.2, -0.35}, kContactHand = {0.1, -0.15, 0.48}, kOverShoulderHand = {-0.3, 0.12, 0.2};
constexpr double kBackswingSpineYaw = 0.6, kFollowSpineYaw = 0.55, kForehandKnees = -0.04;
constexpr Range kBetweenShots = {0.3, 0.6};

BuiltAction tennis_swing(Context& c) {
  const int hand = chance(c.rng, kRightHandedChance) ? kRight : kLeft;
  const ActionLabel label{"tennis_swing", side_name(hand), "none", "none", uniform_int(c.rng, 1, 2)};
  const double away = side_sign(hand);  // yaw > 0 turns left: a right-hander turns right, away
  const double s = c.slow();
  Keyframer k(c.style);
  double t = uniform(c.rng, kStillBefore) + 0.6 * s;
  k.hand(hand, t, kReadyHand);
  k.hand(1 - hand, t, kFreeHand);
  k.offset(kRootY, t, kForehandKnees);
  for (int i = 0; i < label.count; ++i) {
    const double back = t + 0.6 * s, contact = back + 0.2 * s, follow = contact + 0.2 * s, ready = follow + 0.6 * s;
    k.hand(hand, back, kBackswingHand);
    k.offset(kSpineYaw, back, -away * kBackswingSpineYaw);
    k.hand(hand, contact, kContactHand);
    k.offset(kSpineYaw, contact, 0.0);
    k.hand(hand, follow, kOverShoulderHand);
    k.offset(kSpineYaw, follow, away * kFollowSpineYaw);
    k.hand(hand, ready, kReadyHand);
    k.offset(kSpineYaw, ready, 0.0);
    t = ready + uniform(c.rng, kBetweenShots);
    k.hand(hand, t, kReadyHand);
    k.hand(1 - hand, t, kFreeHand);
    k.offset(kRootY, t, kForehandKnees);
  }
  for (int side : {kLeft, kRight}) k.hand_rest(side, t + 0.6 * s);
  return keyframed(c, label, k, t + 0.6 * s + uniform(c.rng, kStillAfter));
}

}  // namespace

const std::vector<Family>& sport_families() {
  static const std::vector<Family> group = {{"golf_swing", golf_swing, false, kRepertoire},
                                            {"tennis_swing", tennis_swing, false, kRepertoire}};
  return group;
}

}  // namespace flowmotion::corpus::families
