// Generation from a trained model (the paper's Eq. 4 and 6): start from Gaussian noise, integrate the
// flow from t = 0 to 1 with a fixed-step solver, the velocity taken from the network's target
// prediction (or directly, for the velocity objective); for a diffusion checkpoint, denoise from step
// T with DDPM or DDIM (diffusion.hpp). Classifier-free guidance on the network's output
//   G = G(x, t, empty) + scale (G(x, t, c) - G(x, t, empty)),
// the conditional and unconditional halves evaluated as one batch. Output is mapped back from the
// normalised space with the checkpoint's Mean/Std.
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

  void validate() const;  // throws std::invalid_argument naming the option
};

// round(seconds * fps); throws std::invalid_argument with the allowed range outside 0.5 .. 9.8 s.
int64_t frames_for_seconds(double seconds, double fps);

struct Samples {
  FloatArray features;               // [N, F, D], denormalised
  std::vector<std::string> prompts;  // N, the prompt of each sample
  std::vector<uint64_t> seeds;       // N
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
