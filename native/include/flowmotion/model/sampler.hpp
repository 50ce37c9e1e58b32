// Generation from a trained model (the paper's Eq. 4 and 6): start from Gaussian noise, integrate the
// flow from t = 0 to 1 with a fixed-step solver on the time grid (i / N)^p, the velocity taken from
// the network's target prediction (or directly, for the velocity objective); for a diffusion
// checkpoint, denoise from step T with DDPM or DDIM (diffusion.hpp). Classifier-free guidance on the
// network's output:
//   G = G(x, t, empty) + scale (G(x, t, c) - G(x, t, empty)),
// the conditional and unconditional halves evaluated as one batch. Output is mapped back from the
// normalised space with the checkpoint's Mean/Std, then smoothed over time by a Gaussian of
// `smoothing` frames (temporal_filter.hpp; the foot contacts are left as generated).
//
// Composition: a prompt of several actions in a row is split into its clauses (prompt_clauses.hpp),
// the motion's frames into as many windows, and each window is generated from its clause, all
// windows of all samples as one padded batch. Neighbouring windows overlap by 2 kJoinFrames frames,
// share their noise there, and are cross-faded linearly across the overlap. A checkpoint with a
// length estimator (length_estimator.hpp) sizes each window in proportion to its clause's estimated
// duration, at least kMinClauseSeconds, so that "walks forward, then claps twice" gives the walk the
// longer part; one without it cuts equal windows.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "flowmotion/model/constraints.hpp"
#include "flowmotion/model/diffusion.hpp"
#include "flowmotion/model/flow.hpp"
#include "flowmotion/model/flow_model.hpp"
#include "flowmotion/motion/array.hpp"

namespace flowmotion {

constexpr double kMinSeconds = 0.5;
constexpr double kMaxSeconds = 9.8;  // one window of the network: the corpus's longest clip
constexpr double kMaxTimelineSeconds = 60.0;
// The duration of a motion asked for without one, from a checkpoint without a length estimator.
constexpr double kFallbackSeconds = 6.0;
// Composition: each window reaches this many frames into its neighbours (0.3 s at 20 fps), and a
// prompt is composed only when every clause gets at least kMinClauseSeconds.
constexpr int64_t kJoinFrames = 6;
constexpr double kMinClauseSeconds = 1.0;
// The output smoothing's default sigma in frames (35 ms at 20 fps): the network's frames carry
// millimetre-sized noise that the Jitter metric (a third difference) amplifies threefold over real
// motion's. Chosen on the corpus's validation split: of sigmas in steps of 0.05, the one whose
// generated motions' Jitter came nearest real motion's (benchmarks/output_smoothing.py).
constexpr double kDefaultSmoothing = 0.7;
// The flow solvers' default time grid exponent (flow::time_grid): t_i = (i / N)^2. At few steps the
// uniform grid's long first steps, taken where the network can only predict the mean motion, flatten
// what is left to the noise; the measured choice is in docs/sampling.md.
constexpr double kDefaultTimeExponent = 2.0;

struct TimelineSegment {
  std::string prompt;
  double seconds = 0.0;
};

// A prompt for some body parts (body_parts.hpp) of the same motion: "walks forward" for the whole
// body with a layer ("waves with the right hand", {"right_arm"}) walks while waving. Every solver step
// takes each layer's prediction for its parts' features and the motion's own prompt's for the rest.
struct Layer {
  std::string prompt;
  std::vector<std::string> parts;
};

// One generation: what to generate, how, and what it must do besides what its prompts say.
struct GenerationRequest {
  // One motion (per_prompt draws) per prompt; or, with `timeline` set instead, one motion of its
  // segments in a row, each generated from its prompt, up to kMaxTimelineSeconds in all.
  std::vector<std::string> prompts;
  std::vector<TimelineSegment> timeline;
  // The durations: frames for every prompt or one each (at most the network's max_frames); or `seconds` for every
  // prompt (kMinSeconds .. kMaxSeconds); neither: each prompt's estimated duration (a checkpoint with
  // a length estimator) or kFallbackSeconds, lengthened to reach the last keyframe or path point and
  // to carry on for that long after a start. A keep motion sets the duration itself.
  std::vector<int64_t> frames;
  std::optional<double> seconds;
  uint64_t seed = 0;  // sample i (prompt-major, n per prompt) draws its noise from seed + i
  double guidance = 2.5;
  // Flow checkpoints: the solver steps. Diffusion: the DDIM steps (1 .. 1000); ddpm always runs the
  // schedule's 1000 steps and requires steps = 1000, so that no setting is silently ignored.
  int steps = 100;
  // Flow checkpoints (objective target or velocity): "euler", "midpoint", "heun" (flow::Solver).
  // Diffusion checkpoints: "ddpm", "ddim" (diffusion::Solver). Another name, or one for the other
  // kind of checkpoint, throws std::invalid_argument from generate().
  std::string solver = "euler";
  // Flow checkpoints: the solver's time grid t_i = (i / steps)^time_exponent; unset,
  // kDefaultTimeExponent. Diffusion checkpoints step through their schedule: set, generate() throws.
  std::optional<double> time_exponent;
  int64_t per_prompt = 1;
  // The network's arithmetic; the solver's state stays float32. bfloat16 uses a copy of the weights
  // made once per Sampler.
  Precision precision = Precision::float32;
  // Split prompts of several actions into clauses and generate each on its own window (above).
  bool compose = true;
  // Sigma in frames of the Gaussian applied over time to the output (0: the network's output as is).
  double smoothing = kDefaultSmoothing;
  std::vector<Layer> layers;
  Constraints constraints;  // applied to every motion of the request (constraints.hpp)

  // Throws std::invalid_argument naming the option: bad numbers, no prompt or an empty one, both
  // prompts and a timeline, a timeline over kMaxTimelineSeconds or asked to loop, layers that claim
  // a joint twice.
  void validate() const;
};

// One window of a composed motion: frames [begin, end) and its share of each in the joined motion.
struct ClauseWindow {
  int64_t begin = 0, end = 0;
  int64_t part_begin = 0, part_end = 0;  // the clause's own part, between the cuts either side
  std::vector<float> weight;             // [end - begin]
};

// The windows of a motion of `frames` frames composed of as many clauses as `shares` has entries:
// clause j's part is proportional to shares[j] (> 0), but at least min_part frames where the motion
// has room for that (frames >= min_part * clauses), the parts cut at their rounded cumulative sums.
// Each window reaches kJoinFrames into its neighbours; across a cut the later window's share rises
// linearly and the earlier one's falls by as much, so the shares of every frame sum to 1. Throws
// std::invalid_argument for frames < 1, no shares, a share <= 0 or min_part < 0.
std::vector<ClauseWindow> clause_windows(int64_t frames, const std::vector<double>& shares, int64_t min_part = 0);
// Equal parts, cut at round(j * frames / clauses).
std::vector<ClauseWindow> clause_windows(int64_t frames, size_t clauses);

// round(seconds * fps); throws std::invalid_argument with the allowed range outside 0.5 .. 9.8 s.
int64_t frames_for_seconds(double seconds, double fps);

struct Samples {
  std::vector<FloatArray> features;  // N, each [F_i, D] denormalised
  std::vector<std::string> prompts;  // N, the prompt of each sample (a timeline's joined by " | ")
  std::vector<uint64_t> seeds;       // N
  // N: the texts each sample was generated from, in order: its clauses (the prompt alone when not
  // composed), a timeline's segments' clauses.
  std::vector<std::vector<std::string>> clauses;
  // N: each clause's own part of the motion, [begin, end) in frames, in order, the parts tiling the
  // motion (cross-faded over kJoinFrames either side of each cut).
  std::vector<std::vector<std::pair<int64_t, int64_t>>> parts;
  std::vector<Placement> placements;  // N: where each motion's canonical coordinates lie in the world
  std::vector<std::string> warnings;  // from the text encoder (unknown words, truncation) and the constraints
};

class Sampler {
 public:
  explicit Sampler(FlowModel model);
  static Sampler load(const std::string& checkpoint) { return Sampler(load_checkpoint(checkpoint)); }

  // Throws std::invalid_argument for a bad request (GenerationRequest::validate, and what the
  // constraints' checks find, constraints.hpp). `progress(done, total)` is called after each solver
  // step and may return false to stop, which throws flow::Cancelled.
  Samples generate(const GenerationRequest& request, const flow::StepCallback& progress = {});

  // Metres a second beyond which a path draws a warning: the root's speed three standard deviations
  // above its mean in the checkpoint's data statistics.
  double fastest_speed() const;

  // Per prompt, the length in frames its words imply: the sum of its clauses' estimates (compose) or
  // the whole sentence's, rounded and kept within kMinSeconds .. kMaxSeconds and the network's
  // max_frames. Throws std::logic_error when the checkpoint has no length estimator,
  // std::invalid_argument for an empty list or an empty prompt.
  std::vector<int64_t> estimated_frames(const std::vector<std::string>& prompts, bool compose);

  const FlowModel& model() const { return model_; }

 private:
  MotionTransformer& network(Precision precision);

  FlowModel model_;
  MotionTransformer bfloat16_network_{nullptr};  // made on first use
  // Guards that first use: two threads may generate with one sampler. Held by pointer, so that a
  // Sampler stays movable.
  std::unique_ptr<std::mutex> bfloat16_made_ = std::make_unique<std::mutex>();
};

}  // namespace flowmotion
