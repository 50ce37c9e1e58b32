#include "flowmotion/model/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "flowmotion/common/error.hpp"
#include "flowmotion/motion/npy.hpp"

namespace fs = std::filesystem;

namespace flowmotion {
namespace {

// Streams are seeded from (seed, purpose, index) so that permutations and per-batch draws never share
// a sequence.
enum class Stream : uint64_t { epoch_order = 1, batch_draws = 2, bucket_order = 3, item_draws = 4 };

std::mt19937_64 seeded(uint64_t seed, Stream stream, uint64_t index) {
  std::seed_seq sequence{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), static_cast<uint32_t>(stream),
                         static_cast<uint32_t>(index), static_cast<uint32_t>(index >> 32)};
  return std::mt19937_64(sequence);
}

// Uniform in [0, n) by modulo: the bias is below 2^-40 for n < 2^24, and unlike
// std::uniform_int_distribution the result is the same with every standard library.
uint64_t below(std::mt19937_64& rng, uint64_t n) { return rng() % n; }

template <typename T>
void shuffle(std::vector<T>& values, std::mt19937_64& rng) {
  for (size_t i = values.size(); i > 1; --i) std::swap(values[i - 1], values[below(rng, i)]);  // Fisher-Yates
}

std::vector<std::string> read_lines(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw IoError("cannot open " + path.string());
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

std::string trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  return text.substr(first, text.find_last_not_of(" \t") - first + 1);
}

FloatArray read_statistics(const fs::path& path, int64_t features) {
  FloatArray array = read_npy(path.string());
  if (array.ndim() != 1 || (features > 0 && array.dim(0) != features))
    throw FormatError(path.string() + ": expected shape (" + std::to_string(features) + ",), got " + array.shape_string());
  return array;
}

double parse_seconds(const std::string& field, const fs::path& path, size_t line) {
  const std::string value = trim(field);
  try {
    size_t used = 0;
    const double seconds = std::stod(value, &used);
    if (used != value.size()) throw std::invalid_argument(value);
    return std::isnan(seconds) ? 0.0 : seconds;  // the reference loader reads NaN as 0
  } catch (const std::exception&) {
    throw FormatError(path.string() + ":" + std::to_string(line) + ": bad time '" + value + "'");
  }
}

struct TimedCaption {
  Caption caption;
  double start = 0, end = 0;
};

// `caption#word/POS word/POS ...#start#end`, one a line; blank lines are ignored.
std::vector<TimedCaption> read_captions(const fs::path& path) {
  std::vector<TimedCaption> captions;
  const auto lines = read_lines(path);
  for (size_t n = 0; n < lines.size(); ++n) {
    if (trim(lines[n]).empty()) continue;
    std::vector<std::string> fields;
    std::stringstream stream(lines[n]);
    for (std::string field; std::getline(stream, field, '#');) fields.push_back(field);
    if (fields.size() != 4)
      throw FormatError(path.string() + ":" + std::to_string(n + 1) + ": expected caption#tokens#start#end, got " +
                        std::to_string(fields.size()) + " fields");
    TimedCaption timed;
    timed.caption.text = trim(fields[0]);
    if (timed.caption.text.empty()) throw FormatError(path.string() + ":" + std::to_string(n + 1) + ": empty caption");
    std::stringstream tokens(fields[1]);
    for (std::string token; tokens >> token;) {
      const size_t slash = token.find('/');
      timed.caption.words.push_back(token.substr(0, slash));
      timed.caption.tags.push_back(slash == std::string::npos ? "" : token.substr(slash + 1));
    }
    timed.start = parse_seconds(fields[2], path, n + 1);
    timed.end = parse_seconds(fields[3], path, n + 1);
    captions.push_back(std::move(timed));
  }
  if (captions.empty()) throw FormatError(path.string() + ": no caption");
  return captions;
}

// The clip's features, checked: (F, D), finite.
FloatArray read_clip(const fs::path& path, int64_t features) {
  FloatArray clip = read_npy(path.string());
  if (clip.ndim() != 2 || clip.dim(1) != features)
    throw FormatError(path.string() + ": expected shape (frames, " + std::to_string(features) + "), got " + clip.shape_string());
  for (size_t i = 0; i < clip.data.size(); ++i)
    if (!std::isfinite(clip.data[i]))
      throw FormatError(path.string() + ": non-finite value at frame " + std::to_string(i / static_cast<size_t>(features)));
  return clip;
}

}  // namespace

DatasetFormat DatasetFormat::humanml3d() { return {"humanml3d", 263, 20.0, 40, 199, 196}; }
DatasetFormat DatasetFormat::kit() { return {"kit", 251, 12.5, 24, 199, 196}; }

DatasetFormat DatasetFormat::for_width(int64_t features, const std::string& source) {
  for (const auto& format : {humanml3d(), kit()})
    if (format.features == features) return format;
  throw FormatError(source + ": " + std::to_string(features) + " features a frame is neither HumanML3D (263) nor KIT-ML (251)");
}

MotionDataset MotionDataset::load(const std::string& directory, const DatasetOptions& options) {
  const fs::path root(directory);
  if (!fs::is_directory(root)) throw IoError("dataset directory not found: " + directory);
  MotionDataset dataset;
  dataset.mean_ = read_statistics(root / "Mean.npy", 0);
  dataset.format_ = DatasetFormat::for_width(dataset.mean_.dim(0), (root / "Mean.npy").string());
  const int64_t D = dataset.format_.features;
  dataset.std_ = read_statistics(root / "Std.npy", D);
  for (int64_t k = 0; k < D; ++k)
    if (!(dataset.std_.data[static_cast<size_t>(k)] > 0.0f))
      throw FormatError((root / "Std.npy").string() + ": entry " + std::to_string(k) + " is not positive");

  const fs::path split = root / (options.split + ".txt");
  for (const std::string& line : read_lines(split)) {
    const std::string id = trim(line);
    if (id.empty()) continue;
    const fs::path motion_path = root / "new_joint_vecs" / (id + ".npy");
    const fs::path text_path = root / "texts" / (id + ".txt");
    FloatArray clip;
    std::vector<TimedCaption> captions;
    try {
      if (!fs::exists(motion_path)) throw IoError(motion_path.string() + ": missing motion file");
      if (!fs::exists(text_path)) throw IoError(text_path.string() + ": missing text file");
      clip = read_clip(motion_path, D);
      captions = read_captions(text_path);
    } catch (const std::runtime_error& error) {  // IoError and FormatError, both naming the path
      if (options.on_broken == BrokenFilePolicy::fail) throw;
      dataset.problems_.push_back(error.what());
      continue;
    }

    const int64_t frames = clip.dim(0);
    const size_t clip_index = dataset.clips_.size();
    auto in_range = [&](int64_t length) { return length >= dataset.format_.min_frames && length <= dataset.format_.max_frames; };
    DatasetItem whole{id, clip_index, 0, frames, {}};
    std::vector<DatasetItem> segments;
    for (auto& timed : captions) {
      if (timed.start == 0.0 && timed.end == 0.0) {
        whole.captions.push_back(std::move(timed.caption));
        continue;
      }
      const int64_t first = std::clamp<int64_t>(static_cast<int64_t>(timed.start * dataset.format_.fps), 0, frames);
      const int64_t last = std::clamp<int64_t>(static_cast<int64_t>(timed.end * dataset.format_.fps), 0, frames);
      if (!in_range(last - first)) {
        ++dataset.filtered_segments_;
        continue;
      }
      segments.push_back({id, clip_index, first, last - first, {std::move(timed.caption)}});
    }
    if (!whole.captions.empty()) {
      if (in_range(frames)) segments.insert(segments.begin(), std::move(whole));
      else ++dataset.filtered_segments_;
    }
    if (segments.empty()) continue;

    for (size_t i = 0; i < clip.data.size(); ++i) {
      const size_t k = i % static_cast<size_t>(D);
      clip.data[i] = (clip.data[i] - dataset.mean_.data[k]) / dataset.std_.data[k];
    }
    dataset.clips_.push_back(std::move(clip.data));
    dataset.clip_frames_.push_back(frames);
    for (auto& segment : segments) dataset.items_.push_back(std::move(segment));
  }
  return dataset;
}

std::vector<std::string> MotionDataset::captions() const {
  std::vector<std::string> all;
  for (const auto& item : items_)
    for (const auto& caption : item.captions) all.push_back(caption.text);
  return all;
}

int64_t MotionDataset::drawn_length(size_t index) const {
  return std::min(items_[index].frames, format_.crop_frames) / kLengthUnit * kLengthUnit;
}

std::vector<size_t> MotionDataset::epoch_order(uint64_t seed, uint64_t epoch, int64_t batch_size) const {
  std::vector<size_t> order(items_.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  auto rng = seeded(seed, Stream::epoch_order, epoch);
  shuffle(order, rng);
  auto bucket_rng = seeded(seed, Stream::bucket_order, epoch);
  const auto B = static_cast<size_t>(batch_size);
  const size_t chunk = B * static_cast<size_t>(kBucketBatches);
  for (size_t begin = 0; begin < order.size(); begin += chunk) {
    const auto first = order.begin() + static_cast<std::ptrdiff_t>(begin);
    const auto last = order.begin() + static_cast<std::ptrdiff_t>(std::min(begin + chunk, order.size()));
    std::stable_sort(first, last, [&](size_t a, size_t b) { return drawn_length(a) < drawn_length(b); });
    // Shuffle whole batches of the sorted chunk, so that lengths do not rise step by step.
    std::vector<std::vector<size_t>> batches;
    for (auto at = first; at < last; at += std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(B), last - at))
      batches.emplace_back(at, at + std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(B), last - at));
    shuffle(batches, bucket_rng);
    auto out = first;
    for (const auto& members : batches) out = std::copy(members.begin(), members.end(), out);
  }
  return order;
}

Batch MotionDataset::batch(uint64_t seed, int64_t step, int64_t batch_size) const {
  if (batch_size < 1) throw std::invalid_argument("batch size must be positive, got " + std::to_string(batch_size));
  if (step < 0) throw std::invalid_argument("batch step must be non-negative, got " + std::to_string(step));
  if (items_.empty()) throw std::invalid_argument("the dataset holds no item to batch");
  const auto n = static_cast<uint64_t>(items_.size());

  // Positions step*B .. step*B + B - 1 of the endless sequence of epoch orders.
  const uint64_t first = static_cast<uint64_t>(step) * static_cast<uint64_t>(batch_size);
  uint64_t cached_epoch = first / n;
  std::vector<size_t> order = epoch_order(seed, cached_epoch, batch_size);
  std::vector<size_t> chosen;
  for (int64_t b = 0; b < batch_size; ++b) {
    const uint64_t position = first + static_cast<uint64_t>(b);
    if (position / n != cached_epoch) {
      cached_epoch = position / n;
      order = epoch_order(seed, cached_epoch, batch_size);
    }
    chosen.push_back(order[position % n]);
  }
  auto rng = seeded(seed, Stream::batch_draws, static_cast<uint64_t>(step));
  return assemble(chosen, [&](size_t, uint64_t range) { return below(rng, range); });
}

Batch MotionDataset::gather(const std::vector<size_t>& items, uint64_t seed) const {
  if (items.empty()) throw std::invalid_argument("gather needs at least one item");
  std::vector<std::mt19937_64> rngs;
  for (size_t index : items) {
    if (index >= items_.size())
      throw std::invalid_argument("item " + std::to_string(index) + " is out of range (the dataset holds " +
                                  std::to_string(items_.size()) + ")");
    rngs.push_back(seeded(seed, Stream::item_draws, index));
  }
  return assemble(items, [&](size_t b, uint64_t range) { return below(rngs[b], range); });
}

Batch MotionDataset::assemble(const std::vector<size_t>& chosen, const std::function<uint64_t(size_t, uint64_t)>& draw) const {
  const int64_t D = format_.features;
  const auto batch_size = static_cast<int64_t>(chosen.size());
  Batch batch;
  std::vector<int64_t> starts;
  for (size_t b = 0; b < chosen.size(); ++b) {
    const DatasetItem& item = items_[chosen[b]];
    const int64_t length = drawn_length(chosen[b]);
    const auto offset = static_cast<int64_t>(draw(b, static_cast<uint64_t>(item.frames - length + 1)));
    const size_t caption = draw(b, item.captions.size());
    starts.push_back(item.start + offset);
    batch.lengths.push_back(length);
    batch.captions.push_back(item.captions[caption].text);
    batch.ids.push_back(item.id);
    batch.items.push_back(chosen[b]);
    batch.caption_indices.push_back(caption);
  }

  const int64_t frames = *std::max_element(batch.lengths.begin(), batch.lengths.end());
  batch.motion = torch::zeros({batch_size, frames, D});
  batch.valid = torch::zeros({batch_size, frames}, torch::kBool);
  float* out = batch.motion.data_ptr<float>();
  for (int64_t b = 0; b < batch_size; ++b) {
    const auto i = static_cast<size_t>(b);
    const auto& clip = clips_[items_[chosen[i]].clip];
    std::copy_n(clip.data() + starts[i] * D, batch.lengths[i] * D, out + b * frames * D);
    batch.valid[b].slice(0, 0, batch.lengths[i]).fill_(true);
  }
  return batch;
}

}  // namespace flowmotion
