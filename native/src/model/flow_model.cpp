#include "flowmotion/flow_model.hpp"

#include <torch/csrc/jit/serialization/pickle.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "flowmotion/error.hpp"

namespace flowmotion {
namespace {

using Dict = c10::impl::GenericDict;

Dict new_dict() { return Dict(c10::StringType::get(), c10::AnyType::get()); }

Dict weights_dict(const torch::nn::Module& module) {
  Dict out = new_dict();
  for (const auto& item : module.named_parameters()) out.insert(item.key(), item.value().detach().clone());
  return out;
}

c10::List<at::Tensor> tensor_list(const std::vector<torch::Tensor>& tensors) {
  c10::List<at::Tensor> list;
  for (const auto& tensor : tensors) list.push_back(tensor);
  return list;
}

Dict network_dict(const NetworkConfig& c) {
  Dict d = new_dict();
  d.insert("motion_features", c.motion_features);
  d.insert("text_features", c.text_features);
  d.insert("width", c.width);
  d.insert("layers", c.layers);
  d.insert("heads", c.heads);
  d.insert("feedforward", c.feedforward);
  d.insert("dropout", c.dropout);
  d.insert("max_frames", c.max_frames);
  return d;
}

Dict text_dict(const TextEncoderConfig& c) {
  Dict d = new_dict();
  d.insert("width", c.width);
  d.insert("layers", c.layers);
  d.insert("heads", c.heads);
  d.insert("feedforward", c.feedforward);
  d.insert("embedding", c.embedding);
  d.insert("max_tokens", c.max_tokens);
  d.insert("dropout", c.dropout);
  return d;
}

// Reads fields of a stored dictionary, naming the file and the field in every error.
class Reader {
 public:
  Reader(std::string path, std::string where, Dict dict)
      : path_(std::move(path)), where_(std::move(where)), dict_(std::move(dict)) {}

  const c10::IValue& at(const std::string& key) const {
    auto found = dict_.find(key);
    if (found == dict_.end()) fail(key, "is missing");
    return found->value();
  }
  bool has(const std::string& key) const { return dict_.find(key) != dict_.end(); }
  int64_t integer(const std::string& key) const {
    const auto& v = at(key);
    if (!v.isInt()) fail(key, "is not an integer");
    return v.toInt();
  }
  double real(const std::string& key) const {
    const auto& v = at(key);
    if (v.isInt()) return static_cast<double>(v.toInt());
    if (!v.isDouble()) fail(key, "is not a number");
    return v.toDouble();
  }
  std::string text(const std::string& key) const {
    const auto& v = at(key);
    if (!v.isString()) fail(key, "is not a string");
    return v.toStringRef();
  }
  torch::Tensor tensor(const std::string& key) const {
    const auto& v = at(key);
    if (!v.isTensor()) fail(key, "is not a tensor");
    return v.toTensor();
  }
  Reader dict(const std::string& key) const {
    const auto& v = at(key);
    if (!v.isGenericDict()) fail(key, "is not a dictionary");
    return Reader(path_, where_ + key + "/", v.toGenericDict());
  }
  std::vector<torch::Tensor> tensors(const std::string& key) const {
    const auto& v = at(key);
    if (!v.isList()) fail(key, "is not a list");
    std::vector<torch::Tensor> out;
    for (const auto& item : v.toListRef()) {
      if (!item.isTensor()) fail(key, "holds a non-tensor");
      out.push_back(item.toTensor());
    }
    return out;
  }
  std::vector<int64_t> integers(const std::string& key) const {
    const auto& v = at(key);
    if (!v.isList()) fail(key, "is not a list");
    std::vector<int64_t> out;
    for (const auto& item : v.toListRef()) {
      if (!item.isInt()) fail(key, "holds a non-integer");
      out.push_back(item.toInt());
    }
    return out;
  }
  std::vector<std::string> strings(const std::string& key) const {
    const auto& v = at(key);
    if (!v.isList()) fail(key, "is not a list");
    std::vector<std::string> out;
    for (const auto& item : v.toListRef()) {
      if (!item.isString()) fail(key, "holds a non-string");
      out.push_back(item.toStringRef());
    }
    return out;
  }
  const Dict& raw() const { return dict_; }
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw FormatError(path_ + ": checkpoint entry '" + where_ + key + "' " + problem);
  }

 private:
  std::string path_, where_;
  Dict dict_;
};

NetworkConfig read_network(const Reader& r) {
  NetworkConfig c;
  c.motion_features = r.integer("motion_features");
  c.text_features = r.integer("text_features");
  c.width = r.integer("width");
  c.layers = r.integer("layers");
  c.heads = r.integer("heads");
  c.feedforward = r.integer("feedforward");
  c.dropout = r.real("dropout");
  c.max_frames = r.integer("max_frames");
  return c;
}

TextEncoderConfig read_text(const Reader& r) {
  TextEncoderConfig c;
  c.width = r.integer("width");
  c.layers = r.integer("layers");
  c.heads = r.integer("heads");
  c.feedforward = r.integer("feedforward");
  c.embedding = r.integer("embedding");
  c.max_tokens = r.integer("max_tokens");
  c.dropout = r.real("dropout");
  return c;
}

std::string shape_of(const torch::Tensor& t) {
  std::ostringstream out;
  out << t.sizes();
  return out.str();
}

// Copies the stored weights into `module`, requiring the same names and shapes, and lists every
// difference in the error.
void assign_weights(torch::nn::Module& module, const Reader& stored, const std::string& path, const std::string& what) {
  std::vector<std::string> problems;
  auto parameters = module.named_parameters();
  for (auto& item : parameters) {
    if (!stored.has(item.key())) {
      problems.push_back("missing tensor '" + item.key() + "' of shape " + shape_of(item.value()));
      continue;
    }
    const auto& value = stored.at(item.key());
    if (!value.isTensor()) {
      problems.push_back("'" + item.key() + "' is not a tensor");
      continue;
    }
    const torch::Tensor tensor = value.toTensor();
    if (tensor.sizes() != item.value().sizes()) {
      problems.push_back("tensor '" + item.key() + "' has shape " + shape_of(tensor) + ", the configuration implies " +
                         shape_of(item.value()));
      continue;
    }
    torch::NoGradGuard no_grad;
    item.value().copy_(tensor);
  }
  for (const auto& entry : stored.raw())
    if (!parameters.contains(entry.key().toStringRef()))
      problems.push_back("unexpected tensor '" + entry.key().toStringRef() + "'");
  if (problems.empty()) return;
  std::string message = path + ": " + what + " weights do not match the stored configuration:";
  for (const auto& problem : problems) message += "\n  " + problem;
  throw FormatError(message);
}

}  // namespace

Objective parse_objective(const std::string& name) {
  if (name == "target") return Objective::target;
  if (name == "velocity") return Objective::velocity;
  if (name == "diffusion") return Objective::diffusion;
  throw std::invalid_argument("objective must be 'target', 'velocity' or 'diffusion', got '" + name + "'");
}

std::string objective_name(Objective objective) {
  switch (objective) {
    case Objective::target: return "target";
    case Objective::velocity: return "velocity";
    case Objective::diffusion: return "diffusion";
  }
  throw std::invalid_argument("unknown objective");
}

void save_checkpoint(const std::string& path, const FlowModel& model, const TrainingState* state) {
  Dict config = new_dict();
  config.insert("network", network_dict(model.config.network));
  config.insert("objective", objective_name(model.config.objective));
  config.insert("sigma_min", model.config.sigma_min);
  config.insert("text_encoder", text_dict(model.config.text));
  config.insert("skeleton", model.config.skeleton);
  config.insert("fps", model.config.fps);

  Dict root = new_dict();
  root.insert("format", std::string(kCheckpointFormat));
  root.insert("version", kCheckpointVersion);
  root.insert("config", config);
  root.insert("network", weights_dict(*model.network));
  root.insert("text_encoder", weights_dict(*model.text_encoder->module()));
  c10::List<std::string> vocabulary;
  for (const auto& word : model.text_encoder->vocabulary().words()) vocabulary.push_back(word);
  root.insert("vocabulary", vocabulary);
  root.insert("mean", model.mean);
  root.insert("std", model.std_dev);
  if (state) {
    Dict training = new_dict();
    training.insert("step", state->step);
    training.insert("seed", static_cast<int64_t>(state->seed));
    training.insert("raw_weights", tensor_list(state->raw_weights));
    training.insert("adam_first", tensor_list(state->adam_first));
    training.insert("adam_second", tensor_list(state->adam_second));
    training.insert("adam_steps", c10::List<int64_t>(state->adam_steps));
    root.insert("training", training);
  }

  const std::vector<char> bytes = torch::pickle_save(root);
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError("cannot write checkpoint " + temporary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw IoError("cannot write checkpoint " + temporary);
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) throw IoError("cannot move checkpoint into place at " + path + ": " + error.message());
}

FlowModel load_checkpoint(const std::string& path, TrainingState* state) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open checkpoint " + path);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  c10::IValue loaded;
  try {
    loaded = torch::pickle_load(bytes);
  } catch (const std::exception&) {
    throw FormatError(path + ": not a FlowMotion checkpoint (unreadable archive)");
  }
  if (!loaded.isGenericDict()) throw FormatError(path + ": not a FlowMotion checkpoint (no dictionary)");
  const Reader root(path, "", loaded.toGenericDict());
  if (!root.has("format") || !root.at("format").isString() || root.text("format") != kCheckpointFormat)
    throw FormatError(path + ": not a FlowMotion checkpoint");
  const int64_t version = root.integer("version");
  if (version != kCheckpointVersion)
    throw FormatError(path + ": checkpoint format version " + std::to_string(version) + ", this build reads version " +
                      std::to_string(kCheckpointVersion));

  FlowModel model;
  const Reader config = root.dict("config");
  model.config.network = read_network(config.dict("network"));
  try {
    model.config.objective = parse_objective(config.text("objective"));
    model.config.text = read_text(config.dict("text_encoder"));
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
  assign_weights(*model.text_encoder->module(), root.dict("text_encoder"), path, "text encoder");
  if (model.config.network.text_features != model.text_encoder->dim())
    throw FormatError(path + ": network expects text embeddings of " + std::to_string(model.config.network.text_features) +
                      ", the text encoder gives " + std::to_string(model.text_encoder->dim()));
  model.network = MotionTransformer(model.config.network);
  assign_weights(*model.network, root.dict("network"), path, "generator");
  model.network->eval();

  const int64_t D = model.config.network.motion_features;
  model.mean = root.tensor("mean");
  model.std_dev = root.tensor("std");
  for (const auto& [name, tensor] : {std::pair{"mean", model.mean}, std::pair{"std", model.std_dev}})
    if (tensor.dim() != 1 || tensor.size(0) != D)
      throw FormatError(path + ": checkpoint entry '" + name + "' has shape " + shape_of(tensor) + ", expected [" +
                        std::to_string(D) + "]");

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
