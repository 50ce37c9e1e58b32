// Checkpoint files of the model library (the generator's and the evaluator's): a LibTorch pickle
// archive (torch::pickle_save) of a string-keyed dictionary, which Python's torch.load also reads.
// Shared by the model and evaluation libraries; not bound to Python.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

namespace flowmotion::archive {

using Dict = c10::impl::GenericDict;

Dict new_dict();
// The module's parameters by name, detached copies.
Dict weights_dict(const torch::nn::Module& module);
c10::List<at::Tensor> tensor_list(const std::vector<torch::Tensor>& tensors);
c10::List<std::string> string_list(const std::vector<std::string>& strings);
std::string shape_of(const torch::Tensor& tensor);  // "[2, 3]"

// The root's "digest" entry: "sha256:" and the SHA-256 of every other entry, encoded in key order as
// tagged values (integers and reals as 8 bytes, strings and lists with their length, tensors as
// dtype, shape and contiguous bytes), so it covers the tensors and the configuration but not how the
// pickle lays them out. Files written before it existed have none and are read unchecked.
constexpr const char* kDigestKey = "digest";

// Writes `root` and its digest atomically (a temporary file, then a rename), so an interrupted save
// leaves the previous file intact. Throws IoError naming the path.
void write(const std::string& path, const Dict& root);

// Reads the archive at `path`, checks its "format" entry is `format`, its digest (when it has one)
// and its "version" entry is `version`. Throws IoError when the file cannot be opened, FormatError
// "PATH: not a DESCRIPTION (WHY)" when it is not such an archive (truncated files included),
// "PATH: DESCRIPTION is corrupted ..." when the contents do not match the digest, and a FormatError
// naming both versions when they differ. The returned dictionary holds no digest entry.
Dict read(const std::string& path, const std::string& format, int64_t version, const std::string& description);

// Reads fields of a stored dictionary, naming the file and the field in every error (FormatError).
class Reader {
 public:
  Reader(std::string path, std::string where, Dict dict);

  const c10::IValue& at(const std::string& key) const;
  bool has(const std::string& key) const;
  int64_t integer(const std::string& key) const;
  double real(const std::string& key) const;
  std::string text(const std::string& key) const;
  torch::Tensor tensor(const std::string& key) const;
  Reader dict(const std::string& key) const;
  std::vector<torch::Tensor> tensors(const std::string& key) const;
  std::vector<int64_t> integers(const std::string& key) const;
  std::vector<std::string> strings(const std::string& key) const;
  const Dict& raw() const { return dict_; }
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;

 private:
  std::string path_, where_;
  Dict dict_;
};

// One stored field of a configuration struct: its name and its member, an integer or a real. A field
// added after files were written is optional: where it is missing, reading gives `absent`.
template <class Config>
struct ConfigField {
  const char* name;
  int64_t Config::*integer;
  double Config::*real;
  bool optional = false;
  int64_t absent = 0;
};
template <class Config>
ConfigField<Config> integer_field(const char* name, int64_t Config::*member) {
  return {name, member, nullptr};
}
template <class Config>
ConfigField<Config> optional_integer_field(const char* name, int64_t Config::*member, int64_t absent) {
  return {name, member, nullptr, true, absent};
}
template <class Config>
ConfigField<Config> real_field(const char* name, double Config::*member) {
  return {name, nullptr, member};
}

// A configuration as a dictionary of its fields, and back. One field list serves both directions,
// so what is written and what is read cannot drift apart.
template <class Config>
Dict config_dict(const Config& config, const std::vector<ConfigField<Config>>& fields) {
  Dict d = new_dict();
  for (const auto& field : fields) {
    if (field.integer) d.insert(field.name, config.*field.integer);
    else d.insert(field.name, config.*field.real);
  }
  return d;
}
template <class Config>
Config read_config(const Reader& stored, const std::vector<ConfigField<Config>>& fields) {
  Config config;
  for (const auto& field : fields) {
    if (field.optional && !stored.has(field.name)) config.*field.integer = field.absent;
    else if (field.integer) config.*field.integer = stored.integer(field.name);
    else config.*field.real = stored.real(field.name);
  }
  return config;
}

// Copies the stored weights into `module`, requiring the same names and shapes; a FormatError lists
// every difference ("PATH: WHAT weights do not match the stored configuration: ...").
void assign_weights(torch::nn::Module& module, const Reader& stored, const std::string& what);

// A stored [D] vector named `key` of length `features`; FormatError naming both shapes otherwise.
torch::Tensor feature_vector(const Reader& root, const std::string& key, int64_t features);

}  // namespace flowmotion::archive
