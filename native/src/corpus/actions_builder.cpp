#include "flowmotion/corpus/actions_builder.hpp"

namespace flowmotion::corpus::families {

double uniform(std::mt19937_64& rng, double low, double high) { return std::uniform_real_distribution<double>(low, high)(rng); }
double uniform(std::mt19937_64& rng, const Range& range) { return uniform(rng, range.low, range.high); }
int uniform_int(std::mt19937_64& rng, int low, int high) { return std::uniform_int_distribution<int>(low, high)(rng); }
bool chance(std::mt19937_64& rng, double p) { return std::bernoulli_distribution(p)(rng); }

const char* side_name(int side) { return side == kLeft ? "left" : "right"; }

void Keyframer::hand(int side, double t, const Vec3& target) {
  keys_[kHandTrack + 3 * side + 0][t] = target.x;
  keys_[kHandTrack + 3 * side + 1][t] = target.y;
  keys_[kHandTrack + 3 * side + 2][t] = target.z;
}

void Keyframer::foot(int side, double t, const Vec3& shift, double pitch) {
  keys_[kFootTrack + 4 * side + 0][t] = shift.x;
  keys_[kFootTrack + 4 * side + 1][t] = shift.y;
  keys_[kFootTrack + 4 * side + 2][t] = shift.z;
  keys_[kFootTrack + 4 * side + 3][t] = pitch;
}

KeyframedSpec Keyframer::finish(double duration) {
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

double Keyframer::rest_value(int track) const {
  if (track >= kFootTrack) return 0.0;  // feet and grounds rest where they began
  if (track >= kElbowTrack) return style_.elbow_out[track - kElbowTrack];
  if (track >= kHandTrack) {
    const Vec3& r = style_.hand_rest[(track - kHandTrack) / 3];
    const int axis = (track - kHandTrack) % 3;
    return axis == 0 ? r.x : axis == 1 ? r.y : r.z;
  }
  return 0.0;
}

KeyCurve& Keyframer::curve_for(KeyframedSpec& spec, int track) {
  if (track >= kGroundTrack) return spec.ground[track - kGroundTrack];
  if (track >= kFootTrack) {
    const int side = (track - kFootTrack) / 4, axis = (track - kFootTrack) % 4;
    return axis == 3 ? spec.foot_pitch[side] : spec.foot[side][axis];
  }
  if (track >= kElbowTrack) return spec.elbow_out[track - kElbowTrack];
  if (track >= kHandTrack) return spec.hand[(track - kHandTrack) / 3][(track - kHandTrack) % 3];
  return spec.offset[track];
}

BuiltAction keyframed(Context& c, ActionLabel label, Keyframer& k, double duration) {
  if (duration > c.max_seconds) return {std::move(label), nullptr};
  return {std::move(label), make_keyframed(c.body, c.style, c.start, k.finish(duration))};
}

}  // namespace flowmotion::corpus::families
