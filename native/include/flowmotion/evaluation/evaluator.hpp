// The evaluation protocol's text and motion encoders (Guo et al. 2022, "Generating Diverse and
// Natural 3D Human Motions from Text", their co-embedding evaluator), trained here from scratch:
//   text:   learned word embedding (vocabulary of the training captions' tagged words, unknown
//           words -> <unk>) concatenated with a one-hot of Guo's 15 part-of-speech categories,
//           a linear layer, a bidirectional GRU, its two final states -> MLP -> 512-d;
//   motion: the features without the 4 foot-contact channels -> a movement encoder of two
//           stride-2 1-D convolutions (one unit = 4 frames) -> a bidirectional GRU over the units,
//           its two final states -> MLP with LayerNorm -> 512-d.
// Both outputs are scaled to unit length, so Euclidean distances (which the protocol's metrics
// use) rank pairs as cosine similarity does. This model is the metric, not part of the generator:
// it shares no weights or code with text_encoder.hpp.
// Shapes: texts come as dataset Captions (tagged words); motions as [F, D] features in data units
// (not normalised: the evaluator normalises with the Mean/Std of the data it was trained on).
#pragma once

#include <torch/torch.h>

#include <array>
#include <cstdint>
#include <string>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "flowmotion/model/dataset.hpp"
#include "flowmotion/model/trainer.hpp"
#include "flowmotion/motion/array.hpp"

namespace flowmotion {

constexpr const char* kEvaluatorFormat = "flowmotion-evaluator";
constexpr int64_t kEvaluatorVersion = 1;
constexpr int64_t kMovementUnitFrames = 4;  // frames per movement unit (two stride-2 convolutions)

// Guo et al.'s part-of-speech categories: nine universal tags, five lists of words that matter
// for motion (locations, body parts, objects, actions, manners), and OTHER.
constexpr int64_t kPosCategories = 15;
// The category of a tagged word: its word list first, then its universal tag (VERB, NOUN, DET,
// ADP, NUM, AUX, PRON, ADJ, ADV; any other tag, e.g. CCONJ, PART, X, is OTHER).
int64_t pos_category(const std::string& word, const std::string& tag);
int64_t other_pos_category();

struct EvaluatorConfig {
  int64_t motion_features = 263;  // D, set from the data
  // Guo's sizes are 300 (GloVe), 512, 512 and 1024; these train in minutes on two CPU cores.
  int64_t word_embedding = 64;
  int64_t text_hidden = 64;
  int64_t movement_width = 64;
  int64_t motion_hidden = 64;
  int64_t embedding = 512;  // the shared space
  int64_t max_words = 20;   // Guo's max_text_len; longer captions are truncated
  double dropout = 0.2;     // in the movement encoder, as Guo's
  void validate() const;    // throws std::invalid_argument naming the field
  bool operator==(const EvaluatorConfig& other) const;
};

// Ids of the tagged words: <pad> 0, <unk> 1, <sos> 2, <eos> 3, then the words.
class EvaluatorVocabulary {
 public:
  static constexpr int64_t kPad = 0, kUnknown = 1, kStart = 2, kEnd = 3;
  // Every word of the captions (lower-cased), most frequent first, ties alphabetical.
  static EvaluatorVocabulary build(const std::vector<Caption>& captions);
  // Throws std::invalid_argument when the specials are not first or a word repeats.
  static EvaluatorVocabulary from_words(std::vector<std::string> words);
  int64_t id(const std::string& word) const;  // kUnknown for a word not in it
  const std::vector<std::string>& words() const { return words_; }
  size_t size() const { return words_.size(); }

 private:
  std::vector<std::string> words_;
  std::unordered_map<std::string, int64_t> ids_;
};

// ids, pos: [B, L] int64 (word ids, POS categories); lengths: [B] int64 (>= 1) -> [B, E] unit rows.
struct EvaluatorTextEncoderImpl : torch::nn::Module {
  EvaluatorTextEncoderImpl(int64_t vocabulary_size, const EvaluatorConfig& config);
  torch::Tensor forward(const torch::Tensor& ids, const torch::Tensor& pos, const torch::Tensor& lengths);

 private:
  torch::nn::Embedding words{nullptr};
  torch::nn::Linear input{nullptr};
  torch::nn::GRU gru{nullptr};
  torch::nn::Sequential output{nullptr};
};
TORCH_MODULE(EvaluatorTextEncoder);

// motion: [B, F, D] normalised features (zero past each length), lengths: [B] int64 frames
// (>= kMovementUnitFrames) -> [B, E] unit rows. Units past a motion's end are masked, so a motion's
// embedding does not depend on what it is batched with.
struct EvaluatorMotionEncoderImpl : torch::nn::Module {
  explicit EvaluatorMotionEncoderImpl(const EvaluatorConfig& config);
  torch::Tensor forward(const torch::Tensor& motion, const torch::Tensor& lengths);

 private:
  torch::nn::Conv1d first{nullptr}, second{nullptr};
  torch::nn::Dropout dropout{nullptr};
  torch::nn::Linear movement_output{nullptr};
  torch::nn::Linear input{nullptr};
  torch::nn::GRU gru{nullptr};
  torch::nn::Sequential output{nullptr};
};
TORCH_MODULE(EvaluatorMotionEncoder);

class Evaluator {
 public:
  // Fresh weights from the global LibTorch generator. mean, std_dev: [D].
  Evaluator(EvaluatorConfig config, EvaluatorVocabulary vocabulary, torch::Tensor mean, torch::Tensor std_dev);

  // Throws IoError when the file cannot be read, FormatError naming the path when it is not an
  // evaluator checkpoint (a truncated file included), was damaged since it was written (its digest,
  // checkpoint_archive.hpp), has another version, or a tensor whose name or shape differs from what
  // its configuration implies.
  static Evaluator load(const std::string& path);
  void save(const std::string& path) const;  // atomic; IoError naming the path

  // Without gradients, in evaluation mode, in chunks. Throws std::invalid_argument for a caption
  // without words, a motion whose shape is not [F >= 4, D] or that is not finite.
  torch::Tensor embed_texts(const std::vector<Caption>& captions);       // -> [N, E]
  torch::Tensor embed_motions(const std::vector<FloatArray>& features);  // [F_i, D] -> [N, E]

  // Token tensors of the captions: <sos> words <eos>, padded. -> ids, pos [N, L], lengths [N].
  std::tuple<torch::Tensor, torch::Tensor, torch::Tensor> tokenize(const std::vector<Caption>& captions) const;

  const EvaluatorConfig& config() const { return config_; }
  const EvaluatorVocabulary& vocabulary() const { return vocabulary_; }
  const torch::Tensor& mean() const { return mean_; }
  const torch::Tensor& std_dev() const { return std_; }
  EvaluatorTextEncoder& text_encoder() { return text_; }
  EvaluatorMotionEncoder& motion_encoder() { return motion_; }
  int64_t parameter_count() const;

 private:
  EvaluatorConfig config_;
  EvaluatorVocabulary vocabulary_;
  torch::Tensor mean_, std_;
  EvaluatorTextEncoder text_{nullptr};
  EvaluatorMotionEncoder motion_{nullptr};
};

struct EvaluatorTrainOptions {
  std::string data_dir;
  std::string out;         // evaluator checkpoint to write
  EvaluatorConfig config;  // motion_features is set from the data
  int64_t steps = 2000;
  int64_t batch_size = 64;
  double learning_rate = 1e-3;
  double temperature = 0.1;  // of the InfoNCE logits
  uint64_t seed = 0;
  int threads = 0;        // 0: every core
  void validate() const;  // throws std::invalid_argument naming the option
};

struct EvaluatorTrainResult {
  int64_t step = 0;
  bool cancelled = false;
  double last_loss = 0;
  std::string checkpoint;
  // R-precision top 1, 2, 3 (batches of 32) on the validation split, 0 and `validated` false when
  // it has fewer than 32 items or none.
  std::array<double, 3> validation_r_precision{};
  bool validated = false;
};

// Trains both encoders on the train split of data_dir with the symmetric InfoNCE loss (CLIP,
// Radford et al. 2021; as TMR, Petrovich et al. 2023, uses it for text-motion retrieval) instead of
// Guo's margin loss over one shifted negative a pair: every other pair of the batch is a negative,
// which learns faster on a CPU budget. Progress (phase "evaluator") after every step; cancellation
// stops after the current step and still writes the checkpoint.
EvaluatorTrainResult train_evaluator(const EvaluatorTrainOptions& options, const TrainControl& control = {});

}  // namespace flowmotion
