// Training of the generator by conditional flow matching (target-predictive or velocity objective) or
// as the MDM-style diffusion baseline (diffusion.hpp):
// AdamW, gradient clipping, optional EMA, 10% condition dropout for classifier-free guidance,
// checkpoints every N steps and at the end (also on cancellation), bit-identical resume, a JSON-lines
// loss log, and a progress callback. Deterministic for a seed and thread count: every step reseeds
// LibTorch from (seed, step), and the data order is a pure function of (seed, step).
//
// Data-parallel over `distributed.world_size` processes (distributed.hpp): every rank draws the same
// global batch of batch_size samples, its condition dropout and its noise (the draws of a
// single-process run), and trains on its own rows of it (shard_rows); each rank's loss is its rows'
// squared error over the global batch's valid frames, so the gradients summed over ranks are the
// single-process run's, and N ranks follow it within float rounding. Network dropout is drawn per
// rank from (seed, step, rank): with dropout 0 the runs agree, with dropout they are statistically
// alike. Rank 0 pre-trains the text encoder (the others wait and receive it), writes the log and
// the checkpoints; every rank resumes from the same checkpoint file.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "flowmotion/model/distributed.hpp"
#include "flowmotion/model/flow_model.hpp"

namespace flowmotion {

// Precision (network.hpp) of the forward and backward passes. bfloat16 keeps float32 master weights,
// optimiser state and loss, and runs the network on a bfloat16 copy of the weights refreshed every
// step, so the weights' updates keep float32 precision (its speed-up is measured in docs/training.md).
// Each bfloat16 batch is cut to its shortest sample's length (crop_to_shortest): the shipped model was trained so,
// and masking the padding instead (which bfloat16 now can) would change what its recipe reproduces.
struct TrainOptions {
  std::string data_dir;
  std::string out;     // checkpoint path
  std::string resume;  // checkpoint to continue from ("" = fresh start); its configuration wins
  std::string log;     // JSON-lines loss log ("" = out + ".log.jsonl")
  // A checkpoint whose frozen text encoder (and vocabulary) to reuse instead of pre-training one, so
  // that models compared with each other share their text encoder ("" = pre-train a new one).
  std::string text_encoder_from;
  // A checkpoint to start the generator from (a warm start, e.g. to add word tokens): its text encoder
  // and network configuration are kept (`network` is ignored; `word_tokens` applies), and each of its
  // parameters whose name and shape the new network shares is copied; the rest start fresh. Optimiser,
  // EMA and step count start anew. "" = random start.
  std::string init_from;
  // Guidance distillation (network.hpp): a checkpoint of the same data whose classifier-free-guided output
  // u + w (c - u) the new network learns to give in one pass, taking the guidance scale w as an input.
  // The new network starts as a copy of the teacher (its text encoder, network, objective, word tokens
  // and length estimator; the guidance input starts at zero) and is trained, at each sample's x_t, t and caption and a
  // scale w ~ U[kMinDistilledGuidance, kMaxDistilledGuidance], towards the teacher's guided output (the
  // teacher without dropout, at `precision`). Every sample keeps its caption: condition_dropout does not
  // apply. A resumed distillation needs its teacher again. "" = train from the data.
  std::string guidance_teacher;
  // Reflow (Liu et al. 2023, rectified flow) for few-step sampling: a checkpoint that guides in one pass
  // (above) whose sampler's endpoints the new network learns to reach in a few steps. At each step the
  // teacher integrates each sample's noise x0 at its caption and a scale w ~ U[kMinDistilledGuidance,
  // kMaxDistilledGuidance] over reflow_teacher_steps Euler steps of the sampler's default grid, to its
  // endpoint x1; the new network is trained at x_t = (1 - t) x0 + t x1 towards x1 (reflow_time says which
  // t). When it predicts x1 from every point of that line, each Euler step stays on it, so any number of
  // steps ends at the teacher's x1. The new network starts as a copy of the teacher (as with
  // guidance_teacher); condition_dropout does not apply. A resumed reflow needs its teacher again.
  std::string reflow_teacher;
  int reflow_teacher_steps = 10;
  // Condition the network on the text encoder's per-word features as well (network.hpp).
  bool word_tokens = false;
  NetworkConfig network = NetworkConfig::preset("cpu");  // text_features is set from the text encoder
  Objective objective = Objective::target;
  double sigma_min = 0.0;
  TextEncoderConfig text;
  PretrainOptions text_pretrain;
  int64_t steps = 10000;  // total, counting the steps of a resumed run
  int64_t batch_size = 64;
  double learning_rate = 1e-4;
  // The last decay_steps steps lower the learning rate linearly towards 0 (learning_rate_at); 0: a
  // constant rate. Runs resumed to the same `steps` with the same decay follow the same schedule.
  int64_t decay_steps = 0;
  double weight_decay = 0.0;
  double clip_norm = 1.0;  // <= 0: no clipping
  double ema_decay = 0.0;  // 0: no EMA
  double condition_dropout = 0.1;
  Precision precision = Precision::float32;
  int64_t checkpoint_every = 1000;
  int64_t log_every = 10;
  uint64_t seed = 0;
  int threads = 0;                 // 0: every core (of each rank)
  DistributedOptions distributed;  // world_size 1: this process alone

  // Throws std::invalid_argument naming the option that is out of range.
  void validate() const;
};

// The learning rate of update `step` (0-based: the steps completed before it):
//   lr(step) = learning_rate * min(1, (steps - step) / decay_steps)
// constant until the decay begins at steps - decay_steps, then falling linearly to
// learning_rate / decay_steps at the last update.
double learning_rate_at(const TrainOptions& options, int64_t step);

// The most solver steps a reflowed network is trained for; reflow_time's grids are those of 1..kMaxReflowSteps.
constexpr int kMaxReflowSteps = 4;

// A reflow training time from three draws in [0, 1): with uniform < 0.5, a time t_i = (i / N)^2 (i < N)
// at which a sampler of N = 1..kMaxReflowSteps Euler steps on the default grid calls the network,
// N and then i chosen uniformly by `pick_steps` and `pick_step`; otherwise t = pick_steps itself, so that
// the other times, which other step counts and constraints visit, are trained as well.
double reflow_time(double uniform, double pick_steps, double pick_step);

struct TrainProgress {
  std::string phase;  // "text" (text-encoder pre-training) or "generator"
  int64_t step = 0;   // completed steps of the phase
  int64_t steps = 0;
  double loss = 0;
  double samples_per_second = 0;
  double eta_seconds = 0;
  // Data-parallel generator steps: this rank's mean wait per step of this run, from the end of its
  // backward pass until the gradients summed over the ranks are in place (the communication not
  // hidden behind computation); 0 in a single process.
  double communication_seconds = 0;
};

struct TrainControl {
  std::function<void(const TrainProgress&)> progress;  // called after every step
  const std::atomic<bool>* cancel = nullptr;           // checked after every step
};

struct TrainResult {
  int64_t step = 0;  // completed generator steps
  bool cancelled = false;
  double last_loss = 0;
  std::string checkpoint;
};

TrainResult train(const TrainOptions& options, const TrainControl& control = {});

}  // namespace flowmotion
