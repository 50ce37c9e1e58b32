#include "flowmotion/corpus/plausibility.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "flowmotion/common/error.hpp"
#include "flowmotion/evaluation/measures/jitter.hpp"
#include "flowmotion/motion/npy.hpp"
#include "flowmotion/motion/quaternion.hpp"

namespace flowmotion::corpus {

namespace {

constexpr int kJoints = 22;
constexpr int kToes[2] = {10, 11};
// Human limits, degrees of flexion between the two bones meeting at a joint.
constexpr double kMaxKneeFlexion = 165.0;
constexpr double kMaxElbowFlexion = 165.0;
constexpr double kMaxTrunkBend = 110.0;          // pelvis->spine3 against spine3->head
constexpr double kKneeBackwardTolerance = 0.03;  // metres the knee may sit behind the hip-ankle line
constexpr double kRadToDeg = 57.29577951308232;

Vec3 joint(const FloatArray& joints, int64_t f, int j) {
  const float* p = &joints.data[static_cast<size_t>((f * kJoints + j) * 3)];
  return {p[0], p[1], p[2]};
}

double flexion_degrees(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 u = b - a, v = c - b;
  const double nu = norm(u), nv = norm(v);
  if (nu < 1e-9 || nv < 1e-9) return 0.0;
  return std::acos(std::clamp(dot(u, v) / (nu * nv), -1.0, 1.0)) * kRadToDeg;
}

bool knee_bends_backwards(const Vec3& hip, const Vec3& knee, const Vec3& ankle, const Vec3& toe) {
  const Vec3 axis = normalized(ankle - hip);
  const Vec3 off_line = (knee - hip) - axis * dot(knee - hip, axis);
  Vec3 forward = toe - ankle;
  forward.y = 0.0;
  if (norm(forward) < 1e-6) return false;
  return dot(off_line, normalized(forward)) < -kKneeBackwardTolerance;
}

bool beyond_limits(const FloatArray& joints, int64_t f) {
  auto J = [&](int j) { return joint(joints, f, j); };
  const int hips[2] = {1, 2}, knees[2] = {4, 5}, ankles[2] = {7, 8};
  const int shoulders[2] = {16, 17}, elbows[2] = {18, 19}, wrists[2] = {20, 21};
  for (int s = 0; s < 2; ++s) {
    if (flexion_degrees(J(hips[s]), J(knees[s]), J(ankles[s])) > kMaxKneeFlexion) return true;
    if (knee_bends_backwards(J(hips[s]), J(knees[s]), J(ankles[s]), J(kToes[s]))) return true;
    if (flexion_degrees(J(shoulders[s]), J(elbows[s]), J(wrists[s])) > kMaxElbowFlexion) return true;
  }
  return flexion_degrees(J(0), J(9), J(15)) > kMaxTrunkBend;
}

bool all_finite(const FloatArray& a) {
  return std::all_of(a.data.begin(), a.data.end(), [](float v) { return std::isfinite(v); });
}

}  // namespace

void PlausibilityAccumulator::add(const FloatArray& joints, bool features_finite) {
  if (joints.ndim() != 3 || joints.dim(1) != kJoints || joints.dim(2) != 3)
    throw std::invalid_argument("plausibility: joints must be [F, 22, 3], got " + joints.shape_string());
  const int64_t frames = joints.dim(0);
  totals_.clips += 1;
  totals_.frames += frames;
  if (!all_finite(joints) || !features_finite) {
    totals_.clips_with_nan += 1;
    return;
  }
  for (int64_t f = 0; f < frames; ++f) {
    double lowest = 0.0;
    for (int j = 0; j < kJoints; ++j) lowest = std::min(lowest, joint(joints, f, j).y);
    totals_.max_floor_penetration = std::max(totals_.max_floor_penetration, -lowest);
    if (-lowest > kFloorTolerance) ++frames_below_;
    if (beyond_limits(joints, f)) ++frames_beyond_;
  }
  for (int toe : kToes) {
    int64_t f = 0;
    while (f < frames) {
      if (joint(joints, f, toe).y >= kStanceHeight) {
        ++f;
        continue;
      }
      const Vec3 first = joint(joints, f, toe);
      double slide = 0.0;
      int64_t run = 0;
      for (; f < frames && joint(joints, f, toe).y < kStanceHeight; ++f, ++run) {
        const Vec3 p = joint(joints, f, toe);
        slide = std::max(slide, std::hypot(p.x - first.x, p.z - first.z));
      }
      if (run >= 2) slides_.push_back(slide);
    }
  }
  if (frames >= 4) {
    jitter_sum_ += mean_jitter(joints, fps_) * static_cast<double>(frames - 3);
    jitter_frames_ += frames - 3;
  }
}

PlausibilityReport PlausibilityAccumulator::report() const {
  PlausibilityReport r = totals_;
  const double frames = static_cast<double>(std::max<int64_t>(1, r.frames));
  r.frames_below_floor = static_cast<double>(frames_below_) / frames;
  r.frames_beyond_limits = static_cast<double>(frames_beyond_) / frames;
  r.jitter = jitter_frames_ ? jitter_sum_ / static_cast<double>(jitter_frames_) : 0.0;
  r.stance_phases = static_cast<int64_t>(slides_.size());
  if (!slides_.empty()) {
    std::vector<double> sorted = slides_;
    std::sort(sorted.begin(), sorted.end());
    double sum = 0.0;
    int64_t over = 0;
    for (double s : sorted) {
      sum += s;
      over += s > kSlideTolerance;
    }
    r.slide_mean = sum / static_cast<double>(sorted.size());
    r.slide_p95 = sorted[static_cast<size_t>(0.95 * static_cast<double>(sorted.size() - 1))];
    r.slide_max = sorted.back();
    r.slides_over_tolerance = static_cast<double>(over) / static_cast<double>(sorted.size());
  }
  return r;
}

PlausibilityReport corpus_stats(const std::string& data_dir, double fps) {
  namespace fs = std::filesystem;
  const fs::path joints_dir = fs::path(data_dir) / "new_joints";
  if (!fs::is_directory(joints_dir)) throw IoError("corpus_stats: no folder " + joints_dir.string());
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(joints_dir))
    if (entry.path().extension() == ".npy") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  PlausibilityAccumulator accumulator(fps);
  for (const fs::path& file : files) {
    const fs::path features = fs::path(data_dir) / "new_joint_vecs" / file.filename();
    const bool finite = !fs::exists(features) || all_finite(read_npy(features.string()));
    accumulator.add(read_npy(file.string()), finite);
  }
  return accumulator.report();
}

}  // namespace flowmotion::corpus
