#include "flowmotion/model/sampler.hpp"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "flowmotion/model/prompt_clauses.hpp"
#include "flowmotion/motion/body_parts.hpp"
#include "flowmotion/motion/skeleton.hpp"
#include "flowmotion/motion/temporal_filter.hpp"

namespace flowmotion {
namespace {

bool blank(const std::string& text) { return text.find_first_not_of(" \t\r\n") == std::string::npos; }

void require_prompts(const std::vector<std::string>& prompts) {
  if (prompts.empty()) throw std::invalid_argument("no prompt given");
  for (size_t i = 0; i < prompts.size(); ++i)
    if (blank(prompts[i])) throw std::invalid_argument("prompt " + std::to_string(i) + " is empty");
}

std::string number_text(double seconds) {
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
void require_solver_fits(Objective objective, const GenerationRequest& options, const diffusion::Schedule& schedule) {
  if (objective != Objective::diffusion) {
    if (!flow_solver(options.solver))
      throw std::invalid_argument("solver '" + options.solver +
                                  "' is for diffusion checkpoints; this checkpoint's "
                                  "objective is '" +
                                  objective_name(objective) + "': use euler, midpoint or heun");
    return;
  }
  if (options.time_exponent)
    throw std::invalid_argument(
        "time_exponent shapes the time grid of flow checkpoints' solvers; this diffusion "
        "checkpoint steps through its schedule (leave time_exponent unset)");
  const std::optional<diffusion::Solver> solver = diffusion_solver(options.solver);
  if (!solver)
    throw std::invalid_argument("solver '" + options.solver +
                                "' is for flow checkpoints; this diffusion checkpoint samples with ddpm or ddim");
  if (*solver == diffusion::Solver::ddpm && options.steps != schedule.steps())
    throw std::invalid_argument("ddpm runs all " + std::to_string(schedule.steps()) +
                                " steps of the diffusion schedule, so steps must be " + std::to_string(schedule.steps()) +
                                ", got " + std::to_string(options.steps) + " (ddim takes fewer)");
}

// The windows of a motion of `frames` frames whose parts begin at `cuts` (cuts[0] = 0, increasing):
// each window reaches kJoinFrames into its neighbours; across a cut the later window's share rises
// linearly and the earlier one's falls by as much, so the shares of every frame sum to 1.
std::vector<ClauseWindow> windows_at_cuts(int64_t frames, const std::vector<int64_t>& cuts) {
  const int64_t J = kJoinFrames;
  const size_t parts = cuts.size();
  // The later window's share across the cut at b: rising linearly over [b - J, b + J).
  const auto rising = [&](int64_t f, int64_t b) {
    return std::clamp((static_cast<double>(f - (b - J)) + 0.5) / (2.0 * J), 0.0, 1.0);
  };
  std::vector<ClauseWindow> windows;
  for (size_t j = 0; j < parts; ++j) {
    ClauseWindow w;
    w.begin = j == 0 ? 0 : std::max<int64_t>(0, cuts[j] - J);
    w.end = j + 1 == parts ? frames : std::min<int64_t>(frames, cuts[j + 1] + J);
    w.part_begin = cuts[j];
    w.part_end = j + 1 == parts ? frames : cuts[j + 1];
    for (int64_t f = w.begin; f < w.end; ++f) {
      double share = 1.0;
      if (j > 0) share *= rising(f, cuts[j]);
      if (j + 1 < parts) share *= 1.0 - rising(f, cuts[j + 1]);
      w.weight.push_back(static_cast<float>(share));
    }
    windows.push_back(std::move(w));
  }
  return windows;
}

// One row of the batch: a window of sample `sample`, generated from text `text` for layer `layer`
// (0: the motion's own prompt).
struct Row {
  int64_t sample;
  size_t layer;
  int64_t text;
  ClauseWindow frames;
};

// Per sample [F_i, D] (or per sample and layer) -> [R, W, D] per row, zero past each window's end
// (W: the longest window).
torch::Tensor windowed(const std::vector<std::vector<torch::Tensor>>& per_sample_layer, const std::vector<Row>& rows,
                       int64_t longest) {
  torch::Tensor out = torch::zeros({static_cast<int64_t>(rows.size()), longest, per_sample_layer.front().front().size(1)});
  for (size_t r = 0; r < rows.size(); ++r) {
    const ClauseWindow& w = rows[r].frames;
    const std::vector<torch::Tensor>& source = per_sample_layer[static_cast<size_t>(rows[r].sample)];
    out[static_cast<int64_t>(r)]
        .slice(0, 0, w.end - w.begin)
        .copy_(source[std::min(rows[r].layer, source.size() - 1)].slice(0, w.begin, w.end));
  }
  return out;
}

// How the layers of a motion are put together: each layer's feature mask ([D], summing to 1 over
// the layers) and, for the layers whose parts do not hold the root, its joints' local velocities
// re-based on the root's layer: every joint's velocity carries its root's, and a part from a standing
// prompt would otherwise tell a walking body to stop. spreads[l]: [3, D], 1 at (c, velocity c of each
// of its joints).
struct LayerMix {
  std::vector<torch::Tensor> masks;
  std::vector<torch::Tensor> spreads;
  int64_t root_velocity = 0;  // the first of the root's three local-velocity features
  size_t root_layer = 0;
};

// [R, W, D] per row -> per sample and layer [F_i, D]: each layer's windows cross-faded by their weights.
std::vector<std::vector<torch::Tensor>> joined(const torch::Tensor& per_row, const std::vector<Row>& rows,
                                               const std::vector<int64_t>& frames, size_t layers) {
  std::vector<std::vector<torch::Tensor>> per_layer(frames.size());
  for (size_t i = 0; i < frames.size(); ++i)
    for (size_t l = 0; l < layers; ++l) per_layer[i].push_back(torch::zeros({frames[i], per_row.size(2)}));
  for (size_t r = 0; r < rows.size(); ++r) {
    const ClauseWindow& w = rows[r].frames;
    per_layer[static_cast<size_t>(rows[r].sample)][rows[r].layer].slice(0, w.begin, w.end) +=
        torch::tensor(w.weight).unsqueeze(1) * per_row[static_cast<int64_t>(r)].slice(0, 0, w.end - w.begin);
  }
  return per_layer;
}

// One sample's layers [F, D] each -> the motion they make together, as `mix` says.
torch::Tensor mixed(const std::vector<torch::Tensor>& layers, const LayerMix& mix) {
  if (layers.size() == 1) return layers[0];
  const torch::Tensor root = layers[mix.root_layer].slice(1, mix.root_velocity, mix.root_velocity + 3);  // [F, 3]
  torch::Tensor out = torch::zeros_like(layers[0]);
  for (size_t l = 0; l < layers.size(); ++l) {
    out += layers[l] * mix.masks[l];
    if (l != mix.root_layer)
      out += torch::matmul(root - layers[l].slice(1, mix.root_velocity, mix.root_velocity + 3), mix.spreads[l]);
  }
  return out;
}

// The parts of one motion: where each begins and the text it is generated from.
// One clause's part of a motion: from frame `begin`, generated from texts[text] (what `clause` said);
// with an action at once (prompt_clauses.hpp), texts[alongside] on the plan's layer alongside_layer.
struct Part {
  int64_t begin;
  int64_t text;
  std::string clause;
  int64_t alongside = -1;
  size_t alongside_layer = 0;
};

// The most frames one window of the network takes: kMaxSeconds, or the network's max_frames.
int64_t window_frames(const FlowModel& model) {
  return std::min<int64_t>(model.config.network.max_frames, std::llround(std::floor(kMaxSeconds * model.config.fps)));
}

// What a request makes, decided before any noise is drawn: each motion's prompt, frames and parts (a
// clause each, a timeline's segments' clauses in a row), the texts encoded in one pass (every clause,
// the whole prompt that stands for them where the motion is too short to compose, then the layers'
// prompts, then the actions at once of the clauses that hold two) and what the planning warns of.
struct Plan {
  struct Motion {
    std::string prompt;
    int64_t frames = 0;
    std::vector<Part> parts;
  };
  std::vector<Motion> motions;
  std::vector<std::string> texts;
  int64_t first_layer_text = 0;
  // The body parts of the layers that clauses of two actions at once make, after the request's own.
  std::vector<std::vector<std::string>> alongside_parts;
  TextEncoding encoded;
  std::vector<std::string> warnings;
};

Plan plan_request(const GenerationRequest& request, const FlowModel& model) {
  Plan plan;
  const NetworkConfig& net = model.config.network;
  const double fps = model.config.fps;
  const int64_t fewest_frames = std::llround(kMinClauseSeconds * fps);
  const int64_t longest_window = window_frames(model);
  const Constraints& constraints = request.constraints;
  // The motions to make: a prompt each, or the timeline as one, with the pieces of text each is
  // made of (a prompt's clauses; each segment's clauses) and the frames each piece starts at.
  struct Piece {
    std::string prompt;
    std::vector<std::string> clauses;  // as written
    int64_t begin = 0, frames = 0;     // frames 0: the prompt's duration, decided below
    int64_t first_text = 0;            // texts[first_text ..]: the clauses, then (several) the whole prompt
    // Per clause: its two actions at once (generated: the whole body's), the second's text and layer.
    std::vector<std::optional<SimultaneousActions>> at_once;
    std::vector<int64_t> alongside_text;
    std::vector<size_t> alongside_layer;
  };
  struct Motion {
    std::string prompt;
    std::vector<Piece> pieces;
    int64_t frames = 0;
  };
  std::vector<Motion> motions;
  const auto piece_of = [&](const std::string& prompt, int64_t begin, int64_t frames) {
    Piece piece{prompt, request.compose ? split_into_clauses(prompt) : std::vector<std::string>{prompt}, begin, frames, 0};
    // Actions at once are layered; a request's own layers leave its clauses whole.
    for (const std::string& clause : piece.clauses)
      piece.at_once.push_back(request.compose && request.layers.empty() ? split_simultaneous(clause) : std::nullopt);
    return piece;
  };
  if (request.timeline.empty()) {
    for (const std::string& prompt : request.prompts) motions.push_back({prompt, {piece_of(prompt, 0, 0)}, 0});
  } else {
    Motion timeline;
    for (const TimelineSegment& segment : request.timeline) {
      const int64_t frames = std::llround(segment.seconds * fps);
      timeline.pieces.push_back(piece_of(segment.prompt, timeline.frames, frames));
      timeline.prompt += (timeline.prompt.empty() ? "" : " | ") + segment.prompt;
      timeline.frames += frames;
    }
    motions.push_back(std::move(timeline));
  }
  // One text-encoding pass: every clause (and the whole prompt, in case its motion is too short to
  // compose), then every layer's prompt.
  std::vector<std::string>& texts = plan.texts;
  for (Motion& m : motions)
    for (Piece& piece : m.pieces) {
      piece.first_text = static_cast<int64_t>(texts.size());
      for (size_t j = 0; j < piece.clauses.size(); ++j)
        texts.push_back(piece.at_once[j] ? piece.at_once[j]->whole_body : piece.clauses[j]);
      if (piece.clauses.size() > 1) texts.push_back(piece.prompt);
    }
  plan.first_layer_text = static_cast<int64_t>(texts.size());
  for (const Layer& layer : request.layers) texts.push_back(layer.prompt);
  for (Motion& m : motions)
    for (Piece& piece : m.pieces)
      for (const std::optional<SimultaneousActions>& at_once : piece.at_once) {
        piece.alongside_text.push_back(at_once ? static_cast<int64_t>(texts.size()) : -1);
        size_t layer = 0;
        if (at_once) {
          texts.push_back(at_once->alongside);
          auto& known = plan.alongside_parts;
          layer = static_cast<size_t>(std::find(known.begin(), known.end(), at_once->parts) - known.begin());
          if (layer == known.size()) known.push_back(at_once->parts);
        }
        piece.alongside_layer.push_back(layer);
      }
  plan.encoded = model.text_encoder->encode(texts);  // [T, E]
  const TextEncoding& encoded = plan.encoded;
  const LengthEstimator& lengths = model.length_estimator;
  std::vector<double> text_frames(texts.size(), 0.0);  // each text's estimated duration in frames
  if (lengths.fitted()) {
    const torch::Tensor estimated = lengths.frames(encoded.embeddings).to(torch::kDouble).contiguous();  // [T]
    text_frames.assign(estimated.data_ptr<double>(), estimated.data_ptr<double>() + estimated.numel());
  }

  // Durations.
  const int64_t shortest = std::llround(std::ceil(kMinSeconds * fps));
  int64_t reach = 0;  // the last frame a constraint names, + 1
  for (const JointKey& key : constraints.keyframes) reach = std::max(reach, key.frame + 1);
  for (const PathPoint& point : constraints.path)
    if (point.frame) reach = std::max<int64_t>(reach, static_cast<int64_t>(std::ceil(*point.frame)) + 1);
  const int64_t start_frames = constraints.start_features ? constraints.start_features->dim(0)
                               : constraints.start_joints ? constraints.start_joints->dim(0)
                                                          : 0;
  if (request.timeline.empty())
    for (size_t p = 0; p < motions.size(); ++p) {
      Motion& m = motions[p];
      Piece& piece = m.pieces[0];
      if (!request.frames.empty()) m.frames = request.frames[request.frames.size() == 1 ? 0 : p];
      else if (request.seconds) m.frames = frames_for_seconds(*request.seconds, fps);
      else if (constraints.keep_features) m.frames = constraints.keep_features->dim(0);
      else {
        double estimate = 0.0;
        for (size_t c = 0; c < piece.clauses.size(); ++c) estimate += text_frames[static_cast<size_t>(piece.first_text) + c];
        m.frames = lengths.fitted() ? std::clamp<int64_t>(std::llround(estimate), shortest, longest_window)
                                    : frames_for_seconds(kFallbackSeconds, fps);
        m.frames = std::max(std::min(m.frames + std::max<int64_t>(0, start_frames - 1), longest_window), reach);
      }
      if (m.frames > net.max_frames)
        throw std::invalid_argument("frames must be at most " + std::to_string(net.max_frames) + ", got " +
                                    std::to_string(m.frames) + " (a timeline makes longer motions)");
      piece.frames = m.frames;
    }

  // Each motion's parts: a clause each, in proportion to the clauses' estimated durations.
  for (Motion& m : motions) {
    std::vector<Part> parts;
    for (const Piece& piece : m.pieces) {
      const size_t count = piece.clauses.size();
      if (count > 1 && piece.frames < fewest_frames * static_cast<int64_t>(count)) {
        plan.warnings.push_back("'" + piece.prompt + "' names " + std::to_string(count) + " actions in a row, too many for " +
                                number_text(static_cast<double>(piece.frames) / fps) + " s (each needs " +
                                number_text(kMinClauseSeconds) + " s): generated as one");
        parts.push_back({piece.begin, piece.first_text + static_cast<int64_t>(count), piece.prompt});
        continue;
      }
      std::vector<double> shares(count, 1.0);
      if (lengths.fitted() && count > 1)
        for (size_t j = 0; j < count; ++j) shares[j] = text_frames[static_cast<size_t>(piece.first_text) + j];
      const std::vector<ClauseWindow> windows = clause_windows(piece.frames, shares, fewest_frames);
      for (size_t j = 0; j < count; ++j)
        parts.push_back({piece.begin + windows[j].part_begin, piece.first_text + static_cast<int64_t>(j), piece.clauses[j],
                         piece.alongside_text[j], piece.alongside_layer[j]});
    }
    plan.motions.push_back({m.prompt, m.frames, std::move(parts)});
  }
  return plan;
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
  return windows_at_cuts(frames, cuts);
}

std::vector<ClauseWindow> clause_windows(int64_t frames, size_t clauses) {
  if (clauses < 1) throw std::invalid_argument("clause_windows: needs frames >= 1 and clauses >= 1");
  return clause_windows(frames, std::vector<double>(clauses, 1.0));
}

void GenerationRequest::validate() const {
  if (!flow_solver(solver) && !diffusion_solver(solver))
    throw std::invalid_argument(
        "solver must be one of euler, midpoint, heun (flow checkpoints) or ddpm, ddim "
        "(diffusion checkpoints); got '" +
        solver + "'");
  if (steps < 1) throw std::invalid_argument("steps must be at least 1, got " + std::to_string(steps));
  if (!(guidance >= 0)) throw std::invalid_argument("guidance must not be negative, got " + std::to_string(guidance));
  if (time_exponent && !(std::isfinite(*time_exponent) && *time_exponent > 0))
    throw std::invalid_argument("time_exponent must be a finite number > 0, got " + std::to_string(*time_exponent));
  if (per_prompt < 1) throw std::invalid_argument("n must be at least 1, got " + std::to_string(per_prompt));
  if (!std::isfinite(smoothing) || smoothing < 0)
    throw std::invalid_argument("smoothing must be a finite number of frames >= 0, got " + std::to_string(smoothing));
  if (!timeline.empty()) {
    if (!prompts.empty()) throw std::invalid_argument("give prompts or a timeline, not both");
    if (!frames.empty() || seconds)
      throw std::invalid_argument("a timeline's segments set its duration: give no frames or seconds");
    if (constraints.loop)
      throw std::invalid_argument("a timeline cannot loop: loop one prompt, or chain the timeline's end into its start");
    double total = 0.0;
    for (size_t i = 0; i < timeline.size(); ++i) {
      if (blank(timeline[i].prompt)) throw std::invalid_argument("timeline segment " + std::to_string(i) + "'s prompt is empty");
      if (!(timeline[i].seconds >= kMinSeconds) || !std::isfinite(timeline[i].seconds))
        throw std::invalid_argument("timeline segment " + std::to_string(i) + " lasts " + number_text(timeline[i].seconds) +
                                    " s; each needs at least " + number_text(kMinSeconds) + " s");
      total += timeline[i].seconds;
    }
    if (total > kMaxTimelineSeconds + 1e-9)
      throw std::invalid_argument("the timeline lasts " + number_text(total) + " s, more than the " +
                                  number_text(kMaxTimelineSeconds) + " s one generation takes");
  } else {
    require_prompts(prompts);
    if (frames.size() > 1 && frames.size() != prompts.size())
      throw std::invalid_argument("frames gives " + std::to_string(frames.size()) + " lengths for " +
                                  std::to_string(prompts.size()) + " prompts (give one for all, or one each)");
    for (int64_t f : frames)
      if (f < 1) throw std::invalid_argument("frames must be at least 1, got " + std::to_string(f));
    if (!frames.empty() && seconds) throw std::invalid_argument("give frames or seconds, not both");
  }
  std::vector<std::string> claimed(64);
  for (size_t l = 0; l < layers.size(); ++l) {
    const std::string name = "layer " + std::to_string(l) + " ('" + layers[l].prompt + "')";
    if (blank(layers[l].prompt)) throw std::invalid_argument("layer " + std::to_string(l) + "'s prompt is empty");
    if (layers[l].parts.empty()) throw std::invalid_argument(name + " names no body part");
    for (const std::string& part : layers[l].parts)
      for (int j : body_part_joints(part, humanml3d_skeleton())) {
        std::string& owner = claimed[static_cast<size_t>(j)];
        if (!owner.empty())
          throw std::invalid_argument(name + " claims joint " + humanml3d_skeleton().joint_names[static_cast<size_t>(j)] +
                                      " (part '" + part + "'), which " + owner + " claims already");
        owner = name;
      }
  }
}

int64_t frames_for_seconds(double seconds, double fps) {
  if (!(seconds >= kMinSeconds && seconds <= kMaxSeconds))
    throw std::invalid_argument("seconds must be between " + number_text(kMinSeconds) + " and " + number_text(kMaxSeconds) +
                                ", got " + number_text(seconds));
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
  const int64_t shortest = std::llround(std::ceil(kMinSeconds * fps)), longest = window_frames(model_);
  std::vector<int64_t> frames;
  for (double f : total) frames.push_back(std::clamp<int64_t>(std::llround(f), shortest, longest));
  return frames;
}

MotionTransformer& Sampler::network(Precision precision) {
  if (precision == Precision::float32) return model_.network;
  const std::lock_guard<std::mutex> making(*bfloat16_made_);
  if (!bfloat16_network_) bfloat16_network_ = converted_copy(model_.network, torch::kBFloat16);
  return bfloat16_network_;
}

double Sampler::fastest_speed() const {
  const FeatureLayout& l = skeleton_by_name(model_.config.skeleton).layout;
  const double mx = model_.mean[l.linear_velocity].item<double>(), mz = model_.mean[l.linear_velocity + 1].item<double>();
  return (std::hypot(mx, mz) + 3.0 * model_.std_dev[l.linear_velocity + 1].item<double>()) * model_.config.fps;
}

Samples Sampler::generate(const GenerationRequest& request, const flow::StepCallback& progress) {
  request.validate();
  const bool diffusion_model = model_.config.objective == Objective::diffusion;
  const diffusion::Schedule schedule = diffusion::Schedule::cosine();
  require_solver_fits(model_.config.objective, request, schedule);
  const Skeleton& skeleton = skeleton_by_name(model_.config.skeleton);
  const NetworkConfig& net = model_.config.network;
  const double fps = model_.config.fps;
  const int64_t D = net.motion_features, J = kJoinFrames;
  const int64_t longest_window = window_frames(model_);
  const Constraints& constraints = request.constraints;
  torch::NoGradGuard no_grad;
  Samples out;

  Plan plan = plan_request(request, model_);
  out.warnings = std::move(plan.warnings);
  const std::vector<std::string>& texts = plan.texts;
  const int64_t first_layer_text = plan.first_layer_text;
  TextEncoding& encoded = plan.encoded;
  // The layers: the request's, then those of the clauses' actions at once.
  std::vector<std::vector<std::string>> layer_parts;
  for (const Layer& layer : request.layers) layer_parts.push_back(layer.parts);
  layer_parts.insert(layer_parts.end(), plan.alongside_parts.begin(), plan.alongside_parts.end());
  const size_t own_layers = request.layers.size();

  // Samples, rows and the constraints of each motion.
  const int64_t P = static_cast<int64_t>(plan.motions.size()), N = P * request.per_prompt;
  std::vector<int64_t> sample_frames;
  std::vector<Row> rows;
  std::vector<ConstraintProjection> projections;  // one a sample: a path may turn each its own way
  ConstraintWarnings constraint_warnings;
  for (int64_t p = 0; p < P; ++p) {
    const Plan::Motion& m = plan.motions[static_cast<size_t>(p)];
    std::vector<int64_t> cuts;
    std::vector<const Part*> window_parts;
    std::vector<std::pair<int64_t, int64_t>> own_parts;
    std::vector<std::string> own_clauses;
    const std::vector<Part>& parts = m.parts;
    for (size_t j = 0; j < parts.size(); ++j) {
      const int64_t end = j + 1 < parts.size() ? parts[j + 1].begin : m.frames;
      own_parts.emplace_back(parts[j].begin, end);
      own_clauses.push_back(parts[j].clause);
      const int64_t pieces = (end - parts[j].begin + longest_window - 2 * J - 1) / (longest_window - 2 * J);
      for (int64_t k = 0; k < pieces; ++k) {
        cuts.push_back(parts[j].begin + (end - parts[j].begin) * k / pieces);
        window_parts.push_back(&parts[j]);
      }
    }
    // A window's text on each layer: the part's own; a request layer's prompt; an action at once
    // where its part has one on that layer, elsewhere the part's own (the layer then changes nothing).
    const auto text_on = [&](size_t layer, size_t w) {
      const Part& part = *window_parts[w];
      if (layer == 0) return part.text;
      if (layer <= own_layers) return first_layer_text + static_cast<int64_t>(layer) - 1;
      return part.alongside >= 0 && part.alongside_layer == layer - 1 - own_layers ? part.alongside : part.text;
    };
    const std::vector<ClauseWindow> windows = windows_at_cuts(m.frames, cuts);
    for (int64_t draw = 0; draw < request.per_prompt; ++draw) {
      const int64_t sample = p * request.per_prompt + draw;
      sample_frames.push_back(m.frames);
      projections.emplace_back(constraints, m.frames, skeleton, fps, fastest_speed(), constraint_warnings);
      for (size_t layer = 0; layer <= layer_parts.size(); ++layer)
        for (size_t w = 0; w < windows.size(); ++w) rows.push_back({sample, layer, text_on(layer, w), windows[w]});
      out.prompts.push_back(m.prompt);
      out.clauses.push_back(own_clauses);
      out.parts.push_back(own_parts);
    }
  }
  for (std::string& warning : constraint_warnings.messages)
    if (std::find(out.warnings.begin(), out.warnings.end(), warning) == out.warnings.end())
      out.warnings.push_back(std::move(warning));
  // Each layer's share of every feature: its parts' features, the motion's own prompt the rest.
  const int64_t v0 = skeleton.layout.velocities;
  const auto spread_of = [&](const torch::Tensor& mask) {
    torch::Tensor spread = torch::zeros({3, D});
    for (int j = 0; j < skeleton.joint_count(); ++j)
      if (mask[v0 + 3 * j].item<float>() > 0.5f)
        for (int c = 0; c < 3; ++c) spread[c][v0 + 3 * j + c] = 1.0f;
    return spread;
  };
  LayerMix mix{{torch::ones({D})}, {}, v0, 0};
  for (const std::vector<std::string>& layer : layer_parts) {
    const std::vector<bool> mask = joint_feature_mask(body_parts_joints(layer, skeleton), skeleton);
    mix.masks.push_back(torch::tensor(std::vector<float>(mask.begin(), mask.end())));
    mix.masks[0] = mix.masks[0] - mix.masks.back();
    if (mask[static_cast<size_t>(v0)]) mix.root_layer = mix.masks.size() - 1;
  }
  for (const torch::Tensor& mask : mix.masks) mix.spreads.push_back(spread_of(mask));

  const int64_t R = static_cast<int64_t>(rows.size());
  int64_t W = 0;  // the longest window
  std::vector<int64_t> text_of_row, length_of_row;
  for (const Row& r : rows) {
    length_of_row.push_back(r.frames.end - r.frames.begin);
    W = std::max(W, length_of_row.back());
    text_of_row.push_back(r.text);
  }
  // [R, W]: each window's own frames; the rest is padding.
  const torch::Tensor valid = torch::arange(W).unsqueeze(0) < torch::tensor(length_of_row, torch::kLong).unsqueeze(1);

  for (std::string& warning : encoded.warnings)  // once each: the clauses of a prompt repeat its subject
    if (std::find(out.warnings.begin(), out.warnings.end(), warning) == out.warnings.end())
      out.warnings.push_back(std::move(warning));
  const torch::Tensor row_texts = torch::tensor(text_of_row, torch::kLong);
  const torch::Tensor text = encoded.embeddings.index_select(0, row_texts);        // [R, E]
  const torch::Tensor words = encoded.words.index_select(0, row_texts);            // [R, L, W]
  const torch::Tensor word_valid = encoded.word_valid.index_select(0, row_texts);  // [R, L]
  const bool with_words = net.word_features > 0, one_pass = net.guidance_input != 0;
  if (one_pass && (request.guidance < kMinDistilledGuidance || request.guidance > kMaxDistilledGuidance))
    out.warnings.push_back("guidance " + number_text(request.guidance) + " is outside the " + number_text(kMinDistilledGuidance) +
                           "-" + number_text(kMaxDistilledGuidance) +
                           " this checkpoint was distilled on (it guides in one pass): its output there is extrapolated");
  // Two passes: the conditional rows, then the empty condition (a zero embedding, no word), one batch of
  // 2R. A distilled network takes the scale instead and needs the R conditional rows alone.
  const auto rows_of_passes = [&](const torch::Tensor& t) { return one_pass ? t : torch::cat({t, torch::zeros_like(t)}); };
  const int64_t passes = one_pass ? 1 : 2;
  MotionTransformer& network_in_use = network(request.precision);
  // What the conditions give every step (projections, attention mask, guidance), computed once.
  const NetworkCondition condition = network_in_use->condition(
      rows_of_passes(text), one_pass ? valid : torch::cat({valid, valid}), with_words ? rows_of_passes(words) : torch::Tensor(),
      with_words ? rows_of_passes(word_valid) : torch::Tensor(), one_pass ? torch::full({R}, request.guidance) : torch::Tensor());

  // One generator per sample, so a sample's noise (x at the start, and DDPM's per-step noise) does not
  // depend on what it is batched with; its windows take their frames of it, so overlaps share noise.
  std::vector<at::Generator> generators;
  for (int64_t i = 0; i < N; ++i) {
    const uint64_t seed = request.seed + static_cast<uint64_t>(i);
    generators.push_back(at::detail::createCPUGenerator(seed));
    out.seeds.push_back(seed);
  }
  const diffusion::NoiseSource draw_noise = [&] {
    std::vector<torch::Tensor> per_sample;
    for (int64_t i = 0; i < N; ++i)
      per_sample.push_back(
          torch::randn({sample_frames[static_cast<size_t>(i)], D}, generators[static_cast<size_t>(i)], torch::kFloat32));
    std::vector<std::vector<torch::Tensor>> sources;
    for (torch::Tensor& noise : per_sample) sources.push_back({noise});
    return windowed(sources, rows, W);  // [R, W, D]
  };

  // The network's guided output at network time `time` in [0, 1].  x: [R, W, D] -> [R, W, D] float32.
  const auto guided = [&](const torch::Tensor& x, double time) {
    const torch::Tensor out =
        network_in_use->denoise(one_pass ? x : torch::cat({x, x}), torch::full({passes * R}, time), condition).to(torch::kFloat32);
    return one_pass ? out : flow::guided_prediction(out.slice(0, 0, R), out.slice(0, R), torch::full({R}, request.guidance));
  };

  // Per sample, the predicted clean motion put together from its rows and projected onto its
  // constraints (denormalised for that, as constraints are in metres); with layers, the root's layer
  // also keeps a motion of its own, projected too, so that what it is told to do is not drowned by
  // parts from prompts that stand still. -> per sample: the motion, then the root layer's own.
  // x1: [R, W, D] normalised.
  const auto projected = [&](const torch::Tensor& per_row, double time) {
    std::vector<std::vector<torch::Tensor>> layers = joined(per_row, rows, sample_frames, mix.masks.size());
    std::vector<std::vector<torch::Tensor>> out;
    for (int64_t i = 0; i < N; ++i) {
      const ConstraintProjection& projection = projections[static_cast<size_t>(i)];
      const auto data = [&](const torch::Tensor& x) { return x * model_.std_dev + model_.mean; };
      const auto normalised = [&](const torch::Tensor& x) { return (x - model_.mean) / model_.std_dev; };
      const auto meet = [&](const torch::Tensor& x) {
        return projection.empty() ? x : normalised(projection.project(data(x), time));
      };
      std::vector<torch::Tensor>& own = layers[static_cast<size_t>(i)];
      if (own.size() == 1) {
        out.push_back(
            {projection.empty() ? own[0] : normalised(projection.shown(projection.project(data(own[0]), time), data(own[0])))});
        continue;
      }
      own[mix.root_layer] = meet(own[mix.root_layer]);
      const torch::Tensor together = meet(mixed(own, mix));
      std::vector<torch::Tensor> sources(own.size(), together);
      sources[mix.root_layer] = own[mix.root_layer];
      // The other layers see their own prediction, with their parts as the motion has them on their
      // own root: their prompts stand, and arms shown on a walking body came out worse.
      for (size_t l = 0; l < own.size(); ++l)
        if (l != mix.root_layer) sources[l] = own[l] * (1 - mix.masks[l]) + on_root_of(together, own[l], skeleton) * mix.masks[l];
      out.push_back(std::move(sources));
    }
    return out;
  };
  // A row per sample, no layers, no constraints: the network's prediction stands as it is.
  const bool direct = R == N && layer_parts.empty() && constraints.empty();
  const auto refined = [&](const torch::Tensor& x1, double time) { return direct ? x1 : windowed(projected(x1, time), rows, W); };

  const torch::Tensor start = draw_noise();
  torch::Tensor motion;
  if (diffusion_model) {
    const diffusion::CleanPredictor predict = [&](const torch::Tensor& x, int t) {
      const double time = schedule.network_time(t);
      return refined(guided(x, time), time);
    };
    motion = *diffusion_solver(request.solver) == diffusion::Solver::ddpm
                 ? diffusion::sample_ddpm(schedule, predict, start, draw_noise, progress)
                 : diffusion::sample_ddim(schedule, predict, start, request.steps, progress);
  } else {
    const double s = model_.config.sigma_min;
    const bool target = model_.config.objective == Objective::target;
    const flow::VelocityField field = [&](const torch::Tensor& x, double t) {
      const torch::Tensor g = guided(x, t), times = torch::full({R}, t);
      if (direct) return target ? flow::velocity_from_target(g, x, times, s) : g;
      return flow::velocity_from_target(refined(target ? g : flow::target_from_velocity(g, x, times, s), t), x, times, s);
    };
    const std::vector<double> grid = flow::time_grid(request.steps, request.time_exponent.value_or(kDefaultTimeExponent));
    motion = flow::integrate(field, start, grid, *flow_solver(request.solver), progress);
  }
  const std::vector<std::vector<torch::Tensor>> finals = joined(motion, rows, sample_frames, mix.masks.size());
  for (int64_t i = 0; i < N; ++i) {
    const torch::Tensor features =
        (mixed(finals[static_cast<size_t>(i)], mix) * model_.std_dev + model_.mean).contiguous();  // [F, D]
    const int64_t F = features.size(0);
    FloatArray smoothed = gaussian_over_time(
        FloatArray({F, D}, std::vector<float>(features.data_ptr<float>(), features.data_ptr<float>() + features.numel())),
        request.smoothing, std::max<int64_t>(0, D - kContactChannels));
    // The smoothing moves constrained frames by millimetres: meet the constraints once more.
    const ConstraintProjection& projection = projections[static_cast<size_t>(i)];
    if (!projection.empty()) {
      const torch::Tensor met = projection.project(torch::from_blob(smoothed.data.data(), {F, D}).clone()).contiguous();
      smoothed.data.assign(met.data_ptr<float>(), met.data_ptr<float>() + met.numel());
    }
    out.features.push_back(std::move(smoothed));
    out.placements.push_back(projection.placement());
  }
  return out;
}

}  // namespace flowmotion
