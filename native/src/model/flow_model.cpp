#include "flowmotion/model/flow_model.hpp"

#include "flowmotion/common/error.hpp"
#include "flowmotion/model/checkpoint_archive.hpp"

namespace flowmotion {
namespace {

using archive::Dict;
using archive::new_dict;
using archive::Reader;

const std::vector<archive::ConfigField<NetworkConfig>> kNetworkFields = {
    archive::integer_field("motion_features", &NetworkConfig::motion_features),
    archive::integer_field("text_features", &NetworkConfig::text_features),
    // Checkpoints written before word conditioning existed have none.
    archive::optional_integer_field("word_features", &NetworkConfig::word_features, 0),
    archive::integer_field("width", &NetworkConfig::width), archive::integer_field("layers", &NetworkConfig::layers),
    archive::integer_field("heads", &NetworkConfig::heads), archive::integer_field("feedforward", &NetworkConfig::feedforward),
    archive::real_field("dropout", &NetworkConfig::dropout), archive::integer_field("max_frames", &NetworkConfig::max_frames),
    // Checkpoints written before guidance distillation existed guide in two passes.
    archive::optional_integer_field("guidance_input", &NetworkConfig::guidance_input, 0)};

const std::vector<archive::ConfigField<TextEncoderConfig>> kTextFields = {
    archive::integer_field("width", &TextEncoderConfig::width),
    archive::integer_field("layers", &TextEncoderConfig::layers),
    archive::integer_field("heads", &TextEncoderConfig::heads),
    archive::integer_field("feedforward", &TextEncoderConfig::feedforward),
    archive::integer_field("embedding", &TextEncoderConfig::embedding),
    archive::integer_field("max_tokens", &TextEncoderConfig::max_tokens),
    archive::real_field("dropout", &TextEncoderConfig::dropout)};

}  // namespace

Objective parse_objective(const std::string& name) {
  if (name == "target") return Objective::target;
  if (name == "velocity") return Objective::velocity;
  if (name == "diffusion") return Objective::diffusion;
  throw std::invalid_argument("objective must be 'target', 'velocity' or 'diffusion', got '" + name + "'");
}

std::string objective_name(Objective objective) {
  switch (objective) {
    case Objective::target:
      return "target";
    case Objective::velocity:
      return "velocity";
    case Objective::diffusion:
      return "diffusion";
  }
  throw std::invalid_argument("unknown objective");
}

void save_checkpoint(const std::string& path, const FlowModel& model, const TrainingState* state) {
  Dict config = new_dict();
  config.insert("network", archive::config_dict(model.config.network, kNetworkFields));
  config.insert("objective", objective_name(model.config.objective));
  config.insert("sigma_min", model.config.sigma_min);
  config.insert("text_encoder", archive::config_dict(model.config.text, kTextFields));
  config.insert("skeleton", model.config.skeleton);
  config.insert("fps", model.config.fps);

  Dict root = new_dict();
  root.insert("format", std::string(kCheckpointFormat));
  root.insert("version", kCheckpointVersion);
  root.insert("config", config);
  root.insert("network", archive::weights_dict(*model.network));
  root.insert("text_encoder", archive::weights_dict(*model.text_encoder->module()));
  root.insert("vocabulary", archive::string_list(model.text_encoder->vocabulary().words()));
  root.insert("mean", model.mean);
  root.insert("std", model.std_dev);
  if (model.length_estimator.fitted()) {
    Dict lengths = new_dict();
    lengths.insert("weights", model.length_estimator.weights);
    lengths.insert("bias", model.length_estimator.bias);
    root.insert("length_estimator", lengths);
  }
  if (state) {
    Dict training = new_dict();
    training.insert("step", state->step);
    training.insert("seed", static_cast<int64_t>(state->seed));
    training.insert("raw_weights", archive::tensor_list(state->raw_weights));
    training.insert("adam_first", archive::tensor_list(state->adam_first));
    training.insert("adam_second", archive::tensor_list(state->adam_second));
    training.insert("adam_steps", c10::List<int64_t>(state->adam_steps));
    root.insert("training", training);
  }

  archive::write(path, root);
}

FlowModel load_checkpoint(const std::string& path, TrainingState* state) {
  const Reader root(path, "", archive::read(path, kCheckpointFormat, kCheckpointVersion, "FlowMotion checkpoint"));

  FlowModel model;
  const Reader config = root.dict("config");
  model.config.network = archive::read_config(config.dict("network"), kNetworkFields);
  try {
    model.config.objective = parse_objective(config.text("objective"));
    model.config.text = archive::read_config(config.dict("text_encoder"), kTextFields);
    model.config.network.validate();
    model.config.text.validate();
  } catch (const std::invalid_argument& error) {
    throw FormatError(path + ": " + error.what());
  }
  model.config.sigma_min = config.real("sigma_min");
  model.config.skeleton = config.text("skeleton");
  model.config.fps = config.real("fps");

  Vocabulary vocabulary;
  try {
    vocabulary = Vocabulary::from_words(root.strings("vocabulary"));
  } catch (const std::invalid_argument& error) {
    throw FormatError(path + ": " + error.what());
  }
  model.text_encoder = std::make_shared<BuiltinTextEncoder>(std::move(vocabulary), model.config.text);
  archive::assign_weights(*model.text_encoder->module(), root.dict("text_encoder"), "text encoder");
  if (model.config.network.text_features != model.text_encoder->dim())
    throw FormatError(path + ": network expects text embeddings of " + std::to_string(model.config.network.text_features) +
                      ", the text encoder gives " + std::to_string(model.text_encoder->dim()));
  if (model.config.network.word_features != 0 && model.config.network.word_features != model.text_encoder->word_dim())
    throw FormatError(path + ": network expects word features of " + std::to_string(model.config.network.word_features) +
                      ", the text encoder gives " + std::to_string(model.text_encoder->word_dim()));
  model.network = MotionTransformer(model.config.network);
  archive::assign_weights(*model.network, root.dict("network"), "generator");
  model.network->eval();

  const int64_t D = model.config.network.motion_features;
  model.mean = archive::feature_vector(root, "mean", D);
  model.std_dev = archive::feature_vector(root, "std", D);
  if (root.has("length_estimator")) {
    const Reader lengths = root.dict("length_estimator");
    model.length_estimator.weights = archive::feature_vector(lengths, "weights", model.text_encoder->dim()).to(torch::kFloat32);
    model.length_estimator.bias = lengths.real("bias");
  }

  if (state) {
    *state = TrainingState{};
    if (root.has("training")) {
      const Reader training = root.dict("training");
      state->step = training.integer("step");
      state->seed = static_cast<uint64_t>(training.integer("seed"));
      state->raw_weights = training.tensors("raw_weights");
      state->adam_first = training.tensors("adam_first");
      state->adam_second = training.tensors("adam_second");
      state->adam_steps = training.integers("adam_steps");
      const size_t n = model.network->parameters().size();
      if (state->adam_first.size() != n || state->adam_second.size() != n || state->adam_steps.size() != n ||
          (!state->raw_weights.empty() && state->raw_weights.size() != n))
        throw FormatError(path + ": checkpoint's training state does not cover the generator's " + std::to_string(n) +
                          " parameters");
    }
  }
  return model;
}

}  // namespace flowmotion
