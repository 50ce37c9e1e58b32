// What every action family's builder shares: the random draws, the context it builds in (body,
// style, start state, time budget, generator), and the Keyframer that collects pose keys for a
// keyframed segment. Internal to the corpus's action families (actions_*.cpp); the public contract
// is actions.hpp.
#pragma once

#include <map>
#include <random>
#include <vector>

#include "flowmotion/common/numbers.hpp"
#include "flowmotion/corpus/actions.hpp"

namespace flowmotion::corpus::families {

constexpr double kDegree = kPi / 180.0;

// A closed interval a parameter is drawn from, uniformly.
struct Range {
  double low, high;
};

double uniform(std::mt19937_64& rng, double low, double high);
double uniform(std::mt19937_64& rng, const Range& range);
int uniform_int(std::mt19937_64& rng, int low, int high);
bool chance(std::mt19937_64& rng, double p);
template <class T>
const T& pick(std::mt19937_64& rng, const std::vector<T>& options) {
  return options[static_cast<size_t>(uniform_int(rng, 0, static_cast<int>(options.size()) - 1))];
}

const char* side_name(int side);  // "left" / "right"

// Seconds standing still before a keyframed action begins, and most often after it ends.
constexpr Range kStillBefore = {0.2, 0.4};
constexpr Range kStillAfter = {0.2, 0.4};
// Deep poses (squat, kick, bow) grow with the style's amplitude only up to this, staying reachable.
constexpr double kMostPoseAmplitude = 1.1;

// Collects keys per track in any order and builds the KeyframedSpec: every track starts and ends
// at its rest value unless the builder keys those ends itself; a later key at the same time
// replaces an earlier one. Units: root offsets and foot shifts in metres (start body frame,
// x left, z forward), hand targets in metres from the shoulder (chest frame: out, up, forward),
// angles and foot pitch in radians.
class Keyframer {
 public:
  explicit Keyframer(const Style& style) : style_(style) {}

  void offset(int channel, double t, double value) { keys_[channel][t] = value; }
  void hand(int side, double t, const Vec3& target);
  void hand_rest(int side, double t) { hand(side, t, style_.hand_rest[side]); }
  void elbow(int side, double t, double value) { keys_[kElbowTrack + side][t] = value; }
  void foot(int side, double t, const Vec3& shift, double pitch);
  void foot_pitch(int side, double t, double pitch) { keys_[kFootTrack + 4 * side + 3][t] = pitch; }
  // The height of what the foot stands on (stairs), metres above the start floor.
  void ground(int side, double t, double height) { keys_[kGroundTrack + side][t] = height; }

  KeyframedSpec finish(double duration);

 private:
  static constexpr int kHandTrack = 1000, kElbowTrack = 1100, kFootTrack = 1200, kGroundTrack = 1300;

  double rest_value(int track) const;
  static KeyCurve& curve_for(KeyframedSpec& spec, int track);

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

// The keyframed segment of `k` lasting `duration`, or an empty segment when that exceeds the
// context's time budget.
BuiltAction keyframed(Context& c, ActionLabel label, Keyframer& k, double duration);

// One action family: its name, its builder, whether it makes a clip on its own, and the first
// repertoire that draws it.
struct Family {
  const char* name;
  BuiltAction (*build)(Context&);
  bool solo = false;
  int repertoire = kDefaultRepertoire;
};

}  // namespace flowmotion::corpus::families
