#include "flowmotion/sampler.hpp"

#include <ATen/CPUGeneratorImpl.h>

#include <cmath>
#include <optional>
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

template <typename Parse>
auto parsed_or_none(Parse parse, const std::string& name) -> std::optional<decltype(parse(name))> {
  try {
    return parse(name);
  } catch (const std::invalid_argument&) {
    return std::nullopt;
  }
}

std::optional<flow::Solver> flow_solver(const std::string& name) { return parsed_or_none(flow::parse_solver, name); }

std::optional<diffusion::Solver> diffusion_solver(const std::string& name) {
  return parsed_or_none(diffusion::parse_solver, name);
}

// Throws std::invalid_argument when the options' solver is for the other kind of checkpoint, or when
// ddpm is asked for another number of steps than the schedule has.
void require_solver_fits(Objective objective, const SampleOptions& options, const diffusion::Schedule& schedule) {
  if (objective != Objective::diffusion) {
    if (!flow_solver(options.solver))
      throw std::invalid_argument("solver '" + options.solver + "' is for diffusion checkpoints; this checkpoint's "
                                  "objective is '" + objective_name(objective) + "': use euler, midpoint or heun");
    return;
  }
  const std::optional<diffusion::Solver> solver = diffusion_solver(options.solver);
  if (!solver)
    throw std::invalid_argument("solver '" + options.solver +
                                "' is for flow checkpoints; this diffusion checkpoint samples with ddpm or ddim");
  if (*solver == diffusion::Solver::ddpm && options.steps != schedule.steps())
    throw std::invalid_argument("ddpm runs all " + std::to_string(schedule.steps()) +
                                " steps of the diffusion schedule, so steps must be " +
                                std::to_string(schedule.steps()) + ", got " + std::to_string(options.steps) +
                                " (ddim takes fewer)");
}

}  // namespace

void SampleOptions::validate() const {
  if (!flow_solver(solver) && !diffusion_solver(solver))
    throw std::invalid_argument("solver must be one of euler, midpoint, heun (flow checkpoints) or ddpm, ddim "
                                "(diffusion checkpoints); got '" + solver + "'");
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
  if (!bfloat16_network_) bfloat16_network_ = converted_copy(model_.network, torch::kBFloat16);
  return bfloat16_network_;
}

Samples Sampler::generate(const std::vector<std::string>& prompts, const SampleOptions& options,
                          const flow::StepCallback& progress) {
  options.validate();
  const bool diffusion_model = model_.config.objective == Objective::diffusion;
  const diffusion::Schedule schedule = diffusion::Schedule::cosine();
  require_solver_fits(model_.config.objective, options, schedule);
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
  // Conditional rows first, then the empty condition (a zero embedding, no word): one batch of 2N.
  const torch::Tensor text = encoded.embeddings.repeat_interleave(options.per_prompt, 0);  // [N, E]
  const torch::Tensor both_text = torch::cat({text, torch::zeros_like(text)});
  const torch::Tensor words = encoded.words.repeat_interleave(options.per_prompt, 0);  // [N, L, W]
  const torch::Tensor both_words = torch::cat({words, torch::zeros_like(words)});
  const torch::Tensor word_valid = encoded.word_valid.repeat_interleave(options.per_prompt, 0);  // [N, L]
  const torch::Tensor both_word_valid = torch::cat({word_valid, torch::zeros_like(word_valid)});
  const torch::Tensor both_valid = torch::ones({2 * N, F}, torch::kBool);
  const bool with_words = net.word_features > 0;

  // One generator per sample, so a sample's noise (x at the start, and DDPM's per-step noise) does not
  // depend on what it is batched with.
  std::vector<at::Generator> generators;
  for (int64_t i = 0; i < N; ++i) {
    const uint64_t seed = options.seed + static_cast<uint64_t>(i);
    generators.push_back(at::detail::createCPUGenerator(seed));
    out.seeds.push_back(seed);
    out.prompts.push_back(prompts[static_cast<size_t>(i / options.per_prompt)]);
  }
  const diffusion::NoiseSource draw_noise = [&] {
    std::vector<torch::Tensor> rows;
    for (auto& generator : generators) rows.push_back(torch::randn({F, D}, generator, torch::kFloat32));
    return torch::stack(rows);  // [N, F, D]
  };

  // The network's guided output at network time `time` in [0, 1].  x: [N, F, D] -> [N, F, D] float32.
  MotionTransformer& network_in_use = network(options.precision);
  const auto guided = [&](const torch::Tensor& x, double time) {
    const torch::Tensor x2 = torch::cat({x, x}), t2 = torch::full({2 * N}, time);
    const torch::Tensor both =
        (with_words ? network_in_use->forward(x2, t2, both_text, both_valid, both_words, both_word_valid)
                    : network_in_use->forward(x2, t2, both_text, both_valid))
            .to(torch::kFloat32);
    const torch::Tensor conditional = both.slice(0, 0, N), unconditional = both.slice(0, N);
    return unconditional + options.guidance * (conditional - unconditional);
  };

  const torch::Tensor start = draw_noise();
  torch::Tensor motion;
  if (diffusion_model) {
    const diffusion::CleanPredictor predict = [&](const torch::Tensor& x, int t) {
      return guided(x, schedule.network_time(t));
    };
    motion = *diffusion_solver(options.solver) == diffusion::Solver::ddpm
                 ? diffusion::sample_ddpm(schedule, predict, start, draw_noise, progress)
                 : diffusion::sample_ddim(schedule, predict, start, options.steps, progress);
  } else {
    const double s = model_.config.sigma_min;
    const bool target = model_.config.objective == Objective::target;
    const flow::VelocityField field = [&](const torch::Tensor& x, double t) {
      const torch::Tensor g = guided(x, t);
      return target ? flow::velocity_from_target(g, x, torch::full({N}, t), s) : g;
    };
    motion = flow::integrate(field, start, flow::uniform_grid(options.steps), *flow_solver(options.solver), progress);
  }
  const torch::Tensor features = (motion * model_.std_dev + model_.mean).contiguous();  // [N, F, D]
  out.features = FloatArray({N, F, D}, std::vector<float>(features.data_ptr<float>(),
                                                         features.data_ptr<float>() + features.numel()));
  return out;
}

}  // namespace flowmotion
