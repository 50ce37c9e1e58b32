#include "flowmotion/model/length_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "flowmotion/model/flow_model.hpp"
#include "flowmotion/model/prompt_clauses.hpp"

namespace flowmotion {
namespace {

constexpr int64_t kEmbeddingBatch = 256;

struct EmbeddedExamples {
  torch::Tensor embeddings;  // [N, E]
  torch::Tensor frames;      // [N] float32
};

EmbeddedExamples embedded(TextEncoder& encoder, const LengthExamples& examples) {
  return {sentence_embeddings(encoder, examples.captions), torch::tensor(examples.frames, torch::kLong).to(torch::kFloat32)};
}

}  // namespace

torch::Tensor LengthEstimator::frames(const torch::Tensor& embeddings) const {
  if (!fitted()) throw std::logic_error("this model has no length estimator (flowmotion fit-lengths adds one)");
  if (embeddings.dim() != 2 || embeddings.size(1) != weights.size(0))
    throw std::invalid_argument("length estimator: expected embeddings [N, " + std::to_string(weights.size(0)) + "]");
  return torch::exp(torch::mv(embeddings.to(torch::kFloat64), weights.to(torch::kFloat64)) + bias).to(torch::kFloat32);
}

LengthEstimator fit_length_estimator(const torch::Tensor& embeddings, const torch::Tensor& frames, double ridge) {
  if (embeddings.dim() != 2 || frames.dim() != 1 || frames.size(0) != embeddings.size(0) || embeddings.size(0) < 2)
    throw std::invalid_argument("fit_length_estimator: needs embeddings [N, E] and frames [N] with N >= 2");
  if (!std::isfinite(ridge) || ridge < 0)
    throw std::invalid_argument("fit_length_estimator: ridge must be a finite number >= 0, got " + std::to_string(ridge));
  const torch::Tensor y_all = frames.to(torch::kFloat64);
  if (!(y_all > 0).all().item<bool>()) throw std::invalid_argument("fit_length_estimator: every length must be > 0");
  torch::NoGradGuard no_grad;
  const torch::Tensor x = embeddings.to(torch::kFloat64), y = torch::log(y_all);  // [N, E], [N]
  const torch::Tensor x_mean = x.mean(0), y_mean = y.mean();
  const torch::Tensor xc = x - x_mean, yc = y - y_mean;
  const int64_t E = x.size(1);
  const torch::Tensor gram = torch::mm(xc.t(), xc) + ridge * torch::eye(E, torch::kFloat64);  // [E, E]
  const torch::Tensor w = torch::linalg::solve(gram, torch::mv(xc.t(), yc), true);            // [E]
  LengthEstimator estimator;
  estimator.weights = w.to(torch::kFloat32);
  estimator.bias = (y_mean - torch::dot(x_mean, w)).item<double>();
  return estimator;
}

LengthExamples single_action_captions(const MotionDataset& data) {
  LengthExamples examples;
  for (size_t i = 0; i < data.size(); ++i) {
    const DatasetItem& item = data.item(i);
    for (const Caption& caption : item.captions)
      if (split_into_clauses(caption.text).size() == 1) {
        examples.captions.push_back(caption.text);
        examples.frames.push_back(item.frames);
      }
  }
  return examples;
}

torch::Tensor sentence_embeddings(TextEncoder& encoder, const std::vector<std::string>& texts) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> parts;
  for (size_t begin = 0; begin < texts.size(); begin += kEmbeddingBatch) {
    const size_t end = std::min(texts.size(), begin + static_cast<size_t>(kEmbeddingBatch));
    parts.push_back(
        encoder.encode({texts.begin() + static_cast<std::ptrdiff_t>(begin), texts.begin() + static_cast<std::ptrdiff_t>(end)})
            .embeddings);
  }
  if (parts.empty()) return torch::zeros({0, encoder.dim()});
  return torch::cat(parts);
}

LengthScore score_length_estimator(const LengthEstimator& estimator, const torch::Tensor& embeddings,
                                   const torch::Tensor& frames) {
  if (frames.numel() == 0) throw std::invalid_argument("score_length_estimator: no captions to score");
  const torch::Tensor estimate = estimator.frames(embeddings).to(torch::kFloat64);
  const torch::Tensor truth = frames.to(torch::kFloat64);
  const torch::Tensor log_error = torch::log(estimate) - torch::log(truth);
  const torch::Tensor centred = torch::log(truth) - torch::log(truth).mean();
  LengthScore score;
  score.captions = frames.numel();
  const double spread = centred.pow(2).sum().item<double>();
  score.r_squared = spread > 0 ? 1.0 - log_error.pow(2).sum().item<double>() / spread : 0.0;
  score.median_error_frames = (estimate - truth).abs().median().item<double>();
  return score;
}

LengthFitReport fit_checkpoint_lengths(const std::string& checkpoint, const std::string& data_dir, const std::string& out,
                                       double ridge) {
  FlowModel model = load_checkpoint(checkpoint);
  const MotionDataset train = MotionDataset::load(data_dir, {"train"});
  if (train.format().features != model.config.network.motion_features)
    throw std::invalid_argument(data_dir + " has " + std::to_string(train.format().features) + " features a frame, " +
                                checkpoint + " generates " + std::to_string(model.config.network.motion_features));
  const LengthExamples examples = single_action_captions(train);
  if (examples.captions.size() < 2)
    throw std::invalid_argument(data_dir + ": the train split has fewer than 2 captions of one action to fit lengths to");
  TextEncoder& encoder = *model.text_encoder;
  const EmbeddedExamples train_set = embedded(encoder, examples);  // embedded once: fitted, then scored
  model.length_estimator = fit_length_estimator(train_set.embeddings, train_set.frames, ridge);
  LengthFitReport report;
  report.train = score_length_estimator(model.length_estimator, train_set.embeddings, train_set.frames);
  if (std::filesystem::exists(std::filesystem::path(data_dir) / "val.txt")) {
    const LengthExamples validation = single_action_captions(MotionDataset::load(data_dir, {"val"}));
    if (!validation.captions.empty()) {
      const EmbeddedExamples val_set = embedded(encoder, validation);
      report.validation = score_length_estimator(model.length_estimator, val_set.embeddings, val_set.frames);
    }
  }
  save_checkpoint(out, model);
  return report;
}

}  // namespace flowmotion
