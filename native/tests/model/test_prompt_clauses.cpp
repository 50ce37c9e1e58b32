// Splitting prompts of several actions into one prompt per action.
#include <gtest/gtest.h>

#include "flowmotion/model/prompt_clauses.hpp"

using flowmotion::split_into_clauses;
using Clauses = std::vector<std::string>;

TEST(PromptClauses, OneActionStaysAsWritten) {
  for (const std::string prompt :
       {"a person jumps up and down twice.", "A man walks backwards and forwards",
        "the person waves with the left and the right hand", "then jumps", "someone is walking in a clockwise circle"})
    EXPECT_EQ(split_into_clauses(prompt), Clauses{prompt}) << prompt;
}

TEST(PromptClauses, TheCorpusJoinsSplitAndEveryClauseGetsTheSubject) {
  EXPECT_EQ(split_into_clauses("a person walks forward, then jumps twice and waves with the right hand."),
            (Clauses{"a person walks forward", "a person jumps twice", "a person waves with the right hand"}));
  EXPECT_EQ(split_into_clauses("someone bows once and takes a few steps straight ahead"),
            (Clauses{"someone bows once", "someone takes a few steps straight ahead"}));
  EXPECT_EQ(split_into_clauses("This person is backing up leisurely, then is jumping in place three times."),
            (Clauses{"This person is backing up leisurely", "This person is jumping in place three times"}));
  EXPECT_EQ(split_into_clauses("a person first walks ahead before turning to the right and then stays still"),
            (Clauses{"a person walks ahead", "a person turning to the right", "a person stays still"}));
  EXPECT_EQ(split_into_clauses("the man claps, after that kicks with his left leg, and then squats"),
            (Clauses{"the man claps", "the man kicks with his left leg", "the man squats"}));
  EXPECT_EQ(split_into_clauses("someone puts his right hand up in the air, after that jumps up and down twice"),
            (Clauses{"someone puts his right hand up in the air", "someone jumps up and down twice"}));
}

TEST(PromptClauses, UsersWaysOfJoiningSplitToo) {
  EXPECT_EQ(split_into_clauses("walk forward then jump"), (Clauses{"walk forward", "jump"}));
  EXPECT_EQ(split_into_clauses("a woman waves, and then finally sits down."), (Clauses{"a woman waves", "a woman sits down"}));
  EXPECT_EQ(split_into_clauses("a person runs; afterwards the man stretches"), (Clauses{"a person runs", "the man stretches"}));
  EXPECT_EQ(split_into_clauses("First, a man bows, then he claps twice"), (Clauses{"a man bows", "he claps twice"}));
}

TEST(PromptClauses, AndJoinsNoActionToItsOwnStanceReachOrReturn) {
  // One action told in two verbs: the second returns from or ends the first, or the first is only the
  // stance or reach the second is done from.
  for (const std::string prompt :
       {"this person squats and stands back up three times", "a man raises both hands over his head and lowers them again",
        "The person is kneeling down on their right knee and getting back up", "a person walks quickly and comes to a stop",
        "a figure walks a few steps and stops", "the man stands on his right foot and hops two times",
        "the man is standing on his left foot and hopping four times", "This person stands and shifts their weight",
        "the person bends over and lifts something off the ground", "a person reaching down and picking up an object",
        "a figure raises both hands and waves", "the woman raising her arms and stretching"})
    EXPECT_EQ(split_into_clauses(prompt), Clauses{prompt}) << prompt;
  // Within a sequence, and after a clause with its own subject.
  EXPECT_EQ(split_into_clauses("a person claps twice, then the man stands on his left foot and hops twice"),
            (Clauses{"a person claps twice", "the man stands on his left foot and hops twice"}));
  // Standing still is an action of its own; so are two actions joined by "and".
  EXPECT_EQ(split_into_clauses("a person stands still and waves"), (Clauses{"a person stands still", "a person waves"}));
  EXPECT_EQ(split_into_clauses("a person raises the left hand and jumps"),
            (Clauses{"a person raises the left hand", "a person jumps"}));
  EXPECT_EQ(split_into_clauses("someone bends over and kicks, then walks back"),
            (Clauses{"someone bends over", "someone kicks", "someone walks back"}));
}

TEST(PromptClauses, WordsOutsideTheVocabularyJoinByTheirMeaning) {
  // "hunching" is read as "bending" and "elevating" as "lifting" (the lexicon): one action, as its reading is.
  for (const std::string prompt : {"someone is hunching over and elevating something off the ground with their right mitt",
                                   "a person stooping down and picking up an object"})
    EXPECT_EQ(split_into_clauses(prompt), Clauses{prompt}) << prompt;
  const auto at_once = flowmotion::split_simultaneous("a person ambles forward while applauding");
  ASSERT_TRUE(at_once);
  EXPECT_EQ(at_once->alongside, "a person applauding");
}

TEST(PromptClauses, ActionsAtOnceAreOneClause) {
  EXPECT_EQ(split_into_clauses("a person walks forward while waving, then jumps"),
            (Clauses{"a person walks forward while waving", "a person jumps"}));
  EXPECT_EQ(split_into_clauses("a man walks and waves at the same time"), Clauses{"a man walks and waves at the same time"});
  EXPECT_EQ(split_into_clauses("a man walks and waves simultaneously, then sits down"),
            (Clauses{"a man walks and waves simultaneously", "a man sits down"}));
  // Bare "and" stays a sequence, as in the corpus's captions.
  EXPECT_EQ(split_into_clauses("a man walks and waves"), (Clauses{"a man walks", "a man waves"}));
}

TEST(PromptClauses, ActionsAtOnceSplitIntoTheWholeBodysAndTheUpperBodys) {
  using flowmotion::split_simultaneous;
  using Parts = std::vector<std::string>;
  const auto expect = [](const std::string& clause, const std::string& whole, const std::string& alongside, const Parts& parts) {
    const auto got = split_simultaneous(clause);
    ASSERT_TRUE(got) << clause;
    EXPECT_EQ(got->whole_body, whole) << clause;
    EXPECT_EQ(got->alongside, alongside) << clause;
    EXPECT_EQ(got->parts, parts) << clause;
  };
  expect("a person walks forward while waving with the right hand", "a person walks forward",
         "a person waving with the right hand", {"arms"});
  expect("someone jogs in a circle as she claps", "someone jogs in a circle", "someone claps", {"arms"});
  expect("the man waves while he is walking backwards", "the man is walking backwards", "the man waves", {"arms"});
  expect("a person walks and looks around at the same time", "a person walks", "a person looks around", {"head"});
  expect("a person runs and punches simultaneously.", "a person runs", "a person punches", {"arms"});
  expect("someone jogs and puts his hands up in the air at the same time", "someone jogs", "someone puts his hands up in the air",
         {"arms"});
  expect("a man runs while making a throwing motion", "a man runs", "a man making a throwing motion", {"arms"});
  // One action, or two of a kind: not two actions at once.
  for (const std::string clause : {"a person walks forward", "a person walks while turning", "a person claps while waving",
                                   "a person waves and claps", "a person walks while lifting the right leg"})
    EXPECT_FALSE(split_simultaneous(clause)) << clause;
  expect("walks while waving", "walks", "waving", {"arms"});
}
