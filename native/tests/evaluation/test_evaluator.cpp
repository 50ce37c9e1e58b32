// The evaluation protocol's text and motion encoders: tokens, shapes, invariances, checkpoint
// files and a short contrastive training on a tiny synthetic set.
#include <gtest/gtest.h>

#include <torch/csrc/jit/serialization/pickle.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <iterator>

#include "flowmotion/common/error.hpp"
#include "flowmotion/evaluation/evaluator.hpp"
#include "flowmotion/evaluation/metrics.hpp"
#include "flowmotion/model/checkpoint_archive.hpp"
#include "flowmotion/model/flow_model.hpp"
#include "flowmotion/motion/skeleton.hpp"
#include "test_support.hpp"
#include "tiny_dataset.hpp"

namespace fs = std::filesystem;
using namespace flowmotion;

namespace {

constexpr int64_t kFeatures = 263;

EvaluatorConfig tiny_config() {
  EvaluatorConfig c;
  c.word_embedding = 8;
  c.text_hidden = 16;
  c.movement_width = 16;
  c.motion_hidden = 16;
  c.embedding = 12;
  c.max_words = 6;
  c.dropout = 0.0;
  return c;
}

Caption caption(const std::string& text, const std::vector<std::string>& words, const std::vector<std::string>& tags) {
  return Caption{text, words, tags};
}

Evaluator fresh_evaluator(const EvaluatorConfig& config = tiny_config()) {
  torch::manual_seed(7);
  const auto vocabulary = EvaluatorVocabulary::build({caption("a person walks", {"a", "person", "walk"}, {"DET", "NOUN", "VERB"}),
                                                      caption("a man jumps", {"a", "man", "jump"}, {"DET", "NOUN", "VERB"})});
  return Evaluator(config, vocabulary, torch::full({config.motion_features}, 0.5f), torch::full({config.motion_features}, 2.0f));
}

FloatArray wave_motion(int64_t frames, float frequency, int64_t features = kFeatures) {
  FloatArray m({frames, features});
  for (int64_t f = 0; f < frames; ++f)
    for (int64_t k = 0; k < features; ++k) m.data[size_t(f * features + k)] = std::sin(frequency * float(f) + 0.3f * float(k));
  return m;
}

std::string message_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const std::exception& error) {
    return error.what();
  }
  return "";
}

// Rewrites a stored checkpoint's dictionary and saves it under `name`.
fs::path rewrite(const fs::path& source, const fs::path& target, const std::function<void(c10::impl::GenericDict&)>& change) {
  std::ifstream in(source, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto root = torch::pickle_load(bytes).toGenericDict();
  change(root);
  flowmotion::archive::write(target.string(), root);  // with the changed contents' digest
  return target;
}

// 32 clips whose captions differ in verb, direction and speed, and whose motions differ in the
// same three ways (frequency, sign, amplitude), so every clip can be told from every other.
const std::vector<std::string> kVerbs = {"walk", "run", "jump", "wave"};
const std::vector<std::string> kDirections = {"forward", "backward", "left", "right"};
const std::vector<std::string> kSpeeds = {"slowly", "quickly"};

fs::path write_retrieval_set(const fs::path& root, int clips = 32) {
  flowmotion::testing::TinyDataset data(root, kFeatures, 0.0f, 1.0f);
  std::vector<std::string> ids;
  for (int c = 0; c < clips; ++c) {
    const int verb = c % 4, direction = (c / 4) % 4, speed = (c / 16) % 2;
    const std::string words = "a/DET person/NOUN " + kVerbs[size_t(verb)] + "/VERB " + kDirections[size_t(direction)] + "/ADV " +
                              kSpeeds[size_t(speed)] + "/ADV";
    const std::string text =
        "a person " + kVerbs[size_t(verb)] + "s " + kDirections[size_t(direction)] + " " + kSpeeds[size_t(speed)];
    ids.push_back("c" + std::to_string(c));
    data.add(ids.back(), c, 40, {text + "#" + words + "#0.0#0.0"}, [=](int, int64_t f, int64_t k) {
      const float amplitude = speed ? 1.5f : 0.5f;
      const float sign = (k % 4 == direction) ? 1.0f : -0.3f;
      return amplitude * sign * std::sin(0.2f * float(1 + verb) * float(f) + 0.1f * float(k));
    });
  }
  data.split("train", ids);
  data.split("val", ids);
  return root;
}

EvaluatorTrainOptions tiny_training(const fs::path& data, const fs::path& out, int64_t steps) {
  EvaluatorTrainOptions o;
  o.data_dir = data.string();
  o.out = out.string();
  o.config = tiny_config();
  o.steps = steps;
  o.batch_size = 16;
  o.learning_rate = 5e-3;
  o.threads = 1;
  return o;
}

}  // namespace

TEST(EvaluatorTokens, PosCategoriesFollowGuosWordListsThenTheUniversalTag) {
  EXPECT_EQ(pos_category("walk", "VERB"), 12);   // an action word
  EXPECT_EQ(pos_category("Left", "ADJ"), 9);     // a location, whatever its case
  EXPECT_EQ(pos_category("knee", "NOUN"), 10);   // a body part
  EXPECT_EQ(pos_category("chair", "NOUN"), 11);  // an object
  EXPECT_EQ(pos_category("slowly", "ADV"), 13);  // a manner
  EXPECT_EQ(pos_category("person", "NOUN"), 1);
  EXPECT_EQ(pos_category("the", "DET"), 2);
  EXPECT_EQ(pos_category("twice", "ADV"), 8);
  EXPECT_EQ(pos_category("and", "CCONJ"), other_pos_category());
  EXPECT_EQ(pos_category("hmm", ""), 14);
  EXPECT_EQ(other_pos_category(), kPosCategories - 1);
}

TEST(EvaluatorTokens, CaptionsBecomeStartWordsEndWithUnknownsAsOther) {
  Evaluator evaluator = fresh_evaluator();
  const auto& vocabulary = evaluator.vocabulary();
  EXPECT_EQ(vocabulary.words()[0], "<pad>");
  EXPECT_EQ(vocabulary.words()[1], "<unk>");
  EXPECT_EQ(vocabulary.words()[4], "a");  // the most frequent word
  auto [ids, pos, lengths] =
      evaluator.tokenize({caption("a person flies", {"a", "person", "fly"}, {"DET", "NOUN", "VERB"}),
                          caption("long", {"a", "b", "c", "d", "e", "f", "g", "h"}, {"X", "X", "X", "X", "X", "X", "X", "X"})});
  ASSERT_EQ(ids.sizes(), (torch::IntArrayRef{2, 8}));  // 6 words at most, plus <sos> and <eos>
  EXPECT_EQ(lengths[0].item<int64_t>(), 5);
  EXPECT_EQ(lengths[1].item<int64_t>(), 8);
  EXPECT_EQ(ids[0][0].item<int64_t>(), EvaluatorVocabulary::kStart);
  EXPECT_EQ(ids[0][1].item<int64_t>(), vocabulary.id("a"));
  EXPECT_EQ(pos[0][1].item<int64_t>(), 2);  // DET
  EXPECT_EQ(ids[0][3].item<int64_t>(), EvaluatorVocabulary::kUnknown);
  EXPECT_EQ(pos[0][3].item<int64_t>(), other_pos_category());  // unknown: OTHER, not its VERB tag
  EXPECT_EQ(ids[0][4].item<int64_t>(), EvaluatorVocabulary::kEnd);
  EXPECT_EQ(ids[0][5].item<int64_t>(), EvaluatorVocabulary::kPad);
  EXPECT_THROW(evaluator.tokenize({caption("", {}, {})}), std::invalid_argument);
  EXPECT_THROW(evaluator.tokenize({caption("a b", {"a", "b"}, {"DET"})}), std::invalid_argument);
}

TEST(Evaluator, EmbeddingsAreUnitRowsIndependentOfBatchAndContacts) {
  Evaluator evaluator = fresh_evaluator();
  const auto texts = evaluator.embed_texts({caption("a person walks", {"a", "person", "walk"}, {"DET", "NOUN", "VERB"}),
                                            caption("a man jumps", {"a", "man", "jump"}, {"DET", "NOUN", "VERB"})});
  ASSERT_EQ(texts.sizes(), (torch::IntArrayRef{2, 12}));
  EXPECT_TRUE(torch::allclose(texts.norm(2, 1), torch::ones({2}), 1e-5, 1e-5));

  const FloatArray short_motion = wave_motion(40, 0.3f), long_motion = wave_motion(120, 0.1f);
  const auto alone = evaluator.embed_motions({short_motion});
  const auto together = evaluator.embed_motions({long_motion, short_motion});
  ASSERT_EQ(together.sizes(), (torch::IntArrayRef{2, 12}));
  EXPECT_TRUE(torch::allclose(together.norm(2, 1), torch::ones({2}), 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(alone[0], together[1], 1e-5, 1e-6));  // padding does not leak in
  EXPECT_FALSE(torch::allclose(together[0], together[1], 1e-3, 1e-3));

  FloatArray other_contacts = short_motion;
  for (int64_t f = 0; f < 40; ++f)
    for (int64_t k = kFeatures - kContactChannels; k < kFeatures; ++k) other_contacts.data[size_t(f * kFeatures + k)] = 9.0f;
  EXPECT_TRUE(torch::allclose(evaluator.embed_motions({other_contacts})[0], alone[0], 1e-6, 1e-6));
}

TEST(Evaluator, RejectsMotionsOfAnotherShape) {
  Evaluator evaluator = fresh_evaluator();
  EXPECT_NE(message_of([&] { evaluator.embed_motions({wave_motion(40, 0.3f, 251)}); }).find("(40, 251)"), std::string::npos);
  EXPECT_THROW(evaluator.embed_motions({wave_motion(3, 0.3f)}), std::invalid_argument);
  FloatArray broken = wave_motion(40, 0.3f);
  broken.data[5] = std::nanf("");
  EXPECT_THROW(evaluator.embed_motions({broken}), std::invalid_argument);
  EXPECT_THROW(evaluator.embed_motions({}), std::invalid_argument);
  EvaluatorConfig bad = tiny_config();
  bad.motion_features = 4;
  EXPECT_THROW(fresh_evaluator(bad), std::invalid_argument);
}

TEST(EvaluatorCheckpoint, RoundTripsConfigVocabularyStatisticsAndWeights) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  Evaluator evaluator = fresh_evaluator();
  evaluator.save((dir / "eval.pt").string());
  Evaluator loaded = Evaluator::load((dir / "eval.pt").string());
  EXPECT_TRUE(loaded.config() == evaluator.config());
  EXPECT_EQ(loaded.vocabulary().words(), evaluator.vocabulary().words());
  EXPECT_TRUE(torch::equal(loaded.mean(), evaluator.mean()));
  EXPECT_TRUE(torch::equal(loaded.std_dev(), evaluator.std_dev()));
  const FloatArray motion = wave_motion(48, 0.2f);
  EXPECT_TRUE(torch::equal(loaded.embed_motions({motion}), evaluator.embed_motions({motion})));
  const auto text = caption("a man walks", {"a", "man", "walk"}, {"DET", "NOUN", "VERB"});
  EXPECT_TRUE(torch::equal(loaded.embed_texts({text}), evaluator.embed_texts({text})));
  EXPECT_FALSE(fs::exists(dir / "eval.pt.tmp"));
}

TEST(EvaluatorCheckpoint, MismatchesAreNamedErrors) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const fs::path good = dir / "eval.pt";
  fresh_evaluator().save(good.string());
  const auto load = [](const fs::path& path) { return [path] { Evaluator::load(path.string()); }; };

  EXPECT_THROW(Evaluator::load((dir / "absent.pt").string()), IoError);
  std::ofstream(dir / "garbage.pt") << "not an archive";
  EXPECT_THROW(Evaluator::load((dir / "garbage.pt").string()), FormatError);

  const auto version = rewrite(good, dir / "version.pt", [](auto& root) { root.insert_or_assign("version", int64_t(99)); });
  EXPECT_NE(message_of(load(version)).find("version 99"), std::string::npos) << message_of(load(version));

  const auto generator =
      rewrite(good, dir / "generator.pt", [](auto& root) { root.insert_or_assign("format", std::string(kCheckpointFormat)); });
  EXPECT_NE(message_of(load(generator)).find("not a FlowMotion evaluator checkpoint"), std::string::npos);

  const auto shape = rewrite(good, dir / "shape.pt", [](auto& root) {
    auto text = root.at("text_encoder").toGenericDict();
    text.insert_or_assign("words.weight", torch::zeros({3, 8}));
  });
  const std::string shape_message = message_of(load(shape));
  EXPECT_NE(shape_message.find("words.weight"), std::string::npos) << shape_message;

  const auto width = rewrite(good, dir / "width.pt", [](auto& root) { root.insert_or_assign("mean", torch::zeros({251})); });
  EXPECT_NE(message_of(load(width)).find("'mean' has shape [251]"), std::string::npos) << message_of(load(width));

  // The generator's loader refuses an evaluator checkpoint in turn.
  EXPECT_NE(message_of([&] { load_checkpoint(good.string()); }).find("not a FlowMotion checkpoint"), std::string::npos);
}

TEST(EvaluatorTraining, LossFallsAndRetrievalBeatsChance) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const auto options = tiny_training(write_retrieval_set(dir / "data"), dir / "eval.pt", 150);
  std::vector<double> losses;
  const auto result = train_evaluator(options, {[&](const TrainProgress& p) {
                                        EXPECT_EQ(p.phase, "evaluator");
                                        losses.push_back(p.loss);
                                      }});
  ASSERT_EQ(losses.size(), 150u);
  EXPECT_EQ(result.step, 150);
  EXPECT_FALSE(result.cancelled);
  const double first = (losses[0] + losses[1] + losses[2]) / 3, last = (losses[147] + losses[148] + losses[149]) / 3;
  EXPECT_LT(last, 0.5 * first);
  // Validated on the 32 clips (the val split repeats them): chance is 1/32 for top 1, 3/32 for top 3.
  ASSERT_TRUE(result.validated);
  EXPECT_GT(result.validation_r_precision[0], 4.0 / 32);
  EXPECT_GT(result.validation_r_precision[2], 12.0 / 32);
  EXPECT_GE(result.validation_r_precision[2], result.validation_r_precision[0]);
  EXPECT_EQ(Evaluator::load(options.out).config().motion_features, kFeatures);
}

TEST(EvaluatorTraining, CancellationStillWritesTheCheckpoint) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const auto options = tiny_training(write_retrieval_set(dir / "data", 8), dir / "eval.pt", 50);
  std::atomic<bool> cancel{true};
  const auto result = train_evaluator(options, {{}, &cancel});
  EXPECT_TRUE(result.cancelled);
  EXPECT_EQ(result.step, 1);
  EXPECT_FALSE(result.validated);
  EXPECT_TRUE(fs::exists(options.out));
  EXPECT_THROW(train_evaluator(tiny_training(dir / "absent", dir / "x.pt", 5)), IoError);
  auto bad = options;
  bad.batch_size = 1;
  EXPECT_THROW(train_evaluator(bad), std::invalid_argument);
}

TEST(DatasetGather, DrawsDependOnlyOnSeedAndItemAndKeepTheTags) {
  const fs::path root = flowmotion::testing::scratch_dir();
  flowmotion::testing::TinyDataset data(root, kFeatures, 0.0f, 1.0f);
  std::vector<std::string> ids;
  for (int c = 0; c < 6; ++c) {
    ids.push_back("g" + std::to_string(c));
    // 50 frames: windows of 48 start at frame 0, 1 or 2; two captions to draw from.
    data.add(ids.back(), c, 50, {"one#a/DET person/NOUN walk/VERB#0.0#0.0", "two#someone/PRON jump/VERB#0.0#0.0"});
  }
  data.split("test", ids);
  const auto dataset = MotionDataset::load(root.string(), DatasetOptions{"test"});
  ASSERT_EQ(dataset.size(), 6u);
  EXPECT_EQ(dataset.item(0).captions[0].tags, (std::vector<std::string>{"DET", "NOUN", "VERB"}));
  EXPECT_EQ(dataset.item(0).captions[1].words, (std::vector<std::string>{"someone", "jump"}));

  const Batch all = dataset.gather({0, 1, 2, 3, 4, 5}, 9);
  const Batch part = dataset.gather({4, 1}, 9);
  for (const auto& [in_part, index] : {std::pair{0, 4}, std::pair{1, 1}}) {
    EXPECT_EQ(part.items[size_t(in_part)], size_t(index));
    EXPECT_EQ(part.caption_indices[size_t(in_part)], all.caption_indices[size_t(index)]);
    EXPECT_EQ(part.captions[size_t(in_part)], all.captions[size_t(index)]);
    EXPECT_TRUE(torch::equal(part.motion[in_part], all.motion[index]));
  }
  EXPECT_EQ(all.lengths, std::vector<int64_t>(6, 48));
  // The window's first frame holds raw_value(clip, start, 0) = clip * 1000 + start.
  for (int64_t b = 0; b < 6; ++b) {
    const float start = all.motion[b][0][0].item<float>() - float(b * 1000);
    EXPECT_TRUE(start == 0.0f || start == 1.0f || start == 2.0f) << start;
  }
  EXPECT_THROW(dataset.gather({6}, 0), std::invalid_argument);
  EXPECT_THROW(dataset.gather({}, 0), std::invalid_argument);
}
