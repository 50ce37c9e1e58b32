#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "flowmotion/common/error.hpp"
#include "flowmotion/corpus/corpus.hpp"
#include "flowmotion/model/dataset.hpp"
#include "flowmotion/motion/npy.hpp"
#include "test_support.hpp"
#include "tiny_dataset.hpp"

namespace fs = std::filesystem;
using flowmotion::BrokenFilePolicy;
using flowmotion::DatasetOptions;
using flowmotion::FloatArray;
using flowmotion::MotionDataset;

namespace {

using flowmotion::testing::kMean;
using flowmotion::testing::kStd;
using flowmotion::testing::raw_value;
using flowmotion::testing::TinyDataset;
using flowmotion::testing::whole;

float normalised(float raw) { return (raw - kMean) / kStd; }

// Builds the standard test set: A 60 frames; B 100 frames with a 1.0..3.5 s segment (50 frames) and a
// 0..1 s one (20 frames: filtered); C 30 frames (filtered); D 250 frames (too long as a whole:
// filtered) with a 0.5..8.0 s segment (150 frames); E 198 frames (cropped to 196).
TinyDataset standard(const fs::path& root) {
  TinyDataset data(root, 263);
  data.add("A", 1, 60, {whole("a person walks"), whole("someone walks forward")});
  data.add("B", 2, 100,
           {whole("a person jumps"), "a person waves#a/DET person/NOUN wave/VERB#1.0#3.5", "a person bows#a/DET#0.0#1.0"});
  data.add("C", 3, 30, {whole("too short")});
  data.add("D", 4, 250, {whole("too long"), "a person kicks#a/DET#0.5#8.0"});
  data.add("E", 5, 198, {whole("a person runs")});
  data.split("train", {"A", "B", "C", "D", "E"});
  return data;
}

}  // namespace

TEST(Dataset, SegmentsAndLengthFiltersFollowTheLiterature) {
  const auto data = standard(flowmotion::testing::scratch_dir());
  const auto dataset = MotionDataset::load(data.root.string());
  EXPECT_EQ(dataset.format().name, "humanml3d");
  ASSERT_EQ(dataset.size(), 5u);
  using Span = std::pair<int64_t, int64_t>;
  std::map<std::string, Span> spans;  // caption -> (start, frames)
  for (size_t i = 0; i < dataset.size(); ++i)
    spans[dataset.item(i).captions.front().text] = {dataset.item(i).start, dataset.item(i).frames};
  EXPECT_EQ(spans.at("a person walks"), (Span{0, 60}));
  EXPECT_EQ(spans.at("a person jumps"), (Span{0, 100}));
  EXPECT_EQ(spans.at("a person waves"), (Span{20, 50}));  // 1.0 s .. 3.5 s at 20 fps
  EXPECT_EQ(spans.at("a person kicks"), (Span{10, 150}));
  EXPECT_EQ(spans.at("a person runs"), (Span{0, 198}));
  // Bows (20 frames), C (30) and D as a whole (250) are filtered.
  EXPECT_EQ(dataset.filtered_segments(), 3u);
  EXPECT_TRUE(dataset.problems().empty());
  // Both captions of A are kept, words without their POS tags.
  const auto& a = dataset.item(0);
  ASSERT_EQ(a.captions.size(), 2u);
  EXPECT_EQ(a.captions[0].words, (std::vector<std::string>{"a", "person", "walk"}));
}

TEST(Dataset, BatchesHoldNormalisedContiguousWindowsWithMasks) {
  const auto data = standard(flowmotion::testing::scratch_dir());
  const auto dataset = MotionDataset::load(data.root.string());
  const std::map<std::string, int> clip_of = {{"A", 1}, {"B", 2}, {"D", 4}, {"E", 5}};
  std::set<int64_t> crop_offsets;
  for (int64_t step = 0; step < 12; ++step) {
    const auto batch = dataset.batch(7, step, 3);
    ASSERT_EQ(batch.motion.size(0), 3);
    ASSERT_EQ(batch.motion.size(2), 263);
    const auto motion = batch.motion.accessor<float, 3>();
    for (int64_t b = 0; b < 3; ++b) {
      const int64_t length = batch.lengths[size_t(b)];
      EXPECT_EQ(length % 4, 0);
      EXPECT_LE(length, 196);
      EXPECT_EQ(batch.valid[b].sum().item<int64_t>(), length);
      // Recover the window's first clip frame from the encoded value, then check every frame.
      const int clip = clip_of.at(batch.ids[size_t(b)]);
      const int64_t first = std::lround(motion[b][0][0] * kStd + kMean) - clip * 1000;
      if (batch.ids[size_t(b)] == "E") crop_offsets.insert(first);
      for (int64_t f = 0; f < length; f += 7)
        for (int64_t k : {0, 5, 262}) ASSERT_NEAR(motion[b][f][k], normalised(raw_value(clip, first + f, k)), 1e-4);
      for (int64_t f = length; f < batch.motion.size(1); ++f) ASSERT_EQ(motion[b][f][0], 0.0f);
    }
  }
  // E (198 frames) is cut to 196 at offsets 0..2, and more than one of them is drawn.
  EXPECT_GT(crop_offsets.size(), 1u);
  for (int64_t offset : crop_offsets) EXPECT_LE(offset, 2);
}

TEST(Dataset, BatchStreamIsDeterministicAndCoversEachEpoch) {
  const auto data = standard(flowmotion::testing::scratch_dir());
  const auto dataset = MotionDataset::load(data.root.string());
  const auto first = dataset.batch(3, 4, 5), again = dataset.batch(3, 4, 5);
  EXPECT_EQ(first.ids, again.ids);
  EXPECT_EQ(first.captions, again.captions);
  EXPECT_TRUE(torch::equal(first.motion, again.motion));
  // With the batch as large as the dataset, each batch is one whole epoch: every item once.
  for (int64_t step = 0; step < 6; ++step) {
    const auto batch = dataset.batch(3, step, 5);
    std::multiset<std::string> ids(batch.ids.begin(), batch.ids.end());
    EXPECT_EQ(ids, (std::multiset<std::string>{"A", "B", "B", "D", "E"}));
  }
  // One item a batch: five steps are one epoch, and epochs are shuffled differently.
  auto epoch_ids = [&](uint64_t seed, int64_t epoch) {
    std::vector<std::string> ids;
    for (int64_t step = epoch * 5; step < epoch * 5 + 5; ++step) ids.push_back(dataset.batch(seed, step, 1).ids[0]);
    return ids;
  };
  std::set<std::vector<std::string>> orders;
  for (int64_t epoch = 0; epoch < 6; ++epoch) orders.insert(epoch_ids(3, epoch));
  EXPECT_GT(orders.size(), 1u);
  EXPECT_NE(epoch_ids(3, 0), epoch_ids(4, 0));
}

TEST(Dataset, BatchesGroupSimilarLengths) {
  // 64 clips of distinct lengths 40, 42, ..., 166: with batches of 4 and chunks of kBucketBatches
  // batches, one epoch is one chunk, so each batch holds 4 neighbours in the sorted lengths (their
  // drawn lengths, multiples of 4, span at most 8 frames) and pads nothing beyond its own longest.
  TinyDataset data(flowmotion::testing::scratch_dir(), 263);
  std::vector<std::string> ids;
  for (int i = 0; i < 64; ++i) {
    ids.push_back("clip" + std::to_string(i));
    data.add(ids.back(), i + 1, 40 + 2 * i, {whole("a person walks")});
  }
  data.split("train", ids);
  const auto dataset = MotionDataset::load(data.root.string());
  ASSERT_EQ(flowmotion::kBucketBatches * 4, 64);
  std::set<std::string> seen;
  std::vector<int64_t> smallest_per_batch;
  for (int64_t step = 0; step < 16; ++step) {
    const auto batch = dataset.batch(5, step, 4);
    const auto [low, high] = std::minmax_element(batch.lengths.begin(), batch.lengths.end());
    EXPECT_LE(*high - *low, 8) << "step " << step;
    EXPECT_EQ(batch.motion.size(1), *high);
    smallest_per_batch.push_back(*low);
    seen.insert(batch.ids.begin(), batch.ids.end());
  }
  EXPECT_EQ(seen.size(), 64u);  // still every item once an epoch
  // Batches are not served in order of length.
  EXPECT_FALSE(std::is_sorted(smallest_per_batch.begin(), smallest_per_batch.end()));
}

TEST(Dataset, BrokenFilesAreSkippedAndReportedOrFatal) {
  TinyDataset data(flowmotion::testing::scratch_dir(), 263);
  data.add("good", 1, 60, {whole("a person walks")});
  data.add("notext", 2, 60, {});
  fs::remove(data.root / "texts" / "notext.txt");
  data.add("garbage", 3, 60, {whole("x")});
  std::ofstream(data.root / "new_joint_vecs" / "garbage.npy") << "not an npy file";
  data.add("nan", 4, 60, {whole("x")});
  FloatArray with_nan({60, 263});
  with_nan.data[263 * 5] = std::nanf("");
  flowmotion::write_npy((data.root / "new_joint_vecs" / "nan.npy").string(), with_nan);
  data.add("narrow", 5, 60, {whole("x")});
  flowmotion::write_npy((data.root / "new_joint_vecs" / "narrow.npy").string(), FloatArray({60, 251}));
  data.add("badline", 6, 60, {"caption without fields"});
  data.split("train", {"good", "notext", "garbage", "nan", "narrow", "badline", "absent"});

  const auto dataset = MotionDataset::load(data.root.string());
  EXPECT_EQ(dataset.size(), 1u);
  ASSERT_EQ(dataset.problems().size(), 6u);
  for (const std::string name : {"notext.txt", "garbage.npy", "nan.npy", "narrow.npy", "badline.txt", "absent.npy"}) {
    bool named = false;
    for (const auto& problem : dataset.problems()) named = named || problem.find(name) != std::string::npos;
    EXPECT_TRUE(named) << name;
  }
  DatasetOptions strict;
  strict.on_broken = BrokenFilePolicy::fail;
  try {
    MotionDataset::load(data.root.string(), strict);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("notext.txt"), std::string::npos) << error.what();
  }
}

TEST(Dataset, KitLayoutUsesItsWidthAndFrameRate) {
  TinyDataset data(flowmotion::testing::scratch_dir(), 251);
  // KIT at 12.5 fps: 2.0 .. 6.0 s is frames 25 .. 75; 30 frames as a whole pass KIT's minimum of 24.
  data.add("k1", 1, 100, {"a person walks#a/DET#2.0#6.0"});
  data.add("k2", 2, 30, {whole("a person waves")});
  data.split("val", {"k1", "k2"});
  DatasetOptions options;
  options.split = "val";
  const auto dataset = MotionDataset::load(data.root.string(), options);
  EXPECT_EQ(dataset.format().name, "kit");
  ASSERT_EQ(dataset.size(), 2u);
  EXPECT_EQ(dataset.item(0).start, 25);
  EXPECT_EQ(dataset.item(0).frames, 50);
  EXPECT_EQ(dataset.item(1).frames, 30);
  EXPECT_EQ(dataset.batch(0, 0, 2).motion.size(2), 251);
}

TEST(Dataset, MissingDirectoryOrStatisticsAreErrors) {
  EXPECT_THROW(MotionDataset::load("/nonexistent/flowmotion"), flowmotion::IoError);
  TinyDataset data(flowmotion::testing::scratch_dir(), 263);
  data.split("train", {});
  flowmotion::write_npy((data.root / "Mean.npy").string(), FloatArray({100}));
  EXPECT_THROW(MotionDataset::load(data.root.string()), flowmotion::FormatError);
  fs::remove(data.root / "Mean.npy");
  EXPECT_THROW(MotionDataset::load(data.root.string()), flowmotion::IoError);
}

TEST(Dataset, ReadsTheReferenceClip) {
  FLOWMOTION_REQUIRE_REFERENCE_DATA(reference);
  // The reference folder has the real statistics and one real clip but no split or text: build a
  // dataset around them in the scratch directory.
  const fs::path root = flowmotion::testing::scratch_dir();
  fs::create_directories(root / "new_joint_vecs");
  fs::create_directories(root / "texts");
  for (const char* file : {"Mean.npy", "Std.npy"}) fs::copy_file(fs::path(reference) / file, root / file);
  fs::copy_file(fs::path(reference) / "new_joint_vecs" / "012314.npy", root / "new_joint_vecs" / "012314.npy");
  std::ofstream(root / "texts" / "012314.txt") << whole("a person serves a tennis ball") << "\n";
  std::ofstream(root / "train.txt") << "012314\n";
  const auto dataset = MotionDataset::load(root.string());
  ASSERT_EQ(dataset.size(), 1u);
  EXPECT_EQ(dataset.item(0).frames, 170);
  const auto batch = dataset.batch(0, 0, 1);
  EXPECT_EQ(batch.lengths[0], 168);
  const auto raw = flowmotion::read_npy((root / "new_joint_vecs" / "012314.npy").string());
  const auto mean = flowmotion::read_npy((root / "Mean.npy").string());
  const auto std_dev = flowmotion::read_npy((root / "Std.npy").string());
  // The window starts at frame 0, 1 or 2; its root height entry (3) must match one of them.
  const float got = batch.motion[0][0][3].item<float>();
  bool matched = false;
  for (int64_t start = 0; start <= 2; ++start)
    matched = matched || std::abs(got - (raw.data[size_t(start * 263 + 3)] - mean.data[3]) / std_dev.data[3]) < 1e-5;
  EXPECT_TRUE(matched);
}

TEST(Dataset, ReadsTheProceduralCorpus) {
  const fs::path root = flowmotion::testing::scratch_dir();
  flowmotion::corpus::CorpusOptions options;
  options.out_dir = root.string();
  options.clips = 40;
  options.seed = 3;
  const auto summary = flowmotion::corpus::synthesize_corpus(options);
  const auto dataset = MotionDataset::load(root.string());
  EXPECT_TRUE(dataset.problems().empty());
  EXPECT_EQ(dataset.format().name, "humanml3d");
  // Whole-clip captions only: every training clip is one item unless the length filter drops it.
  EXPECT_EQ(dataset.size() + dataset.filtered_segments(), size_t(summary.train));
  ASSERT_GT(dataset.size(), 0u);
  for (size_t i = 0; i < dataset.size(); ++i) {
    EXPECT_GE(dataset.item(i).frames, 40);
    EXPECT_LE(dataset.item(i).frames, 199);
    EXPECT_GE(dataset.item(i).captions.size(), 3u);
  }
  const auto batch = dataset.batch(0, 0, 8);
  EXPECT_EQ(batch.motion.size(2), 263);
  EXPECT_TRUE(torch::isfinite(batch.motion).all().item<bool>());
}
