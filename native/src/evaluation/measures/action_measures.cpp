#include "flowmotion/evaluation/measures/action_measures.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "flowmotion/common/numbers.hpp"
#include "flowmotion/motion/quaternion.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion::metrics {
namespace {

constexpr double kLowLevel = 0.3, kHighLevel = 0.7;  // hysteresis levels of count_repetitions

const Skeleton& skeleton() { return humanml3d_skeleton(); }

void require_joints(const FloatArray& joints, int64_t min_frames) {
  if (joints.ndim() != 3 || joints.dim(1) != skeleton().joint_count() || joints.dim(2) != 3)
    throw std::invalid_argument("joints must be [F, 22, 3] on the HumanML3D skeleton, got " + joints.shape_string());
  if (joints.dim(0) < min_frames)
    throw std::invalid_argument("joints need at least " + std::to_string(min_frames) + " frames, got " +
                                std::to_string(joints.dim(0)));
  if (!std::all_of(joints.data.begin(), joints.data.end(), [](float v) { return std::isfinite(v); }))
    throw std::invalid_argument("joints hold NaN or infinite values");
}

Vec3 at(const FloatArray& joints, int64_t f, int j) {
  const float* p = &joints.data[static_cast<size_t>((f * joints.dim(1) + j) * 3)];
  return {p[0], p[1], p[2]};
}

Vec3 horizontal(const Vec3& v) { return {v.x, 0.0, v.z}; }

// Unit horizontal facing of frame f (zero when the across vector is vertical or degenerate).
Vec3 facing(const FloatArray& joints, int64_t f) {
  const auto& face = skeleton().face_joints;  // right hip, left hip, right shoulder, left shoulder
  const Vec3 across = (at(joints, f, face[0]) - at(joints, f, face[1])) + (at(joints, f, face[2]) - at(joints, f, face[3]));
  return normalized(horizontal(cross({0.0, 1.0, 0.0}, across)));
}

// The body's left for a horizontal facing: up x facing.
Vec3 left_of(const Vec3& forward) { return cross({0.0, 1.0, 0.0}, forward); }

int end_frames(const FloatArray& joints) {
  return static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(kEndFrames, joints.dim(0) / 4)));
}

// Mean facing of the first end_frames frames.
Vec3 initial_facing(const FloatArray& joints) {
  Vec3 sum;
  for (int f = 0; f < end_frames(joints); ++f) sum += facing(joints, f);
  const Vec3 forward = normalized(sum);
  if (norm(forward) == 0.0) throw std::invalid_argument("joints: the initial facing is undefined");
  return forward;
}

// Moves of each side's joint as seen in the per-frame body frame (origin pelvis, axes left, up,
// facing) or in the world, the largest over the frames of its distance from frame 0.
// Joint j of frame f in that frame's body frame: (left, up, facing) from the pelvis.
Vec3 in_body_frame(const FloatArray& joints, int64_t f, int j) {
  const Vec3 forward = facing(joints, f), left = left_of(forward);
  const Vec3 d = at(joints, f, j) - at(joints, f, 0);
  return {dot(d, left), d.y, dot(d, forward)};
}

SideActivity side_activity(const FloatArray& joints, int left_joint, int right_joint, bool body_frame) {
  require_joints(joints, 1);
  const auto position = [&](int64_t f, int j) { return body_frame ? in_body_frame(joints, f, j) : at(joints, f, j); };
  const auto activity = [&](int j) {
    const Vec3 rest = position(0, j);
    double largest = 0.0;
    for (int64_t f = 1; f < joints.dim(0); ++f) largest = std::max(largest, norm(position(f, j) - rest));
    return largest;
  };
  return decide_side(activity(left_joint), activity(right_joint));
}

// Per frame, the height of the lowest foot joint (ankles and toes): [F].
std::vector<double> lowest_foot_heights(const FloatArray& joints) {
  require_joints(joints, 1);
  std::vector<double> lowest_foot;
  for (int64_t f = 0; f < joints.dim(0); ++f) {
    double lowest = at(joints, f, skeleton().contact_joints()[0]).y;
    for (int j : skeleton().contact_joints()) lowest = std::min(lowest, at(joints, f, j).y);
    lowest_foot.push_back(lowest);
  }
  return lowest_foot;
}

}  // namespace

int humanml3d_joint(const std::string& name) {
  const auto& names = skeleton().joint_names;
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw std::invalid_argument("the HumanML3D skeleton has no joint '" + name + "'");
  return static_cast<int>(it - names.begin());
}

SideActivity decide_side(double left, double right) {
  SideActivity result;
  result.left = left;
  result.right = right;
  const double stronger = std::max(left, right), weaker = std::min(left, right);
  if (stronger < kMinLimbActivity) result.side = "none";
  else if (weaker >= kBothSidesRatio * stronger) result.side = "both";
  else result.side = left > right ? "left" : "right";
  return result;
}

Travel measure_travel(const FloatArray& joints) {
  require_joints(joints, 2);
  const Vec3 forward = initial_facing(joints), left = left_of(forward);
  const Vec3 d = horizontal(at(joints, joints.dim(0) - 1, 0) - at(joints, 0, 0));
  Travel travel;
  travel.forward = dot(d, forward);
  travel.left = dot(d, left);
  travel.distance = norm(d);
  if (travel.distance < kMinTravelDistance) travel.direction = "none";
  else if (std::abs(travel.forward) >= std::abs(travel.left)) travel.direction = travel.forward > 0 ? "forward" : "backward";
  else travel.direction = travel.left > 0 ? "left" : "right";
  return travel;
}

std::vector<double> heading_angles(const FloatArray& joints) {
  require_joints(joints, 1);
  std::vector<double> angles(static_cast<size_t>(joints.dim(0)));
  for (int64_t f = 0; f < joints.dim(0); ++f) {
    const Vec3 forward = facing(joints, f);
    double angle = std::atan2(forward.x, forward.z);
    if (f > 0) {  // unwrap: the representative nearest the previous frame's angle
      const double previous = angles[static_cast<size_t>(f - 1)];
      angle += 2.0 * kPi * std::round((previous - angle) / (2.0 * kPi));
    }
    angles[static_cast<size_t>(f)] = angle;
  }
  return angles;
}

double heading_change_degrees(const FloatArray& joints) {
  const std::vector<double> angles = heading_angles(joints);
  const int k = end_frames(joints);
  double start = 0.0, end = 0.0;
  for (int i = 0; i < k; ++i) {
    start += angles[static_cast<size_t>(i)];
    end += angles[angles.size() - 1 - static_cast<size_t>(i)];
  }
  return (end - start) / k * 180.0 / kPi;
}

std::string circle_direction(const FloatArray& joints) {
  require_joints(joints, 3);
  // Shoelace area in (x, z), the path closed by its chord. Seen from above with Y up, x points right
  // and z down the page, so a counterclockwise path has a negative area in (x, z).
  double twice_area = 0.0;
  const int64_t frames = joints.dim(0);
  for (int64_t f = 0; f < frames; ++f) {
    const Vec3 a = at(joints, f, 0), b = at(joints, (f + 1) % frames, 0);
    twice_area += a.x * b.z - b.x * a.z;
  }
  if (std::abs(twice_area) / 2.0 < kMinCircleArea) return "none";
  return twice_area < 0 ? "counterclockwise" : "clockwise";
}

SideActivity hand_activity(const FloatArray& joints) {
  return side_activity(joints, humanml3d_joint("left_wrist"), humanml3d_joint("right_wrist"), true);
}

SideActivity leg_activity(const FloatArray& joints) {
  return side_activity(joints, skeleton().left_foot[0], skeleton().right_foot[0], false);
}

int count_repetitions(const std::vector<double>& signal, double min_prominence) {
  const int64_t n = static_cast<int64_t>(signal.size());
  int peaks = 0;
  for (int64_t i = 1; i + 1 < n; ++i) {
    // A peak: higher than the sample before, and than the first different sample after (plateaus
    // count once, at their first sample).
    if (!(signal[i] > signal[i - 1])) continue;
    int64_t next = i + 1;
    while (next < n && signal[next] == signal[i]) ++next;
    if (next == n || !(signal[next] < signal[i])) continue;
    // Prominence: the peak's height above the higher of the lowest points between it and the
    // nearest higher sample (or the signal's end) on each side.
    double left_low = signal[i], right_low = signal[i];
    for (int64_t k = i - 1; k >= 0 && signal[k] <= signal[i]; --k) left_low = std::min(left_low, signal[k]);
    for (int64_t k = next; k < n && signal[k] <= signal[i]; ++k) right_low = std::min(right_low, signal[k]);
    if (signal[i] - std::max(left_low, right_low) >= min_prominence) ++peaks;
  }
  return peaks;
}

std::vector<double> joint_height(const FloatArray& joints, int joint) {
  require_joints(joints, 1);
  std::vector<double> heights;
  for (int64_t f = 0; f < joints.dim(0); ++f) heights.push_back(at(joints, f, joint).y);
  return heights;
}

std::vector<double> forward_reach(const FloatArray& joints, int joint) {
  require_joints(joints, 1);
  const Vec3 forward = initial_facing(joints);
  std::vector<double> reach;
  for (int64_t f = 0; f < joints.dim(0); ++f) reach.push_back(dot(at(joints, f, joint) - at(joints, f, 0), forward));
  return reach;
}

std::vector<double> joint_distance(const FloatArray& joints, int a, int b) {
  require_joints(joints, 1);
  std::vector<double> distance;
  for (int64_t f = 0; f < joints.dim(0); ++f) distance.push_back(norm(at(joints, f, a) - at(joints, f, b)));
  return distance;
}

double jump_height(const FloatArray& joints) {
  const std::vector<double> lowest_foot = lowest_foot_heights(joints);
  const auto [lo, hi] = std::minmax_element(lowest_foot.begin(), lowest_foot.end());
  return *hi - *lo;
}

double peak_joint_speed(const FloatArray& joints, int joint) {
  require_joints(joints, 2);
  double fastest = 0.0;
  for (int64_t f = 0; f + 1 < joints.dim(0); ++f)
    fastest = std::max(fastest, norm(at(joints, f + 1, joint) - at(joints, f, joint)));
  return fastest * skeleton().fps;
}

double peak_descent_speed(const FloatArray& joints, int joint) {
  require_joints(joints, 2);
  const std::vector<double> height = joint_height(joints, joint);
  double fastest = 0.0;
  for (size_t f = 0; f + 1 < height.size(); ++f) fastest = std::max(fastest, height[f] - height[f + 1]);
  return fastest * skeleton().fps;
}

double mean_joint_speed(const FloatArray& joints) {
  require_joints(joints, 2);
  double sum = 0.0;
  for (int64_t f = 0; f + 1 < joints.dim(0); ++f)
    for (int j = 0; j < joints.dim(1); ++j) sum += norm(at(joints, f + 1, j) - at(joints, f, j));
  return sum * skeleton().fps / static_cast<double>((joints.dim(0) - 1) * joints.dim(1));
}

double root_excursion(const FloatArray& joints) {
  require_joints(joints, 1);
  const Vec3 start = horizontal(at(joints, 0, 0));
  double largest = 0.0;
  for (int64_t f = 1; f < joints.dim(0); ++f) largest = std::max(largest, norm(horizontal(at(joints, f, 0)) - start));
  return largest;
}

int step_count(const FloatArray& joints) {
  return count_repetitions(joint_height(joints, skeleton().left_foot[0]), kStepLift) +
         count_repetitions(joint_height(joints, skeleton().right_foot[0]), kStepLift);
}

constexpr size_t kPeakFrames = 3;  // a swing peak is the highest within this many frames either side

StepRhythm step_rhythm(const FloatArray& joints) {
  require_joints(joints, 3);
  std::vector<std::pair<int64_t, int>> peaks;  // (frame, side), sides 0 left and 1 right
  const int ankles[2] = {skeleton().left_foot[0], skeleton().right_foot[0]};
  for (int s = 0; s < 2; ++s) {
    const std::vector<double> h = joint_height(joints, ankles[s]);
    const double floor = *std::min_element(h.begin(), h.end());
    for (size_t f = kPeakFrames; f + kPeakFrames < h.size(); ++f) {
      const auto window = h.begin() + static_cast<std::ptrdiff_t>(f);
      const bool highest = std::max_element(window - kPeakFrames, window + kPeakFrames + 1) == window;
      if (highest && h[f] - floor >= kStepLift) peaks.emplace_back(static_cast<int64_t>(f), s);
    }
  }
  std::sort(peaks.begin(), peaks.end());
  double sum[2] = {0.0, 0.0};
  int n[2] = {0, 0};
  for (size_t i = 1; i + 2 < peaks.size(); ++i)  // not the first and last steps: from and to standing
    if (peaks[i].second != peaks[i + 1].second) {
      sum[peaks[i].second] += static_cast<double>(peaks[i + 1].first - peaks[i].first);
      ++n[peaks[i].second];
    }
  const double fps = skeleton().fps;
  return {n[0] ? sum[0] / n[0] / fps : 0.0, n[1] ? sum[1] / n[1] / fps : 0.0};
}

double knee_lift(const FloatArray& joints) {
  require_joints(joints, 1);
  const int hips[2] = {humanml3d_joint("left_hip"), humanml3d_joint("right_hip")};
  const int knees[2] = {humanml3d_joint("left_knee"), humanml3d_joint("right_knee")};
  double highest = 0.0;
  for (int64_t f = 0; f < joints.dim(0); ++f)
    for (int s = 0; s < 2; ++s) {
      const Vec3 thigh = at(joints, f, knees[s]) - at(joints, f, hips[s]);
      highest = std::max(highest, thigh.y + norm(thigh));
    }
  return highest;
}

double heel_height(const FloatArray& joints) {
  require_joints(joints, 1);
  const int ankles[2] = {skeleton().left_foot[0], skeleton().right_foot[0]};
  const int toes[2] = {skeleton().left_foot[1], skeleton().right_foot[1]};
  std::vector<double> heights;
  for (int64_t f = 0; f < joints.dim(0); ++f) {
    const int s = at(joints, f, toes[0]).y <= at(joints, f, toes[1]).y ? 0 : 1;
    heights.push_back(at(joints, f, ankles[s]).y - at(joints, f, toes[s]).y);
  }
  std::nth_element(heights.begin(), heights.begin() + static_cast<int64_t>(heights.size() / 2), heights.end());
  return heights[heights.size() / 2];
}

double kneeling_height(const FloatArray& joints) {
  const std::vector<double> left = joint_height(joints, humanml3d_joint("left_knee"));
  const std::vector<double> right = joint_height(joints, humanml3d_joint("right_knee"));
  return std::max(*std::min_element(left.begin(), left.end()), *std::min_element(right.begin(), right.end()));
}

double one_leg_share(const FloatArray& joints) {
  const std::vector<double> left = joint_height(joints, skeleton().left_foot[0]);
  const std::vector<double> right = joint_height(joints, skeleton().right_foot[0]);
  int64_t raised = 0;
  for (size_t f = 0; f < left.size(); ++f) raised += std::abs(left[f] - right[f]) >= kOneFootRaised;
  return static_cast<double>(raised) / static_cast<double>(left.size());
}

double raised_share(const FloatArray& joints) {
  const std::vector<double> lowest_foot = lowest_foot_heights(joints);
  const double floor = *std::min_element(lowest_foot.begin(), lowest_foot.end());
  int64_t raised = 0;
  for (double y : lowest_foot) raised += y - floor >= kStandingRaised;
  return static_cast<double>(raised) / static_cast<double>(lowest_foot.size());
}

std::string first_lifted_foot(const FloatArray& joints) {
  require_joints(joints, 1);
  const int ankles[2] = {skeleton().left_foot[0], skeleton().right_foot[0]};
  for (int64_t f = 0; f < joints.dim(0); ++f)
    for (int s = 0; s < 2; ++s)
      if (at(joints, f, ankles[s]).y - at(joints, 0, ankles[s]).y >= kStepLift) return s == 0 ? "left" : "right";
  return "none";
}

double hands_together_share(const FloatArray& joints) {
  const std::vector<double> apart = joint_distance(joints, humanml3d_joint("left_wrist"), humanml3d_joint("right_wrist"));
  int64_t together = 0;
  for (double d : apart) together += d < kHandsApart;
  return static_cast<double>(together) / static_cast<double>(apart.size());
}

double hands_forward_share(const FloatArray& joints) {
  const std::vector<double> left = forward_reach(joints, humanml3d_joint("left_wrist"));
  const std::vector<double> right = forward_reach(joints, humanml3d_joint("right_wrist"));
  int64_t forward = 0;
  for (int64_t f = 0; f < joints.dim(0); ++f) {
    const double pelvis = at(joints, f, 0).y;
    const double lower =
        std::min(at(joints, f, humanml3d_joint("left_wrist")).y, at(joints, f, humanml3d_joint("right_wrist")).y);
    const size_t i = static_cast<size_t>(f);
    forward += std::min(left[i], right[i]) >= kHandsForward && lower - pelvis >= kHandsAbovePelvis;
  }
  return static_cast<double>(forward) / static_cast<double>(joints.dim(0));
}

double near_head_share(const FloatArray& joints, int wrist) {
  require_joints(joints, 1);
  const int head = humanml3d_joint("head");
  int64_t near = 0;
  for (int64_t f = 0; f < joints.dim(0); ++f) near += norm(at(joints, f, wrist) - at(joints, f, head)) < kNearHead;
  return static_cast<double>(near) / static_cast<double>(joints.dim(0));
}

double overhead_share(const FloatArray& joints) {
  require_joints(joints, 1);
  const int head = humanml3d_joint("head"), left = humanml3d_joint("left_wrist"), right = humanml3d_joint("right_wrist");
  int64_t over = 0;
  for (int64_t f = 0; f < joints.dim(0); ++f) {
    const double top = at(joints, f, head).y;
    over += at(joints, f, left).y > top && at(joints, f, right).y > top;
  }
  return static_cast<double>(over) / static_cast<double>(joints.dim(0));
}

std::string pointing_direction(const FloatArray& joints, int wrist) {
  require_joints(joints, 1);
  const Vec3 rest = in_body_frame(joints, 0, wrist);
  Vec3 farthest;
  for (int64_t f = 1; f < joints.dim(0); ++f) {
    const Vec3 d = in_body_frame(joints, f, wrist) - rest;
    if (norm(d) > norm(farthest)) farthest = d;
  }
  if (norm(farthest) < kMinLimbActivity) return "none";
  if (std::abs(farthest.z) >= std::abs(farthest.x)) return farthest.z > 0 ? "forward" : "backward";
  return farthest.x > 0 ? "left" : "right";
}

std::vector<double> sideways_offset(const FloatArray& joints) {
  require_joints(joints, 1);
  const Vec3 left = left_of(initial_facing(joints));
  std::vector<double> offset;
  for (int64_t f = 0; f < joints.dim(0); ++f) offset.push_back(dot(at(joints, f, 0) - at(joints, 0, 0), left));
  return offset;
}

std::vector<double> head_tilt(const FloatArray& joints) {
  require_joints(joints, 1);
  const int head = humanml3d_joint("head"), neck = humanml3d_joint("neck");
  std::vector<double> tilt;
  for (int64_t f = 0; f < joints.dim(0); ++f) tilt.push_back(dot(at(joints, f, head) - at(joints, f, neck), facing(joints, f)));
  return tilt;
}

}  // namespace flowmotion::metrics
