#include "flowmotion/model/network.hpp"

#include <ATen/Parallel.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace flowmotion {
namespace {

// Continuous t in [0, 1] is stretched onto the range of diffusion step indices MDM's timestep
// embedding was designed for (1000 steps), so its sinusoid frequencies stay useful.
constexpr double kTimeScale = 1000.0;
// Guidance scales (a few units) are spread over a few hundred positions of their sinusoid likewise.
constexpr double kGuidanceScale = 100.0;
constexpr double kSinusoidBase = 10000.0;

void require_positive(int64_t value, const char* name) {
  if (value < 1) throw std::invalid_argument(std::string("network ") + name + " must be positive, got " + std::to_string(value));
}

// a b per batch entry: [N, n, k] x [N, k, m] -> [N, n, m]. Without gradients, float32 entries are
// shared out among the threads, one single-threaded BLAS product each: bmm hands each small product
// to all threads in turn, and their wake-ups cost more than the products (OpenBLAS's OpenMP build
// runs on one thread inside a parallel region). bfloat16's bmm is one oneDNN call already.
torch::Tensor batched_product(const torch::Tensor& a, const torch::Tensor& b) {
  if (torch::GradMode::is_enabled() || a.scalar_type() != torch::kFloat32) return torch::bmm(a, b);
  torch::Tensor out = torch::empty({a.size(0), a.size(1), b.size(2)}, a.options());
  at::parallel_for(0, a.size(0), 1, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      torch::Tensor entry = out[i];
      torch::mm_out(entry, a[i], b[i]);
    }
  });
  return out;
}

// norm(x). Without gradients a bfloat16 x is normalised in float32 and rounded back: LibTorch 1.13's
// bfloat16 layer norm is about ten times slower than its float32 one.
torch::Tensor layer_normalised(torch::nn::LayerNorm& norm, const torch::Tensor& x) {
  if (torch::GradMode::is_enabled() || x.scalar_type() != torch::kBFloat16) return norm->forward(x);
  return torch::layer_norm(x.to(torch::kFloat32), norm->options.normalized_shape(), norm->weight.to(torch::kFloat32),
                           norm->bias.to(torch::kFloat32), norm->options.eps())
      .to(x.scalar_type());
}

}  // namespace

Precision parse_precision(const std::string& name) {
  if (name == "float32") return Precision::float32;
  if (name == "bfloat16") return Precision::bfloat16;
  throw std::invalid_argument("precision must be float32 or bfloat16, got '" + name + "'");
}

torch::ScalarType scalar_type(Precision precision) {
  return precision == Precision::bfloat16 ? torch::kBFloat16 : torch::kFloat32;
}

torch::Tensor encode_with_mask(torch::nn::TransformerEncoder& encoder, const torch::Tensor& x, const torch::Tensor& mask,
                               int64_t heads) {
  namespace fn = torch::nn::functional;
  const int64_t S = x.size(0), B = x.size(1), d = x.size(2), head_width = d / heads;
  // [S, B, d] -> [B * heads, S, head_width], LibTorch's head layout.
  const auto split_heads = [&](const torch::Tensor& t) {
    return t.contiguous().view({S, B * heads, head_width}).transpose(0, 1);
  };
  torch::Tensor h = x;
  for (size_t i = 0; i < encoder->layers->size(); ++i) {
    auto& layer = *encoder->layers->ptr<torch::nn::TransformerEncoderLayerImpl>(i);
    auto& attention = *layer.self_attn;
    const bool training = layer.is_training();
    const std::vector<torch::Tensor> qkv =
        torch::linear(h, attention.in_proj_weight, attention.in_proj_bias).chunk(3, -1);  // 3 x [S, B, d]
    const torch::Tensor q = split_heads(qkv[0]) / std::sqrt(static_cast<double>(head_width));
    torch::Tensor logits = batched_product(q, split_heads(qkv[1]).transpose(1, 2));  // [B * heads, S, S]
    if (mask.defined()) logits = logits + mask;
    const torch::Tensor weights = fn::dropout(fn::softmax(logits, fn::SoftmaxFuncOptions(-1)),
                                              fn::DropoutFuncOptions().p(attention.options.dropout()).training(training));
    const torch::Tensor attended =
        attention.out_proj->forward(batched_product(weights, split_heads(qkv[2])).transpose(0, 1).contiguous().view({S, B, d}));
    h = layer_normalised(layer.norm1, h + layer.dropout1->forward(attended));
    const torch::Tensor fed = layer.linear2->forward(layer.dropout->forward(torch::gelu(layer.linear1->forward(h))));
    h = layer_normalised(layer.norm2, h + layer.dropout2->forward(fed));
  }
  return h;
}

torch::Tensor sinusoidal_encoding(const torch::Tensor& positions, int64_t width) {
  const auto options = positions.options().dtype(torch::kFloat32);
  const torch::Tensor frequencies =
      torch::exp(torch::arange(0, width, 2, options) * (-std::log(kSinusoidBase) / width));  // [d/2]
  const torch::Tensor angles = positions.to(torch::kFloat32).unsqueeze(1) * frequencies;     // [N, d/2]
  // Interleave: [N, d/2, 2] -> [N, d].
  return torch::stack({torch::sin(angles), torch::cos(angles)}, 2).reshape({positions.size(0), width});
}

NetworkConfig NetworkConfig::preset(const std::string& name) {
  NetworkConfig config;
  if (name == "paper") return config;
  if (name == "big") {
    config.heads = 16;
    config.feedforward = 2048;
    return config;
  }
  if (name == "cpu") {
    config.width = 256;
    config.layers = 4;
    return config;
  }
  throw std::invalid_argument("network preset must be one of paper, big, cpu; got '" + name + "'");
}

void NetworkConfig::validate() const {
  require_positive(motion_features, "motion_features");
  require_positive(text_features, "text_features");
  require_positive(width, "width");
  require_positive(layers, "layers");
  require_positive(heads, "heads");
  require_positive(feedforward, "feedforward");
  require_positive(max_frames, "max_frames");
  if (word_features < 0)
    throw std::invalid_argument("network word_features must be 0 (none) or positive, got " + std::to_string(word_features));
  if (width % heads != 0)
    throw std::invalid_argument("network width " + std::to_string(width) + " must be a multiple of heads " +
                                std::to_string(heads));
  if (guidance_input != 0 && guidance_input != 1)
    throw std::invalid_argument("network guidance_input must be 0 or 1, got " + std::to_string(guidance_input));
  if (width % 2 != 0)
    throw std::invalid_argument("network width must be even (sinusoidal encodings), got " + std::to_string(width));
  if (!(dropout >= 0.0 && dropout < 1.0))
    throw std::invalid_argument("network dropout must be in [0, 1), got " + std::to_string(dropout));
}

bool NetworkConfig::operator==(const NetworkConfig& other) const {
  return motion_features == other.motion_features && text_features == other.text_features &&
         word_features == other.word_features && width == other.width && layers == other.layers && heads == other.heads &&
         feedforward == other.feedforward && dropout == other.dropout && max_frames == other.max_frames &&
         guidance_input == other.guidance_input;
}

MotionTransformerImpl::MotionTransformerImpl(const NetworkConfig& config) : config_(config) {
  config_.validate();
  const int64_t d = config_.width;
  input_projection = register_module("input_projection", torch::nn::Linear(config_.motion_features, d));
  text_projection = register_module("text_projection", torch::nn::Linear(config_.text_features, d));
  if (config_.word_features > 0)
    word_projection = register_module("word_projection", torch::nn::Linear(config_.word_features, d));
  time_mlp =
      register_module("time_mlp", torch::nn::Sequential(torch::nn::Linear(d, d), torch::nn::SiLU(), torch::nn::Linear(d, d)));
  if (config_.guidance_input) {
    guidance_mlp = register_module("guidance_mlp",
                                   torch::nn::Sequential(torch::nn::Linear(d, d), torch::nn::SiLU(), torch::nn::Linear(d, d)));
    // A fresh guidance input adds nothing: a network warm-started from a guided one begins as its conditional pass.
    torch::NoGradGuard no_grad;
    for (auto& parameter : guidance_mlp[2]->parameters()) parameter.zero_();
  }
  input_dropout = register_module("input_dropout", torch::nn::Dropout(config_.dropout));
  auto layer = torch::nn::TransformerEncoderLayer(torch::nn::TransformerEncoderLayerOptions(d, config_.heads)
                                                      .dim_feedforward(config_.feedforward)
                                                      .dropout(config_.dropout)
                                                      .activation(torch::kGELU));
  encoder =
      register_module("encoder", torch::nn::TransformerEncoder(torch::nn::TransformerEncoderOptions(layer, config_.layers)));
  output_projection = register_module("output_projection", torch::nn::Linear(d, config_.motion_features));
  // Position 0 is the condition token, 1..F the frames.
  positions_ = register_buffer("positions", sinusoidal_encoding(torch::arange(config_.max_frames + 1), d));
}

torch::Tensor MotionTransformerImpl::embed_time(const torch::Tensor& t) {
  // The sinusoid of t * 1000 in float32 (bfloat16 would round t to 1/256), then the weights' type.
  return time_mlp->forward(
      sinusoidal_encoding(t.to(torch::kFloat32) * kTimeScale, config_.width).to(input_projection->weight.scalar_type()));
}

torch::Tensor MotionTransformerImpl::embed_guidance(const torch::Tensor& guidance) {
  return guidance_mlp->forward(sinusoidal_encoding(guidance.to(torch::kFloat32) * kGuidanceScale, config_.width)
                                   .to(input_projection->weight.scalar_type()));
}

void MotionTransformerImpl::check_condition_inputs(const torch::Tensor& text, const torch::Tensor& valid,
                                                   const torch::Tensor& words, const torch::Tensor& word_valid,
                                                   const torch::Tensor& guidance) const {
  if (text.dim() != 2 || text.size(1) != config_.text_features)
    throw std::invalid_argument("network text embedding must be [B, " + std::to_string(config_.text_features) + "]");
  const int64_t batch = text.size(0);
  if (valid.dim() != 2 || valid.size(0) != batch) throw std::invalid_argument("network mask must be [B, F]");
  if (valid.size(1) > config_.max_frames)
    throw std::invalid_argument("motion of " + std::to_string(valid.size(1)) + " frames exceeds the network's " +
                                std::to_string(config_.max_frames));
  const bool with_words = config_.word_features > 0;
  if (with_words != words.defined())
    throw std::invalid_argument(with_words ? "this network is conditioned on word features: pass words and word_valid"
                                           : "this network takes no word features");
  if (with_words &&
      (words.dim() != 3 || words.size(0) != batch || words.size(2) != config_.word_features || !word_valid.defined() ||
       word_valid.dim() != 2 || word_valid.size(0) != batch || word_valid.size(1) != words.size(1)))
    throw std::invalid_argument("network word features must be [B, L, " + std::to_string(config_.word_features) +
                                "] with a [B, L] mask");
  if (static_cast<bool>(config_.guidance_input) != guidance.defined())
    throw std::invalid_argument(config_.guidance_input ? "this network takes the guidance scale as an input: pass guidance [B]"
                                                       : "this network takes no guidance scale (guidance takes two passes)");
  if (guidance.defined() && (guidance.dim() != 1 || guidance.size(0) != batch))
    throw std::invalid_argument("network guidance scales must be [B]");
}

torch::Tensor MotionTransformerImpl::attention_mask(const torch::Tensor& valid, const torch::Tensor& word_valid) const {
  // The condition token is always attended to; padded frames and missing words never are.
  const int64_t batch = valid.size(0);
  std::vector<torch::Tensor> ignored_parts = {torch::zeros({batch, 1}, valid.options().dtype(torch::kBool))};
  if (config_.word_features > 0) ignored_parts.push_back(word_valid.to(torch::kBool).logical_not());
  ignored_parts.push_back(valid.logical_not());
  const torch::Tensor ignored = torch::cat(ignored_parts, 1);  // [B, S]
  if (!ignored.any().item<bool>()) return {};
  const int64_t S = ignored.size(1);
  return torch::zeros({batch, S}, torch::kFloat32)
      .masked_fill(ignored, -std::numeric_limits<float>::infinity())
      .to(input_projection->weight.scalar_type())
      .unsqueeze(1)
      .expand({batch, S, S})
      .repeat_interleave(config_.heads, 0);  // [B * heads, S, S]
}

NetworkCondition MotionTransformerImpl::condition(const torch::Tensor& text, const torch::Tensor& valid,
                                                  const torch::Tensor& words, const torch::Tensor& word_valid,
                                                  const torch::Tensor& guidance) {
  check_condition_inputs(text, valid, words, word_valid, guidance);
  // Inputs follow the weights' type, so a bfloat16 copy of the network computes in bfloat16.
  const auto dtype = input_projection->weight.scalar_type();
  NetworkCondition condition;
  condition.text = text_projection->forward(text.to(dtype));
  if (config_.word_features > 0) condition.words = word_projection->forward(words.to(dtype));
  condition.attention_mask = attention_mask(valid, word_valid);
  if (guidance.defined()) condition.guidance = embed_guidance(guidance);
  condition.frames = valid.size(1);
  return condition;
}

torch::Tensor MotionTransformerImpl::denoise(const torch::Tensor& x, const torch::Tensor& t, const NetworkCondition& condition) {
  const int64_t batch = condition.text.size(0), frames = condition.frames;
  if (x.dim() != 3 || x.size(0) != batch || x.size(1) != frames || x.size(2) != config_.motion_features)
    throw std::invalid_argument("network input must be [B, F, " + std::to_string(config_.motion_features) +
                                "], B and F those of its mask");
  if (t.dim() != 1 || t.size(0) != batch) throw std::invalid_argument("network times must be [B]");
  const auto dtype = input_projection->weight.scalar_type();
  torch::Tensor condition_token = condition.text + embed_time(t);  // [B, d]
  if (condition.guidance.defined()) condition_token = condition_token + condition.guidance;
  // Sequence: the condition token and the frames at positions 0..F; word tokens in between carry the
  // text encoder's own positions.
  const torch::Tensor frame_tokens =
      input_projection->forward(x.to(dtype)) + positions_.slice(0, 1, frames + 1).unsqueeze(0).to(dtype);  // [B, F, d]
  std::vector<torch::Tensor> parts = {(condition_token + positions_[0].to(dtype)).unsqueeze(1)};
  if (condition.words.defined()) parts.push_back(condition.words);  // [B, L, d]
  parts.push_back(frame_tokens);
  const torch::Tensor tokens = input_dropout->forward(torch::cat(parts, 1));  // [B, 1+L+F, d]
  const int64_t word_count = condition.words.defined() ? condition.words.size(1) : 0;
  // LibTorch's encoder is sequence-first: [S, B, d].
  const torch::Tensor encoded = encode_with_mask(encoder, tokens.transpose(0, 1), condition.attention_mask, config_.heads);
  return output_projection->forward(encoded.slice(0, 1 + word_count).transpose(0, 1));  // [B, F, D]
}

torch::Tensor MotionTransformerImpl::forward(const torch::Tensor& x, const torch::Tensor& t, const torch::Tensor& text,
                                             const torch::Tensor& valid, const torch::Tensor& words,
                                             const torch::Tensor& word_valid, const torch::Tensor& guidance) {
  return denoise(x, t, condition(text, valid, words, word_valid, guidance));
}

void copy_values(const std::vector<torch::Tensor>& from, const std::vector<torch::Tensor>& to) {
  if (from.size() != to.size()) throw std::invalid_argument("copy_values: lists of different lengths");
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < from.size(); ++i) to[i].copy_(from[i]);
}

MotionTransformer converted_copy(const MotionTransformer& source, torch::ScalarType type) {
  MotionTransformer copy(source->config());
  copy->to(type);
  copy_values(source->parameters(), copy->parameters());
  copy->train(source->is_training());
  return copy;
}

std::vector<std::string> copy_matching_parameters(const torch::nn::Module& from, torch::nn::Module& to) {
  const auto source = from.named_parameters();
  std::vector<std::string> not_copied;
  torch::NoGradGuard no_grad;
  for (auto& item : to.named_parameters()) {
    const torch::Tensor* match = source.find(item.key());
    if (match && match->sizes() == item.value().sizes()) item.value().copy_(*match);
    else not_copied.push_back(item.key());
  }
  return not_copied;
}

int64_t parameter_count(const torch::nn::Module& module) {
  int64_t count = 0;
  for (const auto& parameter : module.parameters())
    if (parameter.requires_grad()) count += parameter.numel();
  return count;
}

}  // namespace flowmotion
