#include "flowmotion/corpus/actions_locomotion.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

namespace flowmotion::corpus::families {

namespace {

enum class Gait { kWalk, kSideStep, kJog, kRun, kTurn };

GaitSpec gait_for(Context& c, Gait gait, double speed) {
  GaitSpec g;
  const double a = c.amp();
  switch (gait) {
    case Gait::kWalk:
      // Cadence rises with speed; faster walks spend less of the cycle in double support and
      // push off further onto the toes.
      g.step_frequency = (1.2 + 0.6 * speed) * c.style.tempo;
      g.swing_steps = 0.8 + 0.1 * std::clamp((speed - 1.2) / 0.6, 0.0, 1.0);
      g.clearance = uniform(c.rng, 0.06, 0.1);
      g.heel_strike = uniform(c.rng, 0.18, 0.3);
      g.toe_off = uniform(c.rng, 0.6, 0.8) + 0.2 * std::clamp(speed - 1.2, 0.0, 0.6);
      g.placement_lead = -0.08;
      g.bob = 0.012 + 0.008 * speed;
      g.crouch = 0.01 + 0.01 * speed;
      g.arm_swing = (0.07 + 0.08 * speed) * a;
      g.pelvis_twist = (0.04 + 0.04 * speed) * a;
      g.lean = 0.02 + 0.03 * speed;
      break;
    case Gait::kSideStep:
      g.step_frequency = uniform(c.rng, 1.6, 2.0) * c.style.tempo;
      g.clearance = uniform(c.rng, 0.07, 0.1);
      g.heel_strike = 0.05;
      g.toe_off = 0.15;
      g.bob = 0.008;
      g.sway = 0.0;
      g.pelvis_twist = 0.01;
      g.arm_swing = 0.02 * a;
      g.lean = 0.0;
      break;
    case Gait::kJog:
      g.step_frequency = uniform(c.rng, 2.45, 2.75) * c.style.tempo;
      g.swing_steps = 1.12;
      g.clearance = uniform(c.rng, 0.11, 0.15);
      g.heel_strike = 0.12;
      g.toe_off = 0.6;
      g.bob = -0.03;
      g.crouch = 0.05;
      g.sway = 0.015;
      g.pelvis_twist = 0.1 * a;
      g.arm_swing = 0.13 * a;
      g.elbow_bend = 0.2;
      g.lean = 0.1;
      g.spine_lean = 0.04;
      break;
    case Gait::kRun:
      g.step_frequency = uniform(c.rng, 2.8, 3.05) * c.style.tempo;
      g.swing_steps = 1.3;
      g.clearance = uniform(c.rng, 0.17, 0.23);
      g.heel_strike = 0.05;
      g.toe_off = 0.7;
      g.bob = -0.04;
      g.crouch = 0.07;
      g.sway = 0.01;
      g.pelvis_twist = 0.12 * a;
      g.arm_swing = 0.18 * a;
      g.elbow_bend = 0.24;
      g.lean = 0.16;
      g.spine_lean = 0.06;
      break;
    case Gait::kTurn:
      g.step_frequency = uniform(c.rng, 1.5, 1.9) * c.style.tempo;
      g.clearance = uniform(c.rng, 0.06, 0.08);
      g.heel_strike = 0.05;
      g.toe_off = 0.15;
      g.bob = 0.005;
      g.crouch = 0.015;
      g.sway = 0.02;
      g.pelvis_twist = 0.0;
      g.arm_swing = 0.02 * a;
      g.lean = 0.0;
      break;
  }
  g.lead_side = chance(c.rng, 0.5) ? kLeft : kRight;
  g.start_delay = uniform(c.rng, 0.15, 0.35);
  g.settle = uniform(c.rng, 0.35, 0.6);
  return g;
}

double first_lift(const GaitSpec& g) { return g.start_delay; }
double last_land(const GaitSpec& g) { return g.start_delay + (g.steps - 1 + g.swing_steps) / g.step_frequency; }

// Cruise at `speed` between a ramp up over the first steps and a ramp down to rest at the last
// landing.
KeyCurve cruise_profile(const GaitSpec& g, double speed) {
  const double step = 1.0 / g.step_frequency;
  const double begin = std::max(0.05, first_lift(g) - 0.1), end = last_land(g);
  KeyCurve curve;
  curve.add(0.0, 0.0).add(begin, 0.0);
  const double ramp = std::min(1.5 * step, 0.35 * (end - begin));
  curve.add(begin + ramp, speed);
  if (end - ramp > begin + ramp + 1e-3) curve.add(end - ramp, speed);
  curve.add(end, 0.0);
  return curve;
}

// The most steps that fit in `seconds` (at least `fewest`, else 0).
int steps_that_fit(const GaitSpec& g, double seconds, int fewest, int most) {
  const int fit = static_cast<int>(std::floor((seconds - g.start_delay - g.settle) * g.step_frequency + 1.0 - g.swing_steps));
  const int steps = std::min(most, fit);
  return steps >= fewest ? steps : 0;
}

struct SpeedClass {
  const char* name;
  double low, high;
};

// Speeds in m/s, turns in degrees, leans in radians.
constexpr double kSideStepLean = 0.04;  // trunk roll towards the travel side
// Walking backwards lands on the toes and lifts the toes first (negative pitch: heel up); the toe
// lands first, so the foot finishes travelling while it is still high.
constexpr double kBackwardToeStrike = -0.25, kBackwardToeLift = -0.15, kBackwardTravelEnd = 0.7;
constexpr double kBackwardLean = -0.02;
constexpr Range kJogSpeed = {2.0, 2.6}, kRunSpeed = {2.9, 3.5};
constexpr Range kCircleSpeed = {0.8, 1.05};
constexpr double kCircleLean = 0.03;
constexpr Range kQuarterTurnDegrees = {80, 100}, kHalfTurnDegrees = {170, 190};
constexpr double kDegreesPerTurnStep = 50.0;  // the most a foot turns in one step on the spot
constexpr Range kWalkTurnDegrees = {75, 105}, kWalkAndTurnSpeed = {0.95, 1.3};
constexpr Range kStepsBeforeTurn = {2.5, 3.5};
constexpr double kStepsTurning = 2.2;      // a walking turn takes a little over two steps
constexpr Range kStopSettle = {1.0, 1.8};  // seconds standing after the walk, so the stop shows
constexpr Range kZigzagSpeed = {0.9, 1.3}, kZigzagDegrees = {30, 45}, kStepsPerZigzagLeg = {2.0, 3.0};

// Backwards: land on the toes, lift the toes first.
void step_backwards(GaitSpec& g) {
  g.travel_angle = kPi;
  g.heel_strike = kBackwardToeStrike;
  g.toe_off = kBackwardToeLift;
  g.travel_end = kBackwardTravelEnd;
}

BuiltAction build_walk(Context& c, double travel_angle, const char* direction, const std::vector<SpeedClass>& speeds, Gait gait) {
  const SpeedClass& speed = pick(c.rng, speeds);
  const double v = uniform(c.rng, speed.low, speed.high);
  ActionLabel label;
  label.family = gait == Gait::kWalk && travel_angle == 0.0 ? "walk_forward"
                 : gait == Gait::kSideStep                  ? "walk_sideways"
                                                            : "walk_backward";
  label.direction = direction;
  label.speed = speed.name;
  GaitSpec g = gait_for(c, gait, v);
  g.travel_angle = travel_angle;
  if (gait == Gait::kSideStep) {
    g.side_lean = std::sin(travel_angle) * kSideStepLean;
    g.lead_side = travel_angle > 0 ? kLeft : kRight;
  }
  if (travel_angle == kPi) {
    step_backwards(g);
    g.lean = kBackwardLean;
  }
  g.steps = steps_that_fit(g, c.max_seconds, 3, 12);
  if (g.steps == 0) return {label, nullptr};
  g.steps = uniform_int(c.rng, std::min(g.steps, 4), g.steps);
  g.speed = cruise_profile(g, v);
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}

const std::vector<SpeedClass> kForwardSpeeds = {{"slow", 0.65, 0.9}, {"normal", 1.05, 1.35}, {"fast", 1.5, 1.75}};
const std::vector<SpeedClass> kBackwardSpeeds = {{"slow", 0.35, 0.55}, {"normal", 0.6, 0.85}, {"fast", 0.95, 1.2}};
const std::vector<SpeedClass> kSideSpeeds = {{"slow", 0.18, 0.26}, {"normal", 0.28, 0.36}, {"fast", 0.38, 0.45}};

BuiltAction walk_forward(Context& c) { return build_walk(c, 0.0, "forward", kForwardSpeeds, Gait::kWalk); }
BuiltAction walk_backward(Context& c) { return build_walk(c, kPi, "backward", kBackwardSpeeds, Gait::kWalk); }
BuiltAction walk_sideways(Context& c) {
  const bool left = chance(c.rng, 0.5);
  return build_walk(c, left ? kPi / 2 : -kPi / 2, left ? "left" : "right", kSideSpeeds, Gait::kSideStep);
}

BuiltAction build_run(Context& c, Gait gait) {
  ActionLabel label;
  label.family = gait == Gait::kJog ? "jog" : "run";
  label.direction = "forward";
  label.speed = gait == Gait::kJog ? "normal" : "fast";
  const double v = uniform(c.rng, gait == Gait::kJog ? kJogSpeed : kRunSpeed);
  GaitSpec g = gait_for(c, gait, v);
  g.steps = steps_that_fit(g, c.max_seconds, 5, 20);
  if (g.steps == 0) return {label, nullptr};
  g.steps = uniform_int(c.rng, std::min(g.steps, 7), g.steps);
  g.speed = cruise_profile(g, v);
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}
BuiltAction jog(Context& c) { return build_run(c, Gait::kJog); }
BuiltAction run(Context& c) { return build_run(c, Gait::kRun); }

// Heading that follows the travelled distance around a circle of `radius` (> 0 turns left).
KeyCurve heading_along_circle(const KeyCurve& speed, double duration, double signed_radius) {
  KeyCurve heading;
  double distance = 0.0, t = 0.0;
  constexpr double kStep = 0.01, kKeyEvery = 0.1;
  heading.add(0.0, 0.0);
  for (double next_key = kKeyEvery; next_key < duration + 0.5 * kKeyEvery; next_key += kKeyEvery) {
    for (; t < next_key - 1e-9; t += kStep) distance += 0.5 * (speed(t) + speed(t + kStep)) * kStep;
    heading.add(next_key, distance / signed_radius);
  }
  return heading;
}

double travelled(const KeyCurve& speed, double duration) {
  double distance = 0.0;
  constexpr double kStep = 0.01;
  for (double t = 0.0; t < duration; t += kStep) distance += 0.5 * (speed(t) + speed(t + kStep)) * kStep;
  return distance;
}

BuiltAction walk_circle(Context& c) {
  ActionLabel label;
  label.family = "walk_circle";
  const bool counterclockwise = chance(c.rng, 0.5);  // seen from above: turning left
  label.direction = counterclockwise ? "counterclockwise" : "clockwise";
  label.speed = "normal";
  const double v = uniform(c.rng, kCircleSpeed);
  GaitSpec g = gait_for(c, Gait::kWalk, v);
  g.steps = steps_that_fit(g, c.max_seconds, 10, 18);
  if (g.steps == 0) return {label, nullptr};
  g.steps = uniform_int(c.rng, 10, g.steps);
  g.speed = cruise_profile(g, v);
  const double duration = gait_duration(g);
  const double radius = travelled(g.speed, duration) / (2 * kPi);
  g.heading_offset = heading_along_circle(g.speed, duration, counterclockwise ? radius : -radius);
  g.lead_side = counterclockwise ? kRight : kLeft;
  g.lean = kCircleLean;
  label.turn_degrees = counterclockwise ? 360.0 : -360.0;
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}

// Stepping round by `turn` degrees (> 0 to the left) on the spot, at most `degrees_per_step` a
// step, at `cadence` times the turning gait's step frequency.
BuiltAction turn_on_the_spot(Context& c, ActionLabel label, double turn, double degrees_per_step, double cadence) {
  label.turn_degrees = turn;
  GaitSpec g = gait_for(c, Gait::kTurn, 0.0);
  g.step_frequency *= cadence;
  g.steps = static_cast<int>(std::ceil(std::fabs(turn) / degrees_per_step)) + 1;
  g.lead_side = turn > 0 ? kLeft : kRight;
  if (gait_duration(g) > c.max_seconds) return {label, nullptr};
  g.speed = KeyCurve(0.0);
  g.heading_offset.add(0.0, 0.0).add(first_lift(g) - 0.05, 0.0).add(last_land(g), turn * kDegree);
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}

BuiltAction turn_in_place(Context& c) {
  ActionLabel label;
  label.family = "turn_in_place";
  const int kind = uniform_int(c.rng, 0, 2);
  double turn = 0.0;
  if (kind == 2) {
    label.direction = "around";
    turn = (chance(c.rng, 0.5) ? 1 : -1) * uniform(c.rng, kHalfTurnDegrees);
  } else {
    label.direction = kind == 0 ? "left" : "right";
    turn = (kind == 0 ? 1 : -1) * uniform(c.rng, kQuarterTurnDegrees);
  }
  return turn_on_the_spot(c, label, turn, kDegreesPerTurnStep, 1.0);
}

BuiltAction walk_and_turn(Context& c) {
  ActionLabel label;
  label.family = "walk_and_turn";
  const bool left = chance(c.rng, 0.5);
  label.direction = left ? "left" : "right";
  label.speed = "normal";
  const double turn = (left ? 1 : -1) * uniform(c.rng, kWalkTurnDegrees);
  label.turn_degrees = turn;
  const double v = uniform(c.rng, kWalkAndTurnSpeed);
  GaitSpec g = gait_for(c, Gait::kWalk, v);
  g.steps = steps_that_fit(g, c.max_seconds, 7, 12);
  if (g.steps == 0) return {label, nullptr};
  g.steps = uniform_int(c.rng, 7, g.steps);
  g.speed = cruise_profile(g, v);
  const double step = 1.0 / g.step_frequency;
  const double turn_start = first_lift(g) + uniform(c.rng, kStepsBeforeTurn) * step;
  g.heading_offset.add(0.0, 0.0).add(turn_start, 0.0).add(turn_start + kStepsTurning * step, turn * kDegree);
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}

BuiltAction walk_and_stop(Context& c) {
  ActionLabel label;
  label.family = "walk_and_stop";
  label.direction = "forward";
  const SpeedClass& speed = pick(c.rng, kForwardSpeeds);
  label.speed = speed.name;
  const double v = uniform(c.rng, speed.low, speed.high);
  GaitSpec g = gait_for(c, Gait::kWalk, v);
  g.settle = uniform(c.rng, kStopSettle);
  g.steps = steps_that_fit(g, c.max_seconds, 4, 10);
  if (g.steps == 0) return {label, nullptr};
  g.steps = uniform_int(c.rng, 4, g.steps);
  g.speed = cruise_profile(g, v);
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}

BuiltAction zigzag(Context& c) {
  ActionLabel label;
  label.family = "zigzag";
  label.direction = "forward";
  label.speed = "normal";
  const double v = uniform(c.rng, kZigzagSpeed);
  GaitSpec g = gait_for(c, Gait::kWalk, v);
  g.steps = steps_that_fit(g, c.max_seconds, 9, 16);
  if (g.steps == 0) return {label, nullptr};
  g.steps = uniform_int(c.rng, 9, g.steps);
  g.speed = cruise_profile(g, v);
  const double step = 1.0 / g.step_frequency;
  const double angle = uniform(c.rng, kZigzagDegrees) * kDegree * (chance(c.rng, 0.5) ? 1 : -1);
  const double leg = uniform(c.rng, kStepsPerZigzagLeg) * step;
  double t = first_lift(g);
  int sign = 1, legs = 0;
  g.heading_offset.add(0.0, 0.0).add(t, 0.0);
  for (t += leg; t < last_land(g) - leg; t += leg, sign = -sign, ++legs) g.heading_offset.add(t, sign * angle);
  g.heading_offset.add(last_land(g), 0.0);
  label.count = legs;
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}

constexpr int kRepertoire = 2;  // the first repertoire of the gaits below

// Stepping in place: the gait's steps at zero speed land where they lifted, so the root stays
// within its sway. Marching lifts the knees high and swings the arms; jogging and running have a
// flight phase and land on the forefoot.
enum class InPlace { kWalk, kMarch, kJog, kRun };
constexpr Range kWalkInPlaceClearance = {0.08, 0.12}, kMarchClearance = {0.3, 0.38};
constexpr Range kMarchInPlaceClearance = {0.36, 0.44};  // no forward reach of the thigh: lift higher
constexpr Range kJogInPlaceClearance = {0.14, 0.2}, kRunInPlaceClearance = {0.2, 0.26};
constexpr double kForefootLanding = -0.2;  // heel up as the foot lands (negative heel strike)
constexpr double kMarchArmSwing = 0.24, kMarchElbowBend = 0.12;

BuiltAction build_in_place(Context& c, InPlace kind) {
  ActionLabel label;
  label.family = kind == InPlace::kWalk    ? "walk_in_place"
                 : kind == InPlace::kMarch ? "march_in_place"
                 : kind == InPlace::kJog   ? "jog_in_place"
                                           : "run_in_place";
  label.speed = kind == InPlace::kRun ? "fast" : "normal";
  const bool running = kind == InPlace::kJog || kind == InPlace::kRun;
  GaitSpec g = gait_for(c, running ? (kind == InPlace::kJog ? Gait::kJog : Gait::kRun) : Gait::kWalk, 1.2);
  switch (kind) {
    case InPlace::kWalk:
      g.clearance = uniform(c.rng, kWalkInPlaceClearance);
      break;
    case InPlace::kMarch:
      g.step_frequency = uniform(c.rng, 1.6, 2.0) * c.style.tempo;
      g.clearance = uniform(c.rng, kMarchInPlaceClearance);
      g.arm_swing = kMarchArmSwing * c.amp();
      g.elbow_bend = kMarchElbowBend;
      break;
    case InPlace::kJog:
      g.clearance = uniform(c.rng, kJogInPlaceClearance);
      break;
    case InPlace::kRun:
      g.clearance = uniform(c.rng, kRunInPlaceClearance);
      break;
  }
  g.heel_strike = running ? kForefootLanding : 0.05;
  g.toe_off = running ? 0.4 : 0.2;
  g.pelvis_twist *= 0.5;  // nothing to reach forward for
  g.steps = steps_that_fit(g, c.max_seconds, 6, running ? 20 : 14);
  if (g.steps == 0) return {label, nullptr};
  g.steps = uniform_int(c.rng, std::min(g.steps, 8), g.steps);
  g.speed = KeyCurve(0.0);
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}
BuiltAction walk_in_place(Context& c) { return build_in_place(c, InPlace::kWalk); }
BuiltAction march_in_place(Context& c) { return build_in_place(c, InPlace::kMarch); }
BuiltAction jog_in_place(Context& c) { return build_in_place(c, InPlace::kJog); }
BuiltAction run_in_place(Context& c) { return build_in_place(c, InPlace::kRun); }

// Spinning around: a full turn on the spot in quick pivoting steps.
constexpr double kDegreesPerSpinStep = 80.0;
constexpr Range kSpinCadence = {1.15, 1.35};

BuiltAction spin(Context& c) {
  const bool left = chance(c.rng, 0.5);  // counterclockwise seen from above
  const ActionLabel label{"spin", "none", left ? "counterclockwise" : "clockwise", "none", 1};  // one full turn
  return turn_on_the_spot(c, label, left ? 360.0 : -360.0, kDegreesPerSpinStep, uniform(c.rng, kSpinCadence));
}

// A forward walk of `family` at a speed drawn from `speed`, its gait shaped by `shape` before its
// steps are counted.
BuiltAction forward_gait(Context& c, const char* family, const char* speed_class, const Range& speed, int fewest, int most,
                         const std::function<void(Context&, GaitSpec&)>& shape) {
  const double v = uniform(c.rng, speed);
  GaitSpec g = gait_for(c, Gait::kWalk, v);
  shape(c, g);
  const ActionLabel label{family, "none", "forward", speed_class};
  g.steps = steps_that_fit(g, c.max_seconds, fewest, most);
  if (g.steps == 0) return {label, nullptr};
  g.steps = uniform_int(c.rng, std::min(g.steps, fewest + 2), g.steps);
  g.speed = cruise_profile(g, v);
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}

// Marching forward: a walk whose knees come up high, with a big arm swing.
constexpr Range kMarchSpeed = {0.8, 1.15};

BuiltAction march_forward(Context& c) {
  return forward_gait(c, "march_forward", "normal", kMarchSpeed, 4, 12, [](Context& c, GaitSpec& g) {
    g.clearance = uniform(c.rng, kMarchClearance);
    g.arm_swing = kMarchArmSwing * c.amp();
    g.elbow_bend = kMarchElbowBend;
    g.heel_strike = 0.1;
  });
}

// Tiptoeing: short quick steps that land on the toes and keep the heels up, the pelvis raised
// with them, the arms held still.
constexpr Range kTiptoeSpeed = {0.35, 0.6}, kTiptoeHeel = {0.45, 0.6};
constexpr double kTiptoeRise = -0.04;         // negative crouch: the pelvis rises on the toes
constexpr double kToeLandingTravelEnd = 0.7;  // the toe lands first: the foot has stopped travelling

BuiltAction tiptoe(Context& c) {
  return forward_gait(c, "tiptoe", "slow", kTiptoeSpeed, 5, 14, [](Context& c, GaitSpec& g) {
    g.step_frequency = uniform(c.rng, 1.7, 2.1) * c.style.tempo;
    g.stance_pitch = uniform(c.rng, kTiptoeHeel);
    g.heel_strike = -g.stance_pitch;
    g.toe_off = 0.2;
    g.clearance = 0.1;
    g.travel_end = kToeLandingTravelEnd;
    g.crouch = kTiptoeRise;
    g.bob = 0.005;
    g.arm_swing *= 0.3;
    // The last landing lowers the heel over one stance.
    g.settle = std::max(g.settle, (2.0 - g.swing_steps) / g.step_frequency + 0.15);
  });
}

// Limping: a slow walk favouring the hurt leg: the sound foot lifts early after the hurt one lands,
// so the steps come short and long in turn.
constexpr Range kLimpSpeed = {0.5, 0.85}, kLimpShare = {0.2, 0.3};

BuiltAction limp(Context& c) {
  const int hurt = chance(c.rng, 0.5) ? kLeft : kRight;
  const double share = uniform(c.rng, kLimpShare);
  BuiltAction walk = forward_gait(c, "limp", "slow", kLimpSpeed, 5, 12, [=](Context&, GaitSpec& g) {
    g.hurt_side = hurt;
    g.limp = share;
  });
  walk.label.side = side_name(hurt);
  return walk;
}

// The walk with both hands held at `hands` (chest frame) while it lasts, the arms not swinging:
// they rise as it starts and come down as it ends, layered on the gait.
constexpr double kHandsRaise = 0.6;  // seconds to lift the hands and to lower them

BuiltAction holding_hands(Context& c, BuiltAction walk, const Vec3& hands) {
  if (!walk.segment) return walk;
  const double duration = walk.segment->duration();
  Keyframer k(c.style);
  for (int side : {kLeft, kRight})
    for (double t : {kHandsRaise, duration - kHandsRaise}) k.hand(side, t, hands);
  walk.segment = make_layered(std::move(walk.segment), make_keyframed(c.body, c.style, c.start, k.finish(duration)), 0.0);
  return walk;
}

// Carrying something: a slow walk forward with both hands together in front of the belly (a box
// between them).
constexpr Range kCarrySpeed = {0.6, 0.95};
constexpr Vec3 kCarryingHands = {-0.12, -0.3, 0.32};

BuiltAction carry(Context& c) {
  return holding_hands(c,
                       forward_gait(c, "carry", "slow", kCarrySpeed, 4, 10,
                                    [](Context&, GaitSpec& g) {
                                      g.arm_swing = 0.0;
                                      g.lean *= 0.5;
                                    }),
                       kCarryingHands);
}

// Pushing or pulling something heavy: short slow steps forward (pushing, the body leaning into it)
// or backward (pulling, leaning back), the hands forward at chest height, shoulder width apart.
constexpr Range kPushSpeed = {0.3, 0.55};
// Chest frame: the pushing trunk leans forward, so its hands are keyed higher to stay at chest height.
constexpr Vec3 kPushingHands = {0.0, 0.1, 0.45}, kPullingHands = {0.0, -0.08, 0.45};
constexpr double kPushLean = 0.3, kPullLean = -0.15;  // trunk pitch, radians

void pushing_gait(Context&, GaitSpec& g) {
  g.arm_swing = 0.0;
  g.lean = kPushLean;
}
void pulling_gait(Context&, GaitSpec& g) {
  step_backwards(g);
  g.arm_swing = 0.0;
  g.lean = kPullLean;
}

BuiltAction push_pull(Context& c) {
  const bool push = chance(c.rng, 0.5);
  BuiltAction walk = forward_gait(c, "push_pull", "slow", kPushSpeed, 4, 10, push ? pushing_gait : pulling_gait);
  walk.label.direction = push ? "forward" : "backward";
  return holding_hands(c, std::move(walk), push ? kPushingHands : kPullingHands);
}

}  // namespace

const std::vector<Family>& gait_families() {
  static const std::vector<Family> group = {{"walk_in_place", walk_in_place, false, kRepertoire},
                                            {"march_in_place", march_in_place, false, kRepertoire},
                                            {"jog_in_place", jog_in_place, false, kRepertoire},
                                            {"run_in_place", run_in_place, false, kRepertoire},
                                            {"march_forward", march_forward, false, kRepertoire},
                                            {"tiptoe", tiptoe, false, kRepertoire},
                                            {"spin", spin, false, kRepertoire},
                                            {"carry", carry, false, kRepertoire},
                                            {"push_pull", push_pull, false, kRepertoire},
                                            {"limp", limp, false, kRepertoire}};
  return group;
}

const std::vector<Family>& locomotion_families() {
  static const std::vector<Family> group = {{"walk_forward", walk_forward},
                                            {"walk_backward", walk_backward},
                                            {"walk_sideways", walk_sideways},
                                            {"jog", jog, true},
                                            {"run", run, true},
                                            {"walk_circle", walk_circle, true},
                                            {"turn_in_place", turn_in_place},
                                            {"walk_and_turn", walk_and_turn},
                                            {"walk_and_stop", walk_and_stop},
                                            {"zigzag", zigzag, true}};
  return group;
}

}  // namespace flowmotion::corpus::families
