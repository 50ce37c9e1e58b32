// Generation from a trained model (the paper's Eq. 4 and 6): start from Gaussian noise, integrate the
// flow from t = 0 to 1 with a fixed-step solver, the velocity taken from the network's target
// prediction (or directly, for the velocity objective); for a diffusion checkpoint, denoise from step
// T with DDPM or DDIM (diffusion.hpp). Classifier-free guidance on the network's output
//   G = G(x, t, empty) + scale (G(x, t, c) - G(x, t, empty)),
// the conditional and unconditional halves evaluated as one batch. Output is mapped back from the
// normalised space with the checkpoint's Mean/Std, then smoothed over time by a Gaussian of
// `smoothing` frames (temporal_filter.hpp; the foot contacts are left as generated).
//
// Composition: a prompt of several actions in a row is split into its clauses (prompt_clauses.hpp),
// the motion's frames into as many equal windows, and each window is generated from its clause, all
// windows of all samples as one padded batch. Neighbouring windows overlap by 2 kJoinFrames frames,
// share their noise there, and are cross-faded linearly across the overlap. Equal windows, because a
// prototype that put each clause on the corpus's labelled window passed 0.78 of the label checks of
// 60 test sequences against 0.76 with equal windows, which did not justify a duration model.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "flowmotion/array.hpp"
#include "flowmotion/flow.hpp"
#include "flowmotion/diffusion.hpp"
#include "flowmotion/flow_model.hpp"

namespace flowmotion {

constexpr double kMinSeconds = 0.5;
constexpr double kMaxSeconds = 9.8;
// Composition: each window reaches this many frames into its neighbours (0.3 s at 20 fps), and a
// prompt is composed only when every clause gets at least kMinClauseSeconds.
constexpr int64_t kJoinFrames = 6;
constexpr double kMinClauseSeconds = 1.0;
// The output smoothing's default sigma in frames (35 ms at 20 fps): the network's frames carry
// millimetre-sized noise that the Jitter metric (a third difference) amplifies threefold over real
// motion's. Chosen on the corpus's validation split: of sigmas in steps of 0.05, the one whose
// generated motions' Jitter came nearest real motion's (benchmarks/output_smoothing.py).
constexpr double kDefaultSmoothing = 0.7;
// The features left unsmoothed: HumanML3D's and KIT-ML's last four, the foot contacts (0 or 1).
constexpr int64_t kContactFeatures = 4;

struct SampleOptions {
  int64_t frames = 120;
  uint64_t seed = 0;  // sample i (prompt-major, n per prompt) draws its noise from seed + i
  double guidance = 2.5;
  // Flow checkpoints: the solver steps. Diffusion: the DDIM steps (1 .. 1000); ddpm always runs the
  // schedule's 1000 steps and requires steps = 1000, so that no setting is silently ignored.
  int steps = 100;
  // Flow checkpoints (objective target or velocity): "euler", "midpoint", "heun" (flow::Solver).
  // Diffusion checkpoints: "ddpm", "ddim" (diffusion::Solver). Another name, or one for the other
  // kind of checkpoint, throws std::invalid_argument from generate().
  std::string solver = "euler";
  int64_t per_prompt = 1;
  // The network's arithmetic; the solver's state stays float32. bfloat16 uses a copy of the weights
  // made once per Sampler.
  Precision precision = Precision::float32;
  // Split prompts of several actions into clauses and generate each on its own window (above).
  bool compose = true;
  // Sigma in frames of the Gaussian applied over time to the output (0: the network's output as is).
  double smoothing = kDefaultSmoothing;

  void validate() const;  // throws std::invalid_argument naming the option
};

// One window of a composed motion: frames [begin, end) and its share of each in the joined motion.
struct ClauseWindow {
  int64_t begin = 0, end = 0;
  std::vector<float> weight;  // [end - begin]
};

// The windows of a motion of `frames` frames composed of `clauses` clauses: cut into equal parts at
// round(j * frames / clauses), each reaching kJoinFrames into its neighbours. Across a cut the later
// window's share rises linearly and the earlier one's falls by as much, so the shares of every frame
// sum to 1. Throws std::invalid_argument for frames < 1 or clauses < 1.
std::vector<ClauseWindow> clause_windows(int64_t frames, size_t clauses);

// round(seconds * fps); throws std::invalid_argument with the allowed range outside 0.5 .. 9.8 s.
int64_t frames_for_seconds(double seconds, double fps);

struct Samples {
  FloatArray features;               // [N, F, D], denormalised
  std::vector<std::string> prompts;  // N, the prompt of each sample
  std::vector<uint64_t> seeds;       // N
  // N: the clauses each sample was generated from, in order (the prompt alone when not composed).
  std::vector<std::vector<std::string>> clauses;
  std::vector<std::string> warnings; // from the text encoder (unknown words, truncation)
};

class Sampler {
 public:
  explicit Sampler(FlowModel model);
  static Sampler load(const std::string& checkpoint) { return Sampler(load_checkpoint(checkpoint)); }

  // Throws std::invalid_argument for an empty list, an empty or whitespace prompt, or bad options.
  // `progress(done, total)` is called after each solver step and may return false to stop, which
  // throws flow::Cancelled.
  Samples generate(const std::vector<std::string>& prompts, const SampleOptions& options,
                   const flow::StepCallback& progress = {});

  const FlowModel& model() const { return model_; }

 private:
  MotionTransformer& network(Precision precision);

  FlowModel model_;
  MotionTransformer bfloat16_network_{nullptr};  // made on first use
};

}  // namespace flowmotion
