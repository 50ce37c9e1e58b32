#include <gtest/gtest.h>

#include "flowmotion/model/dataset.hpp"
#include "flowmotion/model/text_encoder.hpp"
#include "flowmotion/model/tokenizer.hpp"
#include "test_support.hpp"
#include "tiny_dataset.hpp"

using flowmotion::Vocabulary;

namespace {

bool mentions(const std::vector<std::string>& warnings, const std::string& text) {
  for (const auto& w : warnings)
    if (w.find(text) != std::string::npos) return true;
  return false;
}

flowmotion::TextEncoderConfig tiny_text() {
  flowmotion::TextEncoderConfig config;
  config.width = 16;
  config.layers = 1;
  config.heads = 2;
  config.feedforward = 32;
  config.embedding = 8;
  config.max_tokens = 6;
  config.dropout = 0.0;
  return config;
}

}  // namespace

TEST(Tokenizer, SplitsLowerCasedWords) {
  EXPECT_EQ(flowmotion::split_words("A person Walks, then jumps 2x!"),
            (std::vector<std::string>{"a", "person", "walks", "then", "jumps", "2x"}));
  EXPECT_TRUE(flowmotion::split_words(" ,.! ").empty());
}

TEST(Tokenizer, VocabularyIsOrderedByFrequencyAfterTheSpecials) {
  const auto vocabulary = Vocabulary::build({"walk walk jump", "jump walk", "bow"});
  // walk 3, jump 2, bow 1.
  EXPECT_EQ(vocabulary.words(), (std::vector<std::string>{"<pad>", "<unk>", "walk", "jump", "bow"}));
  EXPECT_EQ(Vocabulary::build({"walk walk jump"}, 2).words(), (std::vector<std::string>{"<pad>", "<unk>", "walk"}));
  EXPECT_THROW(Vocabulary::from_words({"walk"}), std::invalid_argument);
  EXPECT_THROW(Vocabulary::from_words({"<pad>", "<unk>", "a", "a"}), std::invalid_argument);
}

TEST(Tokenizer, UnknownWordsAreCorrectedOrFlaggedNeverSilent) {
  const auto vocabulary = Vocabulary::build({"a person walks forward", "a person jumps"});
  const auto ids = [&](const std::string& w) {
    const auto& words = vocabulary.words();
    return int64_t(std::find(words.begin(), words.end(), w) - words.begin());
  };
  const auto known = vocabulary.encode("A person walks", 10);
  EXPECT_EQ(known.ids, (std::vector<int64_t>{ids("a"), ids("person"), ids("walks")}));
  EXPECT_TRUE(known.warnings.empty());
  // "walksy" is one edit from "walks", a typo; "xylophone" is near no known word.
  const auto unknown = vocabulary.encode("a person walksy xylophone", 10);
  EXPECT_EQ(unknown.ids, (std::vector<int64_t>{ids("a"), ids("person"), ids("walks"), flowmotion::kUnknownToken}));
  EXPECT_TRUE(mentions(unknown.warnings, "'walksy' read as 'walks' (spelling)"));
  EXPECT_TRUE(mentions(unknown.warnings, "'xylophone' unknown: not in the repertoire"));
  // A known word inside a longer one is no reading of it: "personification" is not "person".
  EXPECT_EQ(vocabulary.encode("personification", 10).ids, (std::vector<int64_t>{flowmotion::kUnknownToken}));
  const auto truncated = vocabulary.encode("a a a a a", 3);
  EXPECT_EQ(truncated.ids.size(), 3u);
  EXPECT_TRUE(mentions(truncated.warnings, "truncated"));
  EXPECT_THROW(vocabulary.encode("  !! ", 10), std::invalid_argument);
}

TEST(Tokenizer, NumbersInDigitsAreReadAsTheWordsTheCaptionsUse) {
  const auto vocabulary = Vocabulary::build({"a person claps three times", "a person hops two times", "jumps 7"});
  const auto spelled = vocabulary.encode("a person claps three times", 10);
  const auto digits = vocabulary.encode("A person claps 3 times", 10);
  EXPECT_EQ(digits.ids, spelled.ids);
  EXPECT_TRUE(digits.warnings.empty());
  EXPECT_EQ(vocabulary.encode("hops 02 times", 10).ids, vocabulary.encode("hops two times", 10).ids);
  // A number the vocabulary holds as digits stays as it is; one without a known word is flagged.
  const auto& words = vocabulary.words();
  EXPECT_EQ(vocabulary.encode("jumps 7", 10).ids[1], int64_t(std::find(words.begin(), words.end(), "7") - words.begin()));
  for (const std::string text : {"claps 5 times", "claps 12 times"}) {
    const auto flagged = vocabulary.encode(text, 10);
    EXPECT_EQ(flagged.ids[1], flowmotion::kUnknownToken) << text;
    EXPECT_TRUE(mentions(flagged.warnings, "unknown")) << text;
  }
}

TEST(Tokenizer, HyphenatedWordsAreReadJoinedWhereTheVocabularyKnowsThemSo) {
  const auto vocabulary = Vocabulary::build({"walks in a circle counterclockwise", "walks with the right hand up"});
  EXPECT_EQ(vocabulary.words_of("walks in a circle Counter-Clockwise."),
            (std::vector<std::string>{"walks", "in", "a", "circle", "counterclockwise"}));
  EXPECT_EQ(vocabulary.encode("a circle counter-clockwise", 10).ids, vocabulary.encode("a circle counterclockwise", 10).ids);
  // "righthand" is not a known word, so the parts stay apart; lone and doubled hyphens separate words.
  EXPECT_EQ(vocabulary.words_of("right-hand up - walks--in"), (std::vector<std::string>{"right", "hand", "up", "walks", "in"}));
  EXPECT_THROW(vocabulary.encode(" - ", 10), std::invalid_argument);
}

TEST(TextEncoder, EmbeddingsAreUnitLengthFrozenAndPaddingIndependent) {
  torch::manual_seed(0);
  flowmotion::BuiltinTextEncoder encoder(Vocabulary::build({"a person walks forward", "a person jumps"}), tiny_text());
  const auto both = encoder.encode({"a person walks forward", "jumps"});
  ASSERT_EQ(both.embeddings.sizes(), (std::vector<int64_t>{2, 8}));
  EXPECT_NEAR(both.embeddings.norm(2, 1).min().item<float>(), 1.0f, 1e-5f);
  EXPECT_FALSE(both.embeddings.requires_grad());
  for (const auto& p : encoder.module()->parameters()) EXPECT_FALSE(p.requires_grad());
  // "jumps" padded in a batch equals "jumps" alone.
  const auto alone = encoder.encode({"jumps"});
  EXPECT_LT((alone.embeddings[0] - both.embeddings[1]).abs().max().item<float>(), 1e-5f);
  EXPECT_GT((both.embeddings[0] - both.embeddings[1]).abs().max().item<float>(), 1e-3f);
}

TEST(TextEncoder, WordFeaturesAreTheContextualOutputsOfEachWordAndZeroPastTheEnd) {
  torch::manual_seed(1);
  flowmotion::BuiltinTextEncoder encoder(Vocabulary::build({"a person walks forward", "a person jumps"}), tiny_text());
  const auto both = encoder.encode({"a person walks forward", "jumps"});
  const int64_t width = tiny_text().width;
  EXPECT_EQ(encoder.word_dim(), width);
  ASSERT_EQ(both.words.sizes(), (std::vector<int64_t>{2, 4, width}));
  EXPECT_TRUE(both.word_valid.equal(torch::tensor({{true, true, true, true}, {true, false, false, false}})));
  EXPECT_EQ(both.words[1].slice(0, 1).abs().max().item<float>(), 0.0f);
  EXPECT_FALSE(both.words.requires_grad());
  // Contextual: the same word differs by its sentence; padding changes nothing.
  const auto alone = encoder.encode({"jumps"});
  EXPECT_LT((alone.words[0][0] - both.words[1][0]).abs().max().item<float>(), 1e-5f);
  const auto other = encoder.encode({"a person jumps"});
  EXPECT_GT((other.words[0][2] - alone.words[0][0]).abs().max().item<float>(), 1e-3f);
  // The sentence embedding is the pooled, projected, normalised mean of the word features.
  const auto pooled = encoder.module()->forward(std::get<0>(encoder.tokenize({"a person walks forward"}, nullptr)),
                                                torch::ones({1, 4}, torch::kBool));
  EXPECT_LT((pooled[0] - both.embeddings[0]).abs().max().item<float>(), 1e-5f);
}

TEST(TextEncoder, ContrastivePretrainingLowersTheLossAndAlignsPairs) {
  // Four clips with distinct constant features and distinct captions.
  flowmotion::testing::TinyDataset data(flowmotion::testing::scratch_dir(), 263, 0.0f, 1.0f);
  const std::vector<std::string> captions = {"a person walks", "someone jumps high", "the man waves", "a woman kicks"};
  for (int c = 0; c < 4; ++c)
    data.add("c" + std::to_string(c), c, 40, {flowmotion::testing::whole(captions[size_t(c)])},
             [](int clip, int64_t, int64_t k) { return float((k + clip * 37) % 4 == 0) - 0.25f; });
  data.split("train", {"c0", "c1", "c2", "c3"});
  const auto dataset = flowmotion::MotionDataset::load(data.root.string());
  torch::manual_seed(1);
  flowmotion::BuiltinTextEncoder encoder(Vocabulary::build(dataset.captions()), tiny_text());
  const auto before = encoder.encode(captions).embeddings;
  flowmotion::PretrainOptions options;
  options.steps = 60;
  options.batch_size = 4;
  options.learning_rate = 3e-3;
  const auto losses = flowmotion::pretrain_text_encoder(encoder, dataset, options);
  ASSERT_EQ(losses.size(), 60u);
  // log(4) = 1.386 is chance for a batch of 4.
  EXPECT_GT(losses.front(), 1.0);
  EXPECT_LT(losses.back(), 0.5 * losses.front());
  for (const auto& p : encoder.module()->parameters()) EXPECT_FALSE(p.requires_grad());
  EXPECT_GT((encoder.encode(captions).embeddings - before).abs().max().item<float>(), 1e-3f);
}
