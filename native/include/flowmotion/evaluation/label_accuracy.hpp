// Label accuracy: does a motion do what its prompt says? Each ground-truth action label of the
// procedural corpus (labels/ID.json) is checked against measurements on the motion's joints
// (action_measures.hpp), not by a network. Which attributes a family is checked on:
//   direction of travel  walk_forward, walk_backward, walk_sideways, jog, run, walk_and_stop,
//                        zigzag, jump_forward, march_forward, tiptoe, climb_stairs: the dominant root
//                        displacement relative to the initial facing equals the label's direction;
//                        point: where the pointing wrist goes (pointing_direction)
//   turn                 turn_in_place, walk_and_turn, walk_circle, spin: heading change within
//                        kTurnToleranceDegrees of turn_degrees ("around": of 180 either way)
//   circle               walk_circle: clockwise / counterclockwise seen from above
//   side                 wave, raise_arms, clap, stretch, salute, point, drink, talk_on_phone,
//                        clap_overhead, dance, tennis_swing: the wrist that moves most relative to the body (both when
//                        the weaker moves half as much); punch, throw, box: the faster wrist; kick, lunge: the ankle that moves
//                        most in the world; pick_up, kneel: the lower wrist / knee at its lowest
//                        (both within kBothHeightMargin); kneel_both: the same, "both";
//                        hop, tree_pose: the standing foot is the lower ankle on average
//   count                peaks (action_measures.hpp) of: the pelvis height for jumps and hops,
//                        the wrist height for jumping jacks (a jack is two hops but one arm swing),
//                        the pelvis dips for squats and lunges, the kicking ankle's height, the
//                        punching wrist's forward reach (both wrists' for boxing), the wrists'
//                        distance dips for claps (overhead too), the head's dips for bows, the
//                        head's tilt for nods, the drinking wrist's height for sips, the
//                        pelvis's sideways offset for dance sways, the racket wrist's forward
//                        reach for forehands
//   jump                 jump_in_place, jump_forward, hop, jumping_jacks, jump_rope: jump height at least
//                        kMinJumpHeight
//   still                stand_still: mean joint speed below kStillSpeed
//   in_place, stepping   walk_in_place, march_in_place, jog_in_place, run_in_place: the root's
//                        excursion below kInPlaceTravel, and at least kMinSteps steps
//   knee_lift            march_in_place, march_forward: knee_lift at least kHighKneeLift
//   on_toes              tiptoe: heel_height at least kOnToesHeight
//   at_head              salute, drink, talk_on_phone: the labelled wrist near the head in at least
//                        kAtHeadShare of the frames
//   overhead             clap_overhead: both wrists above the head in kOverheadShare of the frames
//   kneeling             kneel_both: kneeling_height at most kKneelingKnees
//   one_leg              tree_pose: one foot raised (one_leg_share) in kOneLegShare of the frames
//   swing                golf_swing, tennis_swing: a wrist's peak speed at least kSwingSpeed
//   hands_together       golf_swing, carry: the wrists within kHandsApart in kHandsTogetherShare of the frames
//   raised               step_up: both feet up on the box (raised_share) in kRaisedShare of the frames,
//                        and its side is the foot that leaves the floor first
//   lying                lie_down: the head comes down to kLyingHead
//   hands_forward        push_pull: both wrists forward at chest height (hands_forward_share) in
//                        kHandsForwardShare of the frames
//   limp                 limp: the shorter of step_rhythm's two intervals at most kLimpRatio of the
//                        longer, and its side is the foot after whose steps the interval is shorter
//   fall                 fall_down: the pelvis comes down to kFallenPelvis, dropping at kFallSpeed at
//                        its fastest (sitting down is slower), and ends within kGotUp of its first height
//                        (means over kEndFrames)
//   climb                climb_stairs: the pelvis ends at least kMinClimb higher (means over kEndFrames
//                        frames at each end); its side is the foot that leaves the floor first
// Joints: [F, 22, 3] on the HumanML3D skeleton, metres, Y up, 20 frames a second.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "flowmotion/corpus/labels.hpp"
#include "flowmotion/motion/array.hpp"

namespace flowmotion::metrics {

constexpr double kTurnToleranceDegrees = 45.0;
constexpr double kBothHeightMargin = 0.05;  // metres between the mean heights of the two sides
constexpr double kMinJumpHeight = 0.03;     // metres the lowest foot must rise
constexpr double kInPlaceTravel = 0.3;      // metres the root may stray stepping in place
constexpr int kMinSteps = 4;
constexpr double kHighKneeLift = 0.22;  // metres (knee_lift); walking stays below about 0.19
constexpr double kOnToesHeight = 0.08;  // metres of ankle above the toe; flat feet give 0.05
constexpr double kAtHeadShare = 0.2;
constexpr double kOverheadShare = 0.25;
constexpr double kKneelingKnees = 0.15;  // metres: the higher knee at its lowest, kneeling on both
constexpr double kOneLegShare = 0.4;
constexpr double kSwingSpeed = 2.5;  // metres per second: the faster wrist's peak, swinging a club or racket
constexpr double kHandsTogetherShare = 0.4;
constexpr double kRaisedShare = 0.15;
constexpr double kMinClimb = 0.3;   // metres the pelvis ends higher than it began, climbing stairs
constexpr double kLyingHead = 0.4;  // metres: the head's lowest height, lying down (sitting keeps it near 0.9)
constexpr double kHandsForwardShare = 0.4;
constexpr double kLimpRatio = 0.8;
constexpr double kFallenPelvis = 0.35;  // metres: the pelvis's lowest height, fallen onto the floor
constexpr double kFallSpeed = 1.2;      // metres per second: the pelvis's fastest drop, falling (sitting down, squatting: <= 1.1)
constexpr double kGotUp = 0.1;          // metres the pelvis may end below its first height, up again

struct LabelCheck {
  int action = 0;         // index of the action in its clip
  std::string attribute;  // "direction", "turn", "circle", "side", "count", "jump", "still", "in_place",
                          // "stepping", "knee_lift", "on_toes", "at_head", "overhead", "kneeling",
                          // "one_leg", "swing", "hands_together", "raised", "lying", "fall", "hands_forward", "limp", "climb"
  std::string expected;
  std::string measured;
  bool passed = false;
};

// Checks the attributes of `action` on joints [F, 22, 3] that should perform it (F >= 2). A family
// with nothing to check gives no checks.
std::vector<LabelCheck> check_action(const FloatArray& joints, const corpus::ActionLabel& action, int action_index = 0);

// Checks every action of a clip on its window of the motion: the label's [start, end) seconds
// scaled by the motion's length over the labelled clip's (a generated motion may be shorter or
// longer than the clip it was prompted from). joints: [F, 22, 3].
std::vector<LabelCheck> check_clip(const FloatArray& joints, const corpus::ClipLabels& labels);

// Passed and total checks per attribute, and over all.
struct LabelAccuracy {
  std::map<std::string, std::pair<int, int>> per_attribute;  // attribute -> (passed, total)
  int passed = 0, total = 0;
  double accuracy() const { return total ? static_cast<double>(passed) / total : 0.0; }
};
LabelAccuracy summarize_checks(const std::vector<LabelCheck>& checks);

}  // namespace flowmotion::metrics
