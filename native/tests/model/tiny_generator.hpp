// A tiny generator for the model tests: four short synthetic clips with distinct captions and training
// options for a network small enough to train in seconds.
#pragma once

#include <ATen/CPUGeneratorImpl.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "flowmotion/model/sampler.hpp"
#include "flowmotion/model/trainer.hpp"
#include "tiny_dataset.hpp"

namespace flowmotion::testing::tiny {

namespace fs = std::filesystem;

inline const std::vector<std::string> kCaptions = {"a person walks forward", "someone jumps high", "the man waves",
                                                   "a woman kicks"};
constexpr int64_t kFrames = 40;

// Smooth, distinct per clip; Mean 0 and Std 1, so the normalised motion equals these values.
inline float clip_value(int clip, int64_t f, int64_t k) {
  return 0.8f * std::sin(0.15f * float(f) * float(1 + clip) + 0.7f * float(k) + float(clip));
}

inline fs::path write_clips(const fs::path& root, int64_t features = 263) {
  flowmotion::testing::TinyDataset data(root, features, 0.0f, 1.0f);
  std::vector<std::string> ids;
  for (int c = 0; c < 4; ++c) {
    ids.push_back("clip" + std::to_string(c));
    data.add(ids.back(), c, kFrames, {flowmotion::testing::whole(kCaptions[size_t(c)])}, clip_value);
  }
  data.split("train", ids);
  return root;
}

inline TrainOptions tiny_training(const fs::path& data, const fs::path& out, int64_t steps) {
  TrainOptions o;
  o.data_dir = data.string();
  o.out = out.string();
  o.network.width = 32;
  o.network.layers = 1;
  o.network.heads = 2;
  o.network.feedforward = 64;
  o.network.dropout = 0.0;
  o.network.max_frames = 64;
  o.text.width = 16;
  o.text.layers = 1;
  o.text.heads = 2;
  o.text.feedforward = 32;
  o.text.embedding = 8;
  o.text.max_tokens = 8;
  o.text_pretrain.steps = 10;
  o.text_pretrain.batch_size = 4;
  o.steps = steps;
  o.batch_size = 4;
  o.learning_rate = 2e-3;
  o.threads = 1;
  o.log_every = 1;
  return o;
}

// Sample `index` of generated features as a [F, D] tensor.
// The request's prompts set to `prompts`, generated.
inline Samples generate(Sampler& sampler, std::vector<std::string> prompts, GenerationRequest request,
                        const flow::StepCallback& progress = {}) {
  request.prompts = std::move(prompts);
  return sampler.generate(request, progress);
}
inline Samples generate(Sampler&& sampler, std::vector<std::string> prompts, GenerationRequest request) {
  return generate(sampler, std::move(prompts), std::move(request));
}

// Every sample's features, one after another.
inline std::vector<float> values(const Samples& samples) {
  std::vector<float> out;
  for (const FloatArray& f : samples.features) out.insert(out.end(), f.data.begin(), f.data.end());
  return out;
}

// [N, F, D] of samples of one length ({} when their lengths differ).
inline std::vector<int64_t> shape(const Samples& samples) {
  std::vector<int64_t> out = {static_cast<int64_t>(samples.features.size())};
  for (const FloatArray& f : samples.features)
    if (f.shape != samples.features.front().shape) return {};
  out.insert(out.end(), samples.features.front().shape.begin(), samples.features.front().shape.end());
  return out;
}

// Sample `index`'s features: [F, D].
inline torch::Tensor sample_tensor(const Samples& samples, int64_t index) {
  const FloatArray& f = samples.features.at(static_cast<size_t>(index));
  return torch::from_blob(const_cast<float*>(f.data.data()), {f.dim(0), f.dim(1)}).clone();
}

// The network's conditional branch alone for one prompt: x [1, F, D] at network time `time` -> [1, F, D].
using Branch = std::function<torch::Tensor(const torch::Tensor& x, double time)>;
// A test's own sampling loop: 4 steps from the starting noise x [1, F, D] -> the motion [1, F, D].
using ConditionalSampling = std::function<torch::Tensor(const Branch& branch, torch::Tensor x)>;

// Classifier-free guidance at its two ends, for a model trained by `options`: with guidance 1 the
// sampler (12 frames, 4 steps of `solver`, seed 9) gives what `sampling` computes with the conditional
// branch alone from the same noise; with guidance 0 the prompt (its embedding and any word tokens) no
// longer matters.
inline void expect_guidance_ends(const TrainOptions& options, const std::string& solver, const ConditionalSampling& sampling) {
  train(options);
  Sampler sampler = Sampler::load(options.out);
  GenerationRequest sample;
  sample.frames = {12};
  sample.steps = 4;
  sample.solver = solver;
  sample.guidance = 1.0;
  sample.seed = 9;
  sample.smoothing = 0.0;  // the solver's output as the loop below computes it
  const Samples guided = generate(sampler, {kCaptions[1]}, sample);

  FlowModel model = sampler.model();  // shares the weights
  torch::NoGradGuard no_grad;
  auto generator = at::detail::createCPUGenerator(9);
  const torch::Tensor start = torch::randn({12, 263}, generator, torch::kFloat32).unsqueeze(0);
  const TextEncoding text = model.text_encoder->encode({kCaptions[1]});
  const torch::Tensor valid = torch::ones({1, 12}, torch::kBool);
  const bool with_words = model.config.network.word_features > 0;
  const Branch branch = [&](const torch::Tensor& x, double time) {
    const torch::Tensor t = torch::full({1}, time);
    return with_words ? model.network->forward(x, t, text.embeddings, valid, text.words, text.word_valid)
                      : model.network->forward(x, t, text.embeddings, valid);
  };
  const torch::Tensor expected = sampling(branch, start)[0] * model.std_dev + model.mean;
  EXPECT_LT((sample_tensor(guided, 0) - expected).abs().max().item<float>(), 1e-4f);

  sample.guidance = 0.0;
  EXPECT_LT(
      (sample_tensor(generate(sampler, {kCaptions[0]}, sample), 0) - sample_tensor(generate(sampler, {kCaptions[2]}, sample), 0))
          .abs()
          .max()
          .item<float>(),
      1e-5f);
}

}  // namespace flowmotion::testing::tiny
