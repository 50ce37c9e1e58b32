// Training, checkpoints and sampling of tiny generators on a handful of synthetic clips.
#include <gtest/gtest.h>

#include <torch/csrc/jit/serialization/pickle.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <random>

#include "flowmotion/common/error.hpp"
#include "flowmotion/model/checkpoint_archive.hpp"
#include "flowmotion/model/sampler.hpp"
#include "flowmotion/model/trainer.hpp"
#include "test_support.hpp"
#include "tiny_generator.hpp"

namespace fs = std::filesystem;
using namespace flowmotion;
using namespace flowmotion::testing::tiny;

namespace {

// RMS distance between a generated [F, D] motion and clip `clip`'s values.
double distance_to_clip(const torch::Tensor& motion, int clip) {
  double sum = 0.0;
  const auto m = motion.accessor<float, 2>();
  for (int64_t f = 0; f < m.size(0); ++f)
    for (int64_t k = 0; k < m.size(1); ++k) sum += std::pow(m[f][k] - clip_value(clip, f, k), 2);
  return std::sqrt(sum / static_cast<double>(m.size(0) * m.size(1)));
}

// Composition with a model that knows the four clips. One-action prompts come out as without it;
// "A, then B" over 64 frames is clip A on its window [0, 38) and clip B on its window [26, 64)
// (the windows' own frames counted from their starts), with the cross-fade over [26, 38).
void compose_two_captions(Sampler& sampler, const Samples& composed_by_default) {
  GenerationRequest sample;
  sample.frames = {kFrames};
  sample.steps = 20;
  sample.seed = 5;
  sample.compose = false;
  const Samples whole = generate(sampler, kCaptions, sample);
  EXPECT_EQ(values(whole), values(composed_by_default));
  EXPECT_EQ(composed_by_default.clauses[1], std::vector<std::string>{kCaptions[1]});

  sample.compose = true;
  sample.frames = {64};
  const std::string prompt = kCaptions[0] + ", then " + kCaptions[1];
  const Samples two = generate(sampler, {prompt}, sample);
  ASSERT_EQ(two.clauses[0], (std::vector<std::string>{kCaptions[0], kCaptions[1]}));
  const torch::Tensor motion = sample_tensor(two, 0);
  // Window 0's frames before the cross-fade, and window 1's after it (its frames 12..37).
  const torch::Tensor first = motion.slice(0, 0, 26), second = motion.slice(0, 38, 64);
  const auto distance_from = [](const torch::Tensor& part, int clip, int64_t offset) {
    double sum = 0.0;
    const auto m = part.accessor<float, 2>();
    for (int64_t f = 0; f < m.size(0); ++f)
      for (int64_t k = 0; k < m.size(1); ++k) sum += std::pow(m[f][k] - clip_value(clip, f + offset, k), 2);
    return std::sqrt(sum / static_cast<double>(m.size(0) * m.size(1)));
  };
  for (int other : {1, 2, 3}) EXPECT_LT(distance_from(first, 0, 0), 0.92 * distance_from(first, other, 0));
  for (int other : {0, 2, 3}) EXPECT_LT(distance_from(second, 1, 12), 0.92 * distance_from(second, other, 12));
  EXPECT_LT(distance_from(first, 0, 0), 0.4);
  EXPECT_LT(distance_from(second, 1, 12), 0.4);

  // Too short to give each clause a second: generated whole, with a warning.
  sample.frames = {30};
  const Samples short_one = generate(sampler, {prompt}, sample);
  EXPECT_EQ(short_one.clauses[0], std::vector<std::string>{prompt});
  // (The tiny vocabulary also warns about "then".)
  EXPECT_EQ(std::count_if(short_one.warnings.begin(), short_one.warnings.end(),
                          [](const std::string& w) { return w.find("generated as one") != std::string::npos; }),
            1);
}

// Trains on the four clips until the model has them by heart, then samples each caption: the
// motion must be its own clip, not another one nor their average.
void overfit_then_sample(Objective objective, Precision precision = Precision::float32, bool word_tokens = false) {
  constexpr int64_t kSteps = 2000;
  const fs::path dir = flowmotion::testing::scratch_dir();
  TrainOptions options = tiny_training(write_clips(dir / "data"), dir / "model.pt", kSteps);
  // Measured: one layer of width 32 barely conditions on the text (the four captions' first
  // predictions differ by 0.01-0.03 RMS, the clips by 0.8); two layers of width 64 learn it.
  options.network.width = 64;
  options.network.layers = 2;
  options.objective = objective;
  options.precision = precision;
  options.word_tokens = word_tokens;
  std::vector<double> losses;
  const auto result = train(options, {[&](const TrainProgress& p) {
                              if (p.phase == "generator") losses.push_back(p.loss);
                            }});
  ASSERT_EQ(result.step, kSteps);
  ASSERT_EQ(losses.size(), size_t(kSteps));
  double early = 0, late = 0;
  for (int i = 0; i < 20; ++i) early += losses[size_t(i)], late += losses[losses.size() - 1 - size_t(i)];
  // The velocity target x1 - x0 holds the noise x0, which x_t no longer reveals as t -> 1, so its loss
  // has a high floor; the target objective's falls much further.
  const double ratio = objective == Objective::target ? 0.2 : 0.85;
  EXPECT_LT(late, ratio * early) << "first losses " << early / 20 << ", last " << late / 20;

  Sampler sampler = Sampler::load(options.out);
  GenerationRequest sample;
  sample.frames = {kFrames};
  sample.steps = 20;
  sample.seed = 5;
  const Samples samples = generate(sampler, kCaptions, sample);
  ASSERT_EQ(shape(samples), (std::vector<int64_t>{4, kFrames, 263}));

  // Each caption reproduces its clip. Distinct clips lie about 0.8 RMS apart. Measured here: the
  // target objective's samples lie 0.07-0.27 from their own clip; the velocity objective's samples
  // are rough (0.9-1.0 from their own clip, 1.16 or more from the others).
  for (int c = 0; c < 4; ++c) {
    const torch::Tensor motion = sample_tensor(samples, c);
    double own = distance_to_clip(motion, c), nearest_other = 1e9;
    for (int other = 0; other < 4; ++other)
      if (other != c) nearest_other = std::min(nearest_other, distance_to_clip(motion, other));
    EXPECT_LT(own, 0.92 * nearest_other) << "caption " << c;
    if (objective == Objective::target) EXPECT_LT(own, 0.4) << "caption " << c;
  }

  if (objective == Objective::target && precision == Precision::float32 && !word_tokens) compose_two_captions(sampler, samples);

  // Deterministic per seed, different across seeds.
  const Samples again = generate(sampler, kCaptions, sample);
  EXPECT_EQ(values(again), values(samples));
  sample.seed = 6;
  EXPECT_NE(values(generate(sampler, kCaptions, sample)), values(samples));
}

}  // namespace

TEST(Generator, ClauseWindowsCoverTheMotionAndTheirSharesSumToOne) {
  EXPECT_THROW(clause_windows(0, 1), std::invalid_argument);
  EXPECT_THROW(clause_windows(10, 0), std::invalid_argument);
  const std::vector<ClauseWindow> one = clause_windows(40, 1);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].begin, 0);
  EXPECT_EQ(one[0].end, 40);
  EXPECT_EQ(one[0].weight, std::vector<float>(40, 1.0f));
  for (int64_t frames : {40, 64, 197})
    for (size_t clauses : {2u, 3u}) {
      const std::vector<ClauseWindow> windows = clause_windows(frames, clauses);
      ASSERT_EQ(windows.size(), clauses);
      EXPECT_EQ(windows.front().begin, 0);
      EXPECT_EQ(windows.back().end, frames);
      std::vector<double> total(size_t(frames), 0.0);
      for (size_t j = 0; j < clauses; ++j) {
        const ClauseWindow& w = windows[j];
        ASSERT_EQ(w.weight.size(), size_t(w.end - w.begin));
        if (j > 0) EXPECT_EQ(windows[j - 1].end - w.begin, 2 * kJoinFrames) << frames << " frames, window " << j;
        for (int64_t f = w.begin; f < w.end; ++f) total[size_t(f)] += w.weight[size_t(f - w.begin)];
        // Whole away from the joins, where the parts are long enough to have such frames.
        if (frames / int64_t(clauses) >= 3 * kJoinFrames) EXPECT_FLOAT_EQ(w.weight[w.weight.size() / 2], 1.0f);
      }
      for (int64_t f = 0; f < frames; ++f) EXPECT_NEAR(total[size_t(f)], 1.0, 1e-6) << "frame " << f;
    }
}

TEST(Generator, ClauseWindowsFollowTheirSharesAndGiveEachPartItsLeast) {
  using Parts = std::vector<std::pair<int64_t, int64_t>>;
  const auto parts = [](const std::vector<ClauseWindow>& windows) {
    Parts out;
    for (const ClauseWindow& w : windows) out.emplace_back(w.part_begin, w.part_end);
    return out;
  };
  EXPECT_EQ(parts(clause_windows(100, {1.0, 3.0})), (Parts{{0, 25}, {25, 100}}));
  EXPECT_EQ(parts(clause_windows(100, {2.0, 1.0, 1.0})), (Parts{{0, 50}, {50, 75}, {75, 100}}));
  // The part that would fall short is raised to its least, the others share what is left.
  EXPECT_EQ(parts(clause_windows(100, {1.0, 9.0}, 20)), (Parts{{0, 20}, {20, 100}}));
  EXPECT_EQ(parts(clause_windows(100, {1.0, 1.0, 8.0}, 20)), (Parts{{0, 20}, {20, 40}, {40, 100}}));
  // Without room for every least, proportional.
  EXPECT_EQ(parts(clause_windows(30, {1.0, 2.0}, 20)), (Parts{{0, 10}, {10, 30}}));
  // Equal shares cut where the equal windows do, and the windows reach kJoinFrames past the cuts.
  const std::vector<ClauseWindow> equal = clause_windows(64, 3);
  EXPECT_EQ(parts(equal), (Parts{{0, 21}, {21, 43}, {43, 64}}));
  EXPECT_EQ(equal[1].begin, 21 - kJoinFrames);
  EXPECT_EQ(equal[1].end, 43 + kJoinFrames);
  EXPECT_THROW(clause_windows(10, std::vector<double>{}), std::invalid_argument);
  EXPECT_THROW(clause_windows(10, {1.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(clause_windows(10, {1.0}, -1), std::invalid_argument);
}

TEST(Generator, TargetObjectiveLossFallsAndSamplingReproducesTheClips) { overfit_then_sample(Objective::target); }

TEST(Generator, VelocityObjectiveLossFallsAndSamplingReproducesTheClips) { overfit_then_sample(Objective::velocity); }

TEST(Generator, BFloat16TrainingReproducesTheClipsAsFloat32Does) { overfit_then_sample(Objective::target, Precision::bfloat16); }

TEST(Generator, BFloat16TrainingKeepsFloat32WeightsAndRejectsPadding) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  auto options = tiny_training(write_clips(dir / "data"), dir / "model.pt", 2);
  options.precision = Precision::bfloat16;
  train(options);
  const FlowModel model = load_checkpoint(options.out);
  for (const auto& parameter : model.network->parameters()) EXPECT_EQ(parameter.scalar_type(), torch::kFloat32);
  // A bfloat16 copy of the network masks padding: the real frames come out as without it.
  MotionTransformer half = converted_copy(model.network, torch::kBFloat16);
  const torch::Tensor x = torch::randn({1, 8, 263});
  const torch::Tensor text = model.text_encoder->encode({"a person walks"}).embeddings;
  const torch::Tensor padded_valid = torch::ones({1, 8}, torch::kBool).index_put_({0, 7}, false);
  const torch::Tensor padded = half->forward(x, torch::full({1}, 0.5), text, padded_valid).to(torch::kFloat32);
  const torch::Tensor cropped =
      half->forward(x.slice(1, 0, 7), torch::full({1}, 0.5), text, torch::ones({1, 7}, torch::kBool)).to(torch::kFloat32);
  EXPECT_LT((padded.slice(1, 0, 7) - cropped).abs().max().item<float>(), 0.05f);
  x[0][7].fill_(100.0);
  EXPECT_TRUE(half->forward(x, torch::full({1}, 0.5), text, padded_valid)
                  .slice(1, 0, 7)
                  .equal(padded.slice(1, 0, 7).to(torch::kBFloat16)));
  EXPECT_THROW(parse_precision("float16"), std::invalid_argument);
}

TEST(Generator, BFloat16SamplingIsSeededAndCloseToFloat32) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const auto options = tiny_training(write_clips(dir / "data"), dir / "model.pt", 30);
  train(options);
  Sampler sampler = Sampler::load(options.out);
  GenerationRequest sample;
  sample.frames = {kFrames};
  sample.steps = 10;
  const torch::Tensor exact = sample_tensor(generate(sampler, kCaptions, sample), 1);
  sample.precision = Precision::bfloat16;
  const Samples half = generate(sampler, kCaptions, sample);
  EXPECT_EQ(values(generate(sampler, kCaptions, sample)), values(half));
  const torch::Tensor rounded = sample_tensor(half, 1);
  ASSERT_TRUE(torch::isfinite(rounded).all().item<bool>());
  // bfloat16 keeps 8 significant bits (relative rounding 2^-9 = 0.2%); ten steps of rounded network
  // outputs stay within a few percent of the float32 path, and are not identical to it.
  const double relative = ((rounded - exact).pow(2).mean() / exact.pow(2).mean()).sqrt().item<double>();
  EXPECT_LT(relative, 0.05);
  EXPECT_GT(relative, 0.0);
}

TEST(Generator, WordTokenTrainingInBFloat16ReproducesTheClips) {
  overfit_then_sample(Objective::target, Precision::bfloat16, true);
}

TEST(Generator, AWarmStartCopiesTheSharedWeightsAndAddsWordTokens) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const fs::path data = write_clips(dir / "data");
  const auto donor_options = tiny_training(data, dir / "donor.pt", 3);
  train(donor_options);
  auto warm = tiny_training(data, dir / "warm.pt", 1);
  warm.init_from = donor_options.out;
  warm.word_tokens = true;
  warm.learning_rate = 1e-9;  // one step barely moves the weights: they must be the donor's
  warm.seed = 7;
  warm.network.width = 48;  // ignored: the donor's architecture continues
  int text_steps = 0;
  const TrainResult result = train(warm, {[&](const TrainProgress& p) { text_steps += p.phase == "text"; }});
  EXPECT_EQ(result.step, 1);  // a new run: the donor's 3 steps are not counted
  EXPECT_EQ(text_steps, 0);   // the donor's text encoder is reused
  const FlowModel donor = load_checkpoint(donor_options.out), started = load_checkpoint(warm.out);
  EXPECT_EQ(donor.config.network.word_features, 0);
  NetworkConfig expected = donor.config.network;
  expected.word_features = donor_options.text.width;
  EXPECT_TRUE(started.config.network == expected);
  const auto from = donor.network->named_parameters();
  int copied = 0;
  for (const auto& item : started.network->named_parameters()) {
    if (!from.contains(item.key())) continue;
    EXPECT_LT((item.value() - from[item.key()]).abs().max().item<float>(), 1e-6f) << item.key();
    ++copied;
  }
  EXPECT_EQ(copied, static_cast<int>(from.size()));
  EXPECT_TRUE(started.network->named_parameters().contains("word_projection.weight"));
  const auto pa = donor.text_encoder->module()->parameters(), pb = started.text_encoder->module()->parameters();
  for (size_t i = 0; i < pa.size(); ++i) EXPECT_TRUE(torch::equal(pa[i], pb[i])) << "text tensor " << i;

  // The warm-started model samples; it cannot be combined with resuming, a second text-encoder donor,
  // or another objective.
  GenerationRequest sample;
  sample.frames = {12};
  sample.steps = 2;
  EXPECT_EQ(shape(generate(Sampler::load(warm.out), {kCaptions[0]}, sample)), (std::vector<int64_t>{1, 12, 263}));
  auto both = warm;
  both.resume = warm.out;
  EXPECT_THROW(train(both), std::invalid_argument);
  both = warm;
  both.text_encoder_from = donor_options.out;
  EXPECT_THROW(train(both), std::invalid_argument);
  both = warm;
  both.objective = Objective::velocity;
  try {
    train(both);
    ADD_FAILURE() << "another objective was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("target objective"), std::string::npos) << error.what();
  }
}

TEST(Generator, ATextEncoderCanBeSharedBetweenModels) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const fs::path data = write_clips(dir / "data");
  const auto donor = tiny_training(data, dir / "donor.pt", 1);
  train(donor);
  auto shared = tiny_training(data, dir / "shared.pt", 3);
  shared.objective = Objective::velocity;
  shared.text_encoder_from = donor.out;
  shared.text.embedding = 16;  // ignored: the donor's encoder and its configuration are taken
  int text_steps = 0;
  train(shared, {[&](const TrainProgress& p) { text_steps += p.phase == "text"; }});
  EXPECT_EQ(text_steps, 0);  // no pre-training
  const FlowModel a = load_checkpoint(donor.out), b = load_checkpoint(shared.out);
  EXPECT_EQ(b.config.text, a.config.text);
  EXPECT_EQ(b.config.network.text_features, 8);
  EXPECT_EQ(b.text_encoder->vocabulary().size(), a.text_encoder->vocabulary().size());
  const auto pa = a.text_encoder->module()->parameters(), pb = b.text_encoder->module()->parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i) EXPECT_TRUE(torch::equal(pa[i], pb[i])) << "tensor " << i;
}

namespace {

// The sampler of a model trained for one step: enough for the sampler's own logic.
Sampler one_step_sampler() {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const auto options = tiny_training(write_clips(dir / "data"), dir / "model.pt", 1);
  train(options);
  return Sampler::load(options.out);
}

// The same Euler integration written out (s = 0), on the default time grid t_i = (i / 4)^p.
torch::Tensor four_euler_steps(const Branch& branch, torch::Tensor x) {
  for (int i = 0; i < 4; ++i) {
    const double t = std::pow(i / 4.0, kDefaultTimeExponent), next = std::pow((i + 1) / 4.0, kDefaultTimeExponent);
    x = x + (next - t) * (branch(x, t) - x) / (1.0 - t);
  }
  return x;
}

}  // namespace

TEST(Generator, GuidanceOneEqualsThePlainConditionalModel) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  expect_guidance_ends(tiny_training(write_clips(dir / "data"), dir / "model.pt", 5), "euler", four_euler_steps);
}

TEST(Generator, GuidanceEndsHoldWithWordTokens) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  auto options = tiny_training(write_clips(dir / "data"), dir / "model.pt", 5);
  options.word_tokens = true;
  expect_guidance_ends(options, "euler", four_euler_steps);
}

TEST(Generator, GuidanceDistillationLearnsTheTeachersGuidedPrediction) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const fs::path data = write_clips(dir / "data");
  // A teacher whose text moves its output far (trained on four clips, a tiny one learns to ignore its
  // text, and guidance changes little): its text projection scaled up.
  const TrainOptions teaching = tiny_training(data, dir / "teacher.pt", 5);
  train(teaching);
  {
    FlowModel loud = load_checkpoint(teaching.out);
    torch::NoGradGuard no_grad;
    loud.network->named_parameters()["text_projection.weight"].mul_(30.0);
    save_checkpoint(teaching.out, loud);
  }
  TrainOptions distilling = tiny_training(data, dir / "student.pt", 300);
  distilling.guidance_teacher = teaching.out;
  train(distilling);
  FlowModel teacher = load_checkpoint(teaching.out), student = load_checkpoint(distilling.out);
  ASSERT_EQ(student.config.network.guidance_input, 1);
  teacher.network->eval();
  student.network->eval();

  // Each clip on the path from fixed noise, at its own time, with its caption; guidance 3.
  torch::NoGradGuard no_grad;
  torch::manual_seed(11);
  std::vector<float> values;
  for (int c = 0; c < 4; ++c)
    for (int64_t f = 0; f < kFrames; ++f)
      for (int64_t k = 0; k < 263; ++k) values.push_back(clip_value(c, f, k));
  const torch::Tensor x1 = torch::tensor(values).view({4, kFrames, 263});
  const torch::Tensor t = torch::tensor({0.2f, 0.5f, 0.7f, 0.9f}), valid = torch::ones({4, kFrames}, torch::kBool);
  const torch::Tensor x_t = flow::interpolate(torch::randn_like(x1), x1, t, 0.0);
  const TextEncoding text = teacher.text_encoder->encode(kCaptions);
  const torch::Tensor scales = torch::full({4}, 3.0f);
  const torch::Tensor conditional = teacher.network->forward(x_t, t, text.embeddings, valid);
  const torch::Tensor guided =
      flow::guided_prediction(conditional, teacher.network->forward(x_t, t, torch::zeros_like(text.embeddings), valid), scales);
  const torch::Tensor one_pass = student.network->forward(x_t, t, text.embeddings, valid, {}, {}, scales);
  // It started as the conditional pass; it has learnt most of the way to the guided one.
  const double start = (conditional - guided).pow(2).mean().item<double>(),
               now = (one_pass - guided).pow(2).mean().item<double>();
  EXPECT_LT(now, 0.25 * start) << "start " << start << ", now " << now;
}

TEST(Generator, ReflowTimesAreTheFewStepGridsPointsOrUniform) {
  // (i / N)^2 for N = 1..4, i < N.
  const std::vector<double> grid_points = {0.0, 1.0 / 16, 1.0 / 9, 1.0 / 4, 4.0 / 9, 9.0 / 16};
  EXPECT_EQ(reflow_time(0.1, 0.0, 0.9), 0.0);           // N = 1
  EXPECT_EQ(reflow_time(0.1, 0.3, 0.9), 1.0 / 4);       // N = 2, i = 1
  EXPECT_EQ(reflow_time(0.1, 0.6, 0.5), 1.0 / 9);       // N = 3, i = 1
  EXPECT_EQ(reflow_time(0.1, 0.999, 0.999), 9.0 / 16);  // N = 4, i = 3
  EXPECT_EQ(reflow_time(0.7, 0.37, 0.2), 0.37);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> draw(0.0, 1.0);
  for (int k = 0; k < 1000; ++k) {
    const double t = reflow_time(0.49 * draw(rng), draw(rng), draw(rng));
    EXPECT_NE(std::find(grid_points.begin(), grid_points.end(), t), grid_points.end()) << t;
  }
}

TEST(Generator, ReflowBringsTheOneStepSampleToTheTeachersTenStepOne) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const fs::path data = write_clips(dir / "data");
  // A teacher, its guidance in one pass, and that reflowed: each trained from the one before.
  std::vector<fs::path> chain;
  for (const auto& [name, steps] : {std::pair{"teacher.pt", 5}, {"one-pass.pt", 5}, {"reflowed.pt", 300}}) {
    TrainOptions options = tiny_training(data, dir / name, steps);
    if (chain.size() == 1) options.guidance_teacher = chain.back();
    if (chain.size() == 2) options.reflow_teacher = chain.back();
    chain.push_back(train(options).checkpoint);
  }
  EXPECT_EQ(load_checkpoint(chain[2]).config.network.guidance_input, 1);

  GenerationRequest request;
  request.frames = {kFrames};
  request.seed = 2;
  request.compose = false;
  request.smoothing = 0.0;
  Sampler teacher = Sampler::load(chain[1]), student = Sampler::load(chain[2]);
  request.steps = 10;
  const torch::Tensor endpoint = torch::tensor(values(generate(teacher, kCaptions, request)));
  const auto distance = [&](Sampler& sampler, int steps) {
    request.steps = steps;
    return (torch::tensor(values(generate(sampler, kCaptions, request))) - endpoint).pow(2).mean().sqrt().item<double>();
  };
  // The student starts as the teacher, whose one step lands far from its ten; it has learnt most of the way.
  for (int steps : {1, 2}) {
    const double before = distance(teacher, steps), after = distance(student, steps);
    EXPECT_LT(after, 0.5 * before) << steps << " steps: teacher " << before << ", student " << after;
  }
  // A reflow's teacher guides in one pass, and a reflow is not a guidance distillation as well.
  TrainOptions wrong = tiny_training(data, dir / "wrong.pt", 1);
  wrong.reflow_teacher = chain[0];
  EXPECT_THROW(
      {
        try {
          train(wrong);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("distil its guidance first"), std::string::npos) << e.what();
          throw;
        }
      },
      std::invalid_argument);
  wrong.guidance_teacher = chain[0];
  EXPECT_THROW(wrong.validate(), std::invalid_argument);
}

TEST(Generator, ResumeIsBitIdenticalWithAndWithoutEma) {
  for (double ema : {0.0, 0.9}) {
    const fs::path dir = flowmotion::testing::scratch_dir() / (ema > 0 ? "ema" : "plain");
    const fs::path data = write_clips(dir / "data");
    auto straight = tiny_training(data, dir / "straight.pt", 6);
    straight.ema_decay = ema;
    train(straight);
    auto first = tiny_training(data, dir / "part.pt", 3);
    first.ema_decay = ema;
    train(first);
    auto second = tiny_training(data, dir / "resumed.pt", 6);
    second.ema_decay = ema;
    second.resume = first.out;
    EXPECT_EQ(train(second).step, 6);

    TrainingState a, b;
    const FlowModel x = load_checkpoint(straight.out, &a), y = load_checkpoint(second.out, &b);
    const auto px = x.network->parameters(), py = y.network->parameters();
    ASSERT_EQ(px.size(), py.size());
    for (size_t i = 0; i < px.size(); ++i) EXPECT_TRUE(torch::equal(px[i], py[i])) << "ema " << ema << " tensor " << i;
    EXPECT_EQ(a.step, 6);
    EXPECT_EQ(b.step, 6);
    EXPECT_EQ(a.adam_steps, b.adam_steps);
    ASSERT_EQ(a.raw_weights.size(), b.raw_weights.size());
    EXPECT_EQ(a.raw_weights.empty(), ema == 0.0);
    for (size_t i = 0; i < a.adam_first.size(); ++i) EXPECT_TRUE(torch::equal(a.adam_second[i], b.adam_second[i]));
    for (size_t i = 0; i < a.raw_weights.size(); ++i) EXPECT_TRUE(torch::equal(a.raw_weights[i], b.raw_weights[i]));
  }
}

TEST(Generator, LearningRateIsConstantThenFallsLinearlyOverTheDecaySteps) {
  TrainOptions o;
  o.steps = 10;
  o.learning_rate = 1e-3;
  for (int64_t step : {0, 5, 9}) EXPECT_DOUBLE_EQ(learning_rate_at(o, step), 1e-3);
  o.decay_steps = 4;  // updates 6..9 decay: 4/4, 3/4, 2/4, 1/4 of the rate
  const double expected[] = {1e-3, 1e-3, 1e-3, 0.75e-3, 0.5e-3, 0.25e-3};
  for (int64_t step = 4; step < 10; ++step) EXPECT_NEAR(learning_rate_at(o, step), expected[step - 4], 1e-15) << step;
  o.data_dir = "data";
  o.out = "out.pt";
  EXPECT_NO_THROW(o.validate());
  o.decay_steps = 11;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.decay_steps = -1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(Generator, DecayChangesTheUpdatesAndResumesBitIdentically) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const fs::path data = write_clips(dir / "data");
  auto constant = tiny_training(data, dir / "constant.pt", 6);
  train(constant);
  auto straight = tiny_training(data, dir / "straight.pt", 6);
  straight.decay_steps = 4;
  train(straight);
  auto first = tiny_training(data, dir / "part.pt", 3);  // steps 0-2 lie before the decay
  train(first);
  auto second = tiny_training(data, dir / "resumed.pt", 6);
  second.decay_steps = 4;
  second.resume = first.out;
  train(second);

  const auto pc = load_checkpoint(constant.out).network->parameters();
  const auto ps = load_checkpoint(straight.out).network->parameters();
  const auto pr = load_checkpoint(second.out).network->parameters();
  bool any_differs = false;
  for (size_t i = 0; i < ps.size(); ++i) {
    EXPECT_TRUE(torch::equal(ps[i], pr[i])) << "tensor " << i;
    any_differs = any_differs || !torch::equal(ps[i], pc[i]);
  }
  EXPECT_TRUE(any_differs) << "the decayed run trained exactly as the constant one";
}

TEST(Generator, CancellationLeavesAValidCheckpointAndTheLogHasEveryStep) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const auto options = tiny_training(write_clips(dir / "data"), dir / "model.pt", 50);
  std::atomic<bool> cancel{false};
  const auto result = train(options, {[&](const TrainProgress& p) {
                                        if (p.phase == "generator" && p.step == 2) cancel = true;
                                      },
                                      &cancel});
  EXPECT_TRUE(result.cancelled);
  EXPECT_EQ(result.step, 2);
  TrainingState state;
  load_checkpoint(options.out, &state);
  EXPECT_EQ(state.step, 2);
  // 10 text pre-training lines and 2 generator lines.
  std::ifstream log(options.out + ".log.jsonl");
  int lines = 0, generator = 0;
  for (std::string line; std::getline(log, line); ++lines)
    generator += line.find("\"phase\": \"generator\"") != std::string::npos;
  EXPECT_EQ(lines, 12);
  EXPECT_EQ(generator, 2);
}

TEST(Generator, CorruptOrForeignCheckpointsAreRejectedPrecisely) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const auto options = tiny_training(write_clips(dir / "data"), dir / "model.pt", 1);
  train(options);
  std::ofstream(dir / "garbage.pt") << "this is not a checkpoint";
  EXPECT_THROW(load_checkpoint((dir / "garbage.pt").string()), FormatError);
  EXPECT_THROW(load_checkpoint((dir / "absent.pt").string()), IoError);

  std::ifstream in(options.out, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto rewrite = [&](const std::string& name, const std::function<void(c10::impl::GenericDict&)>& edit) {
    auto root = torch::pickle_load(bytes).toGenericDict();
    edit(root);
    const fs::path path = dir / name;
    flowmotion::archive::write(path.string(), root);  // with the edited contents' digest
    return path.string();
  };
  auto message_of = [](const std::string& path) {
    try {
      load_checkpoint(path);
    } catch (const FormatError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  const auto version = rewrite("version.pt", [](auto& root) { root.insert_or_assign("version", int64_t(99)); });
  EXPECT_NE(message_of(version).find("version 99"), std::string::npos) << message_of(version);
  const auto foreign = rewrite("foreign.pt", [](auto& root) { root.insert_or_assign("format", std::string("other")); });
  EXPECT_NE(message_of(foreign).find("not a FlowMotion checkpoint"), std::string::npos);
  const auto shape = rewrite("shape.pt", [](auto& root) {
    auto network = root.at("network").toGenericDict();
    network.insert_or_assign("output_projection.weight", torch::zeros({263, 31}));
    EXPECT_EQ(network.erase("output_projection.bias"), 1u);
  });
  const std::string shape_message = message_of(shape);
  EXPECT_NE(shape_message.find("'output_projection.weight' has shape [263, 31], the configuration implies [263, 32]"),
            std::string::npos)
      << shape_message;
  EXPECT_NE(shape_message.find("missing tensor 'output_projection.bias'"), std::string::npos) << shape_message;
}

TEST(Generator, ResumingOnDataOfAnotherSkeletonIsAnError) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const auto options = tiny_training(write_clips(dir / "data"), dir / "model.pt", 1);
  train(options);
  auto kit = tiny_training(write_clips(dir / "kit", 251), dir / "kit.pt", 2);
  kit.resume = options.out;
  try {
    train(kit);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("humanml3d skeleton"), std::string::npos) << error.what();
  }
}

TEST(Generator, ResumingOnDataWithOtherStatisticsIsAnError) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const auto options = tiny_training(write_clips(dir / "data"), dir / "model.pt", 1);
  train(options);
  flowmotion::testing::TinyDataset other(dir / "other", 263, 0.5f, 2.0f);  // another Mean/Std
  other.add("clip", 0, kFrames, {flowmotion::testing::whole(kCaptions[0])}, clip_value);
  other.split("train", {"clip"});
  auto resumed = tiny_training(other.root, dir / "resumed.pt", 2);
  resumed.resume = options.out;
  try {
    train(resumed);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("another Mean/Std"), std::string::npos) << error.what();
  }
}

TEST(Generator, TheTimeExponentShapesTheSolversGrid) {
  Sampler sampler = one_step_sampler();
  GenerationRequest sample;
  sample.frames = {8};
  const auto features = [&](int steps, std::optional<double> exponent) {
    sample.steps = steps;
    sample.time_exponent = exponent;
    return values(generate(sampler, {"walks"}, sample));
  };
  // One step spans [0, 1] whatever the exponent; with more, unset means kDefaultTimeExponent.
  EXPECT_EQ(features(1, 1.0), features(1, 3.0));
  EXPECT_EQ(features(4, std::nullopt), features(4, kDefaultTimeExponent));
  EXPECT_NE(features(4, 1.0), features(4, kDefaultTimeExponent));
}

TEST(Generator, BadSamplingInputsFailClearly) {
  Sampler sampler = one_step_sampler();
  GenerationRequest sample;
  sample.frames = {8};
  sample.steps = 2;
  EXPECT_THROW(generate(sampler, {""}, sample), std::invalid_argument);
  EXPECT_THROW(generate(sampler, {"  \t"}, sample), std::invalid_argument);
  EXPECT_THROW(generate(sampler, {}, sample), std::invalid_argument);
  auto bad = sample;
  bad.steps = 0;
  EXPECT_THROW(generate(sampler, {"walks"}, bad), std::invalid_argument);
  bad = sample;
  bad.guidance = -0.5;
  EXPECT_THROW(generate(sampler, {"walks"}, bad), std::invalid_argument);
  for (double exponent : {0.0, -1.0, std::nan("")}) {
    bad = sample;
    bad.time_exponent = exponent;
    EXPECT_THROW(generate(sampler, {"walks"}, bad), std::invalid_argument) << exponent;
  }
  bad = sample;
  bad.frames = {65};  // the tiny network covers 64
  EXPECT_THROW(generate(sampler, {"walks"}, bad), std::invalid_argument);
  EXPECT_EQ(frames_for_seconds(6.0, 20.0), 120);
  EXPECT_EQ(frames_for_seconds(0.5, 12.5), 6);
  for (double seconds : {0.4, 9.9, std::nan("")}) {
    try {
      frames_for_seconds(seconds, 20.0);
      FAIL() << seconds;
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("between 0.5 and 9.8"), std::string::npos) << error.what();
    }
  }
  // Longer than the encoder's 8 tokens: truncated, with a warning; unknown words are named.
  const auto samples = generate(sampler, {"a person walks forward and then jumps high and waves"}, sample);
  bool truncated = false, unknown = false;
  for (const auto& w : samples.warnings) {
    truncated = truncated || w.find("truncated") != std::string::npos;
    unknown = unknown || w.find("'and'") != std::string::npos;
  }
  EXPECT_TRUE(truncated);
  EXPECT_TRUE(unknown);
  // A cancelled generation throws.
  EXPECT_THROW(generate(sampler, {"walks"}, sample, [](int, int) { return false; }), flow::Cancelled);
}
