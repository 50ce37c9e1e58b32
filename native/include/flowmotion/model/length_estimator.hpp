// How long a prompt's motion lasts, read from its words (Guo et al. 2022 also estimate a motion's
// length from its text): a ridge regression of the log length in frames on the frozen text encoder's
// sentence embedding e [E],
//   log F(e) = w . e + b,
//   (w, b) = argmin  sum_i (w . e_i + b - log F_i)^2 + ridge |w|^2     (b not penalised),
// solved in closed form on centred data: w = (Xc^T Xc + ridge I)^-1 Xc^T yc, b = mean(y) - mean(X) . w.
// Why: the generator counts repetitions and steps from the length it is given, not from the count
// words (models/README.md: at one fixed length "claps twice" and "claps six times" come out alike),
// so a prompt without a set duration needs the one its words imply, and each clause of a composed
// prompt its share of the motion.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <vector>

#include "flowmotion/model/dataset.hpp"
#include "flowmotion/model/text_encoder.hpp"

namespace flowmotion {

constexpr double kDefaultLengthRidge = 0.01;

struct LengthEstimator {
  torch::Tensor weights;  // [E] float32; undefined when the checkpoint has no estimator
  double bias = 0.0;

  bool fitted() const { return weights.defined(); }
  // embeddings [N, E] -> [N] estimated lengths in frames, exp(w . e + b), unrounded. Throws
  // std::logic_error when not fitted, std::invalid_argument for another width than the weights'.
  torch::Tensor frames(const torch::Tensor& embeddings) const;
};

// embeddings [N, E], frames [N] (> 0) with N >= 2. Throws std::invalid_argument for mismatched
// shapes, a length <= 0, or a negative or non-finite ridge.
LengthEstimator fit_length_estimator(const torch::Tensor& embeddings, const torch::Tensor& frames,
                                     double ridge = kDefaultLengthRidge);

// The captions a length estimator learns from: those of one action (split_into_clauses leaves them
// whole), each with its segment's length, so that the estimate is one clause's duration and a
// composed prompt's is the sum of its clauses'.
struct LengthExamples {
  std::vector<std::string> captions;
  std::vector<int64_t> frames;
};
LengthExamples single_action_captions(const MotionDataset& data);

// Embeds texts in batches (the encoder's warnings dropped: a dataset's own words are known).
torch::Tensor sentence_embeddings(TextEncoder& encoder, const std::vector<std::string>& texts);  // [N, E]

struct LengthScore {
  int64_t captions = 0;
  double r_squared = 0.0;            // of log frames
  double median_error_frames = 0.0;  // |estimate - true|
};
// embeddings [N, E] and their true lengths frames [N]. Throws std::invalid_argument for N = 0.
LengthScore score_length_estimator(const LengthEstimator& estimator, const torch::Tensor& embeddings,
                                   const torch::Tensor& frames);

struct LengthFitReport {
  LengthScore train, validation;  // validation.captions is 0 where the dataset has no val split
};
// Loads the generator checkpoint, fits its length estimator to the single-action captions of the
// dataset's train split (embedded by the checkpoint's own text encoder, which must have been trained
// on it), scores it on the val split, and writes a generation-only copy with the estimator to `out`
// (which may be `checkpoint`). Throws what load_checkpoint and MotionDataset::load throw, and
// std::invalid_argument when the dataset's features differ from the model's or the train split has
// fewer than 2 single-action captions.
LengthFitReport fit_checkpoint_lengths(const std::string& checkpoint, const std::string& data_dir, const std::string& out,
                                       double ridge = kDefaultLengthRidge);

}  // namespace flowmotion
