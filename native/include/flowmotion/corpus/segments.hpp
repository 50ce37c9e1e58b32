// Motion segments of the procedural corpus. A clip is a chain of segments; each starts from the
// BodyState where the previous one ended and ends at rest (zero velocity and acceleration in
// every channel), so that the chain stays C2 across boundaries. Two kinds cover every action:
// locomotion (footstep-planned gaits, turns on the spot) and keyframed actions (curves of channel
// offsets from the neutral stance, with feet that may leave the floor).
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "flowmotion/corpus/body_model.hpp"
#include "flowmotion/corpus/curves.hpp"

namespace flowmotion::corpus {

// Per-clip style: the neutral posture and how movements are scaled.
struct Style {
  double stance_half_width = 0.11;  // ankle distance from the midline, metres
  double toe_out = 0.12;            // foot yaw outwards, radians
  double knee_out = 0.05;
  double spine_pitch = 0.04;  // forward slouch, radians
  double neck_pitch = 0.05;
  std::array<Vec3, 2> hand_rest{};  // hand from shoulder (out, up, forward), chest frame
  std::array<double, 2> elbow_out{{0.35, 0.35}};
  double tempo = 1.0;                           // > 1 is faster
  double amplitude = 1.0;                       // scales gesture and swing amplitudes
  std::array<double, 2> arm_swing{{1.0, 1.0}};  // per-side arm swing (small asymmetry)
  double pelvis_height = 0.93;                  // standing, from the body model and stance width
};

Style sample_style(const BodyModel& body, std::mt19937_64& rng);

// Where the body stands at a segment boundary (at rest, both feet flat on the floor).
struct BodyState {
  Vec3 root_ground;  // pelvis projected to the floor
  double heading = 0.0;
  std::array<Vec3, 2> toe{};  // toe joints, on the floor
  std::array<double, 2> foot_yaw{};
  double floor = 0.0;  // height of what the feet stand on (0 but at the top of stairs)
};

// Standing neutrally at the origin facing +Z.
BodyState initial_state(const BodyModel& body, const Style& style);
// The toe position of a foot in neutral stance for a body at `root_ground` with `heading`.
Vec3 neutral_toe(const BodyModel& body, const Style& style, int side, const Vec3& root_ground, double heading);
// The neutral standing pose for `state`.
Pose neutral_pose(const BodyModel& body, const Style& style, const BodyState& state);

class Segment {
 public:
  virtual ~Segment() = default;
  double duration() const { return duration_; }
  virtual Pose evaluate(double t) const = 0;  // t in [0, duration]
  const BodyState& end_state() const { return end_; }

 protected:
  double duration_ = 0.0;
  BodyState end_;
};

// A footstep-planned gait. Speed and heading are curves over the segment's time; steps alternate
// feet at a fixed frequency, each landing where the pelvis will be at the middle of its stance.
struct GaitSpec {
  KeyCurve speed;               // m/s along the travel direction
  KeyCurve heading_offset;      // radians added to the start heading
  double travel_angle = 0.0;    // travel direction relative to the heading (0 forward, pi back)
  double step_frequency = 1.8;  // steps per second
  double swing_steps = 0.8;     // swing duration in steps: < 1 walking, > 1 running (flight)
  int steps = 6;
  int lead_side = kLeft;
  double start_delay = 0.25;    // seconds standing before the first lift
  double settle = 0.35;         // seconds standing after the last landing
  double clearance = 0.08;      // swing foot lift, metres
  double travel_end = 0.85;     // share of the swing by which the foot has travelled (it then
                                // only comes down); travel starts at 0.15
  double placement_lead = 0.0;  // feet land where the pelvis will be this share of the stance
                                // after mid-stance: < 0 lands closer, leaving the reach backwards
                                // to the push-off onto the toes
  double heel_strike = 0.25;    // foot pitch at landing (toe up), radians
  double toe_off = 0.5;         // foot pitch at lift-off (heel up), radians
  double stance_pitch = 0.0;    // heel up through each stance after the first (tiptoeing), radians;
                                // the last landing lowers the heel over one stance, which the
                                // settle must cover
  double bob = 0.02;            // pelvis vertical oscillation, metres (signed: < 0 for running)
  double crouch = 0.02;         // pelvis lowered while moving, metres
  double sway = 0.025;          // pelvis lateral shift towards the stance foot, metres
  double pelvis_twist = 0.08;   // radians
  double arm_swing = 0.18;      // hand forward/back excursion, metres
  double elbow_bend = 0.0;      // extra hand lift and forward carry while moving (jog, run), m
  double lean = 0.05;           // forward trunk pitch while moving, radians
  double spine_lean = 0.0;      // extra spine pitch while moving
  double side_lean = 0.0;       // trunk roll while moving sideways
  double limp = 0.0;            // share of a step by which the sound foot lifts early (limping)
  int hurt_side = kLeft;        // the foot the body spends less time on, limping
};

// The segment's duration is set by the gait: start_delay + (steps - 1 + swing) / frequency + settle.
double gait_duration(const GaitSpec& gait);

std::unique_ptr<Segment> make_locomotion(const BodyModel& body, const Style& style, const BodyState& start, const GaitSpec& gait);

// Keyframed action: curves of channel offsets from the neutral pose of the start state. Root and
// feet offsets are in the start body frame (x left, z forward). A curve left empty means no
// offset. The final offsets of root and feet define the end state (e.g. after a jump forward; up
// stairs, the root's final height offset is the new floor's height),
// the final heading offset turns the end state; every other curve must end at 0.
struct KeyframedSpec {
  double duration = 1.0;
  std::array<KeyCurve, kChannelCount> offset;  // root x/y/z, heading, and the angle channels
  // Hand targets in the chest frame (out, up, forward); empty curves keep the rest position.
  std::array<std::array<KeyCurve, 3>, 2> hand;
  std::array<KeyCurve, 2> elbow_out;
  // Feet: ankle offset (x, y, z) in the start body frame, and pitch.
  std::array<std::array<KeyCurve, 3>, 2> foot;
  std::array<KeyCurve, 2> foot_pitch;
  // Height (start body frame) of what each foot stands on, for its contact; empty: the start floor.
  std::array<KeyCurve, 2> ground;
};

std::unique_ptr<Segment> make_keyframed(const BodyModel& body, const Style& style, const BodyState& start, KeyframedSpec spec);

// `upper`'s arms and head layered on `base` from `delay` seconds on: while `upper` runs, the arm
// channels are its own (the base's arm swing fading out and back in) and the neck channels add its
// offsets from rest to the base's. Duration and end state are the base's; upper must end by then.
std::unique_ptr<Segment> make_layered(std::unique_ptr<Segment> base, std::unique_ptr<Segment> upper, double delay);

}  // namespace flowmotion::corpus
