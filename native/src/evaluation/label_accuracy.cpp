#include "flowmotion/evaluation/label_accuracy.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>

#include "flowmotion/evaluation/measures/action_measures.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion::metrics {
namespace {

const std::set<std::string> kTravelFamilies = {"walk_forward",  "walk_backward", "walk_sideways", "jog",           "run",
                                               "walk_and_stop", "zigzag",        "jump_forward",  "march_forward", "tiptoe",
                                               "climb_stairs",  "carry",         "push_pull",     "limp"};
const std::set<std::string> kTurnFamilies = {"turn_in_place", "walk_and_turn", "walk_circle", "spin"};
const std::set<std::string> kMovingHandFamilies = {"wave",  "raise_arms",    "clap",          "stretch", "salute",      "point",
                                                   "drink", "talk_on_phone", "clap_overhead", "dance",   "tennis_swing"};
const std::set<std::string> kReachingHandFamilies = {"punch", "throw", "box"};
const std::set<std::string> kSwingFamilies = {"golf_swing", "tennis_swing"};
const std::set<std::string> kInPlaceFamilies = {"walk_in_place", "march_in_place", "jog_in_place", "run_in_place"};
const std::set<std::string> kHighKneeFamilies = {"march_in_place", "march_forward"};
const std::set<std::string> kHandAtHeadFamilies = {"salute", "drink", "talk_on_phone"};
const std::set<std::string> kMovingLegFamilies = {"kick", "lunge"};
const std::set<std::string> kJumpFamilies = {"jump_in_place", "jump_forward", "hop", "jumping_jacks", "jump_rope"};

// Smallest prominence of a repetition's peak, metres.
constexpr double kPelvisRise = 0.04, kPelvisDip = 0.05, kSquatDip = 0.1, kLimbSwing = 0.1, kArmsOverhead = 0.2,
                 kClapClosing = 0.05, kBowDip = 0.05, kNodDip = 0.012, kSipRise = 0.15, kBoxingPunch = 0.2, kSwayShift = 0.04,
                 kRacketSwing = 0.3;

// "left_wrist" for ("left", "wrist").
int side_joint(const std::string& side, const std::string& part) {
  if (side != "left" && side != "right")
    throw std::invalid_argument("label side must be left or right for this family, got '" + side + "'");
  return humanml3d_joint(side + "_" + part);
}

// "0.125 m", "90.0 deg": a measured value with its unit.
std::string formatted(double value, const char* format) {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}
std::string metres(double value) { return formatted(value, "%.3f m"); }
std::string degrees(double value) { return formatted(value, "%.1f deg"); }

std::vector<double> negated(std::vector<double> signal) {
  for (double& v : signal) v = -v;
  return signal;
}

double mean_of(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

double min_of(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

// The first and the last `n` values (all of them when there are fewer).
std::vector<double> head(const std::vector<double>& v, size_t n) { return {v.begin(), v.begin() + std::min(n, v.size())}; }
std::vector<double> tail(const std::vector<double>& v, size_t n) { return {v.end() - std::min(n, v.size()), v.end()}; }

// The side whose joint is lower by `statistic` of its height; both within kBothHeightMargin.
std::string lower_side(const FloatArray& joints, const std::string& part, double (*statistic)(const std::vector<double>&)) {
  const double left = statistic(joint_height(joints, humanml3d_joint("left_" + part)));
  const double right = statistic(joint_height(joints, humanml3d_joint("right_" + part)));
  if (std::abs(left - right) < kBothHeightMargin) return "both";
  return left < right ? "left" : "right";
}

// The faster wrist at its fastest (punching, throwing: the other hand guards or counter-swings
// more slowly); decide_side's "none" limit then reads as 0.1 m/s.
std::string reaching_side(const FloatArray& joints) {
  return decide_side(peak_joint_speed(joints, humanml3d_joint("left_wrist")), peak_joint_speed(joints, humanml3d_joint("right_"
                                                                                                                       "wrist")))
      .side;
}

// The repetition signal of a counted family, with its smallest range; false when the family's
// count is not measured.
bool repetition_signal(const FloatArray& joints, const corpus::ActionLabel& action, std::vector<double>& signal,
                       double& min_prominence) {
  const std::string& f = action.family;
  const int pelvis = 0;
  if (f == "jumping_jacks") {  // two hops a jack (out and in), but one arm swing overhead
    signal = joint_height(joints, humanml3d_joint("left_wrist")), min_prominence = kArmsOverhead;
  } else if (kJumpFamilies.count(f)) {
    signal = joint_height(joints, pelvis), min_prominence = kPelvisRise;
  } else if (f == "squat") {
    signal = negated(joint_height(joints, pelvis)), min_prominence = kSquatDip;
  } else if (f == "lunge") {
    signal = negated(joint_height(joints, pelvis)), min_prominence = kPelvisDip;
  } else if (f == "kick") {
    signal = joint_height(joints, side_joint(action.side, "ankle")), min_prominence = kLimbSwing;
  } else if (f == "punch") {
    signal = forward_reach(joints, side_joint(action.side, "wrist")), min_prominence = kLimbSwing;
  } else if (f == "clap" || f == "clap_overhead") {
    signal = negated(joint_distance(joints, humanml3d_joint("left_wrist"), humanml3d_joint("right_wrist")));
    min_prominence = kClapClosing;
  } else if (f == "bow") {
    signal = negated(joint_height(joints, humanml3d_joint("head"))), min_prominence = kBowDip;
  } else if (f == "tennis_swing") {
    signal = forward_reach(joints, side_joint(action.side, "wrist")), min_prominence = kRacketSwing;
  } else if (f == "dance") {  // each sway goes to the left once
    signal = sideways_offset(joints), min_prominence = kSwayShift;
  } else if (f == "nod") {
    signal = head_tilt(joints), min_prominence = kNodDip;
  } else if (f == "drink") {  // each sip lifts the cup from the chest to the mouth
    signal = joint_height(joints, side_joint(action.side, "wrist")), min_prominence = kSipRise;
  } else {
    return false;
  }
  return true;
}

LabelCheck make_check(int index, const char* attribute, std::string expected, std::string measured, bool passed) {
  return {index, attribute, std::move(expected), std::move(measured), passed};
}

}  // namespace

std::vector<LabelCheck> check_action(const FloatArray& joints, const corpus::ActionLabel& action, int action_index) {
  std::vector<LabelCheck> checks;
  const std::string& family = action.family;
  if (kTravelFamilies.count(family)) {
    const Travel travel = measure_travel(joints);
    checks.push_back(
        make_check(action_index, "direction", action.direction, travel.direction, travel.direction == action.direction));
  }
  if (kTurnFamilies.count(family)) {
    const double turned = heading_change_degrees(joints);
    const bool around = action.direction == "around";
    const double error = around ? std::abs(std::abs(turned) - 180.0) : std::abs(turned - action.turn_degrees);
    checks.push_back(make_check(action_index, "turn", around ? "around" : degrees(action.turn_degrees), degrees(turned),
                                error <= kTurnToleranceDegrees));
  }
  if (family == "walk_circle") {
    const std::string circle = circle_direction(joints);
    checks.push_back(make_check(action_index, "circle", action.direction, circle, circle == action.direction));
  }
  std::string side;
  if (kMovingHandFamilies.count(family)) side = hand_activity(joints).side;
  if (kMovingLegFamilies.count(family)) side = leg_activity(joints).side;
  if (kReachingHandFamilies.count(family)) side = reaching_side(joints);
  if (family == "pick_up") side = lower_side(joints, "wrist", min_of);
  if (family == "kneel" || family == "kneel_both") side = lower_side(joints, "knee", min_of);
  if (family == "tree_pose") side = lower_side(joints, "ankle", mean_of);  // the lifted foot is the higher
  if (family == "step_up" || family == "climb_stairs") side = first_lifted_foot(joints);
  if (family == "hop") side = lower_side(joints, "ankle", mean_of);  // the free foot is tucked up
  if (family == "limp") {
    const StepRhythm rhythm = step_rhythm(joints);
    const double shorter = std::min(rhythm.after_left, rhythm.after_right),
                 longer = std::max(rhythm.after_left, rhythm.after_right);
    const double ratio = shorter > 0.0 ? shorter / longer : 1.0;  // 1: too few steps to tell
    checks.push_back(
        make_check(action_index, "limp", "<= " + formatted(kLimpRatio, "%.2f"), formatted(ratio, "%.2f"), ratio <= kLimpRatio));
    side = rhythm.after_left < rhythm.after_right ? "left" : "right";
  }
  if (!side.empty()) checks.push_back(make_check(action_index, "side", action.side, side, side == action.side));
  std::vector<double> signal;
  double min_prominence = 0.0;
  if (family == "box" && action.count > 0) {  // jabs and crosses alternate hands: both wrists' punches
    const int count = count_repetitions(forward_reach(joints, humanml3d_joint("left_wrist")), kBoxingPunch) +
                      count_repetitions(forward_reach(joints, humanml3d_joint("right_wrist")), kBoxingPunch);
    checks.push_back(
        make_check(action_index, "count", std::to_string(action.count), std::to_string(count), count == action.count));
  } else if (action.count > 0 && repetition_signal(joints, action, signal, min_prominence)) {
    const int count = count_repetitions(signal, min_prominence);
    checks.push_back(
        make_check(action_index, "count", std::to_string(action.count), std::to_string(count), count == action.count));
  }
  if (kJumpFamilies.count(family)) {
    const double height = jump_height(joints);
    checks.push_back(make_check(action_index, "jump", ">= " + metres(kMinJumpHeight), metres(height), height >= kMinJumpHeight));
  }
  if (kInPlaceFamilies.count(family)) {
    const double excursion = root_excursion(joints);
    checks.push_back(
        make_check(action_index, "in_place", "< " + metres(kInPlaceTravel), metres(excursion), excursion < kInPlaceTravel));
    const int steps = step_count(joints);
    checks.push_back(
        make_check(action_index, "stepping", ">= " + std::to_string(kMinSteps), std::to_string(steps), steps >= kMinSteps));
  }
  if (kHighKneeFamilies.count(family)) {
    const double lift = knee_lift(joints);
    checks.push_back(make_check(action_index, "knee_lift", ">= " + metres(kHighKneeLift), metres(lift), lift >= kHighKneeLift));
  }
  if (family == "tiptoe") {
    const double heel = heel_height(joints);
    checks.push_back(make_check(action_index, "on_toes", ">= " + metres(kOnToesHeight), metres(heel), heel >= kOnToesHeight));
  }
  if (kHandAtHeadFamilies.count(family)) {
    const double share = near_head_share(joints, side_joint(action.side, "wrist"));
    checks.push_back(make_check(action_index, "at_head", ">= " + formatted(kAtHeadShare, "%.2f"), formatted(share, "%.2f"),
                                share >= kAtHeadShare));
  }
  if (family == "clap_overhead") {
    const double share = overhead_share(joints);
    checks.push_back(make_check(action_index, "overhead", ">= " + formatted(kOverheadShare, "%.2f"), formatted(share, "%.2f"),
                                share >= kOverheadShare));
  }
  if (family == "point") {
    const std::string aimed = pointing_direction(joints, side_joint(action.side, "wrist"));
    checks.push_back(make_check(action_index, "direction", action.direction, aimed, aimed == action.direction));
  }
  if (family == "kneel_both") {
    const double knees = kneeling_height(joints);
    checks.push_back(
        make_check(action_index, "kneeling", "<= " + metres(kKneelingKnees), metres(knees), knees <= kKneelingKnees));
  }
  if (family == "tree_pose") {
    const double share = one_leg_share(joints);
    checks.push_back(make_check(action_index, "one_leg", ">= " + formatted(kOneLegShare, "%.2f"), formatted(share, "%.2f"),
                                share >= kOneLegShare));
  }
  if (family == "climb_stairs") {
    const std::vector<double> pelvis = joint_height(joints, 0);
    const double rise = mean_of(tail(pelvis, kEndFrames)) - mean_of(head(pelvis, kEndFrames));
    checks.push_back(make_check(action_index, "climb", ">= " + metres(kMinClimb), metres(rise), rise >= kMinClimb));
  }
  if (family == "lie_down") {
    const double head = min_of(joint_height(joints, humanml3d_joint("head")));
    checks.push_back(make_check(action_index, "lying", "<= " + metres(kLyingHead), metres(head), head <= kLyingHead));
  }
  if (family == "push_pull") {
    const double share = hands_forward_share(joints);
    checks.push_back(make_check(action_index, "hands_forward", ">= " + formatted(kHandsForwardShare, "%.2f"),
                                formatted(share, "%.2f"), share >= kHandsForwardShare));
  }
  if (family == "fall_down") {
    const std::vector<double> pelvis = joint_height(joints, 0);
    const double lowest = min_of(pelvis), drop = peak_descent_speed(joints, 0);
    const double end_below = mean_of(head(pelvis, kEndFrames)) - mean_of(tail(pelvis, kEndFrames));
    checks.push_back(make_check(action_index, "fall",
                                "<= " + metres(kFallenPelvis) + ", >= " + formatted(kFallSpeed, "%.1f m/s") + ", back up",
                                metres(lowest) + ", " + formatted(drop, "%.1f m/s") + ", " + metres(end_below) + " lower",
                                lowest <= kFallenPelvis && drop >= kFallSpeed && end_below <= kGotUp));
  }
  if (family == "step_up") {
    const double share = raised_share(joints);
    checks.push_back(make_check(action_index, "raised", ">= " + formatted(kRaisedShare, "%.2f"), formatted(share, "%.2f"),
                                share >= kRaisedShare));
  }
  if (kSwingFamilies.count(family)) {
    const double speed =
        std::max(peak_joint_speed(joints, humanml3d_joint("left_wrist")), peak_joint_speed(joints, humanml3d_joint("right_"
                                                                                                                   "wrist")));
    checks.push_back(make_check(action_index, "swing", ">= " + formatted(kSwingSpeed, "%.1f m/s"), formatted(speed, "%.1f m/s"),
                                speed >= kSwingSpeed));
  }
  if (family == "golf_swing" || family == "carry") {
    const double share = hands_together_share(joints);
    checks.push_back(make_check(action_index, "hands_together", ">= " + formatted(kHandsTogetherShare, "%.2f"),
                                formatted(share, "%.2f"), share >= kHandsTogetherShare));
  }
  if (family == "stand_still") {
    const double speed = mean_joint_speed(joints);
    checks.push_back(make_check(action_index, "still", "< " + formatted(kStillSpeed, "%.3f m/s"), formatted(speed, "%.3f m/s"),
                                speed < kStillSpeed));
  }
  return checks;
}

std::vector<LabelCheck> check_clip(const FloatArray& joints, const corpus::ClipLabels& labels) {
  if (joints.ndim() != 3 || joints.dim(0) < 2)
    throw std::invalid_argument("check_clip: joints must be [F, 22, 3] with F >= 2, got " + joints.shape_string());
  if (labels.frames < 2 || !(labels.fps > 0))
    throw std::invalid_argument("check_clip: labels of clip '" + labels.id + "' need frames >= 2 and fps > 0");
  const int64_t frames = joints.dim(0);
  const double frames_per_second = labels.fps * static_cast<double>(frames) / labels.frames;
  const int64_t frame_size = joints.dim(1) * joints.dim(2);
  std::vector<LabelCheck> checks;
  for (size_t i = 0; i < labels.actions.size(); ++i) {
    const corpus::ActionLabel& action = labels.actions[i];
    const int64_t begin = std::clamp<int64_t>(std::llround(action.start_seconds * frames_per_second), 0, frames - 2);
    const int64_t end = std::clamp<int64_t>(std::llround(action.end_seconds * frames_per_second), begin + 2, frames);
    FloatArray window({end - begin, joints.dim(1), joints.dim(2)});
    std::copy(joints.data.begin() + begin * frame_size, joints.data.begin() + end * frame_size, window.data.begin());
    for (LabelCheck& check : check_action(window, action, static_cast<int>(i))) checks.push_back(std::move(check));
  }
  return checks;
}

LabelAccuracy summarize_checks(const std::vector<LabelCheck>& checks) {
  LabelAccuracy summary;
  for (const LabelCheck& check : checks) {
    auto& [passed, total] = summary.per_attribute[check.attribute];
    passed += check.passed ? 1 : 0;
    ++total;
    summary.passed += check.passed ? 1 : 0;
    ++summary.total;
  }
  return summary;
}

}  // namespace flowmotion::metrics
