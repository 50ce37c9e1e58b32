// Writes small datasets in HumanML3D's layout for the model tests.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "flowmotion/motion/array.hpp"
#include "flowmotion/motion/npy.hpp"

namespace flowmotion::testing {

constexpr float kMean = 2.0f, kStd = 4.0f;

// Raw feature value of clip `clip`, frame f, entry k: encodes where it came from.
inline float raw_value(int clip, int64_t f, int64_t k) { return float(clip * 1000 + f) + 0.001f * float(k % 7); }

// A caption line for the whole clip.
inline std::string whole(const std::string& caption) { return caption + "#a/DET person/NOUN walk/VERB#0.0#0.0"; }

struct TinyDataset {
  using Values = std::function<float(int clip, int64_t frame, int64_t entry)>;

  std::filesystem::path root;
  int64_t features;

  // Mean.npy and Std.npy hold `mean` and `std_dev` in every entry.
  TinyDataset(std::filesystem::path root_, int64_t features_, float mean = kMean, float std_dev = kStd)
      : root(std::move(root_)), features(features_) {
    std::filesystem::create_directories(root / "new_joint_vecs");
    std::filesystem::create_directories(root / "texts");
    write_npy((root / "Mean.npy").string(), FloatArray({features}, std::vector<float>(size_t(features), mean)));
    write_npy((root / "Std.npy").string(), FloatArray({features}, std::vector<float>(size_t(features), std_dev)));
  }

  void add(const std::string& id, int clip, int64_t frames, const std::vector<std::string>& lines,
           const Values& values = raw_value) {
    FloatArray motion({frames, features});
    for (int64_t f = 0; f < frames; ++f)
      for (int64_t k = 0; k < features; ++k) motion.data[size_t(f * features + k)] = values(clip, f, k);
    write_npy((root / "new_joint_vecs" / (id + ".npy")).string(), motion);
    std::ofstream text(root / "texts" / (id + ".txt"));
    for (const auto& line : lines) text << line << "\n";
  }

  void split(const std::string& name, const std::vector<std::string>& ids) {
    std::ofstream out(root / (name + ".txt"));
    for (const auto& id : ids) out << id << "\n";
  }
};

}  // namespace flowmotion::testing
