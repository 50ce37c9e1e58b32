// The training-data loader: any directory in HumanML3D's layout (ours, the real HumanML3D with 263
// features a frame, KIT-ML with 251):
//   new_joint_vecs/ID.npy  (F, D) features     texts/ID.txt  lines `caption#word/POS ...#start#end`
//   train.txt / val.txt / test.txt  (IDs)      Mean.npy, Std.npy  (D,)
// Conventions of the literature's loader (Guo et al. 2022, "Generating Diverse and Natural 3D Human
// Motions from Text"): a caption with start/end times (seconds, not both 0) is its own segment
// motion[start*fps : end*fps]; segments outside [min_frames, max_frames] are dropped; a clip longer
// than crop_frames is cut at a random window each time it is drawn; lengths are rounded down to a
// multiple of 4. The whole split is held in memory, so batching costs a copy.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "flowmotion/motion/array.hpp"

namespace flowmotion {

struct DatasetFormat {
  std::string name;
  int64_t features = 0;  // D
  double fps = 0;
  int64_t min_frames = 0;  // shortest segment kept
  int64_t max_frames = 0;  // longest segment kept
  int64_t crop_frames = 196;

  static DatasetFormat humanml3d();  // 263, 20 fps, 40..199
  static DatasetFormat kit();        // 251, 12.5 fps, 24..199
  // The format whose feature width is `features`; throws FormatError otherwise.
  static DatasetFormat for_width(int64_t features, const std::string& source);
};

// Lengths drawn for training are multiples of this (the literature's unit length).
constexpr int64_t kLengthUnit = 4;
// Each epoch's shuffled order is cut into chunks of this many batches, and each chunk is sorted by
// length before it is cut into batches (whose order is then shuffled), so that a batch pads its
// samples to a length close to their own: on the procedural corpus (mean 115 frames, crop 196) this
// roughly halves the frames a training step computes.
constexpr int64_t kBucketBatches = 16;

enum class BrokenFilePolicy { skip, fail };

struct DatasetOptions {
  std::string split = "train";  // reads SPLIT.txt
  BrokenFilePolicy on_broken = BrokenFilePolicy::skip;
};

struct Caption {
  std::string text;
  std::vector<std::string> words;  // the tagged tokens' words, POS tags removed
  std::vector<std::string> tags;   // their POS tags (universal tags, e.g. VERB; "" where none)
};

// One trainable segment: a clip, or a captioned time window of it.
struct DatasetItem {
  std::string id;
  size_t clip = 0;     // index into the loaded clips
  int64_t start = 0;   // first frame of the segment in the clip
  int64_t frames = 0;  // segment length
  std::vector<Caption> captions;
};

struct Batch {
  torch::Tensor motion;               // [B, F, D] normalised features, zero past each length
  torch::Tensor valid;                // [B, F] bool, true for real frames
  std::vector<int64_t> lengths;       // B frame counts (F = the largest)
  std::vector<std::string> captions;  // B captions, one drawn per sample
  std::vector<std::string> ids;
  std::vector<size_t> items;            // B indices of the items drawn
  std::vector<size_t> caption_indices;  // B: which caption of its item each sample drew
};

class MotionDataset {
 public:
  // Throws IoError / FormatError naming the path when the directory, split list or statistics are
  // missing or malformed, and for a broken clip file under BrokenFilePolicy::fail. Under `skip`,
  // broken clips are left out and listed in problems().
  static MotionDataset load(const std::string& directory, const DatasetOptions& options = {});

  const DatasetFormat& format() const { return format_; }
  size_t size() const { return items_.size(); }
  const DatasetItem& item(size_t index) const { return items_.at(index); }
  const FloatArray& mean() const { return mean_; }    // (D,)
  const FloatArray& std_dev() const { return std_; }  // (D,)
  // "path: reason" for every clip file left out as broken.
  const std::vector<std::string>& problems() const { return problems_; }
  // Segments dropped by the length filter (not errors).
  size_t filtered_segments() const { return filtered_segments_; }
  // Every caption of every item, in item order (for building a vocabulary).
  std::vector<std::string> captions() const;

  // Batch number `step` of the stream for `seed`: the items of successive seeded permutations
  // (one per epoch, length-bucketed as kBucketBatches says), batch_size at a time, each with a random
  // caption and, where longer than
  // crop_frames, a random window; lengths rounded down to a multiple of kLengthUnit. A pure function
  // of (seed, step, batch_size), so resuming at a step reproduces the data order.
  Batch batch(uint64_t seed, int64_t step, int64_t batch_size) const;

  // The given items in the given order, each with a random caption and window as batch() draws
  // them; item i's draws depend only on (seed, i), so every grouping of the items into calls gives
  // the same samples (the evaluation protocol's one pass over a split).
  Batch gather(const std::vector<size_t>& items, uint64_t seed) const;

 private:
  // The samples of `chosen`, each drawing its window offset and its caption with draw(b, n), uniform in [0, n).
  Batch assemble(const std::vector<size_t>& chosen, const std::function<uint64_t(size_t, uint64_t)>& draw) const;
  int64_t drawn_length(size_t index) const;  // the item's length as batches draw it
  std::vector<size_t> epoch_order(uint64_t seed, uint64_t epoch, int64_t batch_size) const;

  DatasetFormat format_;
  FloatArray mean_, std_;
  std::vector<std::vector<float>> clips_;  // clip c: [F_c * D], normalised
  std::vector<int64_t> clip_frames_;
  std::vector<DatasetItem> items_;
  std::vector<std::string> problems_;
  size_t filtered_segments_ = 0;
};

}  // namespace flowmotion
