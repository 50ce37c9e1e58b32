#include "flowmotion/sampler.hpp"

#include <ATen/CPUGeneratorImpl.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flowmotion {
namespace {

bool blank(const std::string& text) { return text.find_first_not_of(" \t\r\n") == std::string::npos; }

std::string seconds_text(double seconds) {
  std::ostringstream out;
  out << seconds;
  return out.str();
}

}  // namespace

void SampleOptions::validate() const {
  if (frames < 1) throw std::invalid_argument("frames must be at least 1, got " + std::to_string(frames));
  if (steps < 1) throw std::invalid_argument("steps must be at least 1, got " + std::to_string(steps));
  if (!(guidance >= 0)) throw std::invalid_argument("guidance must not be negative, got " + std::to_string(guidance));
  if (per_prompt < 1) throw std::invalid_argument("n must be at least 1, got " + std::to_string(per_prompt));
}

int64_t frames_for_seconds(double seconds, double fps) {
  if (!(seconds >= kMinSeconds && seconds <= kMaxSeconds))
    throw std::invalid_argument("seconds must be between " + seconds_text(kMinSeconds) + " and " +
                                seconds_text(kMaxSeconds) + ", got " + seconds_text(seconds));
  return std::llround(seconds * fps);
}

Sampler::Sampler(FlowModel model) : model_(std::move(model)) { model_.network->eval(); }

MotionTransformer& Sampler::network(Precision precision) {
  if (precision == Precision::float32) return model_.network;
  if (!bfloat16_network_) {
    bfloat16_network_ = MotionTransformer(model_.config.network);
    bfloat16_network_->to(torch::kBFloat16);
    copy_values(model_.network->parameters(), bfloat16_network_->parameters());
    bfloat16_network_->eval();
  }
  return bfloat16_network_;
}

Samples Sampler::generate(const std::vector<std::string>& prompts, const SampleOptions& options,
                          const flow::StepCallback& progress) {
  options.validate();
  if (prompts.empty()) throw std::invalid_argument("no prompt given");
  for (size_t i = 0; i < prompts.size(); ++i)
    if (blank(prompts[i])) throw std::invalid_argument("prompt " + std::to_string(i) + " is empty");
  const NetworkConfig& net = model_.config.network;
  if (options.frames > net.max_frames)
    throw std::invalid_argument("frames must be at most " + std::to_string(net.max_frames) + ", got " +
                                std::to_string(options.frames));
  torch::NoGradGuard no_grad;

  Samples out;
  TextEncoding encoded = model_.text_encoder->encode(prompts);  // [P, E]
  out.warnings = std::move(encoded.warnings);
  const int64_t P = static_cast<int64_t>(prompts.size()), N = P * options.per_prompt, F = options.frames;
  const int64_t D = net.motion_features;
  const torch::Tensor text = encoded.embeddings.repeat_interleave(options.per_prompt, 0);  // [N, E]
  // Conditional rows first, then the empty condition: one batch of 2N.
  const torch::Tensor both_text = torch::cat({text, torch::zeros_like(text)});
  const torch::Tensor both_valid = torch::ones({2 * N, F}, torch::kBool);

  std::vector<torch::Tensor> noise;
  for (int64_t i = 0; i < N; ++i) {
    const uint64_t seed = options.seed + static_cast<uint64_t>(i);
    auto generator = at::detail::createCPUGenerator(seed);
    noise.push_back(torch::randn({F, D}, generator, torch::kFloat32));
    out.seeds.push_back(seed);
    out.prompts.push_back(prompts[static_cast<size_t>(i / options.per_prompt)]);
  }

  const double s = model_.config.sigma_min;
  const bool target = model_.config.objective == Objective::target;
  MotionTransformer& network_in_use = network(options.precision);
  const flow::VelocityField field = [&](const torch::Tensor& x, double t) {
    const torch::Tensor times = torch::full({2 * N}, t);
    const torch::Tensor both =
        network_in_use->forward(torch::cat({x, x}), times, both_text, both_valid).to(torch::kFloat32);
    const torch::Tensor conditional = both.slice(0, 0, N), unconditional = both.slice(0, N);
    const torch::Tensor guided = unconditional + options.guidance * (conditional - unconditional);
    return target ? flow::velocity_from_target(guided, x, times.slice(0, 0, N), s) : guided;
  };
  const torch::Tensor motion =
      flow::integrate(field, torch::stack(noise), flow::uniform_grid(options.steps), options.solver, progress);
  const torch::Tensor features = (motion * model_.std_dev + model_.mean).contiguous();  // [N, F, D]
  out.features = FloatArray({N, F, D}, std::vector<float>(features.data_ptr<float>(),
                                                         features.data_ptr<float>() + features.numel()));
  return out;
}

}  // namespace flowmotion
