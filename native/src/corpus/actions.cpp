#include "flowmotion/corpus/actions.hpp"
#include "flowmotion/common/numbers.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>

namespace flowmotion::corpus {

namespace {

constexpr double kDegree = kPi / 180.0;

double uniform(std::mt19937_64& rng, double low, double high) {
  return std::uniform_real_distribution<double>(low, high)(rng);
}
int uniform_int(std::mt19937_64& rng, int low, int high) {
  return std::uniform_int_distribution<int>(low, high)(rng);
}
bool chance(std::mt19937_64& rng, double p) { return std::bernoulli_distribution(p)(rng); }
template <class T>
const T& pick(std::mt19937_64& rng, const std::vector<T>& options) {
  return options[static_cast<size_t>(uniform_int(rng, 0, static_cast<int>(options.size()) - 1))];
}

const char* side_name(int side) { return side == kLeft ? "left" : "right"; }

// Collects keys per track in any order and builds the KeyframedSpec: every track starts and ends
// at its rest value unless the builder keys those ends itself; a later key at the same time
// replaces an earlier one.
class Keyframer {
 public:
  explicit Keyframer(const Style& style) : style_(style) {}

  void offset(int channel, double t, double value) { keys_[channel][t] = value; }
  void hand(int side, double t, const Vec3& target) {
    keys_[kHandTrack + 3 * side + 0][t] = target.x;
    keys_[kHandTrack + 3 * side + 1][t] = target.y;
    keys_[kHandTrack + 3 * side + 2][t] = target.z;
  }
  void hand_rest(int side, double t) { hand(side, t, style_.hand_rest[side]); }
  void elbow(int side, double t, double value) { keys_[kElbowTrack + side][t] = value; }
  void foot(int side, double t, const Vec3& shift, double pitch) {
    keys_[kFootTrack + 4 * side + 0][t] = shift.x;
    keys_[kFootTrack + 4 * side + 1][t] = shift.y;
    keys_[kFootTrack + 4 * side + 2][t] = shift.z;
    keys_[kFootTrack + 4 * side + 3][t] = pitch;
  }
  void foot_pitch(int side, double t, double pitch) { keys_[kFootTrack + 4 * side + 3][t] = pitch; }

  KeyframedSpec finish(double duration) {
    KeyframedSpec spec;
    spec.duration = duration;
    for (auto& [track, keys] : keys_) {
      const double rest = rest_value(track);
      if (keys.begin()->first > 1e-9) keys.emplace(0.0, rest);
      if (keys.rbegin()->first < duration - 1e-9) keys.emplace(duration, rest);
      KeyCurve curve;
      for (const auto& [t, v] : keys)
        if (t <= duration + 1e-9) curve.add(t, v);
      curve_for(spec, track) = curve;
    }
    return spec;
  }

 private:
  static constexpr int kHandTrack = 1000, kElbowTrack = 1100, kFootTrack = 1200;

  double rest_value(int track) const {
    if (track >= kFootTrack) return 0.0;
    if (track >= kElbowTrack) return style_.elbow_out[track - kElbowTrack];
    if (track >= kHandTrack) {
      const Vec3& r = style_.hand_rest[(track - kHandTrack) / 3];
      const int axis = (track - kHandTrack) % 3;
      return axis == 0 ? r.x : axis == 1 ? r.y : r.z;
    }
    return 0.0;
  }

  static KeyCurve& curve_for(KeyframedSpec& spec, int track) {
    if (track >= kFootTrack) {
      const int side = (track - kFootTrack) / 4, axis = (track - kFootTrack) % 4;
      return axis == 3 ? spec.foot_pitch[side] : spec.foot[side][axis];
    }
    if (track >= kElbowTrack) return spec.elbow_out[track - kElbowTrack];
    if (track >= kHandTrack) return spec.hand[(track - kHandTrack) / 3][(track - kHandTrack) % 3];
    return spec.offset[track];
  }

  const Style& style_;
  std::map<int, std::map<double, double>> keys_;
};

struct Context {
  const BodyModel& body;
  const Style& style;
  const BodyState& start;
  double max_seconds;
  std::mt19937_64& rng;
  double slow() const { return 1.0 / style.tempo; }  // multiplies durations
  double amp() const { return style.amplitude; }
};

using Builder = std::function<BuiltAction(Context&)>;

BuiltAction keyframed(Context& c, ActionLabel label, Keyframer& k, double duration) {
  if (duration > c.max_seconds) return {std::move(label), nullptr};
  return {std::move(label), make_keyframed(c.body, c.style, c.start, k.finish(duration))};
}

// ---- locomotion ---------------------------------------------------------------------------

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
double last_land(const GaitSpec& g) {
  return g.start_delay + (g.steps - 1 + g.swing_steps) / g.step_frequency;
}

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
  const int fit = static_cast<int>(std::floor((seconds - g.start_delay - g.settle) * g.step_frequency +
                                              1.0 - g.swing_steps));
  const int steps = std::min(most, fit);
  return steps >= fewest ? steps : 0;
}

struct SpeedClass {
  const char* name;
  double low, high;
};

BuiltAction build_walk(Context& c, double travel_angle, const char* direction,
                       const std::vector<SpeedClass>& speeds, Gait gait) {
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
    g.side_lean = std::sin(travel_angle) * 0.04;
    g.lead_side = travel_angle > 0 ? kLeft : kRight;
  }
  if (travel_angle == kPi) {  // backwards: land on the toes, lift the toes first
    g.heel_strike = -0.25;
    g.toe_off = -0.15;
    g.travel_end = 0.7;  // the toe lands first: finish travelling while it is still high
    g.lean = -0.02;
  }
  g.steps = steps_that_fit(g, c.max_seconds, 3, 12);
  if (g.steps == 0) return {label, nullptr};
  g.steps = uniform_int(c.rng, std::min(g.steps, 4), g.steps);
  g.speed = cruise_profile(g, v);
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}

const std::vector<SpeedClass> kForwardSpeeds = {{"slow", 0.65, 0.9}, {"normal", 1.05, 1.35},
                                                {"fast", 1.5, 1.75}};
const std::vector<SpeedClass> kBackwardSpeeds = {{"slow", 0.35, 0.55}, {"normal", 0.6, 0.85},
                                                 {"fast", 0.95, 1.2}};
const std::vector<SpeedClass> kSideSpeeds = {{"slow", 0.18, 0.26}, {"normal", 0.28, 0.36},
                                             {"fast", 0.38, 0.45}};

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
  const double v = gait == Gait::kJog ? uniform(c.rng, 2.0, 2.6) : uniform(c.rng, 2.9, 3.5);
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
  const double v = uniform(c.rng, 0.8, 1.05);
  GaitSpec g = gait_for(c, Gait::kWalk, v);
  g.steps = steps_that_fit(g, c.max_seconds, 10, 18);
  if (g.steps == 0) return {label, nullptr};
  g.steps = uniform_int(c.rng, 10, g.steps);
  g.speed = cruise_profile(g, v);
  const double duration = gait_duration(g);
  const double radius = travelled(g.speed, duration) / (2 * kPi);
  g.heading_offset = heading_along_circle(g.speed, duration, counterclockwise ? radius : -radius);
  g.lead_side = counterclockwise ? kRight : kLeft;
  g.lean = 0.03;
  label.turn_degrees = counterclockwise ? 360.0 : -360.0;
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}

BuiltAction turn_in_place(Context& c) {
  ActionLabel label;
  label.family = "turn_in_place";
  const int kind = uniform_int(c.rng, 0, 2);
  double turn = 0.0;
  if (kind == 2) {
    label.direction = "around";
    turn = (chance(c.rng, 0.5) ? 1 : -1) * uniform(c.rng, 170, 190);
  } else {
    label.direction = kind == 0 ? "left" : "right";
    turn = (kind == 0 ? 1 : -1) * uniform(c.rng, 80, 100);
  }
  label.turn_degrees = turn;
  GaitSpec g = gait_for(c, Gait::kTurn, 0.0);
  g.steps = static_cast<int>(std::ceil(std::fabs(turn) / 50.0)) + 1;
  g.lead_side = turn > 0 ? kLeft : kRight;
  if (gait_duration(g) > c.max_seconds) return {label, nullptr};
  g.speed = KeyCurve(0.0);
  g.heading_offset.add(0.0, 0.0).add(first_lift(g) - 0.05, 0.0).add(last_land(g), turn * kDegree);
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}

BuiltAction walk_and_turn(Context& c) {
  ActionLabel label;
  label.family = "walk_and_turn";
  const bool left = chance(c.rng, 0.5);
  label.direction = left ? "left" : "right";
  label.speed = "normal";
  const double turn = (left ? 1 : -1) * uniform(c.rng, 75, 105);
  label.turn_degrees = turn;
  const double v = uniform(c.rng, 0.95, 1.3);
  GaitSpec g = gait_for(c, Gait::kWalk, v);
  g.steps = steps_that_fit(g, c.max_seconds, 7, 12);
  if (g.steps == 0) return {label, nullptr};
  g.steps = uniform_int(c.rng, 7, g.steps);
  g.speed = cruise_profile(g, v);
  const double step = 1.0 / g.step_frequency;
  const double turn_start = first_lift(g) + uniform(c.rng, 2.5, 3.5) * step;
  g.heading_offset.add(0.0, 0.0).add(turn_start, 0.0).add(turn_start + 2.2 * step, turn * kDegree);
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
  g.settle = uniform(c.rng, 1.0, 1.8);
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
  const double v = uniform(c.rng, 0.9, 1.3);
  GaitSpec g = gait_for(c, Gait::kWalk, v);
  g.steps = steps_that_fit(g, c.max_seconds, 9, 16);
  if (g.steps == 0) return {label, nullptr};
  g.steps = uniform_int(c.rng, 9, g.steps);
  g.speed = cruise_profile(g, v);
  const double step = 1.0 / g.step_frequency;
  const double angle = uniform(c.rng, 30, 45) * kDegree * (chance(c.rng, 0.5) ? 1 : -1);
  const double leg = uniform(c.rng, 2.0, 3.0) * step;
  double t = first_lift(g);
  int sign = 1, legs = 0;
  g.heading_offset.add(0.0, 0.0).add(t, 0.0);
  for (t += leg; t < last_land(g) - leg; t += leg, sign = -sign, ++legs)
    g.heading_offset.add(t, sign * angle);
  g.heading_offset.add(last_land(g), 0.0);
  label.count = legs;
  return {label, make_locomotion(c.body, c.style, c.start, g)};
}

// ---- jumps ----------------------------------------------------------------------------------

// One jump starting at time r (both feet, or the feet listed), landing `forward` ahead of `base`.
void jump_keys(Keyframer& k, const Context& c, double r, double height, double base, double forward,
               bool swing_arms) {
  const double s = c.slow();
  const double a = c.amp();
  const double crouch = r + 0.3 * s, push = r + 0.45 * s, apex = r + 0.62 * s,
               touch = r + 0.79 * s, land = r + 0.92 * s;
  k.offset(kRootY, crouch, -0.14 * a);
  k.offset(kRootY, push, 0.03);
  k.offset(kRootY, apex, 0.03 + height);
  k.offset(kRootY, touch, 0.03);
  k.offset(kRootY, land, -0.12 * a);
  k.offset(kRootZ, r, base);
  k.offset(kRootZ, crouch, base - 0.03 - 0.05 * forward);
  k.offset(kRootZ, push, base + 0.1 * forward);
  k.offset(kRootZ, apex, base + 0.5 * forward);
  k.offset(kRootZ, touch, base + 0.92 * forward);
  k.offset(kRootZ, land, base + forward);
  k.offset(kPelvisPitch, crouch, 0.3 + 0.2 * forward);
  k.offset(kPelvisPitch, push, 0.05);
  k.offset(kPelvisPitch, land, 0.25);
  k.offset(kSpinePitch, crouch, 0.15);
  k.offset(kSpinePitch, apex, -0.03);
  k.offset(kSpinePitch, land, 0.12);
  for (int side : {kLeft, kRight}) {
    k.foot(side, r, {0, 0, base}, 0.0);
    k.foot(side, crouch, {0, 0, base}, 0.0);
    // Feet leave the floor straight up and come down straight, travelling while in the air.
    k.foot(side, push, {0, 0, base}, 0.6);
    k.foot(side, push + 0.05 * s, {0, 0.05, base + 0.04 * forward}, 0.5);
    k.foot(side, apex, {0, height, base + 0.5 * forward}, 0.35);
    k.foot(side, touch - 0.05 * s, {0, 0.05, base + 0.96 * forward}, 0.45);
    k.foot(side, touch, {0, 0, base + forward}, 0.45);
    k.foot(side, land, {0, 0, base + forward}, 0.0);
    if (swing_arms) {
      const Vec3& rest = c.style.hand_rest[side];
      k.hand(side, crouch, {rest.x, rest.y + 0.06, rest.z - 0.22 * a});
      k.hand(side, push, {0.1, -0.15, 0.35});
      k.hand(side, apex, {0.15, 0.05, 0.3});
      k.hand(side, land, {0.1, -0.3, 0.25});
    }
  }
}

BuiltAction build_jump(Context& c, bool forward) {
  ActionLabel label;
  label.family = forward ? "jump_forward" : "jump_in_place";
  label.direction = forward ? "forward" : "none";
  label.count = uniform_int(c.rng, 1, forward ? 2 : 3);
  const double s = c.slow();
  const double period = 1.2 * s;
  const double lead = uniform(c.rng, 0.2, 0.4);
  Keyframer k(c.style);
  const double distance = forward ? uniform(c.rng, 0.4, 0.8) : 0.0;
  const double height = uniform(c.rng, 0.1, 0.2) * c.amp();
  const bool arms = chance(c.rng, 0.85);
  double r = lead;
  for (int i = 0; i < label.count; ++i, r += period) jump_keys(k, c, r, height, i * distance, distance, arms);
  // Stay where the last jump landed.
  const double end = r + uniform(c.rng, 0.3, 0.5);
  const double total = label.count * distance;
  k.offset(kRootZ, end, total);
  for (int side : {kLeft, kRight}) k.foot(side, end, {0, 0, total}, 0.0);
  return keyframed(c, label, k, end);
}
BuiltAction jump_in_place(Context& c) { return build_jump(c, false); }
BuiltAction jump_forward(Context& c) { return build_jump(c, true); }

BuiltAction hop(Context& c) {
  ActionLabel label;
  label.family = "hop";
  const int stand = chance(c.rng, 0.5) ? kLeft : kRight;
  const int free = 1 - stand;
  label.side = side_name(stand);
  label.count = uniform_int(c.rng, 2, 4);
  const double s = c.slow();
  Keyframer k(c.style);
  const double shift = side_sign(stand) * c.style.stance_half_width * 0.9;
  const double lift_time = 0.45 * s;
  k.offset(kRootX, lift_time, shift);
  k.offset(kPelvisRoll, lift_time, -side_sign(stand) * 0.05);
  const Vec3 tucked = {0, 0.2, -0.15};
  k.foot(free, 0.25 * s, {0, 0, 0}, 0.0);
  k.foot(free, 0.35 * s, {0, 0.06, -0.01}, 0.2);  // up first, then back
  k.foot(free, lift_time, tucked, 0.5);
  double r = lift_time + 0.1 * s;
  const double period = 0.55 * s;
  const double height = uniform(c.rng, 0.05, 0.1);
  for (int i = 0; i < label.count; ++i, r += period) {
    k.offset(kRootY, r + 0.15 * s, -0.07);
    k.offset(kRootY, r + 0.25 * s, 0.02);
    k.offset(kRootY, r + 0.35 * s, 0.02 + height);
    k.offset(kRootY, r + 0.45 * s, 0.02);
    k.offset(kRootY, r + period, -0.05);
    k.foot(stand, r + 0.15 * s, {0, 0, 0}, 0.0);
    k.foot(stand, r + 0.25 * s, {0, 0, 0}, 0.5);
    k.foot(stand, r + 0.35 * s, {0, height - 0.02, 0}, 0.3);
    k.foot(stand, r + 0.45 * s, {0, 0, 0}, 0.4);
    k.foot(stand, r + period, {0, 0, 0}, 0.0);
    k.foot(free, r + 0.35 * s, {tucked.x, tucked.y + height, tucked.z}, 0.5);
    k.foot(free, r + period, tucked, 0.5);
  }
  for (int side : {kLeft, kRight}) {
    k.hand(side, lift_time, {0.22, -0.38, 0.08});
    k.hand(side, r, {0.22, -0.38, 0.08});
  }
  const double down = r + 0.35 * s, end = down + 0.4 * s;
  k.offset(kRootY, r + 0.1 * s, 0.0);
  k.foot(free, down - 0.12 * s, {0, 0.06, -0.01}, 0.2);  // forward first, then down
  k.foot(free, down, {0, 0, 0}, 0.0);
  k.offset(kRootX, down, shift);
  k.offset(kPelvisRoll, down, -side_sign(stand) * 0.05);
  return keyframed(c, label, k, end);
}

BuiltAction jumping_jacks(Context& c) {
  ActionLabel label;
  label.family = "jumping_jacks";
  label.count = uniform_int(c.rng, 2, 5);
  const double s = c.slow();
  const double period = 0.8 * s;
  Keyframer k(c.style);
  double r = uniform(c.rng, 0.2, 0.4);
  const double open = uniform(c.rng, 0.18, 0.26);
  for (int i = 0; i < label.count; ++i, r += period) {
    // push, lift, air, land (feet apart), push, lift, air, land (feet together)
    const double t[8] = {0.12, 0.16, 0.27, 0.4, 0.52, 0.56, 0.67, 0.8};
    const double root_y[8] = {-0.06, 0.0, 0.08, -0.05, -0.02, 0.02, 0.08, -0.04};
    const double spread[8] = {0.0, 0.08, 0.92, 1.0, 1.0, 0.92, 0.08, 0.0};
    const double lift[8] = {0.0, 0.04, 0.06, 0.0, 0.0, 0.04, 0.06, 0.0};
    const double pitch[8] = {0.4, 0.4, 0.3, 0.0, 0.4, 0.4, 0.3, 0.0};
    for (int j = 0; j < 8; ++j) {
      k.offset(kRootY, r + t[j] * s, root_y[j]);
      for (int side : {kLeft, kRight})
        k.foot(side, r + t[j] * s, {side_sign(side) * open * spread[j], lift[j], 0}, pitch[j]);
    }
    for (int side : {kLeft, kRight}) {
      k.hand(side, r + t[2] * s, {0.4, 0.15, 0.05});
      k.hand(side, r + t[3] * s, {0.12, 0.47, 0.05});
      k.hand(side, r + t[6] * s, {0.4, 0.15, 0.05});
      k.hand(side, r + t[7] * s, c.style.hand_rest[side]);
    }
  }
  return keyframed(c, label, k, r + uniform(c.rng, 0.3, 0.5));
}

// ---- in-place body actions ------------------------------------------------------------------

BuiltAction squat(Context& c) {
  ActionLabel label;
  label.family = "squat";
  label.count = uniform_int(c.rng, 1, 3);
  const double s = c.slow() * uniform(c.rng, 0.9, 1.2);
  const double depth = uniform(c.rng, 0.3, 0.42) * std::min(1.1, c.amp());
  const bool arms_forward = chance(c.rng, 0.6);
  Keyframer k(c.style);
  double r = uniform(c.rng, 0.2, 0.4);
  const double period = 2.0 * s;
  for (int i = 0; i < label.count; ++i, r += period) {
    const double down = r + 0.8 * s, hold = r + 1.1 * s, up = r + period;
    for (double t : {down, hold}) {
      k.offset(kRootY, t, -depth);
      k.offset(kRootZ, t, -0.12);
      k.offset(kPelvisPitch, t, 0.6);
      k.offset(kSpinePitch, t, 0.1);
      k.offset(kNeckPitch, t, -0.35);
      for (int side : {kLeft, kRight}) {
        k.offset(leg_channel(side, kKneeOut), t, 0.15);
        if (arms_forward) k.hand(side, t, {0.02, -0.06, 0.48});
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
  return keyframed(c, label, k, r + uniform(c.rng, 0.2, 0.4));
}

BuiltAction lunge(Context& c) {
  ActionLabel label;
  label.family = "lunge";
  const int front = chance(c.rng, 0.5) ? kLeft : kRight;
  const int back = 1 - front;
  label.side = side_name(front);
  label.direction = "forward";
  label.count = uniform_int(c.rng, 1, 2);
  const double s = c.slow();
  const double length = uniform(c.rng, 0.5, 0.68);
  const double depth = uniform(c.rng, 0.25, 0.35);
  Keyframer k(c.style);
  double r = uniform(c.rng, 0.2, 0.4);
  const double period = 2.8 * s;
  for (int i = 0; i < label.count; ++i, r += period) {
    k.foot(front, r, {0, 0, 0}, 0.0);
    k.foot(front, r + 0.3 * s, {0, 0.1, 0.2 * length}, -0.1);
    k.foot(front, r + 0.6 * s, {0, 0.07, 0.9 * length}, -0.1);
    k.foot(front, r + 0.8 * s, {0, 0, length}, 0.0);
    k.foot(front, r + 1.95 * s, {0, 0, length}, 0.0);
    k.foot(front, r + 2.15 * s, {0, 0.07, 0.9 * length}, 0.0);
    k.foot(front, r + 2.45 * s, {0, 0.1, 0.2 * length}, 0.0);
    k.foot(front, r + 2.65 * s, {0, 0, 0}, 0.0);
    k.foot_pitch(back, r + 0.5 * s, 0.0);
    k.foot_pitch(back, r + 1.0 * s, 0.7);
    k.foot_pitch(back, r + 1.7 * s, 0.7);
    k.foot_pitch(back, r + 2.3 * s, 0.0);
    const double times[6] = {0.45, 0.8, 1.3, 1.6, 2.1, 2.65};
    const double zs[6] = {0.15, 0.35, 0.45, 0.45, 0.35, 0.0};
    const double ys[6] = {-0.02, -0.05, -depth, -depth, -0.05, 0.0};
    for (int j = 0; j < 6; ++j) {
      k.offset(kRootZ, r + times[j] * s, zs[j] * length);
      k.offset(kRootY, r + times[j] * s, ys[j]);
      k.offset(kRootX, r + times[j] * s, j < 5 ? side_sign(front) * 0.02 : 0.0);
    }
    k.offset(kSpinePitch, r + 1.3 * s, -c.style.spine_pitch);
    k.offset(kSpinePitch, r + 1.6 * s, -c.style.spine_pitch);
    k.offset(kSpinePitch, r + 2.65 * s, 0.0);
  }
  return keyframed(c, label, k, r + uniform(c.rng, 0.2, 0.4));
}

BuiltAction kick(Context& c) {
  ActionLabel label;
  label.family = "kick";
  const int kicker = chance(c.rng, 0.5) ? kLeft : kRight;
  label.side = side_name(kicker);
  label.direction = "forward";
  label.count = uniform_int(c.rng, 1, 3);
  const double s = c.slow();
  const double height = uniform(c.rng, 0.4, 0.7) * std::min(1.1, c.amp());
  const double reach = uniform(c.rng, 0.5, 0.7);
  Keyframer k(c.style);
  double r = uniform(c.rng, 0.2, 0.4);
  const double shift = -side_sign(kicker) * c.style.stance_half_width * 0.6;
  k.offset(kRootX, r + 0.3 * s, shift);
  const double period = 1.0 * s;
  for (int i = 0; i < label.count; ++i, r += period) {
    const double chamber = r + 0.5 * s, extend = r + 0.68 * s, retract = r + 0.88 * s;
    k.foot(kicker, r + 0.3 * s, {0, 0, 0}, 0.0);
    k.foot(kicker, chamber, {0, 0.3, 0.08}, 0.6);
    k.foot(kicker, extend, {0, height, reach}, 0.3);
    k.foot(kicker, retract, {0, 0.3, 0.05}, 0.5);
    k.foot(kicker, r + 1.05 * s, {0, 0.02, 0}, 0.0);
    k.offset(kPelvisPitch, chamber, -0.05);
    k.offset(kPelvisPitch, extend, -0.2);
    k.offset(kPelvisPitch, retract, -0.05);
    k.offset(kSpinePitch, extend, 0.08);
    for (int side : {kLeft, kRight}) {
      k.hand(side, chamber, {0.2, -0.3, 0.12});
      k.hand(side, extend, {0.25, -0.3, side == kicker ? -0.1 : 0.2});
      k.hand(side, retract, {0.2, -0.32, 0.1});
    }
  }
  const double down = r + 0.1 * s;
  k.foot(kicker, down, {0, 0, 0}, 0.0);
  k.offset(kRootX, down, shift);
  for (int side : {kLeft, kRight}) k.hand(side, down, {0.15, -0.4, 0.08});
  const double end = down + 0.5 * s;
  k.offset(kRootX, end, 0.0);
  return keyframed(c, label, k, end);
}

BuiltAction sit_down(Context& c) {
  ActionLabel label;
  label.family = "sit_down";
  const double s = c.slow();
  Keyframer k(c.style);
  const double seat = 0.17 - c.style.pelvis_height;
  const double lead = uniform(c.rng, 0.2, 0.4);
  const double squat = lead + 0.9 * s, sit = squat + 0.8 * s;
  const double hold = sit + uniform(c.rng, 1.0, 2.0);
  const double rise = hold + 0.9 * s, up = rise + 0.9 * s;
  for (double t : {squat, rise}) {
    k.offset(kRootY, t, -0.45);
    k.offset(kRootZ, t, -0.14);
    k.offset(kPelvisPitch, t, 0.65);
    k.offset(kSpinePitch, t, 0.2);
    k.offset(kNeckPitch, t, -0.3);
    for (int side : {kLeft, kRight}) k.hand(side, t, {0.1, -0.25, 0.35});
  }
  for (double t : {sit, hold}) {
    k.offset(kRootY, t, seat);
    k.offset(kRootZ, t, -0.45);
    k.offset(kPelvisPitch, t, -0.35);
    k.offset(kSpinePitch, t, 0.3);
    k.offset(kNeckPitch, t, 0.0);
    for (int side : {kLeft, kRight}) {
      k.hand(side, t, {0.12, -0.48, -0.12});
      k.offset(leg_channel(side, kKneeOut), t, 0.2);
    }
  }
  k.offset(kRootY, up, 0.0);
  return keyframed(c, label, k, up + uniform(c.rng, 0.2, 0.4));
}

BuiltAction kneel(Context& c) {
  ActionLabel label;
  label.family = "kneel";
  const int knee = chance(c.rng, 0.5) ? kLeft : kRight;
  label.side = side_name(knee);
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, 0.2, 0.4);
  const double step = lead + 0.5 * s, lower = step + 0.5 * s, down = lower + 0.7 * s;
  const double hold = down + uniform(c.rng, 0.8, 1.6);
  const double raise = hold + 0.7 * s, back = raise + 0.5 * s, end = back + 0.5 * s;
  const double kneeling_root = 0.5 - c.style.pelvis_height;
  // The kneeling foot lifts before it travels back, and comes down after it has come forward.
  k.foot(knee, step - 0.25 * s, {0, 0.05, -0.02}, 0.15);
  k.foot(knee, step, {0, 0.1, -0.25}, 0.3);
  k.foot(knee, step + 0.3 * s, {0, 0.04, -0.41}, 0.7);
  k.foot(knee, lower, {0, 0, -0.42}, 0.9);
  k.foot(knee, down, {0, 0, -0.42}, 1.1);
  k.foot(knee, hold, {0, 0, -0.42}, 1.1);
  k.foot(knee, raise, {0, 0, -0.42}, 0.9);
  k.foot(knee, raise + 0.2 * s, {0, 0.04, -0.41}, 0.7);
  k.foot(knee, back, {0, 0.1, -0.25}, 0.3);
  k.foot(knee, back + 0.25 * s, {0, 0.05, -0.02}, 0.15);
  k.foot(knee, end, {0, 0, 0}, 0.0);
  k.offset(kRootY, lower, -0.12);
  k.offset(kRootZ, lower, -0.1);
  k.offset(kRootY, down, kneeling_root);
  k.offset(kRootZ, down, -0.18);
  k.offset(kRootY, hold, kneeling_root);
  k.offset(kRootZ, hold, -0.18);
  k.offset(kRootY, raise, -0.12);
  k.offset(kRootZ, raise, -0.1);
  k.offset(kRootY, end, 0.0);
  k.offset(kRootZ, end, 0.0);
  k.offset(kSpinePitch, down, 0.15);
  k.offset(kSpinePitch, hold, 0.15);
  return keyframed(c, label, k, end + uniform(c.rng, 0.1, 0.3));
}

BuiltAction pick_up(Context& c) {
  ActionLabel label;
  label.family = "pick_up";
  const int which = uniform_int(c.rng, 0, 2);
  label.side = which == 0 ? "left" : which == 1 ? "right" : "both";
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, 0.2, 0.4);
  const double down = lead + 1.0 * s, grasp = down + 0.3 * s, up = grasp + 0.9 * s,
               hold = up + uniform(c.rng, 0.3, 0.8), end = hold + 0.7 * s;
  const double knees = uniform(c.rng, 0.12, 0.3);
  for (double t : {down, grasp}) {
    k.offset(kRootY, t, -knees);
    k.offset(kRootZ, t, -0.1);
    k.offset(kPelvisPitch, t, 0.85 - knees);
    k.offset(kSpinePitch, t, 0.5);
    k.offset(kNeckPitch, t, -0.1);
  }
  for (int side : {kLeft, kRight}) {
    if (which != 2 && side != which) continue;
    k.hand(side, down, {which == 2 ? -0.02 : 0.0, -0.49, 0.18});
    k.hand(side, grasp, {which == 2 ? -0.04 : 0.0, -0.49, 0.18});
    k.hand(side, up, {which == 2 ? -0.12 : -0.04, -0.3, 0.3});
    k.hand(side, hold, {which == 2 ? -0.12 : -0.04, -0.3, 0.3});
  }
  return keyframed(c, label, k, end);
}

BuiltAction wave(Context& c) {
  ActionLabel label;
  label.family = "wave";
  const int which = uniform_int(c.rng, 0, 2);
  label.side = which == 0 ? "left" : which == 1 ? "right" : "both";
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, 0.2, 0.4);
  const double raised = lead + 0.55 * s;
  const int swings = uniform_int(c.rng, 3, 7);
  const double half = uniform(c.rng, 0.17, 0.25) * s;
  const double high = uniform(c.rng, 0.22, 0.38), out = uniform(c.rng, 0.18, 0.28);
  const double width = uniform(c.rng, 0.06, 0.12) * c.amp();
  for (int side : {kLeft, kRight}) {
    if (which != 2 && side != which) continue;
    k.hand(side, raised, {out, high, 0.12});
    k.elbow(side, raised, 1.3);
    double t = raised;
    for (int i = 0; i < swings; ++i) {
      t += half;
      k.hand(side, t, {out + ((i % 2) ? -width : width), high, 0.12});
    }
    t += half;
    k.hand(side, t, {out, high, 0.12});
    k.elbow(side, t, 1.3);
    k.hand_rest(side, t + 0.6 * s);
    k.elbow(side, t + 0.6 * s, c.style.elbow_out[side]);
  }
  k.offset(kNeckRoll, raised, which == 0 ? -0.05 : which == 1 ? 0.05 : 0.0);
  const double end = raised + (swings + 1) * half + 0.6 * s;
  k.offset(kNeckRoll, end - 0.6 * s, which == 0 ? -0.05 : which == 1 ? 0.05 : 0.0);
  return keyframed(c, label, k, end + uniform(c.rng, 0.2, 0.4));
}

BuiltAction raise_arms(Context& c) {
  ActionLabel label;
  label.family = "raise_arms";
  const int which = uniform_int(c.rng, 0, 2);
  label.side = which == 0 ? "left" : which == 1 ? "right" : "both";
  label.direction = "up";
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, 0.2, 0.4);
  const double up = lead + uniform(c.rng, 0.6, 0.9) * s, hold = up + uniform(c.rng, 0.5, 1.3),
               down = hold + uniform(c.rng, 0.6, 0.9) * s;
  for (int side : {kLeft, kRight}) {
    if (which != 2 && side != which) continue;
    const Vec3 top = {uniform(c.rng, 0.05, 0.14), uniform(c.rng, 0.47, 0.5), uniform(c.rng, 0.0, 0.1)};
    k.hand(side, up, top);
    k.hand(side, hold, top);
    k.hand_rest(side, down);
  }
  return keyframed(c, label, k, down + uniform(c.rng, 0.2, 0.4));
}

BuiltAction clap(Context& c) {
  ActionLabel label;
  label.family = "clap";
  label.side = "both";
  label.count = uniform_int(c.rng, 2, 6);
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, 0.2, 0.4);
  const double ready = lead + 0.5 * s;
  const double period = uniform(c.rng, 0.35, 0.5) * s;
  const double up = uniform(c.rng, -0.2, -0.05), forward = uniform(c.rng, 0.28, 0.36);
  double t = ready;
  for (int side : {kLeft, kRight}) {
    k.hand(side, ready, {-0.04, up, forward});
    k.elbow(side, ready, 0.7);
  }
  for (int i = 0; i < label.count; ++i) {
    for (int side : {kLeft, kRight}) {
      k.hand(side, t + 0.5 * period, {-0.165, up, forward});
      k.hand(side, t + period, {-0.04, up, forward});
    }
    t += period;
  }
  const double end = t + 0.5 * s;
  for (int side : {kLeft, kRight}) k.elbow(side, t, 0.7);
  return keyframed(c, label, k, end + uniform(c.rng, 0.2, 0.4));
}

BuiltAction punch(Context& c) {
  ActionLabel label;
  label.family = "punch";
  const int hand = chance(c.rng, 0.5) ? kLeft : kRight;
  label.side = side_name(hand);
  label.direction = "forward";
  label.count = uniform_int(c.rng, 1, 4);
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, 0.2, 0.4);
  const double guard = lead + 0.45 * s;
  const Vec3 guard_pose = {-0.05, -0.14, 0.2};
  for (int side : {kLeft, kRight}) k.hand(side, guard, guard_pose);
  const double period = uniform(c.rng, 0.45, 0.6) * s;
  const double twist = -side_sign(hand) * uniform(c.rng, 0.25, 0.4);
  double t = guard;
  for (int i = 0; i < label.count; ++i, t += period) {
    k.hand(hand, t + 0.18 * s, {-0.12, -0.04, 0.52});
    k.offset(kSpineYaw, t + 0.18 * s, twist);
    k.offset(kPelvisYaw, t + 0.18 * s, 0.3 * twist);
    k.hand(hand, t + period, guard_pose);
    k.offset(kSpineYaw, t + period, 0.0);
    k.offset(kPelvisYaw, t + period, 0.0);
  }
  for (int side : {kLeft, kRight}) k.hand(side, t + 0.05 * s, guard_pose);
  const double end = t + 0.5 * s;
  return keyframed(c, label, k, end + uniform(c.rng, 0.2, 0.4));
}

BuiltAction throw_ball(Context& c) {
  ActionLabel label;
  label.family = "throw";
  const int hand = chance(c.rng, 0.5) ? kLeft : kRight;
  const int other = 1 - hand;
  label.side = side_name(hand);
  label.direction = "forward";
  label.count = 1;
  const double s = c.slow();
  const double hs = side_sign(hand);
  Keyframer k(c.style);
  const double lead = uniform(c.rng, 0.2, 0.4);
  const double wind = lead + 0.6 * s, release = wind + 0.25 * s, follow = release + 0.25 * s,
               end = follow + 0.7 * s;
  k.hand(hand, wind, {0.2, 0.2, -0.22});
  k.hand(hand, release, {0.05, 0.15, 0.45});
  k.hand(hand, follow, {-0.1, -0.35, 0.3});
  k.hand(other, wind, {0.1, -0.2, 0.3});
  k.hand(other, follow, {0.15, -0.42, -0.05});
  k.offset(kSpineYaw, wind, hs * 0.5);
  k.offset(kSpineYaw, release, -hs * 0.35);
  k.offset(kSpineYaw, follow, -hs * 0.4);
  k.offset(kPelvisYaw, wind, hs * 0.15);
  k.offset(kPelvisYaw, follow, -hs * 0.15);
  k.offset(kSpinePitch, wind, -0.1);
  k.offset(kSpinePitch, release, 0.15);
  k.offset(kSpinePitch, follow, 0.3);
  k.offset(kRootZ, wind, -0.04);
  k.offset(kRootZ, follow, 0.06);
  k.foot_pitch(hand, follow, 0.35);
  k.foot_pitch(hand, end, 0.0);
  return keyframed(c, label, k, end + uniform(c.rng, 0.2, 0.4));
}

BuiltAction stretch(Context& c) {
  ActionLabel label;
  label.family = "stretch";
  label.side = "both";
  const double s = c.slow();
  Keyframer k(c.style);
  const double lead = uniform(c.rng, 0.2, 0.4);
  const double up = lead + 1.0 * s, hold = up + uniform(c.rng, 0.5, 1.0), wide = hold + 0.9 * s,
               wide_hold = wide + uniform(c.rng, 0.3, 0.7), down = wide_hold + 0.9 * s;
  for (int side : {kLeft, kRight}) {
    k.hand(side, up, {0.12, 0.49, 0.02});
    k.hand(side, hold, {0.14, 0.49, 0.0});
    k.hand(side, wide, {0.5, 0.04, 0.0});
    k.hand(side, wide_hold, {0.5, 0.02, 0.0});
    k.hand_rest(side, down);
  }
  k.offset(kSpinePitch, up, -0.15);
  k.offset(kSpinePitch, hold, -0.15);
  k.offset(kSpinePitch, wide, 0.0);
  k.offset(kNeckPitch, up, -0.25);
  k.offset(kNeckPitch, hold, -0.25);
  k.offset(kNeckPitch, wide, 0.0);
  return keyframed(c, label, k, down + uniform(c.rng, 0.2, 0.4));
}

BuiltAction bow(Context& c) {
  ActionLabel label;
  label.family = "bow";
  label.count = uniform_int(c.rng, 1, 2);
  const double s = c.slow();
  Keyframer k(c.style);
  double r = uniform(c.rng, 0.2, 0.4);
  const double depth = uniform(c.rng, 0.5, 0.85) * std::min(1.1, c.amp());
  const double period = 2.1 * s;
  for (int i = 0; i < label.count; ++i, r += period) {
    for (double t : {r + 0.8 * s, r + 1.2 * s}) {
      k.offset(kSpinePitch, t, depth);
      k.offset(kPelvisPitch, t, 0.3 * depth);
      k.offset(kNeckPitch, t, 0.2);
      k.offset(kRootZ, t, -0.05);
    }
    for (int ch : {kSpinePitch, kPelvisPitch, kNeckPitch, kRootZ}) k.offset(ch, r + period, 0.0);
  }
  return keyframed(c, label, k, r + uniform(c.rng, 0.2, 0.4));
}

BuiltAction look_around(Context& c) {
  ActionLabel label;
  label.family = "look_around";
  const double s = c.slow();
  Keyframer k(c.style);
  double t = uniform(c.rng, 0.2, 0.4);
  const int looks = uniform_int(c.rng, 2, 4);
  double sign = chance(c.rng, 0.5) ? 1 : -1;
  for (int i = 0; i < looks; ++i, sign = -sign) {
    t += uniform(c.rng, 0.7, 1.0) * s;
    const double yaw = sign * uniform(c.rng, 0.6, 1.0);
    k.offset(kNeckYaw, t, yaw);
    k.offset(kSpineYaw, t, 0.3 * yaw);
    k.offset(kNeckPitch, t, uniform(c.rng, -0.15, 0.15));
    t += uniform(c.rng, 0.3, 0.6);
    k.offset(kNeckYaw, t, 0.95 * yaw);
    k.offset(kSpineYaw, t, 0.3 * yaw);
  }
  t += 0.8 * s;
  for (int ch : {kNeckYaw, kSpineYaw, kNeckPitch}) k.offset(ch, t, 0.0);
  return keyframed(c, label, k, t + uniform(c.rng, 0.2, 0.4));
}

BuiltAction stand_still(Context& c) {
  ActionLabel label;
  label.family = "stand_still";
  Keyframer k(c.style);
  return keyframed(c, label, k, std::min(c.max_seconds, uniform(c.rng, 2.0, 4.0)));
}

BuiltAction idle_shift(Context& c) {
  ActionLabel label;
  label.family = "idle_shift";
  const double s = c.slow();
  Keyframer k(c.style);
  double t = uniform(c.rng, 0.2, 0.4);
  int toward = chance(c.rng, 0.5) ? kLeft : kRight;
  const int shifts = uniform_int(c.rng, 2, 3);
  for (int i = 0; i < shifts; ++i, toward = 1 - toward) {
    t += uniform(c.rng, 0.9, 1.4) * s;
    const double x = side_sign(toward) * c.style.stance_half_width * uniform(c.rng, 0.4, 0.7);
    k.offset(kRootX, t, x);
    k.offset(kPelvisRoll, t, -side_sign(toward) * 0.06);
    k.offset(kSpineRoll, t, side_sign(toward) * 0.04);
    k.foot_pitch(1 - toward, t, 0.15);
    k.foot_pitch(toward, t, 0.0);
    t += uniform(c.rng, 0.3, 0.8);
    k.offset(kRootX, t, x);
    k.offset(kPelvisRoll, t, -side_sign(toward) * 0.06);
  }
  t += 1.0 * s;
  for (int ch : {kRootX, kPelvisRoll, kSpineRoll}) k.offset(ch, t, 0.0);
  for (int side : {kLeft, kRight}) k.foot_pitch(side, t, 0.0);
  return keyframed(c, label, k, t + uniform(c.rng, 0.2, 0.4));
}

const std::vector<std::pair<std::string, Builder>>& registry() {
  static const std::vector<std::pair<std::string, Builder>> families = {
      {"walk_forward", walk_forward}, {"walk_backward", walk_backward},
      {"walk_sideways", walk_sideways}, {"jog", jog}, {"run", run},
      {"walk_circle", walk_circle}, {"turn_in_place", turn_in_place},
      {"walk_and_turn", walk_and_turn}, {"walk_and_stop", walk_and_stop}, {"zigzag", zigzag},
      {"jump_in_place", jump_in_place}, {"jump_forward", jump_forward}, {"hop", hop},
      {"jumping_jacks", jumping_jacks}, {"squat", squat}, {"lunge", lunge}, {"kick", kick},
      {"sit_down", sit_down}, {"kneel", kneel}, {"pick_up", pick_up}, {"wave", wave},
      {"raise_arms", raise_arms}, {"clap", clap}, {"punch", punch}, {"throw", throw_ball},
      {"stretch", stretch}, {"bow", bow}, {"look_around", look_around},
      {"stand_still", stand_still}, {"idle_shift", idle_shift}};
  return families;
}

}  // namespace

const std::vector<std::string>& family_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& entry : registry()) out.push_back(entry.first);
    return out;
  }();
  return names;
}

bool family_is_solo(const std::string& family) {
  return family == "walk_circle" || family == "zigzag" || family == "run" || family == "jog";
}

BuiltAction build_action(const std::string& family, const BodyModel& body, const Style& style,
                         const BodyState& start, double max_seconds, std::mt19937_64& rng) {
  for (const auto& [name, builder] : registry()) {
    if (name != family) continue;
    Context context{body, style, start, max_seconds, rng};
    return builder(context);
  }
  throw std::invalid_argument("unknown action family '" + family + "'");
}

}  // namespace flowmotion::corpus
