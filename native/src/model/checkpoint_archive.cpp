#include "flowmotion/model/checkpoint_archive.hpp"

#include <torch/csrc/jit/serialization/pickle.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "flowmotion/common/error.hpp"

namespace flowmotion::archive {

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

c10::List<std::string> string_list(const std::vector<std::string>& strings) {
  c10::List<std::string> list;
  for (const auto& text : strings) list.push_back(text);
  return list;
}

std::string shape_of(const torch::Tensor& t) {
  std::ostringstream out;
  out << t.sizes();
  return out.str();
}

void write(const std::string& path, const Dict& root) {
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

Dict read(const std::string& path, const std::string& format, int64_t version, const std::string& description) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open checkpoint " + path);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  c10::IValue loaded;
  try {
    loaded = torch::pickle_load(bytes);
  } catch (const std::exception&) {
    throw FormatError(path + ": not a " + description + " (unreadable archive)");
  }
  if (!loaded.isGenericDict()) throw FormatError(path + ": not a " + description + " (no dictionary)");
  const Reader root(path, "", loaded.toGenericDict());
  if (!root.has("format") || !root.at("format").isString() || root.text("format") != format)
    throw FormatError(path + ": not a " + description);
  const int64_t stored = root.integer("version");
  if (stored != version)
    throw FormatError(path + ": " + description + " format version " + std::to_string(stored) +
                      ", this build reads version " + std::to_string(version));
  return root.raw();
}

Reader::Reader(std::string path, std::string where, Dict dict)
    : path_(std::move(path)), where_(std::move(where)), dict_(std::move(dict)) {}

const c10::IValue& Reader::at(const std::string& key) const {
  auto found = dict_.find(key);
  if (found == dict_.end()) fail(key, "is missing");
  return found->value();
}

bool Reader::has(const std::string& key) const { return dict_.find(key) != dict_.end(); }

int64_t Reader::integer(const std::string& key) const {
  const auto& v = at(key);
  if (!v.isInt()) fail(key, "is not an integer");
  return v.toInt();
}

double Reader::real(const std::string& key) const {
  const auto& v = at(key);
  if (v.isInt()) return static_cast<double>(v.toInt());
  if (!v.isDouble()) fail(key, "is not a number");
  return v.toDouble();
}

std::string Reader::text(const std::string& key) const {
  const auto& v = at(key);
  if (!v.isString()) fail(key, "is not a string");
  return v.toStringRef();
}

torch::Tensor Reader::tensor(const std::string& key) const {
  const auto& v = at(key);
  if (!v.isTensor()) fail(key, "is not a tensor");
  return v.toTensor();
}

Reader Reader::dict(const std::string& key) const {
  const auto& v = at(key);
  if (!v.isGenericDict()) fail(key, "is not a dictionary");
  return Reader(path_, where_ + key + "/", v.toGenericDict());
}

std::vector<torch::Tensor> Reader::tensors(const std::string& key) const {
  const auto& v = at(key);
  if (!v.isList()) fail(key, "is not a list");
  std::vector<torch::Tensor> out;
  for (const auto& item : v.toListRef()) {
    if (!item.isTensor()) fail(key, "holds a non-tensor");
    out.push_back(item.toTensor());
  }
  return out;
}

std::vector<int64_t> Reader::integers(const std::string& key) const {
  const auto& v = at(key);
  if (!v.isList()) fail(key, "is not a list");
  std::vector<int64_t> out;
  for (const auto& item : v.toListRef()) {
    if (!item.isInt()) fail(key, "holds a non-integer");
    out.push_back(item.toInt());
  }
  return out;
}

std::vector<std::string> Reader::strings(const std::string& key) const {
  const auto& v = at(key);
  if (!v.isList()) fail(key, "is not a list");
  std::vector<std::string> out;
  for (const auto& item : v.toListRef()) {
    if (!item.isString()) fail(key, "holds a non-string");
    out.push_back(item.toStringRef());
  }
  return out;
}

void Reader::fail(const std::string& key, const std::string& problem) const {
  throw FormatError(path_ + ": checkpoint entry '" + where_ + key + "' " + problem);
}

void assign_weights(torch::nn::Module& module, const Reader& stored, const std::string& what) {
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
  std::string message = stored.path() + ": " + what + " weights do not match the stored configuration:";
  for (const auto& problem : problems) message += "\n  " + problem;
  throw FormatError(message);
}

torch::Tensor feature_vector(const Reader& root, const std::string& key, int64_t features) {
  const torch::Tensor tensor = root.tensor(key);
  if (tensor.dim() != 1 || tensor.size(0) != features)
    throw FormatError(root.path() + ": checkpoint entry '" + key + "' has shape " + shape_of(tensor) + ", expected [" +
                      std::to_string(features) + "]");
  return tensor;
}

}  // namespace flowmotion::archive
