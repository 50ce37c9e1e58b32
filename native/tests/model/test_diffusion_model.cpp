// The diffusion baseline in the generator's framework: trained by the same trainer, stored in the same
// checkpoint, sampled by the same Sampler with the ddpm and ddim solvers.
#include <gtest/gtest.h>

#include <cmath>

#include "flowmotion/model/diffusion.hpp"
#include "flowmotion/model/sampler.hpp"
#include "flowmotion/model/trainer.hpp"
#include "test_support.hpp"
#include "tiny_generator.hpp"

namespace fs = std::filesystem;
using namespace flowmotion;
using namespace flowmotion::testing::tiny;

namespace {

TrainOptions tiny_diffusion(const fs::path& dir, int64_t steps) {
  TrainOptions options = tiny_training(write_clips(dir / "data"), dir / "diffusion.pt", steps);
  options.objective = Objective::diffusion;
  return options;
}

std::string error_of(Sampler& sampler, const GenerationRequest& options) {
  try {
    generate(sampler, {kCaptions[0]}, options);
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "no error";
}

bool all_finite(const Samples& samples) {
  for (float v : values(samples))
    if (!std::isfinite(v)) return false;
  return true;
}

}  // namespace

TEST(DiffusionModel, LossFallsAndBothSolversGenerateSeededFiniteMotions) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const TrainOptions options = tiny_diffusion(dir, 200);
  std::vector<double> losses;
  train(options, {[&](const TrainProgress& p) {
          if (p.phase == "generator") losses.push_back(p.loss);
        }});
  ASSERT_EQ(losses.size(), 200u);
  double early = 0, late = 0;
  for (int i = 0; i < 20; ++i) early += losses[size_t(i)], late += losses[losses.size() - 1 - size_t(i)];
  EXPECT_LT(late, 0.5 * early) << "first losses " << early / 20 << ", last " << late / 20;

  Sampler sampler = Sampler::load(options.out);
  EXPECT_EQ(sampler.model().config.objective, Objective::diffusion);  // the checkpoint keeps it
  GenerationRequest sample;
  sample.frames = {kFrames};
  sample.solver = "ddim";
  sample.steps = 10;
  sample.seed = 5;
  int reported = 0;
  const Samples ddim = generate(sampler, kCaptions, sample, [&](int done, int total) {
    EXPECT_EQ(total, 10);
    reported = done;
    return true;
  });
  EXPECT_EQ(reported, 10);
  ASSERT_EQ(shape(ddim), (std::vector<int64_t>{4, kFrames, 263}));
  EXPECT_TRUE(all_finite(ddim));
  EXPECT_EQ(values(generate(sampler, kCaptions, sample)), values(ddim));
  sample.seed = 6;
  EXPECT_NE(values(generate(sampler, kCaptions, sample)), values(ddim));

  sample.solver = "ddpm";
  sample.steps = 1000;
  sample.frames = {12};
  const Samples ddpm = generate(sampler, {kCaptions[1]}, sample, [&](int done, int total) {
    EXPECT_EQ(total, 1000);
    reported = done;
    return true;
  });
  EXPECT_EQ(reported, 1000);
  ASSERT_EQ(shape(ddpm), (std::vector<int64_t>{1, 12, 263}));
  EXPECT_TRUE(all_finite(ddpm));
  EXPECT_EQ(values(generate(sampler, {kCaptions[1]}, sample)), values(ddpm));
  // A sample's noise, DDPM's per-step noise included, does not depend on its batch.
  const Samples pair = generate(sampler, {kCaptions[1], kCaptions[2]}, sample);
  EXPECT_LT((sample_tensor(pair, 0) - sample_tensor(ddpm, 0)).abs().max().item<float>(), 1e-4f);
  EXPECT_THROW(generate(sampler, {kCaptions[1]}, sample, [](int, int) { return false; }), flow::Cancelled);
}

TEST(DiffusionModel, GuidanceOneEqualsThePlainConditionalModel) {
  const diffusion::Schedule schedule = diffusion::Schedule::cosine();
  expect_guidance_ends(tiny_diffusion(flowmotion::testing::scratch_dir(), 5), "ddim", [&](const Branch& branch, torch::Tensor x) {
    // DDIM written out on the steps 1000, 750, 500, 250, 0.
    for (int t = 1000; t > 0; t -= 250) {
      const torch::Tensor g = branch(x, t / 1000.0);
      const double abar_t = schedule.alpha_bar(t), abar_r = schedule.alpha_bar(t - 250);
      x = std::sqrt(abar_r) * g + std::sqrt(1 - abar_r) * (x - std::sqrt(abar_t) * g) / std::sqrt(1 - abar_t);
    }
    return x;
  });
}

TEST(DiffusionModel, SolversOfTheOtherKindOfModelFailClearly) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const TrainOptions diffusion_options = tiny_diffusion(dir / "diffusion", 1);
  train(diffusion_options);
  Sampler diffusion_sampler = Sampler::load(diffusion_options.out);
  TrainOptions flow_options = tiny_training(write_clips(dir / "flow" / "data"), dir / "flow" / "flow.pt", 1);
  train(flow_options);
  Sampler flow_sampler = Sampler::load(flow_options.out);

  GenerationRequest sample;
  sample.frames = {8};
  sample.steps = 2;
  for (const char* solver : {"euler", "midpoint", "heun"}) {
    sample.solver = solver;
    EXPECT_NE(error_of(diffusion_sampler, sample).find("this diffusion checkpoint samples with ddpm or ddim"), std::string::npos)
        << error_of(diffusion_sampler, sample);
  }
  for (const char* solver : {"ddpm", "ddim"}) {
    sample.solver = solver;
    EXPECT_NE(error_of(flow_sampler, sample).find("objective is 'target': use euler, midpoint or heun"), std::string::npos)
        << error_of(flow_sampler, sample);
  }
  sample.solver = "rk4";
  EXPECT_NE(error_of(flow_sampler, sample).find("got 'rk4'"), std::string::npos);
  sample.solver = "ddpm";
  sample.steps = 100;
  EXPECT_NE(error_of(diffusion_sampler, sample).find("steps must be 1000, got 100"), std::string::npos)
      << error_of(diffusion_sampler, sample);
  sample.steps = 2;
  sample.time_exponent = 2.0;  // flow solvers' time grid: not silently ignored by a diffusion checkpoint
  EXPECT_NE(error_of(diffusion_sampler, sample).find("leave time_exponent unset"), std::string::npos)
      << error_of(diffusion_sampler, sample);
  sample.time_exponent.reset();
  sample.solver = "ddim";
  sample.steps = 1001;
  EXPECT_NE(error_of(diffusion_sampler, sample).find("between 1 and the schedule's 1000"), std::string::npos)
      << error_of(diffusion_sampler, sample);
  EXPECT_EQ(parse_objective("diffusion"), Objective::diffusion);
  EXPECT_EQ(objective_name(Objective::diffusion), "diffusion");
}
