#include <gtest/gtest.h>

#include "flowmotion/model/network.hpp"

using flowmotion::MotionTransformer;
using flowmotion::NetworkConfig;

namespace {

// Parameters counted from the architecture's definition, layer by layer:
//   linear(a, b) = a b + b; one encoder layer = attention in-projection (3 d^2 + 3 d), out-projection
//   (d^2 + d), feed-forward (d ff + ff + ff d + d), two layer norms (4 d).
int64_t linear(int64_t in, int64_t out) { return in * out + out; }

int64_t expected_parameters(int64_t D, int64_t E, int64_t d, int64_t layers, int64_t ff) {
  const int64_t layer = linear(d, 3 * d) + linear(d, d) + linear(d, ff) + linear(ff, d) + 4 * d;
  return linear(D, d) + linear(E, d) + 2 * linear(d, d) + layers * layer + linear(d, D);
}

NetworkConfig tiny() {
  NetworkConfig config;
  config.motion_features = 7;
  config.text_features = 5;
  config.width = 16;
  config.layers = 2;
  config.heads = 2;
  config.feedforward = 32;
  config.max_frames = 40;
  return config;
}

}  // namespace

TEST(Network, PresetParameterCountsMatchTheArchitecture) {
  // The issue quotes "about 17.9M" for `paper` (with CLIP's 512-wide text embedding).
  const NetworkConfig paper = NetworkConfig::preset("paper");
  const int64_t paper_expected = expected_parameters(263, 512, 512, 8, 1024);
  EXPECT_EQ(flowmotion::parameter_count(*MotionTransformer(paper)), paper_expected);
  EXPECT_NEAR(paper_expected / 1e6, 17.9, 0.05);

  const NetworkConfig cpu = NetworkConfig::preset("cpu");
  EXPECT_EQ(cpu.width, 256);
  EXPECT_EQ(cpu.layers, 4);
  EXPECT_EQ(flowmotion::parameter_count(*MotionTransformer(cpu)), expected_parameters(263, 512, 256, 4, 1024));

  const NetworkConfig big = NetworkConfig::preset("big");
  EXPECT_EQ(big.heads, 16);
  EXPECT_EQ(flowmotion::parameter_count(*MotionTransformer(big)), expected_parameters(263, 512, 512, 8, 2048));
}

TEST(Network, OutputShapeAndPaddingDoesNotLeakIntoValidFrames) {
  torch::manual_seed(0);
  MotionTransformer net(tiny());
  net->eval();
  const auto x = torch::randn({2, 10, 7});
  const auto t = torch::tensor({0.1f, 0.8f});
  const auto text = torch::randn({2, 5});
  auto valid = torch::ones({2, 10}, torch::kBool);
  valid[1].slice(0, 6).fill_(false);  // clip 1 has 6 frames
  const auto out = net->forward(x, t, text, valid);
  ASSERT_EQ(out.sizes(), (std::vector<int64_t>{2, 10, 7}));

  // Changing clip 1's padded frames must not change its valid frames, nor clip 0.
  auto altered = x.clone();
  altered[1].slice(0, 6).fill_(1000.0f);
  const auto out2 = net->forward(altered, t, text, valid);
  EXPECT_LT((out2[1].slice(0, 0, 6) - out[1].slice(0, 0, 6)).abs().max().item<float>(), 1e-5f);
  EXPECT_LT((out2[0] - out[0]).abs().max().item<float>(), 1e-6f);

  // A padded clip equals the same clip run alone at its true length.
  const auto alone =
      net->forward(x[1].slice(0, 0, 6).unsqueeze(0), t.slice(0, 1, 2), text.slice(0, 1, 2), torch::ones({1, 6}, torch::kBool));
  EXPECT_LT((alone[0] - out[1].slice(0, 0, 6)).abs().max().item<float>(), 1e-5f);
}

TEST(Network, OutputDependsOnTimeAndText) {
  torch::manual_seed(1);
  MotionTransformer net(tiny());
  net->eval();
  const auto x = torch::randn({1, 8, 7});
  const auto valid = torch::ones({1, 8}, torch::kBool);
  const auto text = torch::randn({1, 5});
  const auto base = net->forward(x, torch::tensor({0.3f}), text, valid);
  EXPECT_GT((net->forward(x, torch::tensor({0.6f}), text, valid) - base).abs().max().item<float>(), 1e-4f);
  EXPECT_GT((net->forward(x, torch::tensor({0.3f}), torch::zeros({1, 5}), valid) - base).abs().max().item<float>(), 1e-4f);
}

TEST(Network, BadConfigurationsAndInputsAreRejected) {
  auto config = tiny();
  config.heads = 3;  // 16 is not a multiple of 3
  EXPECT_THROW(MotionTransformer{config}, std::invalid_argument);
  EXPECT_THROW(NetworkConfig::preset("huge"), std::invalid_argument);
  MotionTransformer net(tiny());
  const auto valid = torch::ones({1, 8}, torch::kBool);
  EXPECT_THROW(net->forward(torch::randn({1, 8, 6}), torch::zeros({1}), torch::zeros({1, 5}), valid), std::invalid_argument);
  EXPECT_THROW(
      net->forward(torch::randn({1, 41, 7}), torch::zeros({1}), torch::zeros({1, 5}), torch::ones({1, 41}, torch::kBool)),
      std::invalid_argument);
}

TEST(Network, MaskedEncoderEqualsLibTorchsEncoderWithItsKeyPaddingMask) {
  torch::manual_seed(2);
  auto layer = torch::nn::TransformerEncoderLayer(
      torch::nn::TransformerEncoderLayerOptions(16, 4).dim_feedforward(32).dropout(0.1).activation(torch::kGELU));
  torch::nn::TransformerEncoder encoder(torch::nn::TransformerEncoderOptions(layer, 2));
  encoder->eval();
  const auto x = torch::randn({9, 3, 16});  // [S, B, d]
  EXPECT_LT((flowmotion::encode_with_mask(encoder, x, {}, 4) - encoder->forward(x)).abs().max().item<float>(), 1e-5f);

  auto ignored = torch::zeros({3, 9}, torch::kBool);
  ignored[0].slice(0, 5).fill_(true);
  ignored[2][3] = true;
  const auto mask = torch::zeros({3, 9}).masked_fill(ignored, -INFINITY).unsqueeze(1).expand({3, 9, 9}).repeat_interleave(4, 0);
  EXPECT_LT((flowmotion::encode_with_mask(encoder, x, mask, 4) - encoder->forward(x, {}, ignored)).abs().max().item<float>(),
            1e-5f);
}

TEST(Network, WordTokensConditionTheOutputAndMissingWordsAreIgnored) {
  torch::manual_seed(3);
  auto config = tiny();
  config.word_features = 6;
  MotionTransformer net(config);
  net->eval();
  EXPECT_EQ(flowmotion::parameter_count(*net), expected_parameters(7, 5, 16, 2, 32) + linear(6, 16));
  const auto x = torch::randn({2, 8, 7});
  const auto t = torch::tensor({0.2f, 0.7f});
  const auto text = torch::randn({2, 5});
  const auto valid = torch::ones({2, 8}, torch::kBool);
  auto words = torch::randn({2, 4, 6});
  auto word_valid = torch::ones({2, 4}, torch::kBool);
  word_valid[1].slice(0, 2).fill_(false);  // sentence 1 has two words
  const auto out = net->forward(x, t, text, valid, words, word_valid);
  ASSERT_EQ(out.sizes(), (std::vector<int64_t>{2, 8, 7}));

  // The words matter ...
  auto other_words = words.clone();
  other_words[0][1].add_(1.0f);
  EXPECT_GT((net->forward(x, t, text, valid, other_words, word_valid)[0] - out[0]).abs().max().item<float>(), 1e-4f);
  // ... but not past a sentence's end, and a sentence equals itself batched without padding.
  other_words = words.clone();
  other_words[1].slice(0, 2).fill_(1000.0f);
  EXPECT_LT((net->forward(x, t, text, valid, other_words, word_valid) - out).abs().max().item<float>(), 1e-5f);
  const auto alone = net->forward(x.slice(0, 1, 2), t.slice(0, 1, 2), text.slice(0, 1, 2), valid.slice(0, 1, 2),
                                  words.slice(0, 1, 2).slice(1, 0, 2), torch::ones({1, 2}, torch::kBool));
  EXPECT_LT((alone[0] - out[1]).abs().max().item<float>(), 1e-5f);

  // A network with word tokens requires them; one without refuses them.
  EXPECT_THROW(net->forward(x, t, text, valid), std::invalid_argument);
  EXPECT_THROW(net->forward(x, t, text, valid, torch::randn({2, 4, 5}), word_valid), std::invalid_argument);
  MotionTransformer plain(tiny());
  EXPECT_THROW(plain->forward(x, t, text, valid, words, word_valid), std::invalid_argument);
}

TEST(Network, WarmStartCopiesTheParametersBothNetworksShare) {
  torch::manual_seed(4);
  MotionTransformer plain(tiny());
  auto config = tiny();
  config.word_features = 6;
  MotionTransformer worded(config);
  const auto fresh_words = worded->named_parameters()["word_projection.weight"].clone();
  const auto not_copied = flowmotion::copy_matching_parameters(*plain, *worded);
  EXPECT_EQ(not_copied, (std::vector<std::string>{"word_projection.weight", "word_projection.bias"}));
  const auto from = plain->named_parameters();
  for (const auto& item : worded->named_parameters())
    if (item.key().rfind("word_projection", 0) != 0) EXPECT_TRUE(item.value().equal(from[item.key()])) << item.key();
  EXPECT_TRUE(worded->named_parameters()["word_projection.weight"].equal(fresh_words));
}

namespace {

// A network with word tokens and a batch with a padded clip and a missing word: every mask path runs.
struct WordedBatch {
  torch::Tensor x = torch::randn({2, 8, 7}), t = torch::tensor({0.2f, 0.7f}), text = torch::randn({2, 5});
  torch::Tensor valid = torch::ones({2, 8}, torch::kBool).index_put_({1, torch::indexing::Slice(5)}, false);
  torch::Tensor words = torch::randn({2, 3, 6});
  torch::Tensor word_valid = torch::ones({2, 3}, torch::kBool).index_put_({0, 2}, false);
};

MotionTransformer worded_network() {
  auto config = tiny();
  config.word_features = 6;
  MotionTransformer net(config);
  net->eval();
  return net;
}

}  // namespace

TEST(Network, ConditionComputedOnceDenoisesAsForwardDoes) {
  torch::manual_seed(5);
  MotionTransformer net = worded_network();
  const WordedBatch b;
  const flowmotion::NetworkCondition condition = net->condition(b.text, b.valid, b.words, b.word_valid);
  EXPECT_TRUE(net->denoise(b.x, b.t, condition).equal(net->forward(b.x, b.t, b.text, b.valid, b.words, b.word_valid)));
  const torch::Tensor later = torch::tensor({0.9f, 0.95f});
  EXPECT_TRUE(net->denoise(b.x, later, condition).equal(net->forward(b.x, later, b.text, b.valid, b.words, b.word_valid)));
  EXPECT_THROW(net->denoise(b.x.slice(1, 0, 7), b.t, condition), std::invalid_argument);  // frames other than the mask's
  EXPECT_THROW(net->denoise(b.x, b.t.slice(0, 0, 1), condition), std::invalid_argument);
}

TEST(Network, WithoutGradientsTheSameFunctionComesOut) {
  torch::manual_seed(6);
  MotionTransformer net = worded_network();
  const WordedBatch b;
  const auto evaluate = [&](MotionTransformer& network, bool record_gradients) {
    torch::AutoGradMode mode(record_gradients);
    return network->forward(b.x, b.t, b.text, b.valid, b.words, b.word_valid).to(torch::kFloat32);
  };
  const torch::Tensor recorded = evaluate(net, true);
  EXPECT_LT((evaluate(net, false) - recorded).abs().max().item<float>(), 1e-5f);
  MotionTransformer half = flowmotion::converted_copy(net, torch::kBFloat16);
  const torch::Tensor half_recorded = evaluate(half, true);
  // Both bfloat16 paths stay within bfloat16's rounding of the float32 output, and of each other.
  const float scale = recorded.abs().max().item<float>();
  EXPECT_LT((half_recorded - recorded).abs().max().item<float>(), 0.05f * scale);
  EXPECT_LT((evaluate(half, false) - half_recorded).abs().max().item<float>(), 0.05f * scale);
}

TEST(Network, AGuidanceInputStartsAtNothingAndThenConditionsTheOutput) {
  torch::manual_seed(7);
  MotionTransformer plain(tiny());
  plain->eval();
  auto config = tiny();
  config.guidance_input = 1;
  MotionTransformer guided(config);
  guided->eval();
  // Its Linear-SiLU-Linear embedding: two d x d layers more.
  EXPECT_EQ(flowmotion::parameter_count(*guided), flowmotion::parameter_count(*plain) + 2 * linear(16, 16));
  EXPECT_EQ(
      flowmotion::copy_matching_parameters(*plain, *guided),
      (std::vector<std::string>{"guidance_mlp.0.weight", "guidance_mlp.0.bias", "guidance_mlp.2.weight", "guidance_mlp.2.bias"}));
  const torch::Tensor x = torch::randn({2, 6, 7}), t = torch::tensor({0.3f, 0.8f}), text = torch::randn({2, 5});
  const torch::Tensor valid = torch::ones({2, 6}, torch::kBool), scales = torch::tensor({1.5f, 4.0f});
  torch::NoGradGuard no_grad;
  const torch::Tensor expected = plain->forward(x, t, text, valid);
  // A fresh guidance input adds zero: the network it was copied from, at every scale.
  EXPECT_TRUE(guided->forward(x, t, text, valid, {}, {}, scales).equal(expected));
  for (auto& parameter : guided->named_parameters())
    parameter.value().add_(parameter.key().rfind("guidance_mlp.2.", 0) == 0 ? 0.1 : 0.0);
  const torch::Tensor low = guided->forward(x, t, text, valid, {}, {}, torch::full({2}, 1.5f));
  const torch::Tensor high = guided->forward(x, t, text, valid, {}, {}, torch::full({2}, 4.0f));
  EXPECT_GT((low - high).abs().max().item<float>(), 1e-3f);
  // The guidance embedding belongs to the condition, computed once like the text's.
  const flowmotion::NetworkCondition condition = guided->condition(text, valid, {}, {}, torch::full({2}, 4.0f));
  EXPECT_TRUE(guided->denoise(x, t, condition).equal(high));
  EXPECT_THROW(guided->forward(x, t, text, valid), std::invalid_argument);                            // no scale
  EXPECT_THROW(guided->forward(x, t, text, valid, {}, {}, torch::ones({3})), std::invalid_argument);  // one a sample
  EXPECT_THROW(plain->forward(x, t, text, valid, {}, {}, scales), std::invalid_argument);             // a two-pass network
  config.guidance_input = 2;
  EXPECT_THROW(config.validate(), std::invalid_argument);
}
