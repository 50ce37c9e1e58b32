// Directed generation: what a motion must do besides what its prompt says, in world coordinates
// (metres, Y up, frames at the model's fps), and the projection that makes a predicted clean motion
// satisfy it. The target-predictive network gives x1 at every solver step; the sampler projects that
// prediction (constraint_projection below) before stepping the ODE, so the last step's x1, which is
// the output, meets the constraints and every earlier step steers the network towards them.
//
// Frames of the feature format: recovery (features.hpp) puts frame 0's root at the origin facing +Z
// and accumulates the root's heading a[t] = sum_{k<t} f[k, 0] (the rotation r[t] turns by 2 a[t]
// about +Y) and position p[t] = sum_{k<t} rot(inv(r[k+1]), (f[k, 1], 0, f[k, 2])). A Placement maps
// those canonical coordinates into the world:
//   world = R_y(yaw) canonical + (x, 0, z),   R_y(yaw) (0, 0, 1) = (sin yaw, 0, cos yaw).
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "flowmotion/motion/array.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion {

// A frame's canonical coordinates in the world: yaw in radians about +Y, 0 facing +Z, pi/2 facing +X.
struct Placement {
  double x = 0.0, z = 0.0, yaw = 0.0;
};

// Joint positions at one frame: every joint (joints empty, positions [J, 3]) or the listed ones
// (positions [joints.size(), 3]), world metres. Whole-body keys also set the facing at that frame.
struct JointKey {
  int64_t frame = 0;
  std::vector<int> joints;
  FloatArray positions;
};

// A point the pelvis passes over on the ground. Either every point of a path has a frame or none
// has: then the pelvis covers the path over the whole motion at the speed the prompt's motion has.
// heading: the facing there (yaw, radians); unset on every point, the facing is left to the prompt.
struct PathPoint {
  double x = 0.0, z = 0.0;
  std::optional<double> frame;
  std::optional<double> heading;
};

struct Constraints {
  // The motion's first frames are these: features [K, D] (denormalised, as Motion.features) placed
  // in the world at start_placement, so that a motion carries on from another; or world joints
  // [K, J, 3] (a pose alone when K = 1), placed where their first frame stands and faces.
  std::optional<FloatArray> start_features;
  Placement start_placement;
  std::optional<FloatArray> start_joints;
  std::vector<JointKey> keyframes;
  std::vector<PathPoint> path;
  // The last frame equals the first in pose and velocity and faces the same way (an action of F
  // frames repeats every F - 1); loop_in_place also brings the root back to where it started.
  bool loop = false;
  bool loop_in_place = false;
  // Keep these body parts (body_parts.hpp) of an existing motion, features [F, D] denormalised, exactly,
  // and generate the rest from the prompt; the motion gets keep_features' frames.
  std::optional<FloatArray> keep_features;
  std::vector<std::string> keep_parts;

  bool empty() const;
};

// What a constraint check found that does not stop generation (a path faster than the data's motion).
struct ConstraintWarnings {
  std::vector<std::string> messages;
};

// The constraints of one motion of `frames` frames turned into the targets the projection meets, in
// the motion's canonical coordinates. Throws std::invalid_argument naming the constraint and value for
// frames outside the motion, NaN or infinite values, a pose with another joint count, a start longer
// than the motion, keyframes that contradict the path or the start, a keep motion of other length,
// unknown body parts. `fastest` (metres a second) is the speed beyond which a path draws a warning.
class ConstraintProjection {
 public:
  ConstraintProjection(const Constraints& constraints, int64_t frames, const Skeleton& skeleton, double fps, double fastest,
                       ConstraintWarnings& warnings);

  // Where the canonical coordinates lie in the world (for a path without headings, as of the last
  // projection: the body turns so that the way its prompt travels runs along the path).
  Placement placement() const { return {placement_.x, placement_.z, placement_.yaw - path_turn_}; }
  bool empty() const { return empty_; }

  // What the network is shown of a projected motion: the projection itself, except that when the
  // kept parts hold the root the network is shown its own prediction of them, and the generated parts
  // on its own root (every joint's velocity re-based on it): the prompt of the generated parts is not
  // told to travel as the kept motion does, and arms made on a body seen walking came out worse. The
  // output keeps the kept parts: project() puts them back. [F, D] denormalised.
  torch::Tensor shown(const torch::Tensor& projected, const torch::Tensor& predicted) const;

  // x: [F, D] denormalised features, predicted at flow time `time` (1: the motion made) -> [F, D]
  // meeting every constraint (up to float rounding), the corrections spread smoothly over
  // neighbouring frames so that none pops. A path without headings is left out of predictions before
  // kPathTurnTime: the first one after it, still the prompt's own, says which way the body travels.
  torch::Tensor project(const torch::Tensor& x, double time = 1.0) const;

 private:
  struct Anchor {
    int64_t frame;
    std::vector<double> value;
  };
  struct PoseTarget {
    int64_t frame;
    int joint;       // >= 1
    double x, y, z;  // canonical
  };
  torch::Tensor meet_loop(torch::Tensor x) const;
  torch::Tensor meet_fixed(const torch::Tensor& x) const;
  torch::Tensor meet_headings(torch::Tensor x) const;
  torch::Tensor meet_root(torch::Tensor x) const;
  torch::Tensor meet_pose(torch::Tensor x) const;
  std::vector<Anchor> root_anchors(const torch::Tensor& x) const;
  void follow_travel(const torch::Tensor& x) const;

  const Skeleton* skeleton_;
  int64_t frames_ = 0;
  Placement placement_;
  bool path_turns_ = false;
  mutable double path_turn_ = 0.0;  // radians: the path turned into the prediction's direction of travel
  mutable bool turn_decided_ = false;
  bool empty_ = true;
  // Hard feature values: [F, D] values and mask (start features, kept parts), and the frames after a
  // start block over which its residual fades.
  torch::Tensor fixed_values_, fixed_mask_;
  int64_t start_frames_ = 0;  // frames [0, start_frames_) are the start's
  bool start_from_features_ = false;
  bool root_kept_ = false;
  torch::Tensor rebase_spread_;     // [3, D]: kept parts on another root, their velocities re-based
  torch::Tensor kept_mask_;         // [F, D]: 1 at the kept parts' features, where they hold the root
  std::vector<Anchor> headings_;    // value: {a} in the format's half-angle
  std::vector<Anchor> roots_;       // value: {x, z} canonical
  std::vector<Anchor> path_roots_;  // a timed path's, frame by frame, before path_turn_
  std::vector<Anchor> heights_;     // value: {y}
  std::vector<PoseTarget> poses_;
  // An untimed path, canonical: the pelvis covers it at the predicted motion's own speed profile.
  std::vector<std::pair<double, double>> untimed_path_;
  bool loop_ = false, loop_in_place_ = false;
};

// `motion` [F, D] as it moves on `other`'s root: other's root velocities (angular, linear) and every
// joint's local velocity re-based on other's root velocity, the joints' positions (rotation-invariant)
// as they are. Normalised or not alike: the local velocities share one standard deviation.
torch::Tensor on_root_of(const torch::Tensor& motion, const torch::Tensor& other, const Skeleton& skeleton);

// The facing (yaw) of a pose, from its hips and shoulders as the feature format's extraction takes
// it: joints [J, 3] world -> radians, 0 facing +Z.
double facing_yaw(const float* joints, const Skeleton& skeleton);

// The world placement of frame `frame`'s canonical coordinates of a motion placed at `origin`:
// features [F, D] denormalised. Continuing a motion from its frame k starts at placement_at(.., k, ..).
Placement placement_at(const FloatArray& features, int64_t frame, const Placement& origin, const Skeleton& skeleton);

// joints [.., 3] canonical -> world under `placement`, in place.
void place_joints(FloatArray& joints, const Placement& placement);

// The flow time from which a path without headings steers the motion (see project()).
constexpr double kPathTurnTime = 0.2;

// Frames a correction reaches either side of a keyframe before it fades out (0.5 s at 20 fps).
constexpr int64_t kConstraintFadeFrames = 10;

}  // namespace flowmotion
