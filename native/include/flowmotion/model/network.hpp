// The generator network G(x_t, t, c): MDM's Transformer encoder (Tevet et al. 2023), as the FlowMotion
// paper uses it. Motion frames are projected to the model width d; a condition token (the projected text
// embedding plus a timestep embedding: sinusoid, then Linear-SiLU-Linear) is prepended; sinusoidal
// positional encoding; a post-norm Transformer encoder with GELU; a linear head back to the features.
// Padded frames are masked out of attention. The empty condition (for classifier-free guidance) is an
// all-zero text embedding, as in MDM.
// Optionally (word_features > 0) the text encoder's per-word features, projected to d, follow the
// condition token as further tokens that the frames attend to (MotionDiffuse, Zhang et al. 2022, also
// conditions on CLIP's per-token features): one pooled vector has to carry an ordered list of actions
// ("walks, then waves") in its geometry, while word tokens let attention find each action word.
// The empty condition then has no word at all.
// Optionally (guidance_input) the classifier-free guidance scale w is an input too, embedded like the
// time (sinusoid, then Linear-SiLU-Linear) and added to the condition token: a network distilled from a
// guided one (Meng et al. 2023, "On Distillation of Guided Diffusion Models") gives the guided output
// in one pass, without the empty condition's.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <vector>

namespace flowmotion {

// The guidance scales a network with a guidance input is distilled on (trainer.hpp; Meng et al. 2023's
// range, the sampler's default 2.5 inside it); a sampler asked for another warns that it extrapolates.
constexpr double kMinDistilledGuidance = 1.0;
constexpr double kMaxDistilledGuidance = 5.0;

// The arithmetic a network copy computes in. Weights are always kept and saved in float32.
enum class Precision { float32, bfloat16 };
Precision parse_precision(const std::string& name);  // "float32" or "bfloat16"
torch::ScalarType scalar_type(Precision precision);

// Hyperparameters: everything that fixes the weights' shapes and the function the network computes.
// Run-time settings (threads, batch size, ...) live elsewhere.
struct NetworkConfig {
  int64_t motion_features = 263;  // D: 263 for HumanML3D, 251 for KIT-ML
  int64_t text_features = 512;    // E: width of the text encoder's embedding
  int64_t word_features = 0;      // W: width of its per-word features; 0: the embedding alone (MDM)
  int64_t width = 512;            // d
  int64_t layers = 8;
  int64_t heads = 4;
  int64_t feedforward = 1024;
  double dropout = 0.1;
  int64_t max_frames = 1024;   // longest motion the positional encoding covers
  int64_t guidance_input = 0;  // 1: the guidance scale is an input (above); 0: guidance takes two passes

  // "paper" (d 512, 8 layers, 4 heads, ff 1024), "big" (d 512, 8 layers, 16 heads, ff 2048),
  // "cpu" (d 256, 4 layers, 4 heads, ff 1024). Feature widths keep their defaults.
  static NetworkConfig preset(const std::string& name);

  // Throws std::invalid_argument naming the field when a value is out of range (e.g. d not a
  // multiple of heads).
  void validate() const;

  bool operator==(const NetworkConfig& other) const;
};

// What a batch's conditions and frame masks contribute to every evaluation, the same at every solver
// step, so a sampler computes it once: the projected text embedding and words, and the attention mask.
// In the weights' floating type.
struct NetworkCondition {
  torch::Tensor text;            // [B, d] text_projection(text)
  torch::Tensor words;           // [B, L, d] word_projection(words); undefined without word features
  torch::Tensor attention_mask;  // [B * heads, S, S], S = 1 + L + F, added to the logits; undefined: none masked
  torch::Tensor guidance;        // [B, d] guidance_mlp(sinusoid(w)); undefined without guidance_input
  int64_t frames = 0;            // F
};

struct MotionTransformerImpl : torch::nn::Module {
  explicit MotionTransformerImpl(const NetworkConfig& config);

  // x: [B, F, D] noisy motion; t: [B] times in [0, 1]; text: [B, E] (zeros = empty condition);
  // valid: [B, F] bool, true for real frames; with word_features > 0 also words: [B, L, W] and
  // word_valid: [B, L] bool (no valid word = empty condition); with guidance_input also guidance: [B]
  // scales -> [B, F, D], in the weights' floating type (inputs are converted to it).
  // forward(x, t, ...) = denoise(x, t, condition(...)).
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& t, const torch::Tensor& text, const torch::Tensor& valid,
                        const torch::Tensor& words = {}, const torch::Tensor& word_valid = {},
                        const torch::Tensor& guidance = {});

  // The part of forward that does not depend on x or t; arguments as forward's. Throws
  // std::invalid_argument for shapes that do not fit the configuration or each other.
  NetworkCondition condition(const torch::Tensor& text, const torch::Tensor& valid, const torch::Tensor& words = {},
                             const torch::Tensor& word_valid = {}, const torch::Tensor& guidance = {});

  // The rest: x: [B, F, D], t: [B] with the B and F of `condition` -> [B, F, D].
  torch::Tensor denoise(const torch::Tensor& x, const torch::Tensor& t, const NetworkCondition& condition);

  const NetworkConfig& config() const { return config_; }

 private:
  // [B] times -> [B, d].
  torch::Tensor embed_time(const torch::Tensor& t);
  // [B] guidance scales -> [B, d].
  torch::Tensor embed_guidance(const torch::Tensor& guidance);
  // Throws std::invalid_argument unless text, valid, words, word_valid and guidance fit the configuration
  // and each other.
  void check_condition_inputs(const torch::Tensor& text, const torch::Tensor& valid, const torch::Tensor& words,
                              const torch::Tensor& word_valid, const torch::Tensor& guidance) const;
  // [B, F] frame mask and [B, L] word mask -> the additive [B * heads, S, S] mask; undefined when nothing is masked.
  torch::Tensor attention_mask(const torch::Tensor& valid, const torch::Tensor& word_valid) const;

  NetworkConfig config_;
  torch::nn::Linear input_projection{nullptr};  // D -> d
  torch::nn::Linear text_projection{nullptr};   // E -> d
  torch::nn::Linear word_projection{nullptr};   // W -> d, when word_features > 0
  torch::nn::Sequential time_mlp{nullptr};      // d -> d -> d
  torch::nn::Sequential guidance_mlp{nullptr};  // d -> d -> d, when guidance_input; its last layer starts at 0
  torch::nn::Dropout input_dropout{nullptr};
  torch::nn::TransformerEncoder encoder{nullptr};
  torch::nn::Linear output_projection{nullptr};  // d -> D
  torch::Tensor positions_;                      // [max_frames + 1, d] buffer, sinusoidal
};
TORCH_MODULE(MotionTransformer);

// LibTorch's post-norm Transformer encoder (its layers' own weights, GELU) computed with an additive
// attention mask per sample and head. LibTorch 1.13 takes only one [S, S] mask for the whole batch,
// and its key-padding mask has no bfloat16 kernel.  x: [S, B, d]; mask: [B * heads, S, S] added to the
// attention logits (-inf: not attended), or undefined -> [S, B, d]. Without gradients (generation) it
// computes the same function faster, on other kernels: float32's attention products spread over the
// threads by head, bfloat16's layer norms in float32.
torch::Tensor encode_with_mask(torch::nn::TransformerEncoder& encoder, const torch::Tensor& x, const torch::Tensor& mask,
                               int64_t heads);

// Transformer sinusoids (Vaswani et al. 2017): even channels sin(p w_k), odd channels cos(p w_k),
// w_k = 10000^(-2k/d).  positions: [N] -> [N, d] float32; d even.
torch::Tensor sinusoidal_encoding(const torch::Tensor& positions, int64_t width);

// to[i] = from[i] for matching lists of tensors (parameters of two copies of one network), converting
// the floating type where they differ; no gradient is recorded.
void copy_values(const std::vector<torch::Tensor>& from, const std::vector<torch::Tensor>& to);

// A new network of `source`'s configuration holding its values in `type`, in the same train/eval
// mode: the bfloat16 copy that training and sampling run their passes on, beside float32 weights.
MotionTransformer converted_copy(const MotionTransformer& source, torch::ScalarType type);

// Copies every parameter of `from` into the parameter of `to` with the same name and shape (a warm
// start from a related network); the others keep their values. Returns the names of `to`'s
// parameters that were not copied.
std::vector<std::string> copy_matching_parameters(const torch::nn::Module& from, torch::nn::Module& to);

// Number of trainable scalars.
int64_t parameter_count(const torch::nn::Module& module);

}  // namespace flowmotion
