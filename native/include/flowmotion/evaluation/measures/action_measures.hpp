// What a motion does, measured on its joints (no network): where it travels relative to its initial
// facing, how far it turns, which way it circles, which hand or leg moves, how many times a signal
// repeats, how high it jumps, whether it stands still. The label accuracy of the evaluation
// compares these with the corpus's ground-truth labels.
// Joints: [F, 22, 3] on the HumanML3D skeleton, metres, Y up, floor at y = 0, 20 frames a second.
// Facing: normalise((0, 1, 0) x across), across = (right hip - left hip) + (right shoulder - left
// shoulder) (the consistent signs of the feature format's step 4); heading = atan2(facing.x,
// facing.z), increasing when the body turns to its left (counterclockwise seen from above).
#pragma once

#include <string>
#include <vector>

#include "flowmotion/motion/array.hpp"

namespace flowmotion::metrics {

// Frames averaged at each end of a window for its start and end facing and heading (0.25 s).
constexpr int kEndFrames = 5;
constexpr double kMinTravelDistance = 0.25;  // metres: less counts as no travel
constexpr double kMinCircleArea = 0.1;       // square metres enclosed by the root path
constexpr double kMinLimbActivity = 0.1;     // metres a wrist or ankle must move to count
constexpr double kBothSidesRatio = 0.5;      // weaker side at least half the stronger: both
constexpr double kStillSpeed = 0.1;          // metres per second, mean over joints and frames
constexpr double kStepLift = 0.04;           // metres an ankle rises for a step to count
constexpr double kNearHead = 0.25;           // metres between a wrist and the head joint: at the head
constexpr double kOneFootRaised = 0.15;      // metres one ankle is above the other, standing on one leg
constexpr double kHandsApart = 0.25;         // metres between the wrists holding one thing together
constexpr double kHandsForward = 0.3;        // metres the wrists are ahead of the pelvis, pushing
constexpr double kHandsAbovePelvis = 0.2;    // metres the wrists are above the pelvis, at chest height
constexpr double kStandingRaised = 0.1;      // metres above the floor, both feet up on something

// Index of a HumanML3D joint by its skeleton name ("left_wrist"); throws std::invalid_argument for
// an unknown name.
int humanml3d_joint(const std::string& name);

// Horizontal root (pelvis) displacement from the first to the last frame, in the body frame of the
// initial facing.
struct Travel {
  double forward = 0.0;   // metres along the initial facing
  double left = 0.0;      // metres to the initial left
  double distance = 0.0;  // horizontal length of the displacement
  // "forward", "backward", "left" or "right", whichever component dominates; "none" below
  // kMinTravelDistance.
  std::string direction;
};
Travel measure_travel(const FloatArray& joints);

// Per-frame heading, radians, unwrapped (continuous across +-pi): [F].
std::vector<double> heading_angles(const FloatArray& joints);
// End heading minus start heading (each the mean over kEndFrames frames), degrees, > 0 to the left.
double heading_change_degrees(const FloatArray& joints);

// "clockwise" or "counterclockwise" as seen from above (Y up) by the signed area enclosed by the
// root's horizontal path (closed by its chord); "none" below kMinCircleArea.
std::string circle_direction(const FloatArray& joints);

// How much each side's limb moves, and which side that makes.
struct SideActivity {
  double left = 0.0, right = 0.0;  // metres (or the caller's measure)
  std::string side;                // "left", "right", "both" or "none" (below kMinLimbActivity)
};
// "both" when the weaker side reaches kBothSidesRatio of the stronger, "none" when the stronger is
// below kMinLimbActivity, else the stronger side.
SideActivity decide_side(double left, double right);
// Wrists: the largest distance, over the frames, of the wrist's position in the per-frame body
// frame (origin pelvis, axes left, up, facing) from its position in frame 0.
SideActivity hand_activity(const FloatArray& joints);
// Ankles: the largest distance of the ankle from where it was in frame 0, in the world (a planted
// foot does not move while the body leans or the other leg steps or kicks).
SideActivity leg_activity(const FloatArray& joints);

// Repetitions of a 1-D signal [F]: the number of its peaks (interior local maxima, a plateau
// counting once) whose prominence is at least min_prominence. A peak's prominence is its height
// above the higher of the two lowest points between it and the nearest higher sample on each side
// (or the signal's end). Small wiggles have small prominence; a repetition that starts from a
// raised level (punches from a guard) still stands out. To count dips, pass the negated signal.
int count_repetitions(const std::vector<double>& signal, double min_prominence);

// Signals to count repetitions on, [F] each.
std::vector<double> joint_height(const FloatArray& joints, int joint);
// The joint's position along the initial facing, relative to the pelvis of the same frame.
std::vector<double> forward_reach(const FloatArray& joints, int joint);
std::vector<double> joint_distance(const FloatArray& joints, int a, int b);

// Jump height: the largest rise, over the frames, of the lowest foot joint (ankles and toes) above
// its lowest level in the motion. Walking keeps one foot down, so it stays near 0.
double jump_height(const FloatArray& joints);

// The largest speed of one joint between consecutive frames, metres per second.
double peak_joint_speed(const FloatArray& joints, int joint);

// The largest drop of one joint's height between consecutive frames, metres per second (0 when it
// never goes down).
double peak_descent_speed(const FloatArray& joints, int joint);

// Mean speed of the joints over frames and joints, metres per second.
double mean_joint_speed(const FloatArray& joints);

// The largest horizontal distance of the root from where it was in frame 0, metres (stepping in
// place stays within its sway; Travel measures only where the root ends).
double root_excursion(const FloatArray& joints);

// The rhythm of the steps: the mean time from a swing peak of the left ankle's height (prominence
// kStepLift) to the next peak of the right one, and from a right peak to the next left, seconds
// (0 when there is none), leaving out the first and the last step (from and to standing, they are
// uneven in any walk). Limping makes them uneven: the step off the hurt leg comes early.
struct StepRhythm {
  double after_left = 0.0, after_right = 0.0;
};
StepRhythm step_rhythm(const FloatArray& joints);

// Steps: the peaks of each ankle's height with a prominence of at least kStepLift, both ankles
// together.
int step_count(const FloatArray& joints);

// How high a knee comes up: the largest, over the frames and the two legs, of the knee's height
// above the point a thigh length straight below its hip (0 with the thigh hanging, the thigh
// length with the thigh level). Walking stays near 0.15 m, marching goes higher.
double knee_lift(const FloatArray& joints);

// The median, over the frames, of the ankle's height above its toe for the foot whose toe is the
// lower one: about 0.05 m flat-footed on the HumanML3D skeleton, more on the toes.
double heel_height(const FloatArray& joints);

// Kneeling on both knees: the higher of the two knees' lowest heights over the frames, metres.
double kneeling_height(const FloatArray& joints);
// Share of the frames in which one ankle is at least kOneFootRaised higher than the other.
double one_leg_share(const FloatArray& joints);

// Share of the frames in which the lowest foot joint (ankles and toes) is at least kStandingRaised
// above its lowest level in the motion: standing up on something (a jump leaves the floor briefly).
double raised_share(const FloatArray& joints);
// The foot whose ankle first rises kStepLift above where it began: "left", "right" or "none".
std::string first_lifted_foot(const FloatArray& joints);

// Share of the frames in which both wrists are at least kHandsForward ahead of the pelvis (along
// the initial facing) and kHandsAbovePelvis above it: pushing or pulling at chest height.
double hands_forward_share(const FloatArray& joints);

// Share of the frames in which the two wrists are within kHandsApart of each other.
double hands_together_share(const FloatArray& joints);

// Share of the frames in which `wrist` is within kNearHead of the head joint.
double near_head_share(const FloatArray& joints, int wrist);
// Share of the frames in which both wrists are above the head joint.
double overhead_share(const FloatArray& joints);

// Where a hand points: of `wrist`'s largest displacement from frame 0 in the per-frame body frame
// (origin pelvis, axes left, up, facing), the dominant horizontal component: "forward", "backward",
// "left" or "right"; "none" below kMinLimbActivity.
std::string pointing_direction(const FloatArray& joints, int wrist);

// The root's horizontal offset from frame 0 along the initial facing's left, metres [F].
std::vector<double> sideways_offset(const FloatArray& joints);

// The head's lean: the head joint's offset from the neck joint along the per-frame facing, metres
// [F]; a nod is one of its peaks.
std::vector<double> head_tilt(const FloatArray& joints);

}  // namespace flowmotion::metrics
