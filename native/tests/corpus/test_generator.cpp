#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <unistd.h>

#include "flowmotion/corpus/clip.hpp"
#include "flowmotion/corpus/corpus.hpp"
#include "flowmotion/corpus/plausibility.hpp"
#include "flowmotion/motion/npy.hpp"
#include "flowmotion/motion/skeleton.hpp"
#include "test_support.hpp"

namespace flowmotion::corpus {
namespace {

namespace fs = std::filesystem;

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream s(text);
  for (std::string line; std::getline(s, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::stringstream s(text);
  while (std::getline(s, part, sep)) parts.push_back(part);
  if (!text.empty() && text.back() == sep) parts.push_back("");
  return parts;
}

// One corpus shared by the format and plausibility tests.
class SmallCorpus : public ::testing::Test {
 protected:
  static constexpr int kClips = 160;
  static void SetUpTestSuite() {
    // Per process: ctest runs each test of the suite in its own process, possibly in parallel.
    dir_ = fs::temp_directory_path() / "flowmotion_tests" / ("SmallCorpus." + std::to_string(::getpid()));
    fs::remove_all(dir_);
    summary_ = synthesize_corpus({dir_.string(), kClips, 20261214, 2});
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path dir_;
  static CorpusSummary summary_;
};
fs::path SmallCorpus::dir_;
CorpusSummary SmallCorpus::summary_;

TEST_F(SmallCorpus, FilesHaveHumanML3DShapes) {
  for (int i = 0; i < kClips; ++i) {
    const std::string id = clip_id(i);
    const FloatArray joints = read_npy((dir_ / "new_joints" / (id + ".npy")).string());
    const FloatArray features = read_npy((dir_ / "new_joint_vecs" / (id + ".npy")).string());
    ASSERT_EQ(joints.ndim(), 3);
    const int64_t frames = joints.dim(0);
    EXPECT_GE(frames, kMinFrames);
    EXPECT_LE(frames, kMaxFrames);
    EXPECT_EQ(joints.dim(1), 22);
    EXPECT_EQ(joints.dim(2), 3);
    EXPECT_EQ(features.shape, (std::vector<int64_t>{frames - 1, 263}));
    EXPECT_TRUE(fs::exists(dir_ / "labels" / (id + ".json")));
  }
  const FloatArray mean = read_npy((dir_ / "Mean.npy").string());
  const FloatArray std_ = read_npy((dir_ / "Std.npy").string());
  EXPECT_EQ(mean.shape, std::vector<int64_t>{263});
  ASSERT_EQ(std_.shape, std::vector<int64_t>{263});
  for (const auto& [begin, end] : humanml3d_skeleton().std_groups)
    for (int k = begin; k < end; ++k) EXPECT_EQ(std_.data[k], std_.data[begin]) << k;
}

TEST_F(SmallCorpus, TextLinesFollowTheHumanML3DFormat) {
  const std::set<std::string> tags = {"NOUN", "VERB", "AUX",   "ADP",   "DET",  "ADJ", "ADV",
                                      "NUM",  "PRON", "CCONJ", "SCONJ", "PART", "INTJ"};
  for (int i = 0; i < kClips; ++i) {
    const auto lines = lines_of(read_file(dir_ / "texts" / (clip_id(i) + ".txt")));
    EXPECT_GE(lines.size(), 3u);
    EXPECT_LE(lines.size(), 5u);
    std::set<std::string> distinct(lines.begin(), lines.end());
    EXPECT_EQ(distinct.size(), lines.size());
    for (const std::string& line : lines) {
      const auto fields = split(line, '#');
      ASSERT_EQ(fields.size(), 4u) << line;
      EXPECT_FALSE(fields[0].empty());
      EXPECT_EQ(fields[2], "0.0");
      EXPECT_EQ(fields[3], "0.0");
      const auto tokens = split(fields[1], ' ');
      int words = 0;
      for (const std::string& w : split(fields[0], ' '))
        if (std::any_of(w.begin(), w.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)); })) ++words;
      EXPECT_EQ(static_cast<int>(tokens.size()), words) << line;
      for (const std::string& token : tokens) {
        const auto slash = token.rfind('/');
        ASSERT_NE(slash, std::string::npos) << line;
        EXPECT_TRUE(tags.count(token.substr(slash + 1))) << token;
        EXPECT_GT(slash, 0u) << token;
      }
    }
  }
}

TEST_F(SmallCorpus, SplitsAreDisjointCoverEveryClipAndAreRoughly80_5_15) {
  std::set<std::string> seen;
  std::map<std::string, int> sizes;
  for (const char* name : {"train", "val", "test"}) {
    for (const std::string& id : lines_of(read_file(dir_ / (std::string(name) + ".txt")))) {
      EXPECT_TRUE(seen.insert(id).second) << id << " in two splits";
      ++sizes[name];
    }
  }
  EXPECT_EQ(static_cast<int>(seen.size()), kClips);
  for (int i = 0; i < kClips; ++i) EXPECT_TRUE(seen.count(clip_id(i)));
  EXPECT_NEAR(sizes["train"] / double(kClips), 0.80, 0.08);
  EXPECT_NEAR(sizes["test"] / double(kClips), 0.15, 0.07);
  EXPECT_GT(sizes["val"], 0);
  EXPECT_EQ(summary_.train + summary_.val + summary_.test, kClips);
}

TEST_F(SmallCorpus, MeetsThePlausibilityBars) {
  const PlausibilityReport r = corpus_stats(dir_.string());
  EXPECT_EQ(r.clips, kClips);
  EXPECT_EQ(r.clips_with_nan, 0);
  EXPECT_LE(r.max_floor_penetration, kFloorTolerance);
  EXPECT_GT(r.stance_phases, kClips);
  EXPECT_LT(r.slide_mean, 0.5 * kSlideTolerance);
  EXPECT_LT(r.slide_p95, 0.5 * kSlideTolerance);
  EXPECT_LT(r.slides_over_tolerance, 0.02);
  EXPECT_LT(r.slide_max, 2 * kSlideTolerance);
  EXPECT_LT(r.frames_beyond_limits, 0.001);
  EXPECT_GT(r.jitter, 5.0);
  EXPECT_LT(r.jitter, 200.0);
}

TEST(Generator, SameSeedGivesIdenticalClipsAndOtherSeedsDiffer) {
  const SynthesizedClip a = synthesize_clip(42, 7), b = synthesize_clip(42, 7);
  EXPECT_EQ(a.joints.data, b.joints.data);
  EXPECT_EQ(a.features.data, b.features.data);
  ASSERT_EQ(a.captions.size(), b.captions.size());
  for (size_t i = 0; i < a.captions.size(); ++i) EXPECT_EQ(a.captions[i].text, b.captions[i].text);
  EXPECT_EQ(labels_to_json(a.labels), labels_to_json(b.labels));
  const SynthesizedClip c = synthesize_clip(43, 7), d = synthesize_clip(42, 8);
  EXPECT_NE(a.joints.data, c.joints.data);
  EXPECT_NE(a.joints.data, d.joints.data);
}

TEST(Generator, CorpusFilesDoNotDependOnTheThreadCount) {
  const fs::path root = testing::scratch_dir();
  synthesize_corpus({(root / "one").string(), 12, 9, 1});
  synthesize_corpus({(root / "two").string(), 12, 9, 2});
  synthesize_corpus({(root / "other").string(), 12, 10, 2});
  int compared = 0, differing = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root / "one")) {
    if (!entry.is_regular_file()) continue;
    const fs::path relative = fs::relative(entry.path(), root / "one");
    EXPECT_EQ(read_file(entry.path()), read_file(root / "two" / relative)) << relative;
    differing += read_file(entry.path()) != read_file(root / "other" / relative);
    ++compared;
  }
  EXPECT_EQ(compared, 12 * 4 + 5);
  EXPECT_GT(differing, 12 * 3);
}

TEST(Generator, RejectsBadOptions) {
  EXPECT_THROW(synthesize_corpus({"unused", 0, 1, 1}), std::invalid_argument);
  EXPECT_THROW(synthesize_corpus({"unused", 3, 1, 0}), std::invalid_argument);
}

// The families of the corpus the shipped model was trained on (models/flowmotion-default.pt, made by
// `make model`): repertoire 1 must keep drawing exactly these, in this order.
const std::vector<std::string> kShippedModelsFamilies = {
    "walk_forward",  "walk_backward", "walk_sideways", "jog",         "run",           "walk_circle",
    "turn_in_place", "walk_and_turn", "walk_and_stop", "zigzag",      "jump_in_place", "jump_forward",
    "hop",           "jumping_jacks", "squat",         "lunge",       "kick",          "sit_down",
    "kneel",         "pick_up",       "wave",          "raise_arms",  "clap",          "punch",
    "throw",         "stretch",       "bow",           "look_around", "stand_still",   "idle_shift"};

bool contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

TEST(Repertoires, TheFirstIsTheShippedModelsAndTheDefault) {
  EXPECT_EQ(family_names(1), kShippedModelsFamilies);
  EXPECT_EQ(family_names(), family_names(1));
  for (int i : {0, 5, 17}) {
    const SynthesizedClip by_default = synthesize_clip(3, i), first = synthesize_clip(3, i, 1);
    EXPECT_EQ(by_default.joints.data, first.joints.data);
    EXPECT_EQ(labels_to_json(by_default.labels), labels_to_json(first.labels));
    ASSERT_EQ(by_default.captions.size(), first.captions.size());
    for (size_t k = 0; k < first.captions.size(); ++k) EXPECT_EQ(by_default.captions[k].text, first.captions[k].text);
  }
}

TEST(Repertoires, EachBeginsWithThePreviousOneAndAddsFamilies) {
  for (int r = 2; r <= kLatestRepertoire; ++r) {
    const auto &earlier = family_names(r - 1), &later = family_names(r);
    ASSERT_GT(later.size(), earlier.size()) << r;
    EXPECT_TRUE(std::equal(earlier.begin(), earlier.end(), later.begin())) << r;
    EXPECT_EQ(std::set<std::string>(later.begin(), later.end()).size(), later.size()) << r;
  }
}

TEST(Repertoires, UnknownRepertoiresAreRefused) {
  for (int r : {0, kLatestRepertoire + 1}) {
    EXPECT_THROW(family_names(r), std::invalid_argument);
    EXPECT_THROW(synthesize_clip(1, 0, r), std::invalid_argument);
    EXPECT_THROW(synthesize_corpus({"unused", 3, 1, 1, r}), std::invalid_argument);
  }
}

TEST(Repertoires, SummaryCountsTheActionsOfEachFamily) {
  const fs::path root = testing::scratch_dir();
  const CorpusSummary summary = synthesize_corpus({(root / "c").string(), 20, 4, 2, kLatestRepertoire});
  int actions = 0;
  for (int i = 0; i < 20; ++i) actions += static_cast<int>(synthesize_clip(4, i, kLatestRepertoire).labels.actions.size());
  int counted = 0;
  for (const auto& [family, count] : summary.actions_by_family) {
    EXPECT_TRUE(contains(family_names(kLatestRepertoire), family)) << family;
    counted += count;
  }
  EXPECT_EQ(counted, actions);
}

// Word sequences in a caption's tokens.
bool has(const std::vector<Token>& tokens, const std::string& lemma) {
  return std::any_of(tokens.begin(), tokens.end(), [&](const Token& t) { return t.lemma == lemma; });
}

class EveryRepertoire : public ::testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(Generator, EveryRepertoire, ::testing::Range(1, kLatestRepertoire + 1));

TEST_P(EveryRepertoire, CaptionsAgreeWithTheLabels) {
  const std::map<std::string, int> numbers = {{"two", 2}, {"three", 3}, {"four", 4}, {"five", 5}, {"six", 6}};
  // Negation says stillness; "without" says staying where one is.
  const std::set<std::string> unmoving = {"stand_still", "walk_in_place", "march_in_place", "jog_in_place", "run_in_place"};
  int checked_sides = 0, checked_counts = 0;
  for (int i = 0; i < 400; ++i) {
    const SynthesizedClip clip = synthesize_clip(77, i, GetParam());
    const auto& actions = clip.labels.actions;
    auto any = [&](auto predicate) { return std::any_of(actions.begin(), actions.end(), predicate); };
    for (const Caption& caption : clip.captions) {
      const auto& tokens = caption.tokens;
      for (const std::string side : {"left", "right"}) {
        if (!has(tokens, side)) continue;
        ++checked_sides;
        EXPECT_TRUE(any([&](const ActionLabel& a) { return a.side == side || a.direction == side; })) << caption.text;
      }
      for (const std::string direction : {"clockwise", "counterclockwise", "anticlockwise"}) {
        if (!has(tokens, direction)) continue;
        const std::string label = direction == "clockwise" ? "clockwise" : "counterclockwise";
        EXPECT_TRUE(any([&](const ActionLabel& a) { return a.direction == label; })) << caption.text;
      }
      if (has(tokens, "backward"))
        EXPECT_TRUE(any([&](const ActionLabel& a) { return a.direction == "backward"; })) << caption.text;
      if (has(tokens, "twice")) {
        ++checked_counts;
        EXPECT_TRUE(any([&](const ActionLabel& a) { return a.count == 2; })) << caption.text;
      }
      if (has(tokens, "once")) EXPECT_TRUE(any([&](const ActionLabel& a) { return a.count == 1; })) << caption.text;
      if (has(tokens, "not")) EXPECT_TRUE(any([&](const ActionLabel& a) { return a.family == "stand_still"; })) << caption.text;
      // Actions at once are said so, the ways the sampler reads as at once; "while" says nothing else
      // but in the weight shifting's "sways slightly while standing".
      const bool at_once = any([](const ActionLabel& a) { return a.at_once; });
      if (at_once) EXPECT_TRUE(has(tokens, "while") || has(tokens, "as") || has(tokens, "same")) << caption.text;
      if (has(tokens, "while"))
        EXPECT_TRUE(at_once || any([](const ActionLabel& a) { return a.family == "idle_shift"; })) << caption.text;
      if (has(tokens, "without"))
        EXPECT_TRUE(any([&](const ActionLabel& a) { return unmoving.count(a.family) > 0; })) << caption.text;
      for (size_t k = 0; k + 1 < tokens.size(); ++k) {
        const auto number = numbers.find(tokens[k].lemma);
        if (number == numbers.end() || tokens[k].pos != "NUM") continue;
        ++checked_counts;
        EXPECT_TRUE(any([&](const ActionLabel& a) { return a.count == number->second; })) << caption.text;
      }
    }
  }
  EXPECT_GT(checked_sides, 100);
  EXPECT_GT(checked_counts, 50);
}

TEST_P(EveryRepertoire, EveryFamilyAppearsAndCaptionsVary) {
  std::map<std::string, int> families;
  std::set<std::string> texts;
  int captions = 0;
  for (int i = 0; i < 600 * GetParam(); ++i) {
    const SynthesizedClip clip = synthesize_clip(5, i, GetParam());
    for (const ActionLabel& a : clip.labels.actions) ++families[a.family];
    for (const Caption& c : clip.captions) {
      texts.insert(c.text);
      ++captions;
    }
  }
  EXPECT_GE(family_names(GetParam()).size(), 30u);
  for (const std::string& name : family_names(GetParam())) EXPECT_GT(families[name], 0) << name;
  for (const auto& [name, count] : families) EXPECT_TRUE(contains(family_names(GetParam()), name)) << name << " drawn";
  EXPECT_GT(texts.size(), 0.95 * captions);
}

// Segments begin and end at rest, so chained segments stay C2: at both ends of every family's
// segment the pose changes by O(h^3) over a step h.
TEST(Generator, EverySegmentStartsAndEndsAtRest) {
  const BodyModel body(humanml3d_skeleton());
  const double h = 1e-3;
  for (const std::string& family : family_names(kLatestRepertoire)) {
    std::mt19937_64 rng(std::hash<std::string>{}(family));
    const Style style = sample_style(body, rng);
    const BodyState start = initial_state(body, style);
    BuiltAction action;
    for (int attempt = 0; attempt < 10 && !action.segment; ++attempt) action = build_action(family, body, style, start, 9.0, rng);
    ASSERT_TRUE(action.segment) << family;
    const Segment& s = *action.segment;
    const Pose at_start = s.evaluate(0.0), after = s.evaluate(h);
    const Pose at_end = s.evaluate(s.duration()), before = s.evaluate(s.duration() - h);
    const Pose neutral = neutral_pose(body, style, start);
    for (int c = 0; c < kChannelCount; ++c) {
      EXPECT_NEAR(at_start[c], neutral[c], 1e-9) << family << " channel " << c;
      EXPECT_NEAR(after[c], at_start[c], 1e-5) << family << " channel " << c;
      EXPECT_NEAR(before[c], at_end[c], 1e-5) << family << " channel " << c;
    }
    const Pose end_neutral = neutral_pose(body, style, s.end_state());
    for (int c = 0; c < kChannelCount; ++c)
      if (c != kHeading) EXPECT_NEAR(at_end[c], end_neutral[c], 2e-3) << family << " channel " << c;
  }
}

TEST(Generator, ClipPosesAreC2AcrossTransitions) {
  const BodyModel body(humanml3d_skeleton());
  int boundaries = 0;
  for (int trial = 0; trial < 6; ++trial) {
    std::mt19937_64 rng(100 + trial);
    const std::vector<std::string> families = trial % 2 ? std::vector<std::string>{"walk_forward", "wave", "jump_in_place"}
                                                        : std::vector<std::string>{"turn_in_place", "kick", "walk_backward"};
    const ClipMotion clip(body, families, rng);
    for (double t : clip.boundaries()) {
      ++boundaries;
      const double h = 1e-4;
      const JointPositions m2 = body.joints(clip.pose(t - 2 * h)), m1 = body.joints(clip.pose(t - h)),
                           p0 = body.joints(clip.pose(t)), p1 = body.joints(clip.pose(t + h)),
                           p2 = body.joints(clip.pose(t + 2 * h));
      for (int j = 0; j < kJointCount; ++j) {
        const Vec3 left = (p0[j] - m1[j] * 2.0 + m2[j]) / (h * h);
        const Vec3 right = (p2[j] - p1[j] * 2.0 + p0[j]) / (h * h);
        EXPECT_LT(norm(left - right), 0.05) << "joint " << j << " at " << t;
        EXPECT_LT(norm((p1[j] - m1[j]) / (2 * h) - (p0[j] - m1[j]) / h), 1e-3) << "joint " << j;
      }
    }
  }
  EXPECT_EQ(boundaries, 12);
}

// An arm action layered on a gait joins it smoothly: around the layered action's start and end
// the joints' velocities stay continuous (central differences agree with one-sided ones).
TEST(Generator, LayeredActionsJoinTheirGaitSmoothly) {
  const BodyModel body(humanml3d_skeleton());
  int joins = 0;
  for (int trial = 0; trial < 4; ++trial) {
    std::mt19937_64 rng(300 + trial);
    const ClipMotion clip(body, {trial % 2 ? "walk_forward|wave" : "jog_in_place|clap"}, rng);
    ASSERT_EQ(clip.actions().size(), 2u);
    EXPECT_TRUE(clip.actions()[1].at_once);
    EXPECT_LE(clip.actions()[0].start_seconds, clip.actions()[1].start_seconds);
    EXPECT_LE(clip.actions()[1].end_seconds, clip.actions()[0].end_seconds);
    for (double t : {clip.actions()[1].start_seconds, clip.actions()[1].end_seconds}) {
      ++joins;
      const double h = 1e-4;
      const JointPositions m1 = body.joints(clip.pose(t - h)), p0 = body.joints(clip.pose(t)), p1 = body.joints(clip.pose(t + h));
      for (int j = 0; j < kJointCount; ++j) EXPECT_LT(norm((p1[j] - m1[j]) / (2 * h) - (p0[j] - m1[j]) / h), 1e-2) << j;
    }
  }
  EXPECT_EQ(joins, 8);
}

}  // namespace
}  // namespace flowmotion::corpus
