// The length estimator: the ridge regression's closed form, its checkpoint entry, and the sampler's
// use of it (durations of prompts, composed windows in proportion to their clauses' estimates).
#include <gtest/gtest.h>

#include <cmath>

#include "flowmotion/common/error.hpp"
#include "flowmotion/model/length_estimator.hpp"
#include "flowmotion/model/prompt_clauses.hpp"
#include "flowmotion/model/sampler.hpp"
#include "flowmotion/model/trainer.hpp"
#include "test_support.hpp"
#include "tiny_generator.hpp"

namespace fs = std::filesystem;
using namespace flowmotion;
using namespace flowmotion::testing::tiny;

namespace {

// Four clips whose lengths follow their captions.
const std::vector<int64_t> kClipFrames = {40, 48, 60, 80};

fs::path write_clips_of_four_lengths(const fs::path& root) {
  flowmotion::testing::TinyDataset data(root, 263, 0.0f, 1.0f);
  std::vector<std::string> ids;
  for (int c = 0; c < 4; ++c) {
    ids.push_back("clip" + std::to_string(c));
    data.add(ids.back(), c, kClipFrames[size_t(c)], {flowmotion::testing::whole(kCaptions[size_t(c)])}, clip_value);
  }
  data.split("train", ids);
  return root;
}

// A tiny model trained for 2 steps: enough for its text encoder (pre-trained first) to tell the
// captions apart, which is all the length estimator reads.
fs::path tiny_model(const fs::path& dir) {
  TrainOptions options = tiny_training(write_clips_of_four_lengths(dir / "data"), dir / "model.pt", 2);
  options.network.max_frames = 128;
  train(options);
  return options.out;
}

}  // namespace

TEST(LengthEstimator, RidgeWithoutPenaltyRecoversAnExactLogLinearLaw) {
  torch::manual_seed(3);
  const torch::Tensor x = torch::randn({50, 6});
  const torch::Tensor w = torch::tensor({0.3, -0.2, 0.1, 0.0, 0.25, -0.05}, torch::kFloat32);
  const torch::Tensor frames = torch::exp(torch::mv(x, w) + 4.0);
  const LengthEstimator fitted = fit_length_estimator(x, frames, 0.0);
  EXPECT_LT((fitted.weights - w).abs().max().item<float>(), 1e-4f);
  EXPECT_NEAR(fitted.bias, 4.0, 1e-4);
  EXPECT_LT((fitted.frames(x) - frames).abs().max().item<float>(), 1e-2f);
  // A penalty shrinks the weights towards 0 and leaves the mean log length to the bias.
  const LengthEstimator shrunk = fit_length_estimator(x, frames, 1e4);
  EXPECT_LT(shrunk.weights.norm().item<float>(), 0.1f * w.norm().item<float>());
  EXPECT_NEAR(shrunk.bias, torch::log(frames).mean().item<double>(), 0.05);
}

TEST(LengthEstimator, RejectsBadInputs) {
  const torch::Tensor x = torch::randn({4, 3});
  EXPECT_THROW(fit_length_estimator(x, torch::ones({3})), std::invalid_argument);
  EXPECT_THROW(fit_length_estimator(x.slice(0, 0, 1), torch::ones({1})), std::invalid_argument);
  EXPECT_THROW(fit_length_estimator(x, torch::tensor({1.0f, 2.0f, 0.0f, 3.0f})), std::invalid_argument);
  EXPECT_THROW(fit_length_estimator(x, torch::ones({4}), -1.0), std::invalid_argument);
  EXPECT_THROW(fit_length_estimator(x, torch::ones({4}), std::nan("")), std::invalid_argument);
  const LengthEstimator none;
  EXPECT_FALSE(none.fitted());
  EXPECT_THROW(none.frames(x), std::logic_error);
  const LengthEstimator fitted = fit_length_estimator(x, torch::ones({4}));
  EXPECT_THROW(fitted.frames(torch::randn({2, 5})), std::invalid_argument);
}

TEST(LengthEstimator, FittedToADatasetItEstimatesEachCaptionsLengthAndTravelsInTheCheckpoint) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const fs::path model = tiny_model(dir);
  EXPECT_FALSE(load_checkpoint(model.string()).length_estimator.fitted());
  Sampler without = Sampler::load(model.string());
  EXPECT_THROW(without.estimated_frames({kCaptions[0]}, true), std::logic_error);

  const fs::path fitted_path = dir / "fitted.pt";
  // Four captions, eight embedding dimensions: a near-exact fit.
  const LengthFitReport report = fit_checkpoint_lengths(model.string(), (dir / "data").string(), fitted_path.string(), 1e-6);
  EXPECT_EQ(report.train.captions, 4);
  EXPECT_GT(report.train.r_squared, 0.99);
  EXPECT_LT(report.train.median_error_frames, 1.0);
  EXPECT_EQ(report.validation.captions, 0);  // no val split

  Sampler sampler = Sampler::load(fitted_path.string());
  ASSERT_TRUE(sampler.model().length_estimator.fitted());
  EXPECT_EQ(sampler.estimated_frames(kCaptions, true), kClipFrames);
  // A composed prompt lasts as long as its clauses together; generated whole, as its sentence's estimate.
  const std::string two = kCaptions[0] + ", then " + kCaptions[1];
  ASSERT_EQ(split_into_clauses(two).size(), 2u);
  EXPECT_EQ(sampler.estimated_frames({two}, true), std::vector<int64_t>{88});
  EXPECT_NE(sampler.estimated_frames({two}, false), std::vector<int64_t>{88});
  EXPECT_THROW(sampler.estimated_frames({}, true), std::invalid_argument);
  EXPECT_THROW(sampler.estimated_frames({" "}, true), std::invalid_argument);

  // The estimator is saved with the model, and the generator's weights are the source's.
  const FlowModel source = load_checkpoint(model.string()), copy = load_checkpoint(fitted_path.string());
  const auto a = source.network->parameters(), b = copy.network->parameters();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(torch::equal(a[i], b[i]));
  const fs::path resaved = dir / "resaved.pt";
  save_checkpoint(resaved.string(), copy);
  const FlowModel again = load_checkpoint(resaved.string());
  EXPECT_TRUE(torch::equal(again.length_estimator.weights, copy.length_estimator.weights));
  EXPECT_EQ(again.length_estimator.bias, copy.length_estimator.bias);

  // A stored estimator of another width than the text encoder's embedding is named.
  FlowModel broken = load_checkpoint(fitted_path.string());
  broken.length_estimator.weights = torch::zeros({5});
  const fs::path bad = dir / "bad.pt";
  save_checkpoint(bad.string(), broken);
  try {
    load_checkpoint(bad.string());
    FAIL() << "expected a FormatError";
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("weights"), std::string::npos) << error.what();
  }

  // A dataset of another feature width is refused.
  flowmotion::testing::TinyDataset narrow(dir / "narrow", 251, 0.0f, 1.0f);
  narrow.add("c0", 0, 40, {flowmotion::testing::whole(kCaptions[0])}, clip_value);
  narrow.add("c1", 1, 48, {flowmotion::testing::whole(kCaptions[1])}, clip_value);
  narrow.split("train", {"c0", "c1"});
  EXPECT_THROW(fit_checkpoint_lengths(model.string(), (dir / "narrow").string(), (dir / "x.pt").string()), std::invalid_argument);
}

TEST(LengthEstimator, ComposedWindowsFollowTheClausesEstimates) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  FlowModel model = load_checkpoint(tiny_model(dir).string());
  // Weights that make caption 0 three times as long as caption 1: 60 and 20 frames.
  const TextEncoding text = model.text_encoder->encode({kCaptions[0], kCaptions[1]});
  const torch::Tensor e0 = text.embeddings[0], e1 = text.embeddings[1], gap = e0 - e1;
  model.length_estimator.weights = (std::log(3.0) * gap / gap.pow(2).sum()).to(torch::kFloat32);
  model.length_estimator.bias = std::log(20.0) - torch::dot(model.length_estimator.weights, e1).item<double>();
  Sampler sampler(std::move(model));
  const std::string two = kCaptions[0] + ", then " + kCaptions[1];
  EXPECT_EQ(sampler.estimated_frames({two}, true), std::vector<int64_t>{80});

  GenerationRequest sample;
  sample.steps = 2;
  sample.frames = {100};  // three quarters to the first clause
  const Samples composed = generate(sampler, {two, kCaptions[2]}, sample);
  using Parts = std::vector<std::pair<int64_t, int64_t>>;
  EXPECT_EQ(composed.parts[0], (Parts{{0, 75}, {75, 100}}));
  EXPECT_EQ(composed.parts[1], (Parts{{0, 100}}));
  // The shorter clause still gets its second (20 frames).
  sample.frames = {50};
  EXPECT_EQ(generate(sampler, {two}, sample).parts[0], (Parts{{0, 30}, {30, 50}}));
}
