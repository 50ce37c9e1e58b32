#include "flowmotion/model/text_encoder.hpp"

#include <stdexcept>
#include <tuple>

#include "flowmotion/model/dataset.hpp"
#include "flowmotion/model/network.hpp"

namespace flowmotion {
namespace {

void require_positive(int64_t value, const char* name) {
  if (value < 1)
    throw std::invalid_argument(std::string("text encoder ") + name + " must be positive, got " + std::to_string(value));
}

torch::nn::TransformerEncoder transformer(const TextEncoderConfig& config) {
  auto layer = torch::nn::TransformerEncoderLayer(torch::nn::TransformerEncoderLayerOptions(config.width, config.heads)
                                                      .dim_feedforward(config.feedforward)
                                                      .dropout(config.dropout)
                                                      .activation(torch::kGELU));
  return torch::nn::TransformerEncoder(torch::nn::TransformerEncoderOptions(layer, config.layers));
}

// Symmetric InfoNCE over a batch of paired unit embeddings a, b: [B, E] -> scalar.
torch::Tensor symmetric_info_nce(const torch::Tensor& a, const torch::Tensor& b, double temperature) {
  const torch::Tensor logits = torch::matmul(a, b.t()) / temperature;  // [B, B]
  const torch::Tensor labels = torch::arange(a.size(0), torch::kLong);
  return 0.5 * (torch::nn::functional::cross_entropy(logits, labels) + torch::nn::functional::cross_entropy(logits.t(), labels));
}

// The pre-training motion encoder reads units of this many frames (Guo et al. 2022's unit length).
constexpr int64_t kMotionUnit = 4;
// The longest motion the pre-training motion encoder sees (the loader's crop, rounded up), in units.
constexpr int64_t kMotionEncoderUnits = 200 / kMotionUnit;

}  // namespace

void TextEncoderConfig::validate() const {
  require_positive(width, "width");
  require_positive(layers, "layers");
  require_positive(heads, "heads");
  require_positive(feedforward, "feedforward");
  require_positive(embedding, "embedding");
  require_positive(max_tokens, "max_tokens");
  if (width % heads != 0 || width % 2 != 0)
    throw std::invalid_argument("text encoder width " + std::to_string(width) + " must be even and a multiple of heads " +
                                std::to_string(heads));
  if (!(dropout >= 0.0 && dropout < 1.0)) throw std::invalid_argument("text encoder dropout must be in [0, 1)");
}

bool TextEncoderConfig::operator==(const TextEncoderConfig& other) const {
  return width == other.width && layers == other.layers && heads == other.heads && feedforward == other.feedforward &&
         embedding == other.embedding && max_tokens == other.max_tokens && dropout == other.dropout;
}

SequenceEncoderImpl::SequenceEncoderImpl(const TextEncoderConfig& config, int64_t max_length) {
  config.validate();
  encoder = register_module("encoder", transformer(config));
  projection = register_module("projection", torch::nn::Linear(config.width, config.embedding));
  positions_ = register_buffer("positions", sinusoidal_encoding(torch::arange(max_length), config.width));
}

torch::Tensor SequenceEncoderImpl::forward(const torch::Tensor& x, const torch::Tensor& valid) {
  return pool(contextual(x, valid), valid);
}

torch::Tensor SequenceEncoderImpl::contextual(const torch::Tensor& x, const torch::Tensor& valid) {
  const int64_t length = x.size(1);
  if (length > positions_.size(0))
    throw std::invalid_argument("sequence of " + std::to_string(length) + " exceeds the encoder's " +
                                std::to_string(positions_.size(0)));
  return encoder->forward((x + positions_.slice(0, 0, length).unsqueeze(0)).transpose(0, 1), {}, valid.logical_not())
      .transpose(0, 1);  // [B, L, w]
}

torch::Tensor SequenceEncoderImpl::pool(const torch::Tensor& contextual, const torch::Tensor& valid) {
  const torch::Tensor weights = valid.to(contextual.dtype()).unsqueeze(2);  // [B, L, 1]
  const torch::Tensor pooled = (contextual * weights).sum(1) / weights.sum(1).clamp_min(1.0);
  return torch::nn::functional::normalize(projection->forward(pooled), torch::nn::functional::NormalizeFuncOptions().dim(1));
}

TextTransformerImpl::TextTransformerImpl(int64_t vocabulary_size, const TextEncoderConfig& config) {
  embedding = register_module("embedding", torch::nn::Embedding(vocabulary_size, config.width));
  encoder = register_module("encoder", SequenceEncoder(config, config.max_tokens));
}

torch::Tensor TextTransformerImpl::forward(const torch::Tensor& ids, const torch::Tensor& valid) {
  return encoder->forward(embedding->forward(ids), valid);
}

std::pair<torch::Tensor, torch::Tensor> TextTransformerImpl::words_and_embedding(const torch::Tensor& ids,
                                                                                 const torch::Tensor& valid) {
  const torch::Tensor words = encoder->contextual(embedding->forward(ids), valid);  // [B, L, w]
  return {words * valid.unsqueeze(2).to(words.dtype()), encoder->pool(words, valid)};
}

MotionEncoderImpl::MotionEncoderImpl(int64_t motion_features, const TextEncoderConfig& config, int64_t max_units) {
  input = register_module("input", torch::nn::Linear(motion_features, config.width));
  encoder = register_module("encoder", SequenceEncoder(config, max_units));
}

torch::Tensor MotionEncoderImpl::forward(const torch::Tensor& motion, const torch::Tensor& valid) {
  // Mean of each kMotionUnit-frame unit: a quarter of the tokens, a sixteenth of the attention work.
  const int64_t B = motion.size(0), F = motion.size(1), D = motion.size(2);
  const int64_t units = (F + kMotionUnit - 1) / kMotionUnit, padding = units * kMotionUnit - F;
  namespace fn = torch::nn::functional;
  const torch::Tensor weights =
      fn::pad(valid.to(motion.dtype()), fn::PadFuncOptions({0, padding})).view({B, units, kMotionUnit, 1});  // [B, U, 4, 1]
  const torch::Tensor frames = fn::pad(motion, fn::PadFuncOptions({0, 0, 0, padding})).view({B, units, kMotionUnit, D});
  const torch::Tensor counts = weights.sum(2);                                         // [B, U, 1]
  const torch::Tensor unit_means = (frames * weights).sum(2) / counts.clamp_min(1.0);  // [B, U, D]
  return encoder->forward(input->forward(unit_means), counts.squeeze(2) > 0);
}

BuiltinTextEncoder::BuiltinTextEncoder(Vocabulary vocabulary, const TextEncoderConfig& config)
    : vocabulary_(std::move(vocabulary)), config_(config) {
  config_.validate();
  module_ = TextTransformer(static_cast<int64_t>(vocabulary_.size()), config_);
  module_->eval();
  for (auto& parameter : module_->parameters()) parameter.set_requires_grad(false);
}

std::pair<torch::Tensor, torch::Tensor> BuiltinTextEncoder::tokenize(const std::vector<std::string>& sentences,
                                                                     std::vector<std::string>* warnings) const {
  if (sentences.empty()) throw std::invalid_argument("no text to encode");
  std::vector<Tokens> tokens;
  size_t longest = 0;
  for (const auto& sentence : sentences) {
    tokens.push_back(vocabulary_.encode(sentence, static_cast<size_t>(config_.max_tokens)));
    longest = std::max(longest, tokens.back().ids.size());
    if (warnings) warnings->insert(warnings->end(), tokens.back().warnings.begin(), tokens.back().warnings.end());
  }
  const auto n = static_cast<int64_t>(sentences.size());
  torch::Tensor ids = torch::full({n, static_cast<int64_t>(longest)}, kPadToken, torch::kLong);
  torch::Tensor valid = torch::zeros({n, static_cast<int64_t>(longest)}, torch::kBool);
  for (int64_t i = 0; i < n; ++i) {
    const auto& row = tokens[static_cast<size_t>(i)].ids;
    const auto count = static_cast<int64_t>(row.size());
    ids[i].slice(0, 0, count).copy_(torch::tensor(row, torch::kLong));
    valid[i].slice(0, 0, count).fill_(true);
  }
  return {ids, valid};
}

TextEncoding BuiltinTextEncoder::encode(const std::vector<std::string>& sentences) {
  TextEncoding out;
  auto [ids, valid] = tokenize(sentences, &out.warnings);
  torch::NoGradGuard no_grad;
  module_->eval();
  std::tie(out.words, out.embeddings) = module_->words_and_embedding(ids, valid);
  out.word_valid = valid;
  return out;
}

std::vector<double> pretrain_text_encoder(BuiltinTextEncoder& text_encoder, const MotionDataset& dataset,
                                          const PretrainOptions& options,
                                          const std::function<bool(const PretrainProgress&)>& progress) {
  if (options.steps < 0 || options.batch_size < 2)
    throw std::invalid_argument("text pre-training needs steps >= 0 and a batch of at least 2");
  torch::manual_seed(options.seed);
  TextTransformer& text = text_encoder.module();
  MotionEncoder motion(dataset.format().features, text_encoder.config(), kMotionEncoderUnits);
  for (auto& parameter : text->parameters()) parameter.set_requires_grad(true);
  std::vector<torch::Tensor> parameters = text->parameters();
  for (const auto& parameter : motion->parameters()) parameters.push_back(parameter);
  torch::optim::AdamW optimizer(parameters, torch::optim::AdamWOptions(options.learning_rate));
  text->train();
  motion->train();

  std::vector<double> losses;
  for (int64_t step = 0; step < options.steps; ++step) {
    const Batch batch = dataset.batch(options.seed, step, options.batch_size);
    auto [ids, valid] = text_encoder.tokenize(batch.captions, nullptr);
    const torch::Tensor loss =
        symmetric_info_nce(text->forward(ids, valid), motion->forward(batch.motion, batch.valid), options.temperature);
    optimizer.zero_grad();
    loss.backward();
    optimizer.step();
    losses.push_back(loss.item<double>());
    if (progress && !progress({step + 1, options.steps, losses.back()})) break;
  }
  text->eval();
  for (auto& parameter : text->parameters()) parameter.set_requires_grad(false);
  return losses;
}

}  // namespace flowmotion
