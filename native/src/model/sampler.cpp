#include "flowmotion/sampler.hpp"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "flowmotion/prompt_clauses.hpp"
#include "flowmotion/temporal_filter.hpp"

namespace flowmotion {
namespace {

bool blank(const std::string& text) { return text.find_first_not_of(" \t\r\n") == std::string::npos; }

void require_prompts(const std::vector<std::string>& prompts) {
  if (prompts.empty()) throw std::invalid_argument("no prompt given");
  for (size_t i = 0; i < prompts.size(); ++i)
    if (blank(prompts[i])) throw std::invalid_argument("prompt " + std::to_string(i) + " is empty");
}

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

// Throws std::invalid_argument when the options' solver is for the other kind of checkpoint, when
// ddpm is asked for another number of steps than the schedule has, or a diffusion checkpoint for a
// time grid exponent.
void require_solver_fits(Objective objective, const SampleOptions& options, const diffusion::Schedule& schedule) {
  if (objective != Objective::diffusion) {
    if (!flow_solver(options.solver))
      throw std::invalid_argument("solver '" + options.solver + "' is for diffusion checkpoints; this checkpoint's "
                                  "objective is '" + objective_name(objective) + "': use euler, midpoint or heun");
    return;
  }
  if (options.time_exponent)
    throw std::invalid_argument("time_exponent shapes the time grid of flow checkpoints' solvers; this diffusion "
                                "checkpoint steps through its schedule (leave time_exponent unset)");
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

// One row of the batch: a window of sample `sample`, generated from text `text`.
struct Window {
  int64_t sample;
  size_t text;
  ClauseWindow frames;
};

// [N, F, D] per sample -> [R, W, D] per window, zero past each window's end (W: the longest window).
torch::Tensor windowed(const torch::Tensor& per_sample, const std::vector<Window>& windows, int64_t longest) {
  torch::Tensor out = torch::zeros({static_cast<int64_t>(windows.size()), longest, per_sample.size(2)});
  for (size_t r = 0; r < windows.size(); ++r) {
    const ClauseWindow& w = windows[r].frames;
    out[static_cast<int64_t>(r)].slice(0, 0, w.end - w.begin).copy_(per_sample[windows[r].sample].slice(0, w.begin, w.end));
  }
  return out;
}

// [R, W, D] per window -> [N, F, D] per sample: the windows cross-faded by their weights.
torch::Tensor joined(const torch::Tensor& per_window, const std::vector<Window>& windows, int64_t samples,
                     int64_t frames) {
  torch::Tensor out = torch::zeros({samples, frames, per_window.size(2)});
  for (size_t r = 0; r < windows.size(); ++r) {
    const ClauseWindow& w = windows[r].frames;
    out[windows[r].sample].slice(0, w.begin, w.end) +=
        torch::tensor(w.weight).unsqueeze(1) * per_window[static_cast<int64_t>(r)].slice(0, 0, w.end - w.begin);
  }
  return out;
}

}  // namespace

std::vector<ClauseWindow> clause_windows(int64_t frames, const std::vector<double>& shares, int64_t min_part) {
  if (frames < 1 || shares.empty()) throw std::invalid_argument("clause_windows: needs frames >= 1 and a share a clause");
  for (double share : shares)
    if (!(share > 0) || !std::isfinite(share)) throw std::invalid_argument("clause_windows: every share must be > 0");
  if (min_part < 0) throw std::invalid_argument("clause_windows: min_part must be >= 0");
  const size_t clauses = shares.size();
  // The parts in frames: proportional to the shares, those that would fall short of min_part fixed
  // at it and the rest of the motion shared again among the others, until none falls short.
  std::vector<double> parts(clauses);
  std::vector<bool> floored(clauses, false);
  const bool room = frames >= min_part * static_cast<int64_t>(clauses);
  for (bool changed = true; changed;) {
    changed = false;
    double free_share = 0.0, free_frames = static_cast<double>(frames);
    for (size_t j = 0; j < clauses; ++j) {
      if (floored[j]) free_frames -= static_cast<double>(min_part);
      else free_share += shares[j];
    }
    for (size_t j = 0; j < clauses; ++j) {
      parts[j] = floored[j] ? static_cast<double>(min_part) : shares[j] / free_share * free_frames;
      if (room && !floored[j] && parts[j] < static_cast<double>(min_part)) floored[j] = changed = true;
    }
  }
  std::vector<int64_t> cuts = {0};  // cuts[j]: where clause j's part begins
  double sum = 0.0;
  for (size_t j = 0; j + 1 < clauses; ++j) cuts.push_back(std::llround(sum += parts[j]));
  const int64_t J = kJoinFrames;
  // The later window's share across the cut at b: rising linearly over [b - J, b + J).
  const auto rising = [&](int64_t f, int64_t b) {
    return std::clamp((static_cast<double>(f - (b - J)) + 0.5) / (2.0 * J), 0.0, 1.0);
  };
  std::vector<ClauseWindow> windows;
  for (size_t j = 0; j < clauses; ++j) {
    ClauseWindow w;
    w.begin = j == 0 ? 0 : std::max<int64_t>(0, cuts[j] - J);
    w.end = j + 1 == clauses ? frames : std::min<int64_t>(frames, cuts[j + 1] + J);
    w.part_begin = cuts[j];
    w.part_end = j + 1 == clauses ? frames : cuts[j + 1];
    for (int64_t f = w.begin; f < w.end; ++f) {
      double share = 1.0;
      if (j > 0) share *= rising(f, cuts[j]);
      if (j + 1 < clauses) share *= 1.0 - rising(f, cuts[j + 1]);
      w.weight.push_back(static_cast<float>(share));
    }
    windows.push_back(std::move(w));
  }
  return windows;
}

std::vector<ClauseWindow> clause_windows(int64_t frames, size_t clauses) {
  if (clauses < 1) throw std::invalid_argument("clause_windows: needs frames >= 1 and clauses >= 1");
  return clause_windows(frames, std::vector<double>(clauses, 1.0));
}

void SampleOptions::validate() const {
  if (!flow_solver(solver) && !diffusion_solver(solver))
    throw std::invalid_argument("solver must be one of euler, midpoint, heun (flow checkpoints) or ddpm, ddim "
                                "(diffusion checkpoints); got '" + solver + "'");
  if (frames < 1) throw std::invalid_argument("frames must be at least 1, got " + std::to_string(frames));
  if (steps < 1) throw std::invalid_argument("steps must be at least 1, got " + std::to_string(steps));
  if (!(guidance >= 0)) throw std::invalid_argument("guidance must not be negative, got " + std::to_string(guidance));
  if (time_exponent && !(std::isfinite(*time_exponent) && *time_exponent > 0))
    throw std::invalid_argument("time_exponent must be a finite number > 0, got " + std::to_string(*time_exponent));
  if (per_prompt < 1) throw std::invalid_argument("n must be at least 1, got " + std::to_string(per_prompt));
  if (!std::isfinite(smoothing) || smoothing < 0)
    throw std::invalid_argument("smoothing must be a finite number of frames >= 0, got " + std::to_string(smoothing));
}

int64_t frames_for_seconds(double seconds, double fps) {
  if (!(seconds >= kMinSeconds && seconds <= kMaxSeconds))
    throw std::invalid_argument("seconds must be between " + seconds_text(kMinSeconds) + " and " +
                                seconds_text(kMaxSeconds) + ", got " + seconds_text(seconds));
  return std::llround(seconds * fps);
}

Sampler::Sampler(FlowModel model) : model_(std::move(model)) { model_.network->eval(); }

std::vector<int64_t> Sampler::estimated_frames(const std::vector<std::string>& prompts, bool compose) {
  require_prompts(prompts);
  if (!model_.length_estimator.fitted())
    throw std::logic_error("this checkpoint has no length estimator (flowmotion fit-lengths adds one)");
  torch::NoGradGuard no_grad;
  std::vector<std::string> texts;
  std::vector<size_t> prompt_of_text;
  for (size_t p = 0; p < prompts.size(); ++p)
    for (std::string& clause : compose ? split_into_clauses(prompts[p]) : std::vector<std::string>{prompts[p]}) {
      texts.push_back(std::move(clause));
      prompt_of_text.push_back(p);
    }
  const torch::Tensor clause_frames = model_.length_estimator.frames(model_.text_encoder->encode(texts).embeddings);
  std::vector<double> total(prompts.size(), 0.0);
  for (size_t t = 0; t < texts.size(); ++t) total[prompt_of_text[t]] += clause_frames[static_cast<int64_t>(t)].item<double>();
  const double fps = model_.config.fps;
  const int64_t shortest = std::llround(std::ceil(kMinSeconds * fps)),
                longest = std::min<int64_t>(model_.config.network.max_frames, std::llround(std::floor(kMaxSeconds * fps)));
  std::vector<int64_t> frames;
  for (double f : total) frames.push_back(std::clamp<int64_t>(std::llround(f), shortest, longest));
  return frames;
}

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
  require_prompts(prompts);
  const NetworkConfig& net = model_.config.network;
  if (options.frames > net.max_frames)
    throw std::invalid_argument("frames must be at most " + std::to_string(net.max_frames) + ", got " +
                                std::to_string(options.frames));
  torch::NoGradGuard no_grad;

  Samples out;
  const int64_t P = static_cast<int64_t>(prompts.size()), N = P * options.per_prompt, F = options.frames;
  const int64_t D = net.motion_features;
  // The texts to encode (each prompt's clauses), then the windows they are generated on.
  std::vector<std::string> texts;
  std::vector<size_t> first_text_of_prompt, clauses_of_prompt;
  const int64_t fewest_frames = std::llround(kMinClauseSeconds * model_.config.fps);
  for (int64_t p = 0; p < P; ++p) {
    const std::string& prompt = prompts[static_cast<size_t>(p)];
    std::vector<std::string> clauses = options.compose ? split_into_clauses(prompt) : std::vector<std::string>{prompt};
    if (clauses.size() > 1 && F < fewest_frames * static_cast<int64_t>(clauses.size())) {
      out.warnings.push_back("'" + prompt + "' names " + std::to_string(clauses.size()) +
                             " actions in a row, too many for " + seconds_text(static_cast<double>(F) / model_.config.fps) +
                             " s (each needs " + seconds_text(kMinClauseSeconds) + " s): generated as one");
      clauses = {prompt};
    }
    first_text_of_prompt.push_back(texts.size());
    clauses_of_prompt.push_back(clauses.size());
    texts.insert(texts.end(), clauses.begin(), clauses.end());
    for (int64_t m = 0; m < options.per_prompt; ++m) out.clauses.push_back(clauses);
  }
  TextEncoding encoded = model_.text_encoder->encode(texts);  // [T, E]
  const LengthEstimator& lengths = model_.length_estimator;
  const torch::Tensor clause_frames = lengths.fitted() ? lengths.frames(encoded.embeddings) : torch::Tensor();  // [T]
  std::vector<Window> windows;
  for (int64_t p = 0; p < P; ++p) {
    const size_t first = first_text_of_prompt[static_cast<size_t>(p)], count = clauses_of_prompt[static_cast<size_t>(p)];
    std::vector<double> shares(count, 1.0);
    if (lengths.fitted() && count > 1)
      for (size_t j = 0; j < count; ++j) shares[j] = clause_frames[static_cast<int64_t>(first + j)].item<double>();
    const std::vector<ClauseWindow> prompt_windows = clause_windows(F, shares, fewest_frames);
    std::vector<std::pair<int64_t, int64_t>> parts;
    for (const ClauseWindow& w : prompt_windows) parts.emplace_back(w.part_begin, w.part_end);
    for (int64_t m = 0; m < options.per_prompt; ++m) {
      size_t text = first;
      for (const ClauseWindow& w : prompt_windows) windows.push_back({p * options.per_prompt + m, text++, w});
      out.parts.push_back(parts);
    }
  }
  const int64_t R = static_cast<int64_t>(windows.size());
  int64_t W = 0;  // the longest window
  std::vector<int64_t> text_of_row, length_of_row;
  for (const Window& w : windows) {
    length_of_row.push_back(w.frames.end - w.frames.begin);
    W = std::max(W, length_of_row.back());
    text_of_row.push_back(static_cast<int64_t>(w.text));
  }
  // [R, W]: each window's own frames; the rest is padding.
  const torch::Tensor valid = torch::arange(W).unsqueeze(0) < torch::tensor(length_of_row, torch::kLong).unsqueeze(1);

  for (std::string& warning : encoded.warnings)  // once each: the clauses of a prompt repeat its subject
    if (std::find(out.warnings.begin(), out.warnings.end(), warning) == out.warnings.end())
      out.warnings.push_back(std::move(warning));
  const torch::Tensor rows = torch::tensor(text_of_row, torch::kLong);
  // Conditional rows first, then the empty condition (a zero embedding, no word): one batch of 2R.
  const torch::Tensor text = encoded.embeddings.index_select(0, rows);  // [R, E]
  const torch::Tensor both_text = torch::cat({text, torch::zeros_like(text)});
  const torch::Tensor words = encoded.words.index_select(0, rows);  // [R, L, W]
  const torch::Tensor both_words = torch::cat({words, torch::zeros_like(words)});
  const torch::Tensor word_valid = encoded.word_valid.index_select(0, rows);  // [R, L]
  const torch::Tensor both_word_valid = torch::cat({word_valid, torch::zeros_like(word_valid)});
  const torch::Tensor both_valid = torch::cat({valid, valid});  // [2R, W]
  const bool with_words = net.word_features > 0;

  // One generator per sample, so a sample's noise (x at the start, and DDPM's per-step noise) does not
  // depend on what it is batched with; its windows take their frames of it, so overlaps share noise.
  std::vector<at::Generator> generators;
  for (int64_t i = 0; i < N; ++i) {
    const uint64_t seed = options.seed + static_cast<uint64_t>(i);
    generators.push_back(at::detail::createCPUGenerator(seed));
    out.seeds.push_back(seed);
    out.prompts.push_back(prompts[static_cast<size_t>(i / options.per_prompt)]);
  }
  const diffusion::NoiseSource draw_noise = [&] {
    std::vector<torch::Tensor> per_sample;
    for (auto& generator : generators) per_sample.push_back(torch::randn({F, D}, generator, torch::kFloat32));
    return windowed(torch::stack(per_sample), windows, W);  // [R, W, D]
  };

  // The network's guided output at network time `time` in [0, 1].  x: [R, W, D] -> [R, W, D] float32.
  MotionTransformer& network_in_use = network(options.precision);
  const auto guided = [&](const torch::Tensor& x, double time) {
    const torch::Tensor x2 = torch::cat({x, x}), t2 = torch::full({2 * R}, time);
    const torch::Tensor both =
        (with_words ? network_in_use->forward(x2, t2, both_text, both_valid, both_words, both_word_valid)
                    : network_in_use->forward(x2, t2, both_text, both_valid))
            .to(torch::kFloat32);
    const torch::Tensor conditional = both.slice(0, 0, R), unconditional = both.slice(0, R);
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
      return target ? flow::velocity_from_target(g, x, torch::full({R}, t), s) : g;
    };
    const std::vector<double> grid = flow::time_grid(options.steps, options.time_exponent.value_or(kDefaultTimeExponent));
    motion = flow::integrate(field, start, grid, *flow_solver(options.solver), progress);
  }
  const torch::Tensor features =
      (joined(motion, windows, N, F) * model_.std_dev + model_.mean).contiguous();  // [N, F, D]
  out.features = gaussian_over_time(
      FloatArray({N, F, D}, std::vector<float>(features.data_ptr<float>(), features.data_ptr<float>() + features.numel())),
      options.smoothing, std::max<int64_t>(0, D - kContactFeatures));
  return out;
}

}  // namespace flowmotion
