#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "flowmotion/evaluation/measures/action_measures.hpp"
#include "synthetic_body.hpp"

namespace mx = flowmotion::metrics;
using flowmotion::FloatArray;
using flowmotion::kPi;
using flowmotion::Vec3;

using namespace flowmotion::testing;  // the synthetic body: Placement, motion, ramp, joint indices

TEST(ActionMeasures, TravelIsMeasuredAgainstTheInitialFacing) {
  const double heading = 60.0 * kPi / 180.0;
  const Vec3 forward{std::sin(heading), 0, std::cos(heading)}, left{std::cos(heading), 0, -std::sin(heading)};
  const auto travel_along = [&](Vec3 direction, double metres) {
    return mx::measure_travel(motion(40, [&](int64_t f) { return Placement{direction * (metres * f / 39.0), heading}; }));
  };
  const auto ahead = travel_along(forward, 1.5);
  EXPECT_EQ(ahead.direction, "forward");
  EXPECT_NEAR(ahead.forward, 1.5, 1e-5);
  EXPECT_NEAR(ahead.left, 0.0, 1e-5);
  EXPECT_EQ(travel_along(forward, -1.0).direction, "backward");
  EXPECT_EQ(travel_along(left, 0.6).direction, "left");
  EXPECT_EQ(travel_along(left, -0.6).direction, "right");
  EXPECT_EQ(travel_along(forward, 0.1).direction, "none");
}

TEST(ActionMeasures, HeadingChangeIsSignedAndUnwrapped) {
  const auto turn = [](double from_degrees, double to_degrees) {
    return mx::heading_change_degrees(motion(60, [&](int64_t f) {
      const double degrees = from_degrees + (to_degrees - from_degrees) * ramp(f, 60, 10);
      return Placement{{}, degrees * kPi / 180.0};
    }));
  };
  EXPECT_NEAR(turn(0, 90), 90.0, 1e-3);     // to the left
  EXPECT_NEAR(turn(0, -90), -90.0, 1e-3);   // to the right
  EXPECT_NEAR(turn(170, 260), 90.0, 1e-3);  // across the +-180 seam
  EXPECT_NEAR(turn(30, 30 - 360), -360.0, 1e-3);
}

TEST(ActionMeasures, CircleDirectionSeenFromAbove) {
  // Walking forward while turning left: centre 1 m to the initial left; that is counterclockwise
  // seen from above (a positive rotation about +Y). Mirroring x makes it clockwise.
  for (double mirror : {1.0, -1.0}) {
    const FloatArray joints = motion(81, [&](int64_t f) {
      const double phi = 2.0 * kPi * f / 80.0;
      return Placement{{mirror * (1.0 - std::cos(phi)), 0, std::sin(phi)}, mirror * phi};
    });
    EXPECT_EQ(mx::circle_direction(joints), mirror > 0 ? "counterclockwise" : "clockwise");
    // End headings are means over 5 frames: phi of frames 0..4 and 76..80, 2 pi 76 / 80 apart.
    EXPECT_NEAR(mx::heading_change_degrees(joints), mirror * 360.0 * 76.0 / 80.0, 1e-3);
  }
  EXPECT_EQ(mx::circle_direction(motion(40, [](int64_t f) { return Placement{{0, 0, 0.05 * f}}; })), "none");
}

TEST(ActionMeasures, TheMovingHandOrLegIsFoundInTheBodyFrame) {
  // The whole body turns by 90 degrees while the right wrist rises 0.5 m: only the right hand moves
  // relative to the body.
  const auto raise = [](std::vector<int> wrists, double metres) {
    return motion(40, [=](int64_t f) {
      Placement p{{}, 0.5 * kPi * f / 39.0};
      for (int w : wrists) p.pose[static_cast<size_t>(w)].y += metres * f / 39.0;
      return p;
    });
  };
  const auto right = mx::hand_activity(raise({kRightWrist}, 0.5));
  EXPECT_EQ(right.side, "right");
  EXPECT_NEAR(right.right, 0.5, 1e-5);
  EXPECT_NEAR(right.left, 0.0, 1e-5);
  EXPECT_EQ(mx::hand_activity(raise({kLeftWrist, kRightWrist}, 0.5)).side, "both");
  EXPECT_EQ(mx::hand_activity(raise({kLeftWrist}, 0.05)).side, "none");
  const FloatArray kick = motion(30, [](int64_t f) {
    Placement p;
    p.pose[kLeftAnkle] += Vec3{0, 0.4, 0.3} * std::sin(kPi * f / 29.0);
    return p;
  });
  const auto legs = mx::leg_activity(kick);
  EXPECT_EQ(legs.side, "left");
  EXPECT_NEAR(legs.left, 0.5, 1e-3);
}

TEST(ActionMeasures, RepetitionsArePeaksOfEnoughProminence) {
  std::vector<double> three;
  for (int f = 0; f <= 60; ++f) three.push_back(-std::cos(2.0 * kPi * 3.0 * f / 60.0));
  EXPECT_EQ(mx::count_repetitions(three, 0.5), 3);  // prominence 2 each
  // Wiggles of 0.2 on top of every sample add peaks of prominence about 0.2 only.
  std::vector<double> wiggly = three;
  for (size_t i = 0; i < wiggly.size(); ++i) wiggly[i] += (i % 2 ? 0.1 : -0.1);
  EXPECT_EQ(mx::count_repetitions(wiggly, 0.5), 3);
  EXPECT_EQ(mx::count_repetitions(three, 2.5), 0);
  // The ends are no peaks: cos over 3 periods has 2 interior maxima.
  std::vector<double> dips;
  for (double v : three) dips.push_back(-v);
  EXPECT_EQ(mx::count_repetitions(dips, 0.5), 2);
  // Three punches of 0.3 from a guard held at 0.25 (raised from 0 once): 3 peaks of prominence 0.3.
  const std::vector<double> guarded{0, 0.25, 0.55, 0.25, 0.55, 0.25, 0.25, 0.55, 0.25, 0};
  EXPECT_EQ(mx::count_repetitions(guarded, 0.2), 3);
}

TEST(ActionMeasures, SignalsForRepetitions) {
  const FloatArray reach = motion(20, [](int64_t f) {
    Placement p{{1.0, 0, 2.0}, kPi / 2};
    p.pose[kRightWrist].z += 0.03 * f;  // punching along the body's facing
    return p;
  });
  EXPECT_NEAR(mx::forward_reach(reach, kRightWrist).back(), 0.57, 1e-5);
  EXPECT_NEAR(mx::joint_distance(reach, kLeftWrist, kRightWrist).front(), 0.4, 1e-6);
  EXPECT_NEAR(mx::joint_height(reach, kLeftWrist).front(), 0.85, 1e-6);
}

TEST(ActionMeasures, JumpHeightIsTheRiseOfTheLowestFoot) {
  const FloatArray jump = motion(30, [](int64_t f) {
    Placement p;
    if (f >= 10 && f < 15) p.root.y = 0.15;
    return p;
  });
  EXPECT_NEAR(mx::jump_height(jump), 0.15, 1e-6);
  // Alternating steps: one foot always down.
  const FloatArray steps = motion(40, [](int64_t f) {
    Placement p;
    const size_t lifted = (f / 10) % 2 ? 7 : 8;  // left or right ankle
    p.pose[lifted].y += 0.1;
    p.pose[lifted + 3].y += 0.1;  // with its toe
    return p;
  });
  EXPECT_NEAR(mx::jump_height(steps), 0.0, 1e-6);
}

TEST(ActionMeasures, JointSpeeds) {
  const FloatArray flick = motion(10, [](int64_t f) {
    Placement p;
    if (f >= 5) p.pose[kRightWrist].z += 0.2;  // 20 cm in one frame: 4 m/s
    return p;
  });
  EXPECT_NEAR(mx::peak_joint_speed(flick, kRightWrist), 4.0, 1e-5);
  EXPECT_DOUBLE_EQ(mx::peak_joint_speed(flick, kLeftWrist), 0.0);
  // The body 10 cm lower from frame 5 on, then back up 30 cm at frame 8: only the drop counts.
  const FloatArray dip = motion(10, [](int64_t f) { return Placement{{0, f >= 8 ? 0.2 : f >= 5 ? -0.1 : 0.0, 0}}; });
  EXPECT_NEAR(mx::peak_descent_speed(dip, 0), 2.0, 1e-5);
  EXPECT_DOUBLE_EQ(mx::peak_descent_speed(flick, kRightWrist), 0.0);
  EXPECT_DOUBLE_EQ(mx::mean_joint_speed(motion(10, [](int64_t) { return Placement{}; })), 0.0);
  // 5 cm a frame at 20 fps.
  EXPECT_NEAR(mx::mean_joint_speed(motion(10, [](int64_t f) { return Placement{{0.05 * f, 0, 0}}; })), 1.0, 1e-5);
}

TEST(ActionMeasures, RejectOtherSkeletons) { EXPECT_THROW(mx::measure_travel(FloatArray({10, 21, 3})), std::invalid_argument); }

TEST(ActionMeasures, SteppingInPlaceStaysWithinItsSwayAndCountsItsSteps) {
  // Four steps in 80 frames, the ankles lifting 10 cm in turn while the pelvis sways 5 cm.
  const FloatArray in_place = motion(80, [](int64_t f) {
    Placement p{{0.05 * std::sin(kPi * f / 20.0), 0, 0}};
    p.pose[(f / 20) % 2 ? kRightAnkle : kLeftAnkle].y += 0.1 * std::sin(kPi * (f % 20) / 20.0);
    return p;
  });
  EXPECT_NEAR(mx::root_excursion(in_place), 0.05, 1e-3);
  EXPECT_EQ(mx::step_count(in_place), 4);
  EXPECT_NEAR(mx::root_excursion(motion(40, [](int64_t f) { return Placement{{0, 0, 0.05 * f}}; })), 1.95, 1e-5);
  EXPECT_EQ(mx::step_count(motion(40, [](int64_t) { return Placement{}; })), 0);
}

TEST(ActionMeasures, KneeLiftIsTheKneesRiseAboveAHangingThigh) {
  EXPECT_NEAR(mx::knee_lift(motion(10, [](int64_t) { return Placement{}; })), 0.0, 1e-6);
  // The left thigh (40 cm) raised level in the middle frame.
  const FloatArray march = motion(11, [](int64_t f) {
    Placement p;
    if (f == 5) p.pose[kLeftKnee] = {0.1, 0.9, 0.4};
    return p;
  });
  EXPECT_NEAR(mx::knee_lift(march), 0.4, 1e-6);
}

TEST(ActionMeasures, HeelHeightOfTheStandingFoot) {
  // The synthetic feet stand with the ankle 6 cm above the toe; on the toes the ankles rise 7 cm.
  EXPECT_NEAR(mx::heel_height(motion(10, [](int64_t) { return Placement{}; })), 0.06, 1e-6);
  const FloatArray on_toes = motion(10, [](int64_t) {
    Placement p;
    for (int ankle : {kLeftAnkle, kRightAnkle}) p.pose[static_cast<size_t>(ankle)].y += 0.07;
    return p;
  });
  EXPECT_NEAR(mx::heel_height(on_toes), 0.13, 1e-6);
}

TEST(ActionMeasures, HandsAtTheHeadAndOverhead) {
  // The right wrist at the head in the last 6 of 10 frames; both wrists overhead in the last 3.
  const FloatArray hands = motion(10, [](int64_t f) {
    Placement p;
    if (f >= 4) p.pose[kRightWrist] = {-0.1, 1.6, 0.1};
    if (f >= 7)
      for (int wrist : {kLeftWrist, kRightWrist}) p.pose[static_cast<size_t>(wrist)].y = 1.9;
    return p;
  });
  EXPECT_NEAR(mx::near_head_share(hands, kRightWrist), 0.3, 1e-6);  // overhead is 25 cm above the head
  EXPECT_NEAR(mx::near_head_share(hands, kLeftWrist), 0.0, 1e-6);
  EXPECT_NEAR(mx::overhead_share(hands), 0.3, 1e-6);
}

TEST(ActionMeasures, PointingDirectionInTheBodyFrame) {
  // Turned 90 degrees to the left, the body points its right arm ahead of it or out to its right.
  const auto pointing = [](Vec3 reach) {
    return mx::pointing_direction(motion(20,
                                         [=](int64_t f) {
                                           Placement p{{2, 0, 1}, kPi / 2};
                                           p.pose[kRightWrist] += reach * (f / 19.0);
                                           return p;
                                         }),
                                  kRightWrist);
  };
  EXPECT_EQ(pointing({0, 0.5, 0.5}), "forward");
  EXPECT_EQ(pointing({-0.5, 0.5, 0.1}), "right");
  EXPECT_EQ(pointing({0, 0, 0.05}), "none");
}

TEST(ActionMeasures, HeadTiltRisesWithEachNod) {
  const FloatArray nods = motion(61, [](int64_t f) {
    Placement p{{}, 1.0};
    p.pose[kHead].z += 0.04 * bumps(f, 61, 3);
    return p;
  });
  const std::vector<double> tilt = mx::head_tilt(nods);
  EXPECT_NEAR(tilt.front(), 0.02, 1e-6);  // the synthetic head sits 2 cm ahead of the neck
  EXPECT_EQ(mx::count_repetitions(tilt, 0.02), 3);
}

TEST(ActionMeasures, KneelingHeightAndStandingOnOneLeg) {
  // Both knees come down 45 cm, the right one only to 10 cm above its standing height of 50 cm.
  const FloatArray kneeling = motion(20, [](int64_t f) {
    Placement p;
    const double down = std::min(1.0, f / 10.0);
    p.pose[kLeftKnee].y -= 0.45 * down;
    p.pose[kRightKnee].y -= 0.4 * down;
    return p;
  });
  EXPECT_NEAR(mx::kneeling_height(kneeling), 0.1, 1e-6);
  // The right ankle 30 cm up in the last half of the frames.
  const FloatArray one_leg = motion(20, [](int64_t f) {
    Placement p;
    if (f >= 10) p.pose[kRightAnkle].y += 0.3;
    return p;
  });
  EXPECT_NEAR(mx::one_leg_share(one_leg), 0.5, 1e-6);
  EXPECT_NEAR(mx::one_leg_share(motion(20, [](int64_t) { return Placement{}; })), 0.0, 1e-6);
}

TEST(ActionMeasures, SidewaysOffsetAlongTheInitialLeft) {
  // Facing +x (turned 90 degrees left), the body's left is -z: swaying 10 cm that way twice.
  const FloatArray sway = motion(41, [](int64_t f) { return Placement{{0, 0, -0.1 * bumps(f, 41, 2)}, kPi / 2}; });
  const std::vector<double> offset = mx::sideways_offset(sway);
  EXPECT_NEAR(offset[10], 0.1, 1e-6);
  EXPECT_EQ(mx::count_repetitions(offset, 0.05), 2);
}

TEST(ActionMeasures, HandsTogetherShare) {
  // The wrists, 40 cm apart standing, meet in front in the last quarter of the frames.
  const FloatArray grip = motion(20, [](int64_t f) {
    Placement p;
    if (f >= 15)
      for (int wrist : {kLeftWrist, kRightWrist}) p.pose[static_cast<size_t>(wrist)] = {0, 1.0, 0.3};
    return p;
  });
  EXPECT_NEAR(mx::hands_together_share(grip), 0.25, 1e-6);
}

TEST(ActionMeasures, StandingUpOnSomethingAndTheFootThatLeadsThere) {
  // The right foot steps up 20 cm at frame 5, the left joins it at frame 10, both stay up to 19.
  const FloatArray step = motion(20, [](int64_t f) {
    Placement p;
    for (auto [ankle, toe, from] : {std::tuple{kRightAnkle, kRightToe, 5}, std::tuple{kLeftAnkle, kLeftToe, 10}})
      if (f >= from)
        for (int j : {ankle, toe}) p.pose[static_cast<size_t>(j)].y += 0.2;
    return p;
  });
  EXPECT_NEAR(mx::raised_share(step), 0.5, 1e-6);
  EXPECT_EQ(mx::first_lifted_foot(step), "right");
  EXPECT_EQ(mx::first_lifted_foot(motion(10, [](int64_t) { return Placement{}; })), "none");
}
