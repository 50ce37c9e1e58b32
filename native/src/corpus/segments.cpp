#include "flowmotion/corpus/segments.hpp"
#include "flowmotion/common/numbers.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace flowmotion::corpus {

namespace {

// Root path integration step (seconds).
constexpr double kPathStep = 0.005;
// Share of a stance phase spent rolling from heel strike to foot flat, and from heel off to lift.
constexpr double kHeelRollShare = 0.25;
constexpr double kToeRollShare = 0.4;
// Share of the swing phase before the swinging foot starts moving horizontally.
constexpr double kSwingTravelStart = 0.15;
constexpr double kContactFade = 0.3;
// Keyframed feet count as planted up to this height above their start (metres), fading out by twice.
constexpr double kKeyedContactLift = 0.02;
// How far ahead (seconds) the head and the chest look into a change of heading.
constexpr double kHeadLead = 0.35;
constexpr double kChestLead = 0.15;
constexpr double kAnticipationRamp = 0.3;

Vec3 direction(double yaw) { return {std::sin(yaw), 0.0, std::cos(yaw)}; }
Vec3 lerp(const Vec3& a, const Vec3& b, double s) { return a + (b - a) * s; }

double uniform(std::mt19937_64& rng, double low, double high) { return std::uniform_real_distribution<double>(low, high)(rng); }

void set_ankle(Pose& pose, int side, const Vec3& ankle, double pitch, double yaw, double contact) {
  pose[leg_channel(side, kContact)] = contact;
  pose[leg_channel(side, kAnkleX)] = ankle.x;
  pose[leg_channel(side, kAnkleY)] = ankle.y;
  pose[leg_channel(side, kAnkleZ)] = ankle.z;
  pose[leg_channel(side, kFootPitch)] = pitch;
  pose[leg_channel(side, kFootYaw)] = yaw;
}

// Ankle of a foot whose flat placement has its toe at `toe`, rolled by `pitch`: about the heel
// for pitch < 0 (toe up), about the toe for pitch > 0 (heel up).
Vec3 rolled_ankle(const BodyModel& body, int side, const Vec3& toe, double yaw, double pitch) {
  const Vec3 flat_ankle = toe - body.foot_vector(side, yaw, 0.0);
  if (pitch >= 0.0) return toe - body.foot_vector(side, yaw, pitch);
  const Vec3 heel = flat_ankle + body.heel_vector(yaw, 0.0);
  return heel - body.heel_vector(yaw, pitch);
}

class LocomotionSegment : public Segment {
 public:
  LocomotionSegment(const BodyModel& body, const Style& style, const BodyState& start, const GaitSpec& gait)
      : body_(body), style_(style), start_(start), gait_(gait) {
    if (gait.steps < 1 || gait.step_frequency <= 0 || gait.swing_steps <= 0 || gait.swing_steps >= 2)
      throw std::invalid_argument("GaitSpec: needs steps >= 1, frequency > 0, 0 < swing < 2");
    duration_ = gait_duration(gait);
    step_time_ = 1.0 / gait.step_frequency;
    first_lift_ = gait.start_delay;
    last_land_ = first_lift_ + (gait.steps - 1 + gait.swing_steps) * step_time_;
    integrate_path();
    plan_steps();
    active_from_ = std::max(0.0, first_lift_ - 0.5 * step_time_);
    active_to_ = std::min(duration_, last_land_ + 0.5 * step_time_);
    max_speed_ = 1e-6;
    for (double t = 0; t <= duration_; t += kPathStep) max_speed_ = std::max(max_speed_, std::fabs(gait.speed(t)));
    end_.root_ground = root_ground(duration_);
    end_.heading = heading(duration_);
    for (int side : {kLeft, kRight}) {
      end_.toe[side] = placements_[side].back().toe;
      end_.foot_yaw[side] = placements_[side].back().yaw;
    }
  }

  Pose evaluate(double t) const override {
    Pose pose = neutral_pose(body_, style_, start_);
    const double phase = (t - first_lift_) * gait_.step_frequency - gait_.swing_steps / 2;
    const double active = smooth_window(t, active_from_, active_to_, step_time_);
    const double moving = std::fabs(gait_.speed(t)) / max_speed_;
    const double lead = side_sign(gait_.lead_side);
    const double yaw = heading(t);
    const double sway_phase = std::cos(kPi * phase);
    const double twist_phase = std::sin(kPi * phase);

    const Quat body_yaw = yaw_rotation(yaw);
    const Vec3 sway = rotate(body_yaw, {-lead * gait_.sway * active * sway_phase, 0, 0});
    const Vec3 ground = root_ground(t) + sway;
    pose[kRootX] = ground.x;
    pose[kRootZ] = ground.z;
    pose[kRootY] = style_.pelvis_height + start_.floor - gait_.crouch * active + gait_.bob * active * std::cos(2 * kPi * phase);
    pose[kHeading] = yaw;
    const double pelvis_twist = -lead * gait_.pelvis_twist * active * twist_phase;
    pose[kPelvisYaw] = pelvis_twist;
    pose[kPelvisRoll] = -lead * 0.6 * gait_.pelvis_twist * active * sway_phase;
    pose[kPelvisPitch] = gait_.lean * moving;
    pose[kSpinePitch] += gait_.spine_lean * moving;
    pose[kSpineRoll] += gait_.side_lean * moving;
    // Looking into a turn anticipates the heading, so it fades in and out with the segment.
    const double anticipation = smooth_window(t, 0.0, duration_, kAnticipationRamp);
    pose[kSpineYaw] = -1.3 * pelvis_twist + anticipation * (heading(t + kChestLead) - yaw);
    pose[kNeckYaw] = 0.3 * pelvis_twist + anticipation * (heading(t + kHeadLead) - heading(t + kChestLead));

    for (int side : {kLeft, kRight}) {
      const double against = side == gait_.lead_side ? -1.0 : 1.0;
      const double swing = against * gait_.arm_swing * style_.arm_swing[side] * active * twist_phase;
      const Vec3& rest = style_.hand_rest[side];
      pose[arm_channel(side, kHandForward)] = rest.z + swing + gait_.elbow_bend * 0.7 * active;
      pose[arm_channel(side, kHandUp)] = rest.y + 1.2 * swing * swing + gait_.elbow_bend * active;
      foot(side, t, pose);
    }
    return pose;
  }

 private:
  struct Placement {
    Vec3 toe;
    double yaw;
    double land;  // time the foot lands here (-inf for the start)
    double lift;  // time it lifts off again (+inf for the end)
  };

  double heading(double t) const { return start_.heading + gait_.heading_offset(t); }

  void integrate_path() {
    const int n = static_cast<int>(std::ceil(duration_ / kPathStep)) + 2;
    path_.resize(n);
    velocity_.resize(n);
    for (int i = 0; i < n; ++i) {
      const double t = i * kPathStep;
      velocity_[i] = direction(heading(t) + gait_.travel_angle) * gait_.speed(t);
      path_[i] = i == 0 ? start_.root_ground : path_[i - 1] + (velocity_[i - 1] + velocity_[i]) * (0.5 * kPathStep);
    }
  }

  // Cubic Hermite between path samples, with the analytic velocities.
  Vec3 root_ground(double t) const {
    t = std::clamp(t, 0.0, duration_);
    const int i = std::min(static_cast<int>(t / kPathStep), static_cast<int>(path_.size()) - 2);
    const double u = t / kPathStep - i;
    const double u2 = u * u, u3 = u2 * u;
    return path_[i] * (2 * u3 - 3 * u2 + 1) + velocity_[i] * ((u3 - 2 * u2 + u) * kPathStep) + path_[i + 1] * (-2 * u3 + 3 * u2) +
           velocity_[i + 1] * ((u3 - u2) * kPathStep);
  }

  void plan_steps() {
    const double inf = 1e30;
    for (int side : {kLeft, kRight}) placements_[side].push_back({start_.toe[side], start_.foot_yaw[side], -inf, inf});
    const double stance = (2.0 - gait_.swing_steps) * step_time_;
    for (int j = 0; j < gait_.steps; ++j) {
      const int side = (gait_.lead_side + j) % 2;
      const double lift = first_lift_ + j * step_time_ - (side == gait_.hurt_side ? 0.0 : gait_.limp * step_time_);
      const double land = lift + gait_.swing_steps * step_time_;
      // The last step of each foot brings it to the neutral stance of the final pose.
      const bool last = j >= gait_.steps - 2;
      // Stepping sideways, the leading foot reaches ahead and the trailing one closes in, so that
      // the feet never cross.
      const double lateral = 0.5 * step_time_ * std::sin(gait_.travel_angle) * side_sign(side);
      const double at = last ? duration_ : std::clamp(land + (0.5 + gait_.placement_lead) * stance + lateral, 0.0, duration_);
      const double yaw = heading(at);
      placements_[side].back().lift = lift;
      const double foot_yaw = yaw + side_sign(side) * style_.toe_out;
      placements_[side].push_back({neutral_toe(body_, style_, side, root_ground(at), yaw), foot_yaw, land, inf});
    }
  }

  void foot(int side, double t, Pose& pose) const {
    const auto& steps = placements_[side];
    const double stance = (2.0 - gait_.swing_steps) * step_time_;
    for (size_t k = 0; k < steps.size(); ++k) {
      const Placement& p = steps[k];
      if (t <= p.lift) {
        if (t >= p.land) {  // stance: roll heel -> flat -> heel off
          double pitch = 0.0;
          if (p.land > -1e29) pitch -= gait_.heel_strike * (1.0 - smootherstep((t - p.land) / (kHeelRollShare * stance)));
          if (p.lift < 1e29) {
            const double roll = std::min(kToeRollShare * stance, p.lift - std::max(p.land, 0.0));
            pitch += gait_.toe_off * smootherstep((t - (p.lift - roll)) / roll);
          }
          if (gait_.stance_pitch != 0.0 && p.land > -1e29) {  // landed on the toes: stays up there
            const double rolled_in = kHeelRollShare * stance;
            const double lowering = p.lift < 1e29 ? 0.0 : smootherstep((t - p.land - rolled_in) / (stance - rolled_in));
            pitch += gait_.stance_pitch * smootherstep((t - p.land) / rolled_in) * (1.0 - lowering);
          }
          set_ankle(pose, side, rolled_ankle(body_, side, p.toe, p.yaw, pitch), pitch, p.yaw, 1.0);
        } else {  // swing from the previous placement
          const Placement& from = steps[k - 1];
          const double u = (t - from.lift) / (p.land - from.lift);
          const double s = smootherstep(u);
          // The foot travels while it is well clear of the floor: up first, down last.
          const double travel = smootherstep((u - kSwingTravelStart) / (gait_.travel_end - kSwingTravelStart));
          // A tiptoeing foot lifts off from its raised heel.
          const double lift_pitch =
              gait_.stance_pitch != 0.0 && from.land > -1e29 ? gait_.toe_off + gait_.stance_pitch : gait_.toe_off;
          const Vec3 lift_ankle = rolled_ankle(body_, side, from.toe, from.yaw, lift_pitch);
          const Vec3 land_ankle = rolled_ankle(body_, side, p.toe, p.yaw, -gait_.heel_strike);
          Vec3 ankle = lerp(lift_ankle, land_ankle, travel);
          ankle.y = lift_ankle.y + (land_ankle.y - lift_ankle.y) * s;
          // Lift early in the swing (the knee folds), then reach forward to land.
          ankle.y += gait_.clearance * smooth_bump(std::pow(u, 0.8));
          const double pitch = lift_pitch + (-gait_.heel_strike - lift_pitch) * s;
          // Contact fades out over the start of the swing and back in over its end.
          const double contact = 1.0 - smootherstep(u / kContactFade) * smootherstep((1.0 - u) / kContactFade);
          set_ankle(pose, side, ankle, pitch, from.yaw + (p.yaw - from.yaw) * travel, contact);
        }
        return;
      }
    }
  }

  const BodyModel& body_;
  Style style_;
  BodyState start_;
  GaitSpec gait_;
  double step_time_ = 0, first_lift_ = 0, last_land_ = 0, max_speed_ = 1;
  double active_from_ = 0, active_to_ = 0;
  std::vector<Vec3> path_, velocity_;
  std::array<std::vector<Placement>, 2> placements_;
};

class KeyframedSegment : public Segment {
 public:
  KeyframedSegment(const BodyModel& body, const Style& style, const BodyState& start, KeyframedSpec spec)
      : body_(body), style_(style), start_(start), spec_(std::move(spec)), neutral_(neutral_pose(body, style, start)) {
    duration_ = spec_.duration;
    const Quat frame = yaw_rotation(start.heading);
    const double t = duration_;
    const Vec3 root_shift = rotate(frame, {spec_.offset[kRootX](t), 0, spec_.offset[kRootZ](t)});
    end_.root_ground = start.root_ground + root_shift;
    end_.heading = start.heading + spec_.offset[kHeading](t);
    for (int side : {kLeft, kRight}) {
      const Vec3 shift = rotate(frame, {spec_.foot[side][0](t), spec_.foot[side][1](t), spec_.foot[side][2](t)});
      end_.toe[side] = start.toe[side] + shift;
      end_.foot_yaw[side] = start.foot_yaw[side];
    }
    end_.floor = start.floor + spec_.offset[kRootY](t);  // on top of what the feet climbed
  }

  Pose evaluate(double t) const override {
    Pose pose = neutral_;
    for (int c = 0; c < kChannelCount; ++c)
      if (!spec_.offset[c].empty()) pose[c] += spec_.offset[c](t);
    const Quat frame = yaw_rotation(start_.heading);
    const Vec3 root_shift = rotate(frame, {spec_.offset[kRootX](t), 0, spec_.offset[kRootZ](t)});
    pose[kRootX] = neutral_[kRootX] + root_shift.x;
    pose[kRootZ] = neutral_[kRootZ] + root_shift.z;
    for (int side : {kLeft, kRight}) {
      const auto& hand = spec_.hand[side];
      if (!hand[0].empty()) pose[arm_channel(side, kHandOut)] = hand[0](t);
      if (!hand[1].empty()) pose[arm_channel(side, kHandUp)] = hand[1](t);
      if (!hand[2].empty()) pose[arm_channel(side, kHandForward)] = hand[2](t);
      if (!spec_.elbow_out[side].empty()) pose[arm_channel(side, kElbowOut)] = spec_.elbow_out[side](t);
      const auto& foot = spec_.foot[side];
      const double pitch = spec_.foot_pitch[side](t);
      const Vec3 shift = rotate(frame, {foot[0](t), foot[1](t), foot[2](t)});
      const double yaw = start_.foot_yaw[side];
      // A pitched foot rolls about its toe (heel up) or heel (toe up) while on the floor.
      const Vec3 ankle = rolled_ankle(body_, side, start_.toe[side], yaw, pitch) + shift;
      const double contact = 1.0 - smootherstep((foot[1](t) - spec_.ground[side](t) - kKeyedContactLift) / kKeyedContactLift);
      set_ankle(pose, side, ankle, pitch, yaw, contact);
    }
    return pose;
  }

 private:
  const BodyModel& body_;
  Style style_;
  BodyState start_;
  KeyframedSpec spec_;
  Pose neutral_;
};

// Seconds over which the base's arm swing fades out before a layered action and back in after it.
constexpr double kLayerFade = 0.4;

class LayeredSegment : public Segment {
 public:
  LayeredSegment(std::unique_ptr<Segment> base, std::unique_ptr<Segment> upper, double delay)
      : base_(std::move(base)), upper_(std::move(upper)), delay_(delay) {
    if (delay_ < 0 || delay_ + upper_->duration() > base_->duration() + 1e-9)
      throw std::invalid_argument("make_layered: the upper action must lie within the base's duration");
    duration_ = base_->duration();
    end_ = base_->end_state();
    upper_rest_ = upper_->evaluate(0.0);
  }

  Pose evaluate(double t) const override {
    Pose pose = base_->evaluate(t);
    const double u = std::clamp(t - delay_, 0.0, upper_->duration());
    const Pose upper = upper_->evaluate(u);
    const double fade = std::min(kLayerFade, 0.5 * upper_->duration());
    const double layered = smooth_window(t, delay_ - fade, delay_ + upper_->duration() + fade, fade);
    for (int side : {kLeft, kRight}) {
      for (ArmChannel a : {kHandOut, kHandUp, kHandForward, kElbowOut}) {
        const int c = arm_channel(side, a);
        pose[c] = upper_rest_[c] + (pose[c] - upper_rest_[c]) * (1.0 - layered) + (upper[c] - upper_rest_[c]);
      }
    }
    for (int c : {kNeckPitch, kNeckYaw, kNeckRoll}) pose[c] += upper[c] - upper_rest_[c];
    return pose;
  }

 private:
  std::unique_ptr<Segment> base_, upper_;
  double delay_;
  Pose upper_rest_{};
};

}  // namespace

Style sample_style(const BodyModel& body, std::mt19937_64& rng) {
  Style s;
  s.stance_half_width = uniform(rng, 0.09, 0.14);
  s.toe_out = uniform(rng, 0.04, 0.22);
  s.knee_out = uniform(rng, 0.0, 0.12);
  s.spine_pitch = uniform(rng, -0.02, 0.1);
  s.neck_pitch = uniform(rng, -0.05, 0.15);
  const double hang = uniform(rng, 0.47, 0.51);
  const double out = uniform(rng, 0.04, 0.12), forward = uniform(rng, -0.02, 0.08);
  for (int side : {kLeft, kRight}) {
    s.hand_rest[side] = {out + uniform(rng, -0.015, 0.015), -hang + uniform(rng, -0.01, 0.01),
                         forward + uniform(rng, -0.02, 0.02)};
    s.elbow_out[side] = uniform(rng, 0.15, 0.5);
    s.arm_swing[side] = uniform(rng, 0.8, 1.2);
  }
  s.tempo = uniform(rng, 0.88, 1.12);
  s.amplitude = uniform(rng, 0.8, 1.2);
  s.pelvis_height = body.standing_pelvis_height(s.stance_half_width) - uniform(rng, 0.0, 0.02);
  return s;
}

Vec3 neutral_toe(const BodyModel& body, const Style& style, int side, const Vec3& root_ground, double heading) {
  const double s = side_sign(side);
  const Vec3 ankle = root_ground + rotate(yaw_rotation(heading), {s * style.stance_half_width, body.flat_ankle_height(side), 0});
  return ankle + body.foot_vector(side, heading + s * style.toe_out, 0.0);
}

BodyState initial_state(const BodyModel& body, const Style& style) {
  BodyState state;
  for (int side : {kLeft, kRight}) {
    state.toe[side] = neutral_toe(body, style, side, state.root_ground, 0.0);
    state.foot_yaw[side] = side_sign(side) * style.toe_out;
  }
  return state;
}

Pose neutral_pose(const BodyModel& body, const Style& style, const BodyState& state) {
  Pose pose{};
  pose[kRootX] = state.root_ground.x;
  pose[kRootY] = style.pelvis_height + state.floor;
  pose[kRootZ] = state.root_ground.z;
  pose[kHeading] = state.heading;
  pose[kSpinePitch] = style.spine_pitch;
  pose[kNeckPitch] = style.neck_pitch;
  for (int side : {kLeft, kRight}) {
    pose[arm_channel(side, kHandOut)] = style.hand_rest[side].x;
    pose[arm_channel(side, kHandUp)] = style.hand_rest[side].y;
    pose[arm_channel(side, kHandForward)] = style.hand_rest[side].z;
    pose[arm_channel(side, kElbowOut)] = style.elbow_out[side];
    const double yaw = state.foot_yaw[side];
    set_ankle(pose, side, state.toe[side] - body.foot_vector(side, yaw, 0.0), 0.0, yaw, 1.0);
    pose[leg_channel(side, kKneeOut)] = style.knee_out;
  }
  return pose;
}

double gait_duration(const GaitSpec& gait) {
  return gait.start_delay + (gait.steps - 1 + gait.swing_steps) / gait.step_frequency + gait.settle;
}

std::unique_ptr<Segment> make_locomotion(const BodyModel& body, const Style& style, const BodyState& start,
                                         const GaitSpec& gait) {
  return std::make_unique<LocomotionSegment>(body, style, start, gait);
}

std::unique_ptr<Segment> make_keyframed(const BodyModel& body, const Style& style, const BodyState& start, KeyframedSpec spec) {
  return std::make_unique<KeyframedSegment>(body, style, start, std::move(spec));
}

std::unique_ptr<Segment> make_layered(std::unique_ptr<Segment> base, std::unique_ptr<Segment> upper, double delay) {
  return std::make_unique<LayeredSegment>(std::move(base), std::move(upper), delay);
}

}  // namespace flowmotion::corpus
