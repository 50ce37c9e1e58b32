#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "flowmotion/evaluation/label_accuracy.hpp"
#include "synthetic_body.hpp"

namespace mx = flowmotion::metrics;
namespace ft = flowmotion::testing;
using flowmotion::FloatArray;
using flowmotion::kPi;
using flowmotion::Vec3;
using flowmotion::corpus::ActionLabel;

namespace {

ActionLabel label(std::string family, std::string side = "none", std::string direction = "none", int count = 0,
                  double turn_degrees = 0.0) {
  ActionLabel a;
  a.family = std::move(family);
  a.side = std::move(side);
  a.direction = std::move(direction);
  a.count = count;
  a.turn_degrees = turn_degrees;
  return a;
}

// attribute -> passed, for the checks of one action.
std::map<std::string, bool> verdicts(const FloatArray& joints, const ActionLabel& action) {
  std::map<std::string, bool> out;
  for (const auto& check : mx::check_action(joints, action)) out[check.attribute] = check.passed;
  return out;
}

using Verdicts = std::map<std::string, bool>;

FloatArray walk(int64_t frames, double metres, double heading = 0.0) {
  return ft::motion(frames, [=](int64_t f) {
    const double d = metres * f / static_cast<double>(frames - 1);
    return ft::Placement{{d * std::sin(heading), 0, d * std::cos(heading)}, heading};
  });
}

FloatArray turn(double degrees) {
  return ft::motion(60, [=](int64_t f) { return ft::Placement{{}, degrees * kPi / 180.0 * ft::ramp(f, 60, 10)}; });
}

// `count` jumps of 15 cm, each after a moment standing: 20 frames a jump.
FloatArray jumps(int count) {
  return ft::motion(20 * count + 1, [=](int64_t f) {
    const double phase = static_cast<double>(f % 20) / 20.0;
    ft::Placement p;
    if (phase >= 0.5) p.root.y = 0.15 * std::sin(2.0 * kPi * (phase - 0.5));
    return p;
  });
}

}  // namespace

TEST(LabelAccuracy, DirectionOfTravel) {
  const FloatArray forward = walk(40, 2.0, 0.7);
  EXPECT_EQ(verdicts(forward, label("walk_forward", "none", "forward")), (Verdicts{{"direction", true}}));
  EXPECT_EQ(verdicts(forward, label("walk_backward", "none", "backward")), (Verdicts{{"direction", false}}));
  EXPECT_EQ(verdicts(walk(40, -1.0), label("walk_backward", "none", "backward")), (Verdicts{{"direction", true}}));
}

TEST(LabelAccuracy, TurnDirectionAndAngle) {
  EXPECT_EQ(verdicts(turn(90), label("turn_in_place", "none", "left", 0, 90)), (Verdicts{{"turn", true}}));
  EXPECT_EQ(verdicts(turn(-90), label("turn_in_place", "none", "left", 0, 90)), (Verdicts{{"turn", false}}));
  EXPECT_EQ(verdicts(turn(30), label("turn_in_place", "none", "left", 0, 90)), (Verdicts{{"turn", false}}));
  // Turning around either way is "around".
  EXPECT_EQ(verdicts(turn(-175), label("turn_in_place", "none", "around", 0, 180)), (Verdicts{{"turn", true}}));
}

TEST(LabelAccuracy, CircleDirection) {
  const FloatArray counterclockwise = ft::motion(81, [](int64_t f) {
    const double phi = 2.0 * kPi * f / 80.0;
    return ft::Placement{{1.0 - std::cos(phi), 0, std::sin(phi)}, phi};
  });
  EXPECT_EQ(verdicts(counterclockwise, label("walk_circle", "none", "counterclockwise", 0, 360)),
            (Verdicts{{"circle", true}, {"turn", true}}));
  EXPECT_EQ(verdicts(counterclockwise, label("walk_circle", "none", "clockwise", 0, -360)),
            (Verdicts{{"circle", false}, {"turn", false}}));
}

TEST(LabelAccuracy, WhichHandWavesAndHowManyPunches) {
  const FloatArray right_wave = ft::motion(60, [](int64_t f) {
    ft::Placement p;
    p.pose[ft::kRightWrist] += Vec3{-0.1 * std::sin(f * 0.5), 0.7, 0.1} * std::min(1.0, f / 10.0);
    return p;
  });
  EXPECT_EQ(verdicts(right_wave, label("wave", "right")), (Verdicts{{"side", true}}));
  EXPECT_EQ(verdicts(right_wave, label("wave", "left")), (Verdicts{{"side", false}}));
  const FloatArray punches = ft::motion(61, [](int64_t f) {
    ft::Placement p;
    p.pose[ft::kLeftWrist] += Vec3{-0.1, 0.5, 0.5} * ft::bumps(f, 61, 3);
    return p;
  });
  EXPECT_EQ(verdicts(punches, label("punch", "left", "forward", 3)), (Verdicts{{"side", true}, {"count", true}}));
  EXPECT_EQ(verdicts(punches, label("punch", "left", "forward", 2)), (Verdicts{{"side", true}, {"count", false}}));
}

TEST(LabelAccuracy, KicksClapsAndBows) {
  const FloatArray kicks = ft::motion(41, [](int64_t f) {
    ft::Placement p;
    const Vec3 lift = Vec3{0, 0.45, 0.4} * ft::bumps(f, 41, 2);
    p.pose[ft::kRightAnkle] += lift;
    p.pose[ft::kRightToe] += lift;
    return p;
  });
  EXPECT_EQ(verdicts(kicks, label("kick", "right", "forward", 2)), (Verdicts{{"side", true}, {"count", true}}));
  const FloatArray claps = ft::motion(61, [](int64_t f) {
    ft::Placement p;
    const double closing = 0.18 * ft::bumps(f, 61, 4);
    p.pose[ft::kLeftWrist] += Vec3{-closing, 0.3, 0.3};
    p.pose[ft::kRightWrist] += Vec3{closing, 0.3, 0.3};
    return p;
  });
  EXPECT_EQ(verdicts(claps, label("clap", "both", "none", 4)), (Verdicts{{"side", true}, {"count", true}}));
  const FloatArray bows = ft::motion(41, [](int64_t f) {
    ft::Placement p;
    p.pose[ft::kHead] += Vec3{0, -0.3, 0.3} * ft::bumps(f, 41, 1);
    return p;
  });
  EXPECT_EQ(verdicts(bows, label("bow", "none", "none", 1)), (Verdicts{{"count", true}}));
}

TEST(LabelAccuracy, JumpsAreCountedAndMustLeaveTheFloor) {
  EXPECT_EQ(verdicts(jumps(2), label("jump_in_place", "none", "none", 2)), (Verdicts{{"count", true}, {"jump", true}}));
  EXPECT_EQ(verdicts(jumps(2), label("jump_in_place", "none", "none", 3)), (Verdicts{{"count", false}, {"jump", true}}));
  // Squatting twice: the pelvis peaks once (between the squats), and the feet never leave the floor.
  const FloatArray squats = ft::motion(41, [](int64_t f) {
    ft::Placement p;
    const double dip = 0.3 * ft::bumps(f, 41, 2);
    for (int j : {0, 1, 2, 3, 6, 9, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21}) p.pose[static_cast<size_t>(j)].y -= dip;
    return p;
  });
  EXPECT_EQ(verdicts(squats, label("jump_in_place", "none", "none", 2)), (Verdicts{{"count", false}, {"jump", false}}));
  EXPECT_EQ(verdicts(squats, label("squat", "none", "none", 2)), (Verdicts{{"count", true}}));
}

TEST(LabelAccuracy, KneelingKneeAndHoppingFoot) {
  const FloatArray kneel = ft::motion(30, [](int64_t f) {
    ft::Placement p;
    p.pose[ft::kLeftKnee].y -= 0.45 * std::min(1.0, f / 10.0);
    return p;
  });
  EXPECT_EQ(verdicts(kneel, label("kneel", "left")), (Verdicts{{"side", true}}));
  // Hopping on the right foot: the left foot is tucked up throughout.
  const FloatArray hop = ft::motion(41, [](int64_t f) {
    ft::Placement p;
    p.root.y = 0.08 * ft::bumps(f, 41, 2);
    p.pose[ft::kLeftAnkle].y += 0.2;
    p.pose[ft::kLeftToe].y += 0.2;
    return p;
  });
  EXPECT_EQ(verdicts(hop, label("hop", "right", "none", 2)), (Verdicts{{"side", true}, {"count", true}, {"jump", true}}));
  EXPECT_EQ(verdicts(hop, label("hop", "left", "none", 2)), (Verdicts{{"side", false}, {"count", true}, {"jump", true}}));
}

TEST(LabelAccuracy, StandingStill) {
  const FloatArray still = ft::motion(40, [](int64_t) { return ft::Placement{}; });
  EXPECT_EQ(verdicts(still, label("stand_still")), (Verdicts{{"still", true}}));
  EXPECT_EQ(verdicts(walk(40, 2.0), label("stand_still")), (Verdicts{{"still", false}}));
}

TEST(LabelAccuracy, SteppingInPlaceMustStayAndStep) {
  // Eight steps of 15 cm ankle lifts in 80 frames, the thigh coming up level.
  const FloatArray marching = ft::motion(80, [](int64_t f) {
    ft::Placement p;
    const bool right = (f / 10) % 2;
    const double lift = std::sin(kPi * (f % 10) / 10.0);
    p.pose[right ? ft::kRightAnkle : ft::kLeftAnkle].y += 0.15 * lift;
    p.pose[right ? ft::kRightKnee : ft::kLeftKnee] += Vec3{0, 0.4, 0.4} * lift;
    return p;
  });
  EXPECT_EQ(verdicts(marching, label("march_in_place")), (Verdicts{{"in_place", true}, {"stepping", true}, {"knee_lift", true}}));
  EXPECT_EQ(verdicts(walk(40, 2.0), label("jog_in_place")), (Verdicts{{"in_place", false}, {"stepping", false}}));
  const FloatArray still = ft::motion(40, [](int64_t) { return ft::Placement{}; });
  EXPECT_EQ(verdicts(still, label("march_forward", "none", "forward")), (Verdicts{{"direction", false}, {"knee_lift", false}}));
  EXPECT_EQ(verdicts(still, label("tiptoe", "none", "forward")), (Verdicts{{"direction", false}, {"on_toes", false}}));
}

TEST(LabelAccuracy, HandsAtTheHeadOverheadAndPointing) {
  const FloatArray salute = ft::motion(30, [](int64_t f) {
    ft::Placement p;
    if (f >= 10) p.pose[ft::kRightWrist] = {-0.1, 1.6, 0.1};
    return p;
  });
  EXPECT_EQ(verdicts(salute, label("salute", "right")), (Verdicts{{"side", true}, {"at_head", true}}));
  EXPECT_EQ(verdicts(salute, label("talk_on_phone", "left")), (Verdicts{{"side", false}, {"at_head", false}}));
  // Three claps with both hands 30 cm above the head.
  const FloatArray overhead = ft::motion(61, [](int64_t f) {
    ft::Placement p;
    const double closing = 0.18 * ft::bumps(f, 61, 3);
    p.pose[ft::kLeftWrist] = {0.2 - closing, 1.95, 0.05};
    p.pose[ft::kRightWrist] = {-0.2 + closing, 1.95, 0.05};
    return p;
  });
  EXPECT_EQ(verdicts(overhead, label("clap_overhead", "both", "none", 3)),
            (Verdicts{{"side", true}, {"count", true}, {"overhead", true}}));
  const FloatArray point_left = ft::motion(30, [](int64_t f) {
    ft::Placement p;
    p.pose[ft::kLeftWrist] += Vec3{0.45, 0.5, 0.05} * std::min(1.0, f / 10.0);
    return p;
  });
  EXPECT_EQ(verdicts(point_left, label("point", "left", "left")), (Verdicts{{"side", true}, {"direction", true}}));
  EXPECT_EQ(verdicts(point_left, label("point", "left", "forward")), (Verdicts{{"side", true}, {"direction", false}}));
}

TEST(LabelAccuracy, KneelingOnBothKneesAndTheTreePose) {
  const FloatArray both = ft::motion(30, [](int64_t f) {
    ft::Placement p;
    for (int knee : {ft::kLeftKnee, ft::kRightKnee}) p.pose[static_cast<size_t>(knee)].y -= 0.45 * std::min(1.0, f / 10.0);
    return p;
  });
  EXPECT_EQ(verdicts(both, label("kneel_both", "both")), (Verdicts{{"side", true}, {"kneeling", true}}));
  const FloatArray still = ft::motion(30, [](int64_t) { return ft::Placement{}; });
  EXPECT_EQ(verdicts(still, label("kneel_both", "both")), (Verdicts{{"side", true}, {"kneeling", false}}));
  // Standing on the left leg, the right ankle raised 30 cm for most of the motion.
  const FloatArray tree = ft::motion(30, [](int64_t f) {
    ft::Placement p;
    p.pose[ft::kRightAnkle].y += 0.3 * std::min(1.0, f / 5.0);
    return p;
  });
  EXPECT_EQ(verdicts(tree, label("tree_pose", "left")), (Verdicts{{"side", true}, {"one_leg", true}}));
  EXPECT_EQ(verdicts(still, label("tree_pose", "left")), (Verdicts{{"side", false}, {"one_leg", false}}));
}

// The pelvis (0.95 m standing) goes 0.7 m down over `down_frames`, stays there 15 frames and comes
// back up over 30 frames by `rise` of the 0.7 m.
FloatArray drop_and_rise(int64_t down_frames, double rise) {
  return ft::motion(down_frames + 55, [=](int64_t f) {
    const double down = std::clamp(static_cast<double>(f - 5) / static_cast<double>(down_frames), 0.0, 1.0);
    const double up = std::clamp(static_cast<double>(f - 20 - down_frames) / 30.0, 0.0, 1.0);
    return ft::Placement{{0, -0.7 * (down - rise * up), 0}, 0.0};
  });
}

TEST(LabelAccuracy, FallingMustDropFastToTheFloorAndGetBackUp) {
  EXPECT_EQ(verdicts(drop_and_rise(6, 1.0), label("fall_down")), (Verdicts{{"fall", true}}));
  EXPECT_EQ(verdicts(drop_and_rise(40, 1.0), label("fall_down")), (Verdicts{{"fall", false}}));  // sitting down
  EXPECT_EQ(verdicts(drop_and_rise(6, 0.0), label("fall_down")), (Verdicts{{"fall", false}}));   // staying down
  const FloatArray still = ft::motion(30, [](int64_t) { return ft::Placement{}; });
  EXPECT_EQ(verdicts(still, label("fall_down")), (Verdicts{{"fall", false}}));
}

TEST(LabelAccuracy, CarryingMustWalkWithTheHandsTogether) {
  const auto walking = [](double metres, bool hands_together) {
    return ft::motion(40, [=](int64_t f) {
      ft::Placement p{{0, 0, metres * f / 39.0}, 0.0};
      if (hands_together)  // the wrists (0.4 m apart standing) 0.1 m apart
        for (size_t wrist : {ft::kLeftWrist, ft::kRightWrist}) p.pose[wrist].x *= 0.25;
      return p;
    });
  };
  const ActionLabel carry = label("carry", "none", "forward");
  EXPECT_EQ(verdicts(walking(2.0, true), carry), (Verdicts{{"direction", true}, {"hands_together", true}}));
  EXPECT_EQ(verdicts(walking(2.0, false), carry), (Verdicts{{"direction", true}, {"hands_together", false}}));
  EXPECT_EQ(verdicts(walking(0.0, true), carry), (Verdicts{{"direction", false}, {"hands_together", true}}));
}

TEST(LabelAccuracy, PushingAndPullingMustStepWithTheHandsForwardAtTheChest) {
  const auto stepping = [](double metres, bool hands_forward) {
    return ft::motion(40, [=](int64_t f) {
      ft::Placement p{{0, 0, metres * f / 39.0}, 0.0};
      if (hands_forward)  // the wrists from beside the thighs to 0.45 m ahead at 1.3 m
        for (size_t wrist : {ft::kLeftWrist, ft::kRightWrist}) p.pose[wrist] = {p.pose[wrist].x, 1.3, 0.45};
      return p;
    });
  };
  EXPECT_EQ(verdicts(stepping(1.0, true), label("push_pull", "none", "forward")),
            (Verdicts{{"direction", true}, {"hands_forward", true}}));
  EXPECT_EQ(verdicts(stepping(-1.0, true), label("push_pull", "none", "backward")),
            (Verdicts{{"direction", true}, {"hands_forward", true}}));
  EXPECT_EQ(verdicts(stepping(1.0, false), label("push_pull", "none", "forward")),
            (Verdicts{{"direction", true}, {"hands_forward", false}}));
  EXPECT_EQ(verdicts(stepping(0.0, true), label("push_pull", "none", "forward")),
            (Verdicts{{"direction", false}, {"hands_forward", true}}));
}

// A walk of 2 m in 81 frames whose ankles lift 10 cm in turn, a step every 10 frames, the right
// ankle's lifts coming `early` frames before their time.
FloatArray stepping_walk(int64_t early) {
  return ft::motion(81, [=](int64_t f) {
    ft::Placement p{{0, 0, 2.0 * f / 80.0}, 0.0};
    for (int64_t peak = 5; peak < 81; peak += 10) {
      const bool right = (peak / 10) % 2 == 1;
      const int64_t at = right ? peak - early : peak;
      const double lift = 0.1 * std::max(0.0, 1.0 - std::abs(static_cast<double>(f - at)) / 3.0);
      for (size_t joint :
           right ? std::vector<size_t>{ft::kRightAnkle, ft::kRightToe} : std::vector<size_t>{ft::kLeftAnkle, ft::kLeftToe})
        p.pose[joint].y += lift;
    }
    return p;
  });
}

TEST(LabelAccuracy, LimpingMustStepUnevenlyOffTheHurtLeg) {
  const ActionLabel left_hurt = label("limp", "left", "forward");
  EXPECT_EQ(verdicts(stepping_walk(4), left_hurt), (Verdicts{{"direction", true}, {"limp", true}, {"side", true}}));
  EXPECT_EQ(verdicts(stepping_walk(4), label("limp", "right", "forward")),
            (Verdicts{{"direction", true}, {"limp", true}, {"side", false}}));
  EXPECT_EQ(verdicts(stepping_walk(0), left_hurt).at("limp"), false);  // an even walk
}

TEST(LabelAccuracy, ClipActionsAreCheckedOnTheirWindowsScaledToTheMotionsLength) {
  // Labelled clip: 2 s walking forward 2 m, then 2 s turning left by 90 degrees, 81 frames at 20 fps.
  flowmotion::corpus::ClipLabels labels;
  labels.id = "000001";
  labels.frames = 81;
  labels.actions = {label("walk_forward", "none", "forward"), label("turn_in_place", "none", "left", 0, 90)};
  labels.actions[0].start_seconds = 0.0, labels.actions[0].end_seconds = 2.0;
  labels.actions[1].start_seconds = 2.0, labels.actions[1].end_seconds = 4.0;
  // A motion doing the same at half the length (41 frames): the windows scale with it.
  for (int64_t frames : {81, 41}) {
    const int64_t half = (frames - 1) / 2;
    const FloatArray joints = ft::motion(frames, [=](int64_t f) {
      const double walked = 2.0 * std::min<double>(f, half) / half;
      const double turned = f <= half ? 0.0 : 0.5 * kPi * ft::ramp(f - half, frames - half, 2);
      return ft::Placement{{0, 0, walked}, turned};
    });
    const auto checks = mx::check_clip(joints, labels);
    ASSERT_EQ(checks.size(), 2u) << frames;
    EXPECT_EQ(checks[0].action, 0);
    EXPECT_EQ(checks[0].attribute, "direction");
    EXPECT_TRUE(checks[0].passed) << checks[0].measured;
    EXPECT_EQ(checks[1].action, 1);
    EXPECT_TRUE(checks[1].passed) << checks[1].measured;
    const auto summary = mx::summarize_checks(checks);
    EXPECT_EQ(summary.passed, 2);
    EXPECT_EQ(summary.total, 2);
    EXPECT_EQ(summary.per_attribute.at("turn"), std::make_pair(1, 1));
  }
}
