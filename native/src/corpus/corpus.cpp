#include "flowmotion/corpus/corpus.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "flowmotion/common/error.hpp"
#include "flowmotion/corpus/clip.hpp"
#include "flowmotion/motion/features.hpp"
#include "flowmotion/motion/normalization.hpp"
#include "flowmotion/motion/npy.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion::corpus {

namespace {

constexpr double kTrainShare = 0.80;
constexpr double kValShare = 0.05;
// Family draws per clip before giving up (a draw fails when its actions cannot fit 9.8 s).
constexpr int kPlanAttempts = 50;

// SplitMix64 finaliser: decorrelates (seed, index) pairs into independent generator seeds.
uint64_t mix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

const BodyModel& body_model() {
  static const BodyModel body(humanml3d_skeleton());
  return body;
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw IoError("cannot write " + path.string());
}

}  // namespace

std::string clip_id(int index) {
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "%06d", index);
  return buffer;
}

SynthesizedClip synthesize_clip(uint64_t seed, int index, int repertoire) {
  require_repertoire(repertoire);
  std::mt19937_64 rng(mix(mix(seed) ^ static_cast<uint64_t>(index)));
  SynthesizedClip clip;
  clip.labels.id = clip_id(index);
  const double split = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  clip.labels.split = split < kTrainShare ? "train" : split < kTrainShare + kValShare ? "val" : "test";
  for (int attempt = 0; attempt < kPlanAttempts; ++attempt) {
    try {
      const ClipMotion motion(body_model(), choose_families(rng, repertoire), rng);
      clip.joints = motion.joints();
      clip.labels.frames = motion.frames();
      clip.labels.fps = kCorpusFps;
      clip.labels.actions = motion.actions();
      break;
    } catch (const std::invalid_argument&) {
      continue;  // those actions do not fit together; draw others
    }
  }
  if (clip.labels.actions.empty()) throw std::logic_error("corpus: no plan fits for clip " + clip.labels.id);
  clip.captions = write_captions(clip.labels.actions, rng, repertoire);
  clip.features = extract_features(clip.joints, humanml3d_skeleton());
  return clip;
}

CorpusSummary synthesize_corpus(const CorpusOptions& options) {
  if (options.clips < 1) throw std::invalid_argument("synthesize_corpus: clips must be >= 1");
  if (options.threads < 1) throw std::invalid_argument("synthesize_corpus: threads must be >= 1");
  require_repertoire(options.repertoire);
  namespace fs = std::filesystem;
  const auto started = std::chrono::steady_clock::now();
  const fs::path root(options.out_dir);
  for (const char* sub : {"new_joints", "new_joint_vecs", "texts", "labels"}) {
    std::error_code error;
    fs::create_directories(root / sub, error);
    if (error) throw IoError("cannot create " + (root / sub).string() + ": " + error.message());
  }

  std::vector<FloatArray> features(static_cast<size_t>(options.clips));
  std::vector<std::string> splits(static_cast<size_t>(options.clips));
  std::vector<int64_t> frames(static_cast<size_t>(options.clips));
  std::vector<std::vector<std::string>> families(static_cast<size_t>(options.clips));
  std::atomic<int> next{0};
  std::mutex failure_mutex;
  std::exception_ptr failure;
  auto worker = [&] {
    for (int i = next++; i < options.clips; i = next++) {
      try {
        SynthesizedClip clip = synthesize_clip(options.seed, i, options.repertoire);
        const std::string& id = clip.labels.id;
        write_npy((root / "new_joints" / (id + ".npy")).string(), clip.joints);
        write_npy((root / "new_joint_vecs" / (id + ".npy")).string(), clip.features);
        std::string text;
        for (const Caption& caption : clip.captions) text += caption_line(caption) + "\n";
        write_text(root / "texts" / (id + ".txt"), text);
        write_text(root / "labels" / (id + ".json"), labels_to_json(clip.labels));
        splits[static_cast<size_t>(i)] = clip.labels.split;
        frames[static_cast<size_t>(i)] = clip.labels.frames;
        for (const ActionLabel& action : clip.labels.actions) families[static_cast<size_t>(i)].push_back(action.family);
        features[static_cast<size_t>(i)] = std::move(clip.features);
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        next = options.clips;  // stop the other workers
      }
    }
  };
  std::vector<std::thread> workers;
  for (int t = 0; t < options.threads; ++t) workers.emplace_back(worker);
  for (std::thread& t : workers) t.join();
  if (failure) std::rethrow_exception(failure);

  CorpusSummary summary;
  summary.clips = options.clips;
  std::string lists[3];
  for (int i = 0; i < options.clips; ++i) {
    const std::string& split = splits[static_cast<size_t>(i)];
    const int which = split == "train" ? 0 : split == "val" ? 1 : 2;
    lists[which] += clip_id(i) + "\n";
    (which == 0 ? summary.train : which == 1 ? summary.val : summary.test) += 1;
    summary.frames += frames[static_cast<size_t>(i)];
    for (const std::string& family : families[static_cast<size_t>(i)]) ++summary.actions_by_family[family];
  }
  write_text(root / "train.txt", lists[0]);
  write_text(root / "val.txt", lists[1]);
  write_text(root / "test.txt", lists[2]);
  const FeatureStatistics statistics = compute_statistics(features, humanml3d_skeleton());
  write_npy((root / "Mean.npy").string(), statistics.mean);
  write_npy((root / "Std.npy").string(), statistics.std);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return summary;
}

}  // namespace flowmotion::corpus
