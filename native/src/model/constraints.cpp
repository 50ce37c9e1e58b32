#include "flowmotion/model/constraints.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>

#include "flowmotion/common/numbers.hpp"
#include "flowmotion/motion/body_parts.hpp"

namespace flowmotion {
namespace {

// How far (metres) a keyframe's pelvis may lie from the path at its frame before they contradict.
constexpr double kPathTolerance = 0.25;
// A path without headings turns the body to the direction its prediction at kPathTurnTime travels
// in, if it travels more than this.
constexpr double kTravelMetres = 0.05;

std::string number(double v) {
  std::ostringstream out;
  out.precision(4);
  out << v;
  return out.str();
}

void require_finite(const FloatArray& a, const std::string& what) {
  for (size_t i = 0; i < a.data.size(); ++i)
    if (!std::isfinite(a.data[i]))
      throw std::invalid_argument(what + " holds a NaN or infinite value at flat index " + std::to_string(i));
}

void require_finite(double v, const std::string& what) {
  if (!std::isfinite(v)) throw std::invalid_argument(what + " is NaN or infinite");
}

// Rotation about +Y by phi: R (0, 0, 1) = (sin phi, 0, cos phi).
std::pair<double, double> turn(double x, double z, double phi) {
  const double c = std::cos(phi), s = std::sin(phi);
  return {x * c + z * s, -x * s + z * c};
}

// 0 at u <= 0, 1 at u >= 1, flat at both ends.
double smoothstep(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

// A correction over frames [0, F) from its values at anchors (sorted by frame, one an anchor):
//   hold: smooth between anchors, 0 before the first, the last one's value after it (offsets of the
//         root, which accumulate);
//   fade: smooth between anchors up to 2 R apart, otherwise fading to 0 over R frames on either side
//         (corrections of a pose, which is its own at every frame).
enum class Reach { hold, fade };

std::vector<std::vector<double>> correction_field(int64_t frames, const std::map<int64_t, std::vector<double>>& anchors,
                                                  size_t channels, Reach reach, int64_t radius) {
  std::vector<std::vector<double>> field(static_cast<size_t>(frames), std::vector<double>(channels, 0.0));
  if (anchors.empty()) return field;
  const auto blend = [&](int64_t f, const std::vector<double>& a, const std::vector<double>& b, double w) {
    for (size_t c = 0; c < channels; ++c) field[static_cast<size_t>(f)][c] = a[c] + (b[c] - a[c]) * w;
  };
  const std::vector<double> zero(channels, 0.0);
  const int64_t R = std::max<int64_t>(1, radius);
  const auto first = anchors.begin();
  const auto last = std::prev(anchors.end());
  if (reach == Reach::fade)
    for (int64_t f = std::max<int64_t>(0, first->first - R); f < first->first; ++f)
      blend(f, zero, first->second, smoothstep(static_cast<double>(f - (first->first - R)) / static_cast<double>(R)));
  for (auto a = first; a != last; ++a) {
    const auto b = std::next(a);
    const int64_t gap = b->first - a->first;
    for (int64_t f = a->first; f < b->first; ++f) {
      const double u = static_cast<double>(f - a->first);
      if (reach == Reach::hold || gap <= 2 * R) blend(f, a->second, b->second, smoothstep(u / static_cast<double>(gap)));
      else if (f - a->first < R) blend(f, a->second, zero, smoothstep(u / static_cast<double>(R)));
      else if (b->first - f < R)
        blend(f, zero, b->second, smoothstep(1.0 - static_cast<double>(b->first - f) / static_cast<double>(R)));
    }
  }
  for (int64_t f = last->first; f < frames; ++f) {
    const double u = static_cast<double>(f - last->first) / static_cast<double>(R);
    blend(f, last->second, reach == Reach::hold ? last->second : zero, reach == Reach::hold ? 0.0 : smoothstep(u));
  }
  return field;
}

// The recovered root of features x [F, D] (row-major, double): heading a[t] and position (x, z) p[t].
struct Root {
  std::vector<double> a, px, pz;
};

Root root_of(const std::vector<double>& x, int64_t frames, int64_t dim, const FeatureLayout& l) {
  Root r{std::vector<double>(static_cast<size_t>(frames), 0.0), std::vector<double>(static_cast<size_t>(frames), 0.0),
         std::vector<double>(static_cast<size_t>(frames), 0.0)};
  for (int64_t t = 1; t < frames; ++t) {
    const double* prev = &x[static_cast<size_t>((t - 1) * dim)];
    const size_t i = static_cast<size_t>(t);
    r.a[i] = r.a[i - 1] + prev[l.angular_velocity];
    const auto [dx, dz] = turn(prev[l.linear_velocity], prev[l.linear_velocity + 1], -2.0 * r.a[i]);
    r.px[i] = r.px[i - 1] + dx;
    r.pz[i] = r.pz[i - 1] + dz;
  }
  return r;
}

// The heading angle a (half the yaw, as the format stores it) of a canonical facing yaw, the one
// of a + k pi nearest `near`.
double half_angle_near(double yaw, double near) {
  const double a = -0.5 * yaw;
  return a + kPi * std::round((near - a) / kPi);
}

// Canonical coordinates of a world point under placement p.
std::array<double, 3> to_canonical(const Placement& p, double x, double y, double z) {
  const auto [cx, cz] = turn(x - p.x, z - p.z, -p.yaw);
  return {cx, y, cz};
}

double polyline_length(const std::vector<std::pair<double, double>>& line) {
  double length = 0.0;
  for (size_t i = 1; i < line.size(); ++i)
    length += std::hypot(line[i].first - line[i - 1].first, line[i].second - line[i - 1].second);
  return length;
}

// The point at arc length s along a polyline.
std::pair<double, double> point_at(const std::vector<std::pair<double, double>>& line, double s) {
  for (size_t i = 1; i < line.size(); ++i) {
    const double seg = std::hypot(line[i].first - line[i - 1].first, line[i].second - line[i - 1].second);
    if (s <= seg || i + 1 == line.size()) {
      const double u = seg > 0 ? std::clamp(s / seg, 0.0, 1.0) : 0.0;
      return {line[i - 1].first + u * (line[i].first - line[i - 1].first),
              line[i - 1].second + u * (line[i].second - line[i - 1].second)};
    }
    s -= seg;
  }
  return line.front();
}

double distance_to_polyline(const std::vector<std::pair<double, double>>& line, double x, double z) {
  double best = std::hypot(x - line.front().first, z - line.front().second);
  for (size_t i = 1; i < line.size(); ++i) {
    const double ax = line[i - 1].first, az = line[i - 1].second, bx = line[i].first - ax, bz = line[i].second - az;
    const double len2 = bx * bx + bz * bz;
    const double u = len2 > 0 ? std::clamp(((x - ax) * bx + (z - az) * bz) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, std::hypot(x - (ax + u * bx), z - (az + u * bz)));
  }
  return best;
}

}  // namespace

bool Constraints::empty() const {
  return !start_features && !start_joints && keyframes.empty() && path.empty() && !loop && !keep_features;
}

double facing_yaw(const float* joints, const Skeleton& s) {
  const auto& f = s.face_joints;  // right hip, left hip, right shoulder, left shoulder
  const auto at = [&](int j, int c) { return static_cast<double>(joints[3 * j + c]); };
  const double ax = at(f[0], 0) - at(f[1], 0) + at(f[2], 0) - at(f[3], 0);
  const double az = at(f[0], 2) - at(f[1], 2) + at(f[2], 2) - at(f[3], 2);
  // forward = up x across = (az, 0, -ax)
  if (std::hypot(ax, az) < 1e-9) throw std::invalid_argument("the pose's hips and shoulders give no facing (they coincide)");
  return std::atan2(az, -ax);
}

Placement placement_at(const FloatArray& features, int64_t frame, const Placement& origin, const Skeleton& s) {
  if (features.ndim() != 2 || features.dim(1) != s.feature_dim())
    throw std::invalid_argument("features must have shape (frames, " + std::to_string(s.feature_dim()) + "), got " +
                                features.shape_string());
  if (frame < 0 || frame >= features.dim(0))
    throw std::invalid_argument("frame " + std::to_string(frame) + " is outside the motion's " + std::to_string(features.dim(0)) +
                                " frames");
  const std::vector<double> x(features.data.begin(), features.data.end());
  const Root r = root_of(x, frame + 1, features.dim(1), s.layout);
  const auto [wx, wz] = turn(r.px.back(), r.pz.back(), origin.yaw);
  return {origin.x + wx, origin.z + wz, origin.yaw - 2.0 * r.a.back()};
}

torch::Tensor on_root_of(const torch::Tensor& motion, const torch::Tensor& other, const Skeleton& skeleton) {
  const FeatureLayout& l = skeleton.layout;
  const int64_t v0 = l.velocities;
  torch::Tensor every = torch::zeros({3, motion.size(1)});  // the spread of a velocity over every joint
  for (int j = 0; j < skeleton.joint_count(); ++j)
    for (int c = 0; c < 3; ++c) every[c][v0 + 3 * j + c] = 1.0f;
  torch::Tensor out = motion + torch::matmul(other.slice(1, v0, v0 + 3) - motion.slice(1, v0, v0 + 3), every);
  out.slice(1, l.angular_velocity, l.root_height) = other.slice(1, l.angular_velocity, l.root_height);
  return out;
}

void place_joints(FloatArray& joints, const Placement& p) {
  for (size_t i = 0; i + 2 < joints.data.size(); i += 3) {
    const auto [x, z] = turn(joints.data[i], joints.data[i + 2], p.yaw);
    joints.data[i] = static_cast<float>(x + p.x);
    joints.data[i + 2] = static_cast<float>(z + p.z);
  }
}

ConstraintProjection::ConstraintProjection(const Constraints& c, int64_t frames, const Skeleton& skeleton, double fps,
                                           double fastest, ConstraintWarnings& warnings)
    : skeleton_(&skeleton), frames_(frames), empty_(c.empty()), loop_(c.loop), loop_in_place_(c.loop_in_place) {
  if (empty_) return;
  const int J = skeleton.joint_count();
  const int64_t D = skeleton.feature_dim(), F = frames;
  const std::string motion_frames = "the motion's " + std::to_string(F) + " frames (0.." + std::to_string(F - 1) + ")";
  if (c.start_features && c.start_joints) throw std::invalid_argument("give the start as features or as joints, not both");
  if (c.loop_in_place && !c.loop) throw std::invalid_argument("loop_in_place needs loop");

  // Keyframes in world coordinates, the start's joints first (frames 0..K-1).
  std::vector<JointKey> keys;
  if (c.start_joints) {
    const FloatArray& j = *c.start_joints;
    if (j.ndim() != 3 || j.dim(1) != J || j.dim(2) != 3)
      throw std::invalid_argument("start joints must have shape (frames, " + std::to_string(J) + ", 3), got " + j.shape_string());
    require_finite(j, "start joints");
    if (j.dim(0) < 1 || j.dim(0) >= F)
      throw std::invalid_argument("the start's " + std::to_string(j.dim(0)) + " frames must be at least 1 and fewer than " +
                                  motion_frames);
    for (int64_t f = 0; f < j.dim(0); ++f)
      keys.push_back(
          {f, {}, FloatArray({J, 3}, std::vector<float>(j.data.begin() + f * J * 3, j.data.begin() + (f + 1) * J * 3))});
    start_frames_ = j.dim(0);
  }
  if (c.start_features) {
    const FloatArray& s = *c.start_features;
    if (s.ndim() != 2 || s.dim(1) != D)
      throw std::invalid_argument("start features must have shape (frames, " + std::to_string(D) + "), got " + s.shape_string());
    require_finite(s, "start features");
    if (s.dim(0) < 1 || s.dim(0) >= F)
      throw std::invalid_argument("the start's " + std::to_string(s.dim(0)) + " frames must be at least 1 and fewer than " +
                                  motion_frames);
    for (double v : {c.start_placement.x, c.start_placement.z, c.start_placement.yaw}) require_finite(v, "the start's placement");
    start_frames_ = s.dim(0);
    start_from_features_ = true;
  }
  for (size_t k = 0; k < c.keyframes.size(); ++k) {
    const JointKey& key = c.keyframes[k];
    const std::string name = "keyframe " + std::to_string(k) + " (frame " + std::to_string(key.frame) + ")";
    if (key.frame < 0 || key.frame >= F) throw std::invalid_argument(name + " lies outside " + motion_frames);
    if (key.frame < start_frames_)
      throw std::invalid_argument(name + " falls on the start's frames 0.." + std::to_string(start_frames_ - 1));
    const int64_t n = key.joints.empty() ? J : static_cast<int64_t>(key.joints.size());
    if (key.positions.ndim() != 2 || key.positions.dim(0) != n || key.positions.dim(1) != 3)
      throw std::invalid_argument(
          name + ": positions must have shape (" + std::to_string(n) + ", 3) for " +
          (key.joints.empty() ? "every joint of the '" + skeleton.name + "' skeleton" : "its listed joints") + ", got " +
          key.positions.shape_string());
    require_finite(key.positions, name + "'s positions");
    std::vector<int> seen = key.joints;
    std::sort(seen.begin(), seen.end());
    for (size_t i = 0; i < seen.size(); ++i) {
      if (seen[i] < 0 || seen[i] >= J)
        throw std::invalid_argument(name + ": joint " + std::to_string(seen[i]) + " is not one of the skeleton's " +
                                    std::to_string(J));
      if (i > 0 && seen[i] == seen[i - 1])
        throw std::invalid_argument(name + " names joint " + std::to_string(seen[i]) + " twice");
    }
    for (const JointKey& other : keys)
      if (other.frame == key.frame) throw std::invalid_argument(name + ": another keyframe is at the same frame");
    keys.push_back(key);
  }

  // The path, checked, in world coordinates; a point at the motion's end (frame F, its duration)
  // is taken at its last frame.
  std::vector<PathPoint> path = c.path;
  for (PathPoint& p : path)
    if (p.frame && *p.frame > static_cast<double>(F - 1) && *p.frame <= static_cast<double>(F))
      p.frame = static_cast<double>(F - 1);
  const bool timed = !path.empty() && path.front().frame.has_value();
  const bool headed = !path.empty() && path.front().heading.has_value();
  if (path.size() == 1) throw std::invalid_argument("a path needs at least 2 points, got 1");
  for (size_t i = 0; i < path.size(); ++i) {
    const PathPoint& p = path[i];
    const std::string name = "path point " + std::to_string(i);
    require_finite(p.x, name + "'s x");
    require_finite(p.z, name + "'s z");
    if (p.frame.has_value() != timed)
      throw std::invalid_argument("either every path point has a time or none has (" + name + " differs)");
    if (p.heading.has_value() != headed)
      throw std::invalid_argument("either every path point has a heading or none has (" + name + " differs)");
    if (p.heading) require_finite(*p.heading, name + "'s heading");
    if (timed) {
      require_finite(*p.frame, name + "'s time");
      if (*p.frame < 0 || *p.frame > static_cast<double>(F))
        throw std::invalid_argument(name + " at frame " + number(*p.frame) + " lies outside " + motion_frames);
      if (i > 0 && !(*p.frame > *path[i - 1].frame))
        throw std::invalid_argument("path times must increase: point " + std::to_string(i) + " at frame " + number(*p.frame) +
                                    " follows frame " + number(*path[i - 1].frame));
    }
  }
  if (!path.empty()) {
    double asked = 0.0;  // metres a second
    if (timed) {
      for (size_t i = 1; i < path.size(); ++i)
        asked = std::max(asked, std::hypot(path[i].x - path[i - 1].x, path[i].z - path[i - 1].z) /
                                    ((*path[i].frame - *path[i - 1].frame) / fps));
    } else {
      std::vector<std::pair<double, double>> line;
      for (const PathPoint& p : path) line.emplace_back(p.x, p.z);
      asked = polyline_length(line) / (static_cast<double>(F - 1 - std::max<int64_t>(0, start_frames_ - 1)) / fps);
    }
    if (asked > fastest)
      warnings.messages.push_back("the path asks the pelvis for " + number(asked) + " m/s, faster than the about " +
                                  number(fastest) +
                                  " m/s the model's training motions reach: followed as asked, "
                                  "the feet will slide (give the motion more time)");
  }

  // Where the motion stands in the world.
  const auto whole_key_at_zero =
      std::find_if(keys.begin(), keys.end(), [](const JointKey& k) { return k.frame == 0 && k.joints.empty(); });
  if (c.start_features) {
    placement_ = c.start_placement;
  } else if (whole_key_at_zero != keys.end()) {
    const float* p = whole_key_at_zero->positions.data.data();
    placement_ = {p[0], p[2], facing_yaw(p, skeleton)};
  } else if (!path.empty()) {
    const PathPoint& a = path.front();
    const PathPoint& b = path[1];
    // Facing its heading, or where the path leads: towards its point farthest from the start.
    const PathPoint* far = &b;
    for (const PathPoint& p : path)
      if (std::hypot(p.x - a.x, p.z - a.z) > std::hypot(far->x - a.x, far->z - a.z)) far = &p;
    placement_ = {a.x, a.z, a.heading ? *a.heading : std::atan2(far->x - a.x, far->z - a.z)};
    // Without headings, which way the body faces along the path is the prompt's: walking backward
    // or sideways along it turns the body (project() follows the prediction's direction of travel).
    path_turns_ = !a.heading && keys.empty();
  } else {
    for (const JointKey& k : keys)
      if (k.frame == 0) throw std::invalid_argument("a keyframe at frame 0 must give every joint, so that it places the motion");
  }

  // Keyframes, in canonical coordinates.
  std::map<int64_t, double> facing;  // frame -> canonical yaw
  for (const JointKey& key : keys) {
    std::vector<int> joints = key.joints;
    if (joints.empty())
      for (int j = 0; j < J; ++j) joints.push_back(j);
    for (size_t i = 0; i < joints.size(); ++i) {
      const float* p = &key.positions.data[3 * i];
      const auto q = to_canonical(placement_, p[0], p[1], p[2]);
      if (joints[i] == 0) {
        roots_.push_back({key.frame, {q[0], q[2]}});
        heights_.push_back({key.frame, {q[1]}});
      } else {
        poses_.push_back({key.frame, joints[i], q[0], q[1], q[2]});
      }
    }
    if (key.joints.empty()) facing[key.frame] = facing_yaw(key.positions.data.data(), skeleton) - placement_.yaw;
  }

  // The path, canonical.
  std::vector<std::pair<double, double>> line;
  for (const PathPoint& p : path) {
    const auto q = to_canonical(placement_, p.x, 0.0, p.z);
    line.emplace_back(q[0], q[2]);
  }
  const auto path_position_at = [&](double frame) -> std::optional<std::pair<double, double>> {
    for (size_t i = 1; i < path.size(); ++i)
      if (frame >= *path[i - 1].frame && frame <= *path[i].frame) {
        const double u = (frame - *path[i - 1].frame) / (*path[i].frame - *path[i - 1].frame);
        return std::make_pair(line[i - 1].first + u * (line[i].first - line[i - 1].first),
                              line[i - 1].second + u * (line[i].second - line[i - 1].second));
      }
    return std::nullopt;
  };
  for (const Anchor& root : roots_) {
    if (path.empty() || root.frame < start_frames_) continue;
    const double off = timed ? [&] {
      const auto at = path_position_at(static_cast<double>(root.frame));
      return at ? std::hypot(root.value[0] - at->first, root.value[1] - at->second) : 0.0;
    }()
                             : distance_to_polyline(line, root.value[0], root.value[1]);
    if (off > kPathTolerance)
      throw std::invalid_argument("the keyframe at frame " + std::to_string(root.frame) + " puts the pelvis " + number(off) +
                                  " m from the path, which passes elsewhere then (at most " + number(kPathTolerance) + " m)");
  }
  if (timed) {
    const int64_t first = static_cast<int64_t>(std::ceil(*path.front().frame)),
                  last = static_cast<int64_t>(std::floor(*path.back().frame));
    std::vector<double> unwrapped_heading;
    for (const PathPoint& p : path)
      if (p.heading) {
        double h = *p.heading - placement_.yaw;
        if (!unwrapped_heading.empty()) h += 2 * kPi * std::round((unwrapped_heading.back() - h) / (2 * kPi));
        unwrapped_heading.push_back(h);
      }
    for (int64_t f = std::max(first, start_frames_); f <= last; ++f) {
      if (std::any_of(roots_.begin(), roots_.end(), [&](const Anchor& a) { return a.frame == f; })) continue;
      const auto at = path_position_at(static_cast<double>(f));
      path_roots_.push_back({f, {at->first, at->second}});
      if (headed) {
        for (size_t i = 1; i < path.size(); ++i)
          if (static_cast<double>(f) <= *path[i].frame) {
            const double u = (static_cast<double>(f) - *path[i - 1].frame) / (*path[i].frame - *path[i - 1].frame);
            facing.emplace(f, unwrapped_heading[i - 1] + u * (unwrapped_heading[i] - unwrapped_heading[i - 1]));
            break;
          }
      }
    }
  } else if (!path.empty()) {
    untimed_path_ = line;
    if (headed)
      warnings.messages.push_back("an untimed path's headings are left to the prompt: give the points times to set the facing");
  }
  // A loop ends facing the way it started, so that its cycles repeat without turning.
  if (loop_) facing.emplace(F - 1, 0.0);
  for (const auto& [frame, yaw] : facing) headings_.push_back({frame, {yaw}});
  if (loop_in_place_) {
    if (std::any_of(roots_.begin(), roots_.end(), [&](const Anchor& a) { return a.frame == F - 1; }) || !path.empty())
      throw std::invalid_argument(
          "a loop in place brings the pelvis back to its start: it takes no path or pelvis key at the last frame");
    roots_.push_back({F - 1, {0.0, 0.0}});
  }
  for (const Anchor& root : roots_)
    if (root.frame == 0 && std::hypot(root.value[0], root.value[1]) > 1e-4)
      throw std::invalid_argument("the pelvis at frame 0 must be where the motion starts");

  // Hard feature values.
  fixed_values_ = torch::zeros({F, D});
  fixed_mask_ = torch::zeros({F, D});
  if (c.start_features) {
    const FloatArray& s = *c.start_features;
    fixed_values_.slice(0, 0, s.dim(0)).copy_(torch::from_blob(const_cast<float*>(s.data.data()), {s.dim(0), D}).clone());
    fixed_mask_.slice(0, 0, s.dim(0)).fill_(1.0);
  }
  if (c.keep_features) {
    const FloatArray& k = *c.keep_features;
    if (k.ndim() != 2 || k.dim(1) != D)
      throw std::invalid_argument("the motion to keep parts of must have shape (frames, " + std::to_string(D) + "), got " +
                                  k.shape_string());
    require_finite(k, "the motion to keep parts of");
    if (k.dim(0) != F)
      throw std::invalid_argument("the motion to keep parts of has " + std::to_string(k.dim(0)) + " frames; the new one has " +
                                  std::to_string(F) + " (leave its duration unset)");
    if (c.keep_parts.empty()) throw std::invalid_argument("keep names no body part to keep");
    if (c.start_features || c.start_joints)
      throw std::invalid_argument("keep fixes the motion's frames already: it takes no start");
    const std::vector<int> kept = body_parts_joints(c.keep_parts, skeleton);
    root_kept_ = std::find(kept.begin(), kept.end(), 0) != kept.end();
    if (root_kept_ && (!roots_.empty() || !headings_.empty() || !path.empty()))
      throw std::invalid_argument("the kept parts include the root, which keyframes of the pelvis or a path would move");
    const std::vector<bool> mask = joint_feature_mask(kept, skeleton);
    // The joints whose velocities follow another root: the generated ones when the root is kept,
    // the kept ones otherwise.
    rebase_spread_ = torch::zeros({3, D});
    for (int j = 0; j < J; ++j)
      if ((std::find(kept.begin(), kept.end(), j) != kept.end()) != root_kept_)
        for (int k = 0; k < 3; ++k) rebase_spread_[k][skeleton.layout.velocities + 3 * j + k] = 1.0f;
    const torch::Tensor m = torch::tensor(std::vector<float>(mask.begin(), mask.end())).unsqueeze(0).expand({F, D});
    fixed_values_ = fixed_values_ + m * torch::from_blob(const_cast<float*>(k.data.data()), {F, D}).clone();
    fixed_mask_ = torch::maximum(fixed_mask_, m);
    if (root_kept_) kept_mask_ = m.contiguous();
  }
}

torch::Tensor ConstraintProjection::meet_loop(torch::Tensor x) const {
  // The seam: frame F-1 and frame 0 meet halfway (all at the end when the start fixes frame 0), the
  // difference faded in over kConstraintFadeFrames on either side.
  const int64_t F = frames_, R = std::min<int64_t>(kConstraintFadeFrames, std::max<int64_t>(1, (F - 1) / 2));
  const torch::Tensor jump = x[F - 1] - x[0];  // [D]
  const double share = start_frames_ > 0 ? 1.0 : 0.5;
  std::vector<float> end_weight(static_cast<size_t>(F), 0.0f), start_weight(static_cast<size_t>(F), 0.0f);
  for (int64_t k = 0; k < R; ++k) {
    const float w = static_cast<float>(1.0 - smoothstep(static_cast<double>(k) / static_cast<double>(R)));
    end_weight[static_cast<size_t>(F - 1 - k)] = w * static_cast<float>(share);
    if (start_frames_ == 0) start_weight[static_cast<size_t>(k)] = w * static_cast<float>(1.0 - share);
  }
  return x - torch::tensor(end_weight).unsqueeze(1) * jump + torch::tensor(start_weight).unsqueeze(1) * jump;
}

std::vector<ConstraintProjection::Anchor> ConstraintProjection::root_anchors(const torch::Tensor& x) const {
  std::vector<Anchor> anchors = roots_;
  const auto turned = [&](double px, double pz) { return turn(px, pz, path_turn_); };
  for (const Anchor& a : path_roots_) {
    if (std::any_of(roots_.begin(), roots_.end(), [&](const Anchor& r) { return r.frame == a.frame; })) continue;
    const auto [px, pz] = turned(a.value[0], a.value[1]);
    anchors.push_back({a.frame, {px, pz}});
  }
  if (untimed_path_.empty()) return anchors;
  // The pelvis covers the path at the predicted motion's speed profile (uniform where it stands).
  const FeatureLayout& l = skeleton_->layout;
  const int64_t F = frames_, D = x.size(1), base = std::max<int64_t>(0, start_frames_ - 1);
  const std::vector<double> v(x.data_ptr<float>(), x.data_ptr<float>() + x.numel());
  const Root r = root_of(v, F, D, l);
  std::vector<double> covered(static_cast<size_t>(F), 0.0);
  for (int64_t t = base + 1; t < F; ++t) {
    const size_t i = static_cast<size_t>(t);
    covered[i] = covered[i - 1] + std::hypot(r.px[i] - r.px[i - 1], r.pz[i] - r.pz[i - 1]);
  }
  const double total = covered.back(), length = polyline_length(untimed_path_);
  for (int64_t t = base; t < F; ++t) {
    const double u = total > 1e-6 ? covered[static_cast<size_t>(t)] / total
                                  : static_cast<double>(t - base) / static_cast<double>(std::max<int64_t>(1, F - 1 - base));
    const auto [px, pz] = point_at(untimed_path_, u * length);
    const auto [qx, qz] = turned(px, pz);
    if (t >= start_frames_) anchors.push_back({t, {qx, qz}});
  }
  return anchors;
}

void ConstraintProjection::follow_travel(const torch::Tensor& x) const {
  // The direction in which the prediction's pelvis gets farthest from where it starts (0 while it
  // stands), as the placement faces the path's farthest point.
  const FeatureLayout& l = skeleton_->layout;
  const std::vector<double> v(x.data_ptr<float>(), x.data_ptr<float>() + x.numel());
  const Root r = root_of(v, frames_, x.size(1), l);
  size_t far = 0;
  for (size_t t = 1; t < r.px.size(); ++t)
    if (std::hypot(r.px[t], r.pz[t]) > std::hypot(r.px[far], r.pz[far])) far = t;
  if (std::hypot(r.px[far], r.pz[far]) > kTravelMetres) path_turn_ = std::atan2(r.px[far], r.pz[far]);
  turn_decided_ = true;
}

torch::Tensor ConstraintProjection::meet_headings(torch::Tensor x) const {
  if (headings_.empty()) return x;
  const FeatureLayout& l = skeleton_->layout;
  const int64_t F = frames_, D = x.size(1);
  std::vector<double> v(x.data_ptr<float>(), x.data_ptr<float>() + x.numel());
  const Root r = root_of(v, F, D, l);
  std::map<int64_t, std::vector<double>> anchors;
  anchors[std::max<int64_t>(0, start_frames_ - 1)] = {0.0};
  double previous_target = 0.0;
  bool first = true;
  for (const Anchor& h : headings_) {
    const double near = first ? r.a[static_cast<size_t>(h.frame)] : previous_target;
    const double target = half_angle_near(h.value[0], near);
    anchors[h.frame] = {target - r.a[static_cast<size_t>(h.frame)]};
    previous_target = target;
    first = false;
  }
  const auto offset = correction_field(F, anchors, 1, Reach::hold, kConstraintFadeFrames);
  for (int64_t t = 0; t + 1 < F; ++t)
    v[static_cast<size_t>(t * D + l.angular_velocity)] +=
        offset[static_cast<size_t>(t + 1)][0] - offset[static_cast<size_t>(t)][0];
  return torch::tensor(std::vector<float>(v.begin(), v.end())).reshape({F, D});
}

torch::Tensor ConstraintProjection::meet_root(torch::Tensor x) const {
  const std::vector<Anchor> targets = root_anchors(x);
  const FeatureLayout& l = skeleton_->layout;
  const int64_t F = frames_, D = x.size(1);
  std::vector<double> v(x.data_ptr<float>(), x.data_ptr<float>() + x.numel());
  if (!targets.empty()) {
    const Root r = root_of(v, F, D, l);
    std::map<int64_t, std::vector<double>> anchors;
    anchors[std::max<int64_t>(0, start_frames_ - 1)] = {0.0, 0.0};
    for (const Anchor& a : targets) {
      const size_t f = static_cast<size_t>(a.frame);
      anchors[a.frame] = {a.value[0] - r.px[f], a.value[1] - r.pz[f]};
    }
    const auto offset = correction_field(F, anchors, 2, Reach::hold, kConstraintFadeFrames);
    for (int64_t t = 1; t < F; ++t) {
      const size_t i = static_cast<size_t>(t);
      const auto [dx, dz] = turn(v[(i - 1) * D + l.linear_velocity], v[(i - 1) * D + l.linear_velocity + 1], -2.0 * r.a[i]);
      const auto [fx, fz] = turn(dx + offset[i][0] - offset[i - 1][0], dz + offset[i][1] - offset[i - 1][1], 2.0 * r.a[i]);
      v[(i - 1) * D + l.linear_velocity] = fx;
      v[(i - 1) * D + l.linear_velocity + 1] = fz;
      // The whole body moves with its root: every joint's local velocity (turned by r[t-1], the
      // format's quirk) takes the root's change.
      const auto [jx, jz] = turn(offset[i][0] - offset[i - 1][0], offset[i][1] - offset[i - 1][1], 2.0 * r.a[i - 1]);
      for (int j = 0; j < skeleton_->joint_count(); ++j) {
        v[(i - 1) * D + static_cast<size_t>(l.velocities + 3 * j)] += jx;
        v[(i - 1) * D + static_cast<size_t>(l.velocities + 3 * j + 2)] += jz;
      }
    }
  }
  if (!heights_.empty()) {
    std::map<int64_t, std::vector<double>> anchors;
    if (start_from_features_) anchors[start_frames_ - 1] = {0.0};
    for (const Anchor& h : heights_) anchors[h.frame] = {h.value[0] - v[static_cast<size_t>(h.frame * D + l.root_height)]};
    const auto offset = correction_field(F, anchors, 1, Reach::fade, kConstraintFadeFrames);
    // The body rises and sinks with its pelvis: every joint's height (ric y is a height above the
    // floor) and vertical velocity with it.
    for (int64_t t = 0; t < F; ++t) {
      const double dy = offset[static_cast<size_t>(t)][0];
      const double step = t + 1 < F ? offset[static_cast<size_t>(t + 1)][0] - dy : 0.0;
      v[static_cast<size_t>(t * D + l.root_height)] += dy;
      for (int j = 0; j < skeleton_->joint_count(); ++j) {
        if (j > 0) v[static_cast<size_t>(t * D + l.ric + 3 * (j - 1) + 1)] += dy;
        v[static_cast<size_t>(t * D + l.velocities + 3 * j + 1)] += step;
      }
    }
  }
  return torch::tensor(std::vector<float>(v.begin(), v.end())).reshape({F, D});
}

torch::Tensor ConstraintProjection::meet_pose(torch::Tensor x) const {
  if (poses_.empty()) return x;
  const FeatureLayout& l = skeleton_->layout;
  const int64_t F = frames_, D = x.size(1);
  std::vector<double> v(x.data_ptr<float>(), x.data_ptr<float>() + x.numel());
  const Root r = root_of(v, F, D, l);
  std::map<int, std::map<int64_t, std::vector<double>>> per_joint;
  for (const PoseTarget& p : poses_)
    if (start_from_features_) per_joint[p.joint][start_frames_ - 1] = {0.0, 0.0, 0.0};
  for (const PoseTarget& p : poses_) {
    const size_t f = static_cast<size_t>(p.frame);
    // ric = rot(r[f], P - (p.x, 0, p.z)): rotation by +2 a[f].
    const auto [rx, rz] = turn(p.x - r.px[f], p.z - r.pz[f], 2.0 * r.a[f]);
    const double* ric = &v[f * D + static_cast<size_t>(l.ric + 3 * (p.joint - 1))];
    per_joint[p.joint][p.frame] = {rx - ric[0], p.y - ric[1], rz - ric[2]};
  }
  for (const auto& [joint, anchors] : per_joint) {
    const auto offset = correction_field(F, anchors, 3, Reach::fade, kConstraintFadeFrames);
    for (int64_t t = 0; t < F; ++t)
      for (int c = 0; c < 3; ++c)
        v[static_cast<size_t>(t * D + l.ric + 3 * (joint - 1) + c)] += offset[static_cast<size_t>(t)][static_cast<size_t>(c)];
  }
  return torch::tensor(std::vector<float>(v.begin(), v.end())).reshape({F, D});
}

torch::Tensor ConstraintProjection::meet_fixed(const torch::Tensor& x) const {
  torch::Tensor out = x * (1 - fixed_mask_) + fixed_values_ * fixed_mask_;
  if (!rebase_spread_.defined()) return out;
  // Joints kept from one motion on a root from another: their local velocities, which carry the
  // root's, re-based on the root they now move with.
  const int64_t v0 = skeleton_->layout.velocities;
  const torch::Tensor change = out.slice(1, v0, v0 + 3) - (root_kept_ ? x : fixed_values_).slice(1, v0, v0 + 3);  // [F, 3]
  return out + torch::matmul(change, rebase_spread_);
}

torch::Tensor ConstraintProjection::shown(const torch::Tensor& projected, const torch::Tensor& predicted) const {
  if (!root_kept_) return projected;
  return on_root_of(projected, predicted, *skeleton_) * (1 - kept_mask_) + predicted * kept_mask_;
}

torch::Tensor ConstraintProjection::project(const torch::Tensor& features, double time) const {
  if (empty_) return features;
  torch::Tensor x = features.to(torch::kFloat32).contiguous();  // [F, D]
  const bool path_waits = path_turns_ && !turn_decided_ && time < kPathTurnTime;
  if (path_turns_ && !turn_decided_ && !path_waits) follow_travel(x);
  if (loop_) x = meet_loop(x);
  {
    const torch::Tensor before = x;
    x = meet_fixed(x);
    if (start_from_features_) {
      // The start block's last residual fades out over the frames after it, so the motion takes over smoothly.
      const torch::Tensor residual = x[start_frames_ - 1] - before[start_frames_ - 1];  // [D]
      for (int64_t k = 0; k < kConstraintFadeFrames && start_frames_ + k < frames_; ++k) {
        const double w = 1.0 - smoothstep(static_cast<double>(k + 1) / static_cast<double>(kConstraintFadeFrames + 1));
        x[start_frames_ + k] += static_cast<float>(w) * residual;
      }
    }
  }
  x = meet_headings(x);
  if (!path_waits) x = meet_root(x);
  x = meet_pose(x);
  x = meet_fixed(x);
  if (loop_) {
    // The corrections since meet_loop reach frame 0 (its velocities, where the root was moved): the
    // last frame, which stands for the next cycle's first, follows it.
    x[frames_ - 1] = x[0];
  }
  return x;
}

}  // namespace flowmotion
