#include "flowmotion/corpus/clip.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace flowmotion::corpus {

namespace {

constexpr double kMaxSeconds = (kMaxFrames - 1) / kCorpusFps;
constexpr double kMinSeconds = (kMinFrames - 1) / kCorpusFps;
// Attempts at sampling a family's parameters so that it fits in the time left.
constexpr int kFitAttempts = 8;
// Seconds kept free for every action still to come while planning the earlier ones.
constexpr double kReservePerAction = 2.5;
// Legs never straighter than this share of their length: the pelvis comes down instead, so the
// feet reach their targets and stay planted.
constexpr double kMaxLegExtension = 0.99;
// Softness of that limit (metres): the pelvis lowers smoothly, by at most ln(2) times this.
constexpr double kReachSoftness = 0.02;
constexpr double kUnbounded = 10.0;

// A smooth minimum, never above either argument.
double soft_min(double a, double b, double softness) {
  const double low = std::min(a, b);
  return low - softness * std::log1p(std::exp(-std::fabs(a - b) / softness));
}

// Noise amplitudes (standard deviations) per channel: radians for angles, metres for the rest.
struct NoiseSpec {
  int channel;
  double amplitude;
};
std::vector<NoiseSpec> noise_specs() {
  std::vector<NoiseSpec> specs = {{kRootY, 0.004},     {kPelvisPitch, 0.01}, {kPelvisRoll, 0.008}, {kPelvisYaw, 0.01},
                                  {kSpinePitch, 0.02}, {kSpineRoll, 0.015},  {kSpineYaw, 0.02},    {kNeckPitch, 0.04},
                                  {kNeckYaw, 0.05},    {kNeckRoll, 0.025}};
  for (int side : {kLeft, kRight}) {
    specs.push_back({arm_channel(side, kHandOut), 0.01});
    specs.push_back({arm_channel(side, kHandUp), 0.008});
    specs.push_back({arm_channel(side, kHandForward), 0.012});
    specs.push_back({arm_channel(side, kElbowOut), 0.08});
  }
  return specs;
}

// Seconds a layered action keeps from either end of the gait it is layered on.
constexpr double kLayerMargin = 0.3;

double uniform_real(std::mt19937_64& rng, double low, double high) {
  return std::uniform_real_distribution<double>(low, high)(rng);
}

// The family's action, drawn up to kFitAttempts times until it fits in `seconds`.
BuiltAction fitted_action(const BodyModel& body, const Style& style, const std::string& family, const BodyState& state,
                          double seconds, std::mt19937_64& rng) {
  BuiltAction action;
  for (int attempt = 0; attempt < kFitAttempts && !action.segment; ++attempt)
    action = build_action(family, body, style, state, seconds, rng);
  if (!action.segment) throw std::invalid_argument("action '" + family + "' does not fit in the clip");
  return action;
}

// From repertoire 2 on: the share of clips that are a gait with an arm or head action at once,
// and the pairs they are drawn from.
constexpr double kAtOnceShare = 0.1;
const std::vector<std::string> kLayerGaits = {"walk_forward",  "walk_backward", "walk_circle",    "jog",
                                              "turn_in_place", "walk_in_place", "march_in_place", "jog_in_place"};
const std::vector<std::string> kLayeredActions = {"wave",  "clap",   "look_around", "talk_on_phone", "clap_overhead",
                                                  "punch", "salute", "raise_arms",  "point",         "nod"};

}  // namespace

ClipMotion::ClipMotion(const BodyModel& body, const std::vector<std::string>& families, std::mt19937_64& rng)
    : body_(body), style_(sample_style(body, rng)) {
  BodyState state = initial_state(body, style_);
  double t = 0.0;
  for (size_t i = 0; i < families.size(); ++i) {
    // Leave time for each action still to come.
    const double left = kMaxSeconds - t - kReservePerAction * static_cast<double>(families.size() - 1 - i);
    const size_t bar = families[i].find(kAtOnce);
    const std::string base_family = families[i].substr(0, bar);
    BuiltAction action = fitted_action(body, style_, base_family, state, left, rng);
    action.label.start_seconds = t;
    action.label.end_seconds = t + action.segment->duration();
    if (bar != std::string::npos) {  // an arm or head action layered on the gait, inside its time
      const double room = action.segment->duration() - 2.0 * kLayerMargin;
      BuiltAction upper = fitted_action(body, style_, families[i].substr(bar + 1), state, room, rng);
      const double delay = kLayerMargin + uniform_real(rng, 0.0, room - upper.segment->duration());
      upper.label.start_seconds = t + delay;
      upper.label.end_seconds = upper.label.start_seconds + upper.segment->duration();
      upper.label.at_once = true;
      action.segment = make_layered(std::move(action.segment), std::move(upper.segment), delay);
      actions_.push_back(action.label);
      action.label = upper.label;
    }
    starts_.push_back(t);
    t += action.segment->duration();
    state = action.segment->end_state();
    actions_.push_back(action.label);
    segments_.push_back(std::move(action.segment));
  }
  duration_ = std::clamp(t, kMinSeconds, kMaxSeconds);
  frames_ = static_cast<int>(std::floor(duration_ * kCorpusFps + 1e-9)) + 1;
  for (const NoiseSpec& spec : noise_specs())
    noise_.emplace_back(spec.channel, SmoothNoise(rng, spec.amplitude * style_.amplitude, 0.15, 1.2));
}

std::vector<double> ClipMotion::boundaries() const { return std::vector<double>(starts_.begin() + 1, starts_.end()); }

Pose ClipMotion::pose(double t) const {
  size_t i = static_cast<size_t>(std::upper_bound(starts_.begin(), starts_.end(), t) - starts_.begin());
  i = i == 0 ? 0 : i - 1;
  Pose pose = segments_[i]->evaluate(std::min(t - starts_[i], segments_[i]->duration()));
  for (const auto& [channel, noise] : noise_) pose[channel] += noise(t);
  for (int side : {kLeft, kRight}) {
    // Only a planted foot holds the pelvis down; a swinging foot may fall short of its target.
    const double grounded = pose[leg_channel(side, kContact)];
    const double reachable = body_.reachable_root_height(pose, side, kMaxLegExtension);
    pose[kRootY] = soft_min(pose[kRootY], reachable + (1.0 - grounded) * kUnbounded, kReachSoftness);
  }
  return pose;
}

FloatArray ClipMotion::joints() const {
  FloatArray out({frames_, kJointCount, 3});
  for (int f = 0; f < frames_; ++f) {
    const JointPositions p = body_.joints(pose(f / kCorpusFps));
    for (int j = 0; j < kJointCount; ++j) {
      float* dst = &out.data[(static_cast<size_t>(f) * kJointCount + j) * 3];
      dst[0] = static_cast<float>(p[j].x);
      dst[1] = static_cast<float>(p[j].y);
      dst[2] = static_cast<float>(p[j].z);
    }
  }
  return out;
}

std::vector<std::string> choose_families(std::mt19937_64& rng, int repertoire) {
  const auto& names = family_names(repertoire);
  if (repertoire >= 2 && std::bernoulli_distribution(kAtOnceShare)(rng)) {  // repertoire 1 draws nothing here
    const auto pick = [&](const std::vector<std::string>& from) {
      return from[std::uniform_int_distribution<size_t>(0, from.size() - 1)(rng)];
    };
    const std::string gait = pick(kLayerGaits);
    return {gait + kAtOnce + pick(kLayeredActions)};
  }
  std::uniform_int_distribution<size_t> any(0, names.size() - 1);
  const double roll = std::uniform_real_distribution<double>(0, 1)(rng);
  const int count = roll < 0.55 ? 1 : roll < 0.88 ? 2 : 3;
  std::vector<std::string> chosen;
  while (static_cast<int>(chosen.size()) < count) {
    const std::string& name = names[any(rng)];
    if (family_is_solo(name)) {
      if (chosen.empty() && count == 1) chosen.push_back(name);
      continue;
    }
    if (!chosen.empty() && chosen.back() == name) continue;
    chosen.push_back(name);
  }
  return chosen;
}

}  // namespace flowmotion::corpus
