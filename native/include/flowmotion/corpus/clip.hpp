// One procedural clip: a chain of 1 to 3 action segments on a per-clip style, with smooth
// per-clip noise on the trunk, head and arms, sampled at 20 fps into joint positions.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "flowmotion/corpus/actions.hpp"
#include "flowmotion/motion/array.hpp"

namespace flowmotion::corpus {

constexpr double kCorpusFps = 20.0;
constexpr int kMinFrames = 40;   // 2 s
constexpr int kMaxFrames = 196;  // 9.8 s

class ClipMotion {
 public:
  // Plans the clip of `families` (in order; an entry "gait|action" layers the action on the gait)
  // with a random style; throws std::invalid_argument when they do not fit in kMaxFrames.
  ClipMotion(const BodyModel& body, const std::vector<std::string>& families, std::mt19937_64& rng);

  double duration() const { return duration_; }  // seconds covered by the frames
  int frames() const { return frames_; }
  const std::vector<ActionLabel>& actions() const { return actions_; }
  // Times where one segment hands over to the next (seconds).
  std::vector<double> boundaries() const;
  // The pose at time t (after the last segment: its end pose, still breathing).
  Pose pose(double t) const;
  // joints: [frames, 22, 3]
  FloatArray joints() const;

 private:
  const BodyModel& body_;
  Style style_;
  std::vector<std::unique_ptr<Segment>> segments_;
  std::vector<double> starts_;
  std::vector<ActionLabel> actions_;
  std::vector<std::pair<int, SmoothNoise>> noise_;
  double duration_ = 0.0;
  int frames_ = 0;
};

// "walk_forward|wave": a gait and an arm or head action done at the same time, in one entry of
// the families a clip performs.
constexpr char kAtOnce = '|';

// A random sequence of 1 to 3 families of the repertoire (the solo families only alone); from
// repertoire 2 on, some clips are instead one gait with an arm or head action at the same time.
std::vector<std::string> choose_families(std::mt19937_64& rng, int repertoire = kDefaultRepertoire);

}  // namespace flowmotion::corpus
