// Plausibility of a set of motions (a corpus, or real motion capture converted the same way):
// floor penetration, stance foot slide, NaN, joint angles beyond human limits, and jitter.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "flowmotion/motion/array.hpp"

namespace flowmotion::corpus {

// A toe joint this close to the floor (metres) is in stance; a stance phase is a run of such frames.
constexpr double kStanceHeight = 0.025;
constexpr double kFloorTolerance = 0.01;  // deeper than this below the floor is penetration
constexpr double kSlideTolerance = 0.01;  // per stance phase

struct PlausibilityReport {
  int clips = 0;
  int64_t frames = 0;
  int clips_with_nan = 0;              // in joints or features
  double max_floor_penetration = 0.0;  // metres below y = 0, over every joint and frame
  double frames_below_floor = 0.0;     // share of frames with a joint deeper than kFloorTolerance
  int64_t stance_phases = 0;
  double slide_mean = 0.0, slide_p95 = 0.0, slide_max = 0.0;  // metres per stance phase
  double slides_over_tolerance = 0.0;                         // share of stance phases sliding more than kSlideTolerance
  double frames_beyond_limits = 0.0;                          // share of frames with a joint angle beyond human limits
  double jitter = 0.0;                                        // mean jerk magnitude, m/s^3 (frames-weighted over clips)
};

// Accumulates clips one at a time. joints: [F, 22, 3] in metres, Y up, floor at 0.
class PlausibilityAccumulator {
 public:
  explicit PlausibilityAccumulator(double fps) : fps_(fps) {}
  // `features_finite` says whether the clip's feature file (if any) held only finite numbers.
  void add(const FloatArray& joints, bool features_finite = true);
  PlausibilityReport report() const;

 private:
  double fps_;
  PlausibilityReport totals_;
  std::vector<double> slides_;
  int64_t frames_below_ = 0, frames_beyond_ = 0, jitter_frames_ = 0;
  double jitter_sum_ = 0.0;
};

// Reads every new_joints/*.npy of a HumanML3D-layout directory (and new_joint_vecs/*.npy for NaN).
// Throws IoError when the directory has no new_joints folder.
PlausibilityReport corpus_stats(const std::string& data_dir, double fps = 20.0);

}  // namespace flowmotion::corpus
