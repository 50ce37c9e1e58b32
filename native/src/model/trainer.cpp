#include "flowmotion/model/trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "flowmotion/common/error.hpp"
#include "flowmotion/model/dataset.hpp"
#include "flowmotion/model/diffusion.hpp"
#include "flowmotion/model/flow.hpp"
#include "flowmotion/model/runtime.hpp"
#include "flowmotion/model/sampler.hpp"

namespace flowmotion {
namespace {

// SplitMix64 finaliser (Steele et al. 2014): decorrelates the per-step seeds of nearby steps.
uint64_t step_seed(uint64_t seed, int64_t step) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (static_cast<uint64_t>(step) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return (z ^ (z >> 31)) >> 1;  // torch seeds are taken as signed
}

class JsonLinesLog {
 public:
  explicit JsonLinesLog(const std::string& path, bool append)
      : out_(path, append ? std::ios::app : std::ios::trunc), path_(path) {
    if (!out_) throw IoError("cannot write training log " + path);
  }
  void write(const TrainProgress& p) {
    char line[256];
    std::snprintf(line, sizeof line,
                  "{\"phase\": \"%s\", \"step\": %lld, \"loss\": %.9g, \"samples_per_second\": %.6g, "
                  "\"communication_seconds\": %.6g}\n",
                  p.phase.c_str(), static_cast<long long>(p.step), p.loss, p.samples_per_second, p.communication_seconds);
    out_ << line;
    out_.flush();
    if (!out_) throw IoError("cannot write training log " + path_);
  }

 private:
  std::ofstream out_;
  std::string path_;
};

// Measures throughput of the current run for progress reports.
class Throughput {
 public:
  explicit Throughput(int64_t batch_size) : batch_size_(batch_size), start_(std::chrono::steady_clock::now()) {}
  void fill(TrainProgress& p, int64_t steps_this_run) const {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double steps_per_second = seconds > 0 ? steps_this_run / seconds : 0.0;
    p.samples_per_second = steps_per_second * static_cast<double>(batch_size_);
    p.eta_seconds = steps_per_second > 0 ? static_cast<double>(p.steps - p.step) / steps_per_second : 0.0;
  }

 private:
  int64_t batch_size_;
  std::chrono::steady_clock::time_point start_;
};

std::string optimizer_key(const torch::Tensor& parameter) { return c10::guts::to_string(parameter.unsafeGetTensorImpl()); }

void restore_adam(torch::optim::AdamW& optimizer, const std::vector<torch::Tensor>& parameters, const TrainingState& state) {
  for (size_t i = 0; i < parameters.size(); ++i) {
    auto entry = std::make_unique<torch::optim::AdamWParamState>();
    entry->step(state.adam_steps[i]);
    entry->exp_avg(state.adam_first[i].clone());
    entry->exp_avg_sq(state.adam_second[i].clone());
    optimizer.state()[optimizer_key(parameters[i])] = std::move(entry);
  }
}

void capture_adam(torch::optim::AdamW& optimizer, const std::vector<torch::Tensor>& parameters, TrainingState& state) {
  state.adam_first.clear();
  state.adam_second.clear();
  state.adam_steps.clear();
  for (const auto& parameter : parameters) {
    auto found = optimizer.state().find(optimizer_key(parameter));
    if (found == optimizer.state().end()) {
      state.adam_first.push_back(torch::zeros_like(parameter));
      state.adam_second.push_back(torch::zeros_like(parameter));
      state.adam_steps.push_back(0);
      continue;
    }
    auto& entry = static_cast<torch::optim::AdamWParamState&>(*found->second);
    state.adam_first.push_back(entry.exp_avg().clone());
    state.adam_second.push_back(entry.exp_avg_sq().clone());
    state.adam_steps.push_back(entry.step());
  }
}

std::vector<torch::Tensor> detached_copies(const std::vector<torch::Tensor>& tensors) {
  std::vector<torch::Tensor> out;
  for (const auto& t : tensors) out.push_back(t.detach().clone());
  return out;
}

// The objective's noisy input, network time and regression target for the clean motions x1 [B, F, D].
flow::TrainingExample training_example(const FlowModelConfig& config, const torch::Tensor& x1) {
  switch (config.objective) {
    case Objective::target:
      return flow::training_example(x1, config.sigma_min, flow::Prediction::clean);
    case Objective::velocity:
      return flow::training_example(x1, config.sigma_min, flow::Prediction::velocity);
    case Objective::diffusion: {
      static const diffusion::Schedule schedule = diffusion::Schedule::cosine();
      return diffusion::training_example(schedule, x1);
    }
  }
  throw std::invalid_argument("unknown objective");
}

// A reflow step's noise x0 ~ N(0, I) (in x_t; x0 first, then the times, as training_example draws them)
// and reflow_time's times, for motions shaped like `like` [B, F, D]; the target waits for the teacher.
flow::TrainingExample reflow_start(const torch::Tensor& like) {
  const torch::Tensor x0 = torch::randn_like(like);
  const torch::Tensor draws = torch::rand({like.size(0), 3}, torch::kFloat64);
  const auto d = draws.accessor<double, 2>();
  torch::Tensor time = torch::empty({like.size(0)});
  for (int64_t b = 0; b < like.size(0); ++b) time[b] = reflow_time(d[b][0], d[b][1], d[b][2]);
  return {x0, time, torch::Tensor()};
}

// Cuts every sample of the batch to the batch's shortest length (its first frames), so that no
// frame is padding. Length-bucketed batches lose few frames this way (the loader's kBucketBatches).
void crop_to_shortest(Batch& batch) {
  const int64_t shortest = *std::min_element(batch.lengths.begin(), batch.lengths.end());
  batch.motion = batch.motion.slice(1, 0, shortest);
  batch.valid = batch.valid.slice(1, 0, shortest);
  std::fill(batch.lengths.begin(), batch.lengths.end(), shortest);
}

// The resumed or warm-started checkpoint `path` must be for the dataset's skeleton and statistics.
void require_same_data(const FlowModel& model, const MotionDataset& dataset, const std::string& path,
                       const std::string& data_dir) {
  const DatasetFormat& format = dataset.format();
  if (model.config.skeleton != format.name || model.config.network.motion_features != format.features)
    throw std::invalid_argument("checkpoint " + path + " is for the " + model.config.skeleton + " skeleton (" +
                                std::to_string(model.config.network.motion_features) + " features), the data in " + data_dir +
                                " is " + format.name + " (" + std::to_string(format.features) + " features)");
  if (!torch::allclose(model.mean, torch::tensor(dataset.mean().data)) ||
      !torch::allclose(model.std_dev, torch::tensor(dataset.std_dev().data)))
    throw std::invalid_argument("checkpoint " + path + " was trained on data with another Mean/Std than " + data_dir +
                                ": use the same dataset");
}

// One caption's condition, encoded alone so that it does not depend on what it is batched with.
struct EncodedCaption {
  torch::Tensor embedding;  // [E]
  torch::Tensor words;      // [L, W]
};

// A batch's condition; rows whose `keep` is 0 get the empty one (a zero embedding, no word).
struct BatchCondition {
  torch::Tensor text;        // [B, E]
  torch::Tensor words;       // [B, L, W], L the batch's longest caption
  torch::Tensor word_valid;  // [B, L]
};

BatchCondition batch_condition(const std::vector<const EncodedCaption*>& captions, const torch::Tensor& keep) {
  const auto B = static_cast<int64_t>(captions.size());
  int64_t longest = 0;
  for (const auto* caption : captions) longest = std::max(longest, caption->words.size(0));
  const int64_t W = captions[0]->words.size(1);
  BatchCondition out{torch::empty({B, captions[0]->embedding.size(0)}), torch::zeros({B, longest, W}),
                     torch::zeros({B, longest}, torch::kBool)};
  for (int64_t i = 0; i < B; ++i) {
    const EncodedCaption& caption = *captions[static_cast<size_t>(i)];
    const int64_t length = caption.words.size(0);
    out.text[i].copy_(caption.embedding);
    out.words[i].slice(0, 0, length).copy_(caption.words);
    out.word_valid[i].slice(0, 0, length).fill_(true);
  }
  out.text *= keep.unsqueeze(1);
  out.word_valid.logical_and_(keep.unsqueeze(1).to(torch::kBool));
  return out;
}

// What a step trains on: all of the global batch, or one rank's rows of it.
struct StepInputs {
  torch::Tensor x_t;                  // [B, F, D]
  torch::Tensor time;                 // [B]
  torch::Tensor target;               // [B, F, D]
  torch::Tensor valid;                // [B, F]
  torch::Tensor keep;                 // [B] 1: the caption, 0: the empty condition
  std::vector<std::string> captions;  // B
  torch::Tensor guidance;             // [B] the scales of a guidance distillation; undefined otherwise
};

// Rows [rows.first, rows.second) of the global step, cut to their longest sample's frames (the
// rest is padding that the masks would ignore).
StepInputs rows_of(const StepInputs& global, const std::vector<int64_t>& lengths, std::pair<int64_t, int64_t> rows) {
  const int64_t first = rows.first, last = rows.second;  // named, not bound: clang 14 cannot capture structured bindings
  const int64_t frames = *std::max_element(lengths.begin() + first, lengths.begin() + last);
  // A reflow's target is undefined until each rank's teacher has run on its own rows.
  auto cut = [&](const torch::Tensor& t) { return t.defined() ? t.slice(0, first, last).slice(1, 0, frames) : t; };
  return {cut(global.x_t),
          global.time.slice(0, first, last),
          cut(global.target),
          cut(global.valid),
          global.keep.slice(0, first, last),
          std::vector<std::string>(global.captions.begin() + first, global.captions.begin() + last),
          global.guidance.defined() ? global.guidance.slice(0, first, last) : torch::Tensor()};
}

// The teacher's guided output at a step's inputs (x_t, time, valid frames, captions as `text`, scales):
// its conditional and empty-condition passes in one batch of 2B, without gradients.  -> [B, F, D] float32.
torch::Tensor teacher_target(MotionTransformer& teacher, const StepInputs& in, const BatchCondition& text) {
  torch::NoGradGuard no_grad;
  const auto twice = [](const torch::Tensor& t) { return torch::cat({t, t}); };
  const auto with_empty = [](const torch::Tensor& t) { return torch::cat({t, torch::zeros_like(t)}); };
  const bool with_words = teacher->config().word_features > 0;
  const torch::Tensor both = teacher
                                 ->forward(twice(in.x_t), twice(in.time), with_empty(text.text), twice(in.valid),
                                           with_words ? with_empty(text.words) : torch::Tensor(),
                                           with_words ? with_empty(text.word_valid) : torch::Tensor())
                                 .to(torch::kFloat32);
  const int64_t B = in.x_t.size(0);
  return flow::guided_prediction(both.slice(0, 0, B), both.slice(0, B), in.guidance);
}

// A one-pass teacher's sampler run from the noise in `in.x_t` at the rows' scales: Euler steps on the
// sampler's default grid, without gradients; the last step lands on its final prediction.  -> [B, F, D] float32.
torch::Tensor teacher_endpoint(MotionTransformer& teacher, const StepInputs& in, const BatchCondition& text, int steps,
                               double sigma_min) {
  torch::NoGradGuard no_grad;
  const bool with_words = teacher->config().word_features > 0;
  const flow::VelocityField field = [&](const torch::Tensor& x, double t) {
    const torch::Tensor time = torch::full({x.size(0)}, t);
    const torch::Tensor clean = teacher
                                    ->forward(x, time, text.text, in.valid, with_words ? text.words : torch::Tensor(),
                                              with_words ? text.word_valid : torch::Tensor(), in.guidance)
                                    .to(torch::kFloat32);
    return flow::velocity_from_target(clean, x, time, sigma_min);
  };
  return flow::integrate(field, in.x_t, flow::time_grid(steps, kDefaultTimeExponent), flow::Solver::euler);
}

template <typename T>
std::string text_of(const T& value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

// The items (id, segment, captions) and statistics the dataset trains on, as "N items, fingerprint".
std::string data_fingerprint(const MotionDataset& dataset) {
  uint64_t hash = fingerprint(nullptr, 0);
  auto add = [&](const std::string& text) { hash = fingerprint(text.data(), text.size() + 1, hash); };
  for (size_t i = 0; i < dataset.size(); ++i) {
    const DatasetItem& item = dataset.item(i);
    add(item.id + "@" + std::to_string(item.start) + "+" + std::to_string(item.frames));
    for (const auto& caption : item.captions) add(caption.text);
  }
  for (const FloatArray* statistics : {&dataset.mean(), &dataset.std_dev()})
    hash = fingerprint(statistics->data.data(), statistics->data.size() * sizeof(float), hash);
  return std::to_string(dataset.size()) + " items, " + text_of(hash);
}

// Everything the ranks of one run must share; the paths of the output, log and data are each
// rank's own, and so is its thread count.
RunDescription run_description(const TrainOptions& o, const MotionDataset& dataset) {
  auto file = [](const std::string& path) { return path.empty() ? std::string("none") : file_fingerprint(path); };
  const NetworkConfig& n = o.network;
  const TextEncoderConfig& t = o.text;
  return {{"world_size", text_of(o.distributed.world_size)},
          {"data", data_fingerprint(dataset)},
          {"resume (file fingerprint)", file(o.resume)},
          {"text_encoder_from (file fingerprint)", file(o.text_encoder_from)},
          {"init_from (file fingerprint)", file(o.init_from)},
          {"guidance_teacher (file fingerprint)", file(o.guidance_teacher)},
          {"reflow_teacher (file fingerprint), its steps", file(o.reflow_teacher) + " " + text_of(o.reflow_teacher_steps)},
          {"network (width, layers, heads, feedforward, dropout, max_frames)",
           text_of(n.width) + " " + text_of(n.layers) + " " + text_of(n.heads) + " " + text_of(n.feedforward) + " " +
               text_of(n.dropout) + " " + text_of(n.max_frames)},
          {"text encoder (width, layers, heads, feedforward, embedding, max_tokens, dropout)",
           text_of(t.width) + " " + text_of(t.layers) + " " + text_of(t.heads) + " " + text_of(t.feedforward) + " " +
               text_of(t.embedding) + " " + text_of(t.max_tokens) + " " + text_of(t.dropout)},
          {"text pre-training (steps, batch_size, learning_rate, temperature)",
           text_of(o.text_pretrain.steps) + " " + text_of(o.text_pretrain.batch_size) + " " +
               text_of(o.text_pretrain.learning_rate) + " " + text_of(o.text_pretrain.temperature)},
          {"word_tokens", text_of(o.word_tokens)},
          {"objective", objective_name(o.objective)},
          {"sigma_min", text_of(o.sigma_min)},
          {"precision", o.precision == Precision::bfloat16 ? "bfloat16" : "float32"},
          {"steps", text_of(o.steps)},
          {"batch_size", text_of(o.batch_size)},
          {"learning_rate", text_of(o.learning_rate)},
          {"decay_steps", text_of(o.decay_steps)},
          {"weight_decay", text_of(o.weight_decay)},
          {"clip_norm", text_of(o.clip_norm)},
          {"ema_decay", text_of(o.ema_decay)},
          {"condition_dropout", text_of(o.condition_dropout)},
          {"checkpoint_every", text_of(o.checkpoint_every)},
          {"seed", text_of(o.seed)}};
}

TrainResult train_on(const TrainOptions& options, const TrainControl& control, const MotionDataset& dataset, DataParallel* group);

}  // namespace

double learning_rate_at(const TrainOptions& options, int64_t step) {
  if (options.decay_steps == 0) return options.learning_rate;
  const double remaining = static_cast<double>(options.steps - step) / static_cast<double>(options.decay_steps);
  return options.learning_rate * std::min(1.0, remaining);
}

double reflow_time(double uniform, double pick_steps, double pick_step) {
  if (uniform >= 0.5) return pick_steps;
  const int steps = 1 + std::min(kMaxReflowSteps - 1, static_cast<int>(pick_steps * kMaxReflowSteps));
  const int step = std::min(steps - 1, static_cast<int>(pick_step * steps));
  return std::pow(static_cast<double>(step) / steps, kDefaultTimeExponent);
}

void TrainOptions::validate() const {
  require(!data_dir.empty(), "training needs a data directory");
  require(!out.empty(), "training needs an output checkpoint path");
  require(steps >= 1, "steps must be at least 1, got " + std::to_string(steps));
  require(batch_size >= 1, "batch_size must be at least 1, got " + std::to_string(batch_size));
  require(learning_rate > 0, "learning_rate must be positive");
  require(decay_steps >= 0 && decay_steps <= steps,
          "decay_steps must be between 0 and steps (" + std::to_string(steps) + "), got " + std::to_string(decay_steps));
  require(weight_decay >= 0, "weight_decay must not be negative");
  require(ema_decay >= 0 && ema_decay < 1, "ema_decay must be in [0, 1)");
  require(condition_dropout >= 0 && condition_dropout <= 1, "condition_dropout must be in [0, 1]");
  require(sigma_min >= 0 && sigma_min < 1, "sigma_min must be in [0, 1)");
  require(checkpoint_every >= 1, "checkpoint_every must be at least 1");
  require(log_every >= 1, "log_every must be at least 1");
  require(threads >= 0, "threads must be 0 (all cores) or positive");
  require(init_from.empty() || resume.empty(),
          "init_from starts a new run from another model's weights; resume "
          "continues a run: give one of them");
  require(init_from.empty() || text_encoder_from.empty(),
          "init_from already reuses its checkpoint's text encoder: do not give text_encoder_from as well");
  require(guidance_teacher.empty() || (init_from.empty() && text_encoder_from.empty() && !word_tokens),
          "guidance_teacher starts from its teacher's weights, text encoder and word tokens: do not give init_from, "
          "text_encoder_from or word_tokens as well");
  require(reflow_teacher.empty() || (init_from.empty() && text_encoder_from.empty() && !word_tokens),
          "reflow_teacher starts from its teacher's weights, text encoder and word tokens: do not give init_from, "
          "text_encoder_from or word_tokens as well");
  require(guidance_teacher.empty() || reflow_teacher.empty(),
          "give guidance_teacher or reflow_teacher: a reflow's teacher must already guide in one pass");
  require(reflow_teacher_steps >= 1, "reflow_teacher_steps must be at least 1, got " + std::to_string(reflow_teacher_steps));
  distributed.validate();
  require(batch_size >= distributed.world_size, "batch_size (" + std::to_string(batch_size) +
                                                    ", the global batch) must be at least the number of ranks (" +
                                                    std::to_string(distributed.world_size) + ")");
  network.validate();
  text.validate();
}

TrainResult train(const TrainOptions& options, const TrainControl& control) {
  options.validate();
  set_threads(options.threads);
  const MotionDataset dataset = MotionDataset::load(options.data_dir);
  if (dataset.size() == 0) throw std::invalid_argument("no usable training clip in " + options.data_dir);
  if (!options.distributed.enabled()) return train_on(options, control, dataset, nullptr);
  DataParallel group(options.distributed, run_description(options, dataset));
  try {
    return train_on(options, control, dataset, &group);
  } catch (const std::exception& e) {
    group.report_failure(e.what());
    throw;
  }
}

namespace {

TrainResult train_on(const TrainOptions& options, const TrainControl& control, const MotionDataset& dataset,
                     DataParallel* group) {
  const DatasetFormat& format = dataset.format();
  const bool resuming = !options.resume.empty();
  const bool writes = !group || group->is_master();  // the log and the checkpoints
  const std::string log_path = options.log.empty() ? options.out + ".log.jsonl" : options.log;
  std::optional<JsonLinesLog> log;
  if (writes) log.emplace(log_path, resuming);
  auto cancelled = [&] { return control.cancel && control.cancel->load(); };

  // A distillation's teacher: its guided output (guidance_teacher) or its sampler's endpoints (reflow_teacher).
  const bool reflow = !options.reflow_teacher.empty();
  const std::string& teacher_path = reflow ? options.reflow_teacher : options.guidance_teacher;
  std::optional<FlowModel> teacher;
  if (!teacher_path.empty()) {
    teacher = load_checkpoint(teacher_path);
    require_same_data(*teacher, dataset, teacher_path, options.data_dir);
    if (!reflow && teacher->config.network.guidance_input)
      throw std::invalid_argument("checkpoint " + teacher_path +
                                  " already guides in one pass: distil from the two-pass model it was distilled from");
    if (reflow && !teacher->config.network.guidance_input)
      throw std::invalid_argument("checkpoint " + teacher_path +
                                  " guides in two passes: distil its guidance first (guidance_teacher), then reflow that model");
    if (reflow && teacher->config.objective != Objective::target)
      throw std::invalid_argument("checkpoint " + teacher_path + " was trained with the " +
                                  objective_name(teacher->config.objective) + " objective; reflow needs a target-predictive one");
  }

  FlowModel model;
  TrainingState state;
  if (resuming) {
    model = load_checkpoint(options.resume, &state);
    require_same_data(model, dataset, options.resume, options.data_dir);
  } else {
    state.seed = options.seed;
    torch::manual_seed(options.seed);
    model.config.network = options.network;
    model.config.network.motion_features = format.features;
    model.config.network.text_features = options.text.embedding;
    model.config.objective = options.objective;
    model.config.sigma_min = options.sigma_min;
    model.config.text = options.text;
    model.config.skeleton = format.name;
    model.config.fps = format.fps;
    model.mean = torch::tensor(dataset.mean().data);
    model.std_dev = torch::tensor(dataset.std_dev().data);
    std::unique_ptr<FlowModel> warm_start;
    const std::string& warm_path = teacher ? teacher_path : options.init_from;
    if (teacher) {
      warm_start = std::make_unique<FlowModel>(*teacher);
      model.config.objective = teacher->config.objective;
      model.config.sigma_min = teacher->config.sigma_min;
    } else if (!options.init_from.empty()) {
      warm_start = std::make_unique<FlowModel>(load_checkpoint(options.init_from));
      require_same_data(*warm_start, dataset, options.init_from, options.data_dir);
    }
    if (warm_start && warm_start->config.objective != model.config.objective)
      throw std::invalid_argument("checkpoint " + warm_path + " was trained with the " +
                                  objective_name(warm_start->config.objective) + " objective, not " +
                                  objective_name(model.config.objective));
    const std::string& text_donor = warm_start ? warm_path : options.text_encoder_from;
    if (text_donor.empty()) {
      model.text_encoder = std::make_shared<BuiltinTextEncoder>(Vocabulary::build(dataset.captions()), options.text);
      PretrainOptions pretrain = options.text_pretrain;
      pretrain.seed = options.seed;
      Throughput text_speed(pretrain.batch_size);
      if (writes)
        pretrain_text_encoder(*model.text_encoder, dataset, pretrain, [&](const PretrainProgress& p) {
          TrainProgress report{"text", p.step, p.steps, p.loss, 0, 0};
          text_speed.fill(report, p.step);
          if (p.step % options.log_every == 0 || p.step == p.steps) log->write(report);
          if (control.progress) control.progress(report);
          return !cancelled();
        });
      if (group) {
        group->wait_for_master("text encoder");
        group->broadcast_from_master(model.text_encoder->module()->parameters());
      }
    } else {
      const FlowModel donor = warm_start ? *warm_start : load_checkpoint(text_donor);
      model.text_encoder = donor.text_encoder;
      model.config.text = donor.config.text;
      model.config.network.text_features = donor.config.text.embedding;
      if (warm_start) model.config.network = donor.config.network;  // the architecture continues
    }
    if (teacher) {
      model.config.network.guidance_input = 1;
      model.length_estimator = teacher->length_estimator;  // it reads the same text encoder's embeddings
    } else {
      model.config.network.word_features = options.word_tokens ? model.text_encoder->word_dim() : 0;
    }
    model.network = MotionTransformer(model.config.network);
    if (warm_start) copy_matching_parameters(*warm_start->network, *model.network);
  }
  const FlowModelConfig& config = model.config;
  if (teacher.has_value() != static_cast<bool>(config.network.guidance_input)) {
    const std::string& source = resuming ? options.resume : options.init_from;
    throw std::invalid_argument(
        teacher ? "checkpoint " + source + " is not a distillation: resume it without guidance_teacher or reflow_teacher"
                : "checkpoint " + source + " is a distillation: resume it with its guidance_teacher or reflow_teacher");
  }
  // The teacher's passes: without dropout, at the training's precision.
  MotionTransformer teacher_network{nullptr};
  if (teacher) {
    NetworkConfig expected = teacher->config.network;
    expected.guidance_input = 1;
    if (!(expected == config.network) || teacher->config.objective != config.objective)
      throw std::invalid_argument("checkpoint " + options.resume + " was not distilled from " + teacher_path +
                                  " (another network or objective)");
    teacher_network = options.precision == Precision::bfloat16 ? converted_copy(teacher->network, scalar_type(options.precision))
                                                               : teacher->network;
    teacher_network->eval();
  }

  // `trained` is optimised; `model.network` is what gets saved for generation: the EMA copy when kept.
  const bool keep_ema = options.ema_decay > 0;
  MotionTransformer trained = model.network;
  if (keep_ema) {
    trained = MotionTransformer(config.network);
    copy_values(state.raw_weights.empty() ? model.network->parameters() : state.raw_weights, trained->parameters());
  }
  trained->train();
  const std::vector<torch::Tensor> parameters = trained->parameters();
  const std::vector<torch::Tensor> ema = model.network->parameters();
  // What the forward and backward passes run on: `trained` itself, or its bfloat16 copy.
  MotionTransformer compute = trained;
  if (options.precision == Precision::bfloat16) compute = converted_copy(trained, scalar_type(options.precision));
  const std::vector<torch::Tensor> compute_parameters = compute->parameters();
  torch::optim::AdamW optimizer(
      parameters, torch::optim::AdamWOptions(options.learning_rate).betas({0.9, 0.999}).weight_decay(options.weight_decay));
  if (resuming && !state.adam_first.empty()) restore_adam(optimizer, parameters, state);
  if (group) {  // rank 0's draws went to the text encoder's pre-training: start from its weights
    group->broadcast_from_master(parameters);
    if (keep_ema) group->broadcast_from_master(ema);
  }
  // With a group, the gradients are summed over the ranks while the backward pass runs, into `parameters`.
  std::optional<OverlappedGradientSum> gradient_sum;
  if (group) gradient_sum.emplace(*group, compute_parameters, parameters);

  auto save = [&](int64_t completed) {
    if (!writes) return;
    state.step = completed;
    capture_adam(optimizer, parameters, state);
    state.raw_weights = keep_ema ? detached_copies(parameters) : std::vector<torch::Tensor>{};
    save_checkpoint(options.out, model, &state);
  };

  std::unordered_map<std::string, EncodedCaption> text_cache;
  auto condition = [&](const std::vector<std::string>& captions, const torch::Tensor& keep) {
    std::vector<const EncodedCaption*> rows;
    for (const auto& caption : captions) {
      auto found = text_cache.find(caption);
      if (found == text_cache.end()) {
        const TextEncoding encoded = model.text_encoder->encode({caption});
        found = text_cache.emplace(caption, EncodedCaption{encoded.embeddings[0], encoded.words[0]}).first;
      }
      rows.push_back(&found->second);
    }
    return batch_condition(rows, keep);
  };
  const bool with_words = config.network.word_features > 0;

  TrainResult result;
  Throughput speed(options.batch_size);
  const int64_t first_step = state.step;
  int64_t step = first_step;
  double communication_seconds = 0;  // this run's, summed over its steps
  while (step < options.steps) {
    torch::manual_seed(step_seed(state.seed, step));
    Batch batch = dataset.batch(state.seed, step, options.batch_size);
    if (options.precision == Precision::bfloat16) crop_to_shortest(batch);
    const int64_t B = batch.motion.size(0);
    const torch::Tensor keep = teacher ? torch::ones({B}) : (torch::rand({B}) >= options.condition_dropout).to(torch::kFloat32);
    // A reflow's x_t holds the noise x0 until the teacher has run from it.
    const flow::TrainingExample example = reflow ? reflow_start(batch.motion) : training_example(config, batch.motion);
    StepInputs inputs{example.x_t, example.time, example.target, batch.valid, keep, batch.captions, torch::Tensor()};
    if (teacher) inputs.guidance = kMinDistilledGuidance + (kMaxDistilledGuidance - kMinDistilledGuidance) * torch::rand({B});
    if (group) {
      inputs = rows_of(inputs, batch.lengths, shard_rows(B, group->world_size(), group->rank()));
      torch::manual_seed(step_seed(step_seed(state.seed, step), group->rank() + 1));  // this rank's dropout
    }
    const BatchCondition text = condition(inputs.captions, inputs.keep);  // dropped rows: the empty condition
    if (reflow) {
      inputs.target = teacher_endpoint(teacher_network, inputs, text, options.reflow_teacher_steps, config.sigma_min);
      inputs.x_t = flow::interpolate(inputs.x_t, inputs.target, inputs.time, config.sigma_min);
    } else if (teacher) {
      inputs.target = teacher_target(teacher_network, inputs, text);
    }
    if (compute.get() != trained.get()) copy_values(parameters, compute_parameters);
    const torch::Tensor prediction =
        compute
            ->forward(inputs.x_t, inputs.time, text.text, inputs.valid, with_words ? text.words : torch::Tensor(),
                      with_words ? text.word_valid : torch::Tensor(), inputs.guidance)
            .to(torch::kFloat32);
    torch::Tensor loss = flow::masked_squared_error(prediction, inputs.target, inputs.valid);
    // Over the global batch's valid frames: the ranks' losses add up to the single-process loss.
    if (group) loss = loss * (inputs.valid.sum().item<double>() / batch.valid.sum().item<double>());

    optimizer.zero_grad();
    compute->zero_grad();
    if (gradient_sum) {
      gradient_sum->backward(loss);
    } else {
      loss.backward();
      if (compute.get() != trained.get())
        for (size_t i = 0; i < parameters.size(); ++i)
          parameters[i].mutable_grad() = compute_parameters[i].grad().to(torch::kFloat32);
    }
    double step_loss = loss.item<double>();
    bool stop = false;  // with a group: whether any rank was cancelled before this step's sum
    if (group) {        // the loss and the wish to stop, summed over the ranks
      const auto sum_start = std::chrono::steady_clock::now();
      const torch::Tensor loss_and_stop = torch::tensor({step_loss, cancelled() ? 1.0 : 0.0}, torch::kFloat32);
      group->sum({loss_and_stop});
      step_loss = loss_and_stop[0].item<double>();
      stop = loss_and_stop[1].item<double>() > 0;
      communication_seconds +=
          gradient_sum->waited_seconds() + std::chrono::duration<double>(std::chrono::steady_clock::now() - sum_start).count();
    }
    if (options.clip_norm > 0) torch::nn::utils::clip_grad_norm_(parameters, options.clip_norm);
    for (auto& group : optimizer.param_groups())
      static_cast<torch::optim::AdamWOptions&>(group.options()).lr(learning_rate_at(options, step));
    optimizer.step();
    if (keep_ema) {
      torch::NoGradGuard no_grad;
      for (size_t i = 0; i < parameters.size(); ++i) ema[i].mul_(options.ema_decay).add_(parameters[i], 1.0 - options.ema_decay);
    }
    ++step;

    TrainProgress report{"generator", step, options.steps, step_loss, 0, 0};
    speed.fill(report, step - first_step);
    report.communication_seconds = communication_seconds / static_cast<double>(step - first_step);
    result.last_loss = report.loss;
    if (log && (step % options.log_every == 0 || step == options.steps)) log->write(report);
    if (control.progress) control.progress(report);
    if (group ? stop : cancelled()) {
      result.cancelled = true;
      break;
    }
    if (step % options.checkpoint_every == 0 && step < options.steps) save(step);
  }
  save(step);
  if (group) group->finish();
  result.step = step;
  result.checkpoint = options.out;
  return result;
}

}  // namespace

}  // namespace flowmotion
