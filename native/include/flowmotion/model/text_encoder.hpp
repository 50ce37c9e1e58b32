// The text encoder: sentence -> fixed-size embedding, frozen while the generator trains.
// The paper uses CLIP ViT-B/32, which cannot be had here; the built-in replacement is a small
// Transformer over the vocabulary of the training captions, pre-trained contrastively against a motion
// encoder (CLIP's symmetric InfoNCE over text-motion pairs, as in text-motion retrieval, Petrovich et
// al. 2023 "TMR"), then frozen. TextEncoder is the one interface the generator sees, so another model
// (e.g. a TorchScript export of CLIP) can implement it later.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "flowmotion/model/tokenizer.hpp"

namespace flowmotion {

class MotionDataset;

struct TextEncoding {
  torch::Tensor embeddings;           // [N, E] the sentence embedding, unit length
  torch::Tensor words;                // [N, L, W] contextual features of each word (zeros past the end)
  torch::Tensor word_valid;           // [N, L] bool, true for real words
  std::vector<std::string> warnings;  // unknown words, truncation
};

class TextEncoder {
 public:
  virtual ~TextEncoder() = default;
  virtual int64_t dim() const = 0;       // E
  virtual int64_t word_dim() const = 0;  // W
  // sentences: N non-empty texts -> their embeddings and word features, without gradients. Throws
  // std::invalid_argument for a text holding no word.
  virtual TextEncoding encode(const std::vector<std::string>& sentences) = 0;
};

struct TextEncoderConfig {
  int64_t width = 256;
  int64_t layers = 2;
  int64_t heads = 4;
  int64_t feedforward = 512;
  int64_t embedding = 512;  // E, CLIP's width
  int64_t max_tokens = 32;  // longer texts are truncated, with a warning
  double dropout = 0.1;
  void validate() const;
  bool operator==(const TextEncoderConfig& other) const;
};

// A Transformer over already-embedded sequences, mean-pooled over valid positions, projected to
// `output` and scaled to unit length.  x: [B, L, width], valid: [B, L] bool -> [B, output].
struct SequenceEncoderImpl : torch::nn::Module {
  SequenceEncoderImpl(const TextEncoderConfig& config, int64_t max_length);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& valid);
  // The Transformer's output at every position, before pooling: [B, L, width].
  torch::Tensor contextual(const torch::Tensor& x, const torch::Tensor& valid);
  // Pooled, projected, unit length: [B, L, width] -> [B, output].
  torch::Tensor pool(const torch::Tensor& contextual, const torch::Tensor& valid);

 private:
  torch::nn::TransformerEncoder encoder{nullptr};
  torch::nn::Linear projection{nullptr};
  torch::Tensor positions_;  // [max_length, width]
};
TORCH_MODULE(SequenceEncoder);

// ids: [B, L] token ids, valid: [B, L] -> [B, E].
struct TextTransformerImpl : torch::nn::Module {
  TextTransformerImpl(int64_t vocabulary_size, const TextEncoderConfig& config);
  torch::Tensor forward(const torch::Tensor& ids, const torch::Tensor& valid);
  // The per-word features and the sentence embedding of one pass: [B, L, width], [B, E].
  std::pair<torch::Tensor, torch::Tensor> words_and_embedding(const torch::Tensor& ids, const torch::Tensor& valid);

 private:
  torch::nn::Embedding embedding{nullptr};
  SequenceEncoder encoder{nullptr};
};
TORCH_MODULE(TextTransformer);

// The pre-training partner, over 4-frame units. motion: [B, F, D], valid: [B, F] -> [B, E].
struct MotionEncoderImpl : torch::nn::Module {
  MotionEncoderImpl(int64_t motion_features, const TextEncoderConfig& config, int64_t max_units);
  torch::Tensor forward(const torch::Tensor& motion, const torch::Tensor& valid);

 private:
  torch::nn::Linear input{nullptr};
  SequenceEncoder encoder{nullptr};
};
TORCH_MODULE(MotionEncoder);

class BuiltinTextEncoder : public TextEncoder {
 public:
  // Randomly initialised from the global LibTorch generator; frozen (eval mode, no gradients).
  BuiltinTextEncoder(Vocabulary vocabulary, const TextEncoderConfig& config);

  int64_t dim() const override { return config_.embedding; }
  // The Transformer's width: the word features are its contextual outputs, which the pre-training
  // shaped only through their mean, so the generator learns its own projection of them.
  int64_t word_dim() const override { return config_.width; }
  TextEncoding encode(const std::vector<std::string>& sentences) override;

  const Vocabulary& vocabulary() const { return vocabulary_; }
  const TextEncoderConfig& config() const { return config_; }
  TextTransformer& module() { return module_; }

  // Token ids of the sentences, padded.  -> ids [N, L] int64, valid [N, L] bool.
  std::pair<torch::Tensor, torch::Tensor> tokenize(const std::vector<std::string>& sentences,
                                                   std::vector<std::string>* warnings) const;

 private:
  Vocabulary vocabulary_;
  TextEncoderConfig config_;
  TextTransformer module_{nullptr};
};

struct PretrainOptions {
  int64_t steps = 2000;
  int64_t batch_size = 64;
  double learning_rate = 3e-4;
  double temperature = 0.07;  // CLIP's initial value
  uint64_t seed = 0;
};

struct PretrainProgress {
  int64_t step = 0;  // completed steps
  int64_t steps = 0;
  double loss = 0;
};

// Trains the text encoder and a fresh motion encoder on the dataset's (caption, motion) batches with
// the symmetric InfoNCE loss, then freezes the text encoder again. The callback may return false to
// stop early. Returns the loss of each step.
std::vector<double> pretrain_text_encoder(BuiltinTextEncoder& text_encoder, const MotionDataset& dataset,
                                          const PretrainOptions& options,
                                          const std::function<bool(const PretrainProgress&)>& progress = {});

}  // namespace flowmotion
