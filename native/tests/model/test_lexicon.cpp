#include <gtest/gtest.h>

#include <algorithm>

#include "flowmotion/model/lexicon.hpp"
#include "flowmotion/model/tokenizer.hpp"

using flowmotion::Lexicon;
using flowmotion::Vocabulary;

namespace {

// Words in the corpus's own style, so that the shipped lexicon has its targets to read words as.
const Vocabulary& corpus_like() {
  static const Vocabulary vocabulary = Vocabulary::build({
      "a person walks forward",
      "a person is walking",
      "a person runs ahead quickly",
      "a man is running",
      "a woman squats",
      "a person jumps",
      "a person stays still",
      "a person stands still",
      "the person is staying still",
      "a person walks in a circle clockwise",
      "a person walks in a circle counterclockwise",
      "a person walks in a circle anticlockwise",
      "a person turns left",
      "a person turns right",
      "a person stands in place",
      "a person waves with the left hand",
      "a person walks backward",
      "a person raises the right arm up",
      "a person lowers the arm down",
      "a person steps out",
  });
  return vocabulary;
}

// The words `text` is read as, and the warnings.
std::pair<std::vector<std::string>, std::vector<std::string>> read(const std::string& text,
                                                                   const Vocabulary& vocabulary = corpus_like(),
                                                                   const Lexicon& lexicon = Lexicon::builtin()) {
  const auto tokens = vocabulary.encode(text, 32, lexicon);
  std::vector<std::string> words;
  for (const int64_t id : tokens.ids) words.push_back(vocabulary.words()[size_t(id)]);
  return {words, tokens.warnings};
}

using Words = std::vector<std::string>;
using Warnings = std::vector<std::string>;

}  // namespace

TEST(Lexicon, ParsesItsFourKindsOfRowAndNamesTheLineOfABadOne) {
  const Lexicon lexicon = Lexicon::parse(
      "# comment\n"
      "word\tsprints\truns|run\tWordNet hyponym\n"
      "phrase\ton the spot\tin place\tsame meaning\n"
      "phrase\ton the very same spot\tin place\tsame meaning\n"
      "opposite\tleft\tright\topposite meaning\n"
      "unknown\twall walls\t\tnot in the repertoire\n");
  ASSERT_NE(lexicon.word("sprints"), nullptr);
  EXPECT_EQ(lexicon.word("sprints")->alternatives, (std::vector<Words>{{"runs"}, {"run"}}));
  EXPECT_EQ(lexicon.word("sprints")->how, "WordNet hyponym");
  EXPECT_EQ(lexicon.word("runs"), nullptr);
  const Words words{"jumps", "on", "the", "spot", "twice"};
  const auto [count, reading] = lexicon.phrase(words, 1);
  EXPECT_EQ(count, 3u);
  ASSERT_NE(reading, nullptr);
  EXPECT_EQ(reading->alternatives, (std::vector<Words>{{"in", "place"}}));
  EXPECT_EQ(lexicon.phrase(words, 0).first, 0u);
  EXPECT_EQ(lexicon.phrase(words, 5).first, 0u);  // past the end
  EXPECT_EQ(lexicon.opposites("left"), Words{"right"});
  EXPECT_EQ(lexicon.opposites("right"), Words{"left"});
  EXPECT_TRUE(lexicon.opposites("up").empty());
  ASSERT_NE(lexicon.unread("walls"), nullptr);
  EXPECT_EQ(*lexicon.unread("walls"), "not in the repertoire");
  EXPECT_EQ(lexicon.unread("walks"), nullptr);
  for (const std::string bad : {"word\ta b\tc\thow\n", "phrase\tone\tc\thow\n", "word\ta\t\thow\n", "verb\ta\tb\thow\n",
                                "word\ta\tb\n", "opposite\ta\t\thow\n"}) {
    try {
      Lexicon::parse("# first\n" + bad);
      FAIL() << bad;
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("line 2"), std::string::npos) << error.what();
    }
  }
}

TEST(Lexicon, ReadsTheFirstAlternativeTheVocabularyHoldsAndSaysSo) {
  const Lexicon lexicon = Lexicon::parse(
      "word\tsprints\tsprints|runs|running\tWordNet hyponym\n"
      "word\tzooms\tzips\tWordNet hyponym\n"
      "phrase\tdoes not move\tkeeps totally still|stays still\tstillness\n");
  const auto [words, warnings] = read("a person sprints", corpus_like(), lexicon);
  EXPECT_EQ(words, (Words{"a", "person", "runs"}));
  EXPECT_EQ(warnings, Warnings{"'sprints' read as 'runs' (WordNet hyponym)"});
  // No alternative known: the word is unknown, and said to be.
  EXPECT_EQ(read("a person zooms", corpus_like(), lexicon).second, Warnings{"'zooms' unknown: not in the repertoire"});
  const auto still = read("a person does not move", corpus_like(), lexicon);
  EXPECT_EQ(still.first, (Words{"a", "person", "stays", "still"}));
  EXPECT_EQ(still.second, Warnings{"'does not move' read as 'stays still' (stillness)"});
}

TEST(Lexicon, TyposAreCorrectedOnlyOntoOneWordWithNoOppositeAsNear) {
  const Lexicon lexicon = Lexicon::parse(
      "opposite\twith\twithout\topposite meaning\n"
      "opposite\tleft\tright\topposite meaning\n"
      "unknown\twall\t\tnot in the repertoire\n");
  const Vocabulary vocabulary = Vocabulary::build({"walks with the left hand", "jumps up", "squats"});
  EXPECT_EQ(read("walks lefft", vocabulary, lexicon).first, (Words{"walks", "left"}));
  EXPECT_EQ(read("walks lefft", vocabulary, lexicon).second, Warnings{"'lefft' read as 'left' (spelling)"});
  EXPECT_EQ(read("sqauts", vocabulary, lexicon).first, Words{"squats"});  // a swap is one edit
  // "withou" is one edit from "without", two from "with": it may mean the opposite, so stays unknown.
  EXPECT_EQ(read("walks withou", vocabulary, lexicon).first, (Words{"walks", "<unk>"}));
  // A real word near a known one is no typo of it.
  EXPECT_EQ(read("walks wall", vocabulary, lexicon).second, Warnings{"'wall' unknown: not in the repertoire"});
  // Short words get one edit (not two: "hnd" is not "the"), and words under three letters none.
  EXPECT_EQ(read("hnd", vocabulary, lexicon).first, Words{"hand"});
  EXPECT_EQ(read("jmpx", vocabulary, lexicon).first, Words{"<unk>"});
  EXPECT_EQ(read("ip", vocabulary, lexicon).first, Words{"<unk>"});
  // Two known words as near: no telling which was meant.
  const Vocabulary near_two = Vocabulary::build({"hops", "hips"});
  EXPECT_EQ(read("haps", near_two, lexicon).first, Words{"<unk>"});
}

TEST(Lexicon, EditDistanceCountsInsertionsDeletionsSubstitutionsAndSwaps) {
  EXPECT_EQ(flowmotion::edit_distance("walks", "walks"), 0u);
  EXPECT_EQ(flowmotion::edit_distance("walk", "walks"), 1u);
  EXPECT_EQ(flowmotion::edit_distance("wlaks", "walks"), 1u);
  EXPECT_EQ(flowmotion::edit_distance("walks", "talks"), 1u);
  EXPECT_EQ(flowmotion::edit_distance("with", "without"), 3u);
  EXPECT_EQ(flowmotion::edit_distance("", "abc"), 3u);
  EXPECT_EQ(flowmotion::edit_distance("ca", "abc"), 3u);  // restricted form: no edit of a swapped pair
}

TEST(Lexicon, ShippedTableReadsWordsOutsideTheVocabularyByMeaning) {
  const std::vector<std::pair<std::string, std::string>> meant = {
      {"a person dashes ahead", "a person runs ahead"},
      {"a person ambles forward", "a person walks forward"},
      {"a person strides forward", "a person walks forward"},
      {"a person tiptoes forward", "a person walks forward"},
      {"a person scurries ahead", "a person runs ahead"},
      {"a woman hunkers", "a woman squats"},
      {"a person bounces", "a person jumps"},
      {"a guy walked forward", "a man walks forward"},
      {"a person ran ahead rapidly", "a person runs ahead quickly"},
  };
  for (const auto& [text, corpus_words] : meant) {
    const auto [words, warnings] = read(text);
    EXPECT_EQ(words, read(corpus_words).first) << text;
    EXPECT_FALSE(warnings.empty()) << text;
    for (const auto& warning : warnings) EXPECT_NE(warning.find("' read as '"), std::string::npos) << warning;
  }
  const auto [dash_words, dash_warnings] = read("someone dashes");
  EXPECT_NE(std::find(dash_warnings.begin(), dash_warnings.end(), "'dashes' read as 'runs' (WordNet definition)"),
            dash_warnings.end());
  // Motions outside the repertoire are said to be so, not read as another.
  for (const std::string verb : {"dances", "crawls", "climbs", "cartwheels", "drinks"})
    EXPECT_EQ(read("a person " + verb).second, Warnings{"'" + verb + "' unknown: not in the repertoire"}) << verb;
  const auto negated = read("a person does not walk").second;
  EXPECT_NE(std::find(negated.begin(), negated.end(), "'not' unknown: negation is not in the repertoire"), negated.end());
  // A word of the default model's vocabulary is no typo for a model whose captions lack it.
  EXPECT_NE(std::find(negated.begin(), negated.end(), "'does' unknown: not in the repertoire"), negated.end());
}

TEST(Lexicon, ShippedTableReadsTheCorpussPhrasesInTheirOtherForms) {
  EXPECT_EQ(read("a person walks in a circle counter clockwise").first,
            read("a person walks in a circle counterclockwise").first);
  EXPECT_EQ(read("a person walks in a circle anti clockwise").first, read("a person walks in a circle anticlockwise").first);
  EXPECT_EQ(read("a person walks in a circle anti-clockwise").first, read("a person walks in a circle anticlockwise").first);
  EXPECT_EQ(read("a person jumps on the spot").first, read("a person jumps in place").first);
  EXPECT_EQ(read("a person does not move").first, read("a person stays still").first);
  EXPECT_EQ(read("a person doesn't move").first, read("a person stays still").first);
  EXPECT_EQ(read("a person stands in place without moving").first, read("a person stands in place still").first);
  const auto [words, warnings] = read("a person walks in a circle counter clockwise");
  EXPECT_EQ(warnings, Warnings{"'counter clockwise' read as 'counterclockwise' (the corpus's spelling)"});
}

TEST(Lexicon, ShippedTableNeverReadsAWordAsItsOpposite) {
  // Each pair: a vocabulary holding only the first word, and the second (and its typos) to read.
  const std::vector<std::pair<std::string, std::string>> opposite_pairs = {
      {"with", "without"},
      {"left", "right"},
      {"clockwise", "counterclockwise"},
      {"clockwise", "anticlockwise"},
      {"forward", "backward"},
      {"forwards", "backwards"},
      {"in", "out"},
      {"up", "down"},
      {"slowly", "quickly"},
      {"without", "with"},
      {"right", "left"},
      {"counterclockwise", "clockwise"},
      {"backward", "forward"},
      {"out", "in"},
      {"down", "up"},
      {"raises", "lowers"},
      {"sits", "stands"},
  };
  for (const auto& [known, opposite] : opposite_pairs) {
    const Vocabulary vocabulary = Vocabulary::build({"a person " + known});
    // The word itself and every one-letter deletion and neighbour swap of it.
    std::vector<std::string> variants{opposite};
    for (size_t i = 0; i < opposite.size(); ++i) {
      variants.push_back(opposite.substr(0, i) + opposite.substr(i + 1));
      if (i + 1 < opposite.size()) {
        std::string swapped = opposite;
        std::swap(swapped[i], swapped[i + 1]);
        variants.push_back(swapped);
      }
    }
    for (const std::string& variant : variants) {
      const auto [words, warnings] = read("a person " + variant, vocabulary);
      EXPECT_NE(words.back(), known) << "'" << variant << "' read as its opposite '" << known << "'";
    }
  }
}

TEST(Lexicon, EveryWordIsKnownMappedOrReportedNeverDroppedSilently) {
  for (const std::string text :
       {"a guy dashes ahead then does a cartwheel without moving", "someone stands on the spot and waves with the lefft hand",
        "a zombie shambles forward and drinks from a cup"}) {
    const auto words = corpus_like().words_of(text);
    const auto [read_words, warnings] = read(text);
    std::string said;
    for (const auto& warning : warnings) said += warning + "\n";
    for (const auto& word : words) {
      const auto& known = corpus_like().words();
      const bool in_vocabulary = std::find(known.begin(), known.end(), word) != known.end();
      EXPECT_TRUE(in_vocabulary || said.find(word) != std::string::npos) << "'" << word << "' of '" << text << "'";
    }
  }
}
