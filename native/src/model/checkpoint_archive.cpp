#include "flowmotion/model/checkpoint_archive.hpp"

#include <caffe2/serialize/inline_container.h>
#include <caffe2/serialize/read_adapter_interface.h>
#include <torch/csrc/jit/serialization/import_read.h>
#include <torch/csrc/jit/serialization/pickle.h>
#include <torch/csrc/jit/serialization/storage_context.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "flowmotion/common/error.hpp"
#include "flowmotion/model/pickle_check.hpp"
#include "flowmotion/model/sha256.hpp"

namespace flowmotion::archive {
namespace {

constexpr const char* kDigestAlgorithm = "sha256:";

// Feeds `value` to `hash` as the tagged encoding the header describes. `where` names the entry for
// the error an unsupported type raises.
void feed(Sha256& hash, const c10::IValue& value, const std::string& where);

void feed_tag(Sha256& hash, char tag) { hash.update(&tag, 1); }
void feed_count(Sha256& hash, uint64_t count) { hash.update(&count, sizeof count); }
void feed_text(Sha256& hash, const std::string& text) {
  feed_count(hash, text.size());
  hash.update(text.data(), text.size());
}

void feed_dict(Sha256& hash, const Dict& dict, const std::string& where, bool skip_digest) {
  std::vector<std::pair<std::string, const c10::IValue*>> entries;
  for (const auto& entry : dict) {
    if (!entry.key().isString()) throw FormatError(where + " has a key that is not a string");
    if (skip_digest && entry.key().toStringRef() == kDigestKey) continue;
    entries.emplace_back(entry.key().toStringRef(), &entry.value());
  }
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  feed_tag(hash, 'm');
  feed_count(hash, entries.size());
  for (const auto& [key, value] : entries) {
    feed_text(hash, key);
    feed(hash, *value, where + key + "/");
  }
}

void feed(Sha256& hash, const c10::IValue& value, const std::string& where) {
  if (value.isNone()) {
    feed_tag(hash, 'n');
  } else if (value.isBool()) {
    feed_tag(hash, 'b');
    const uint8_t flag = value.toBool();
    hash.update(&flag, 1);
  } else if (value.isInt()) {
    feed_tag(hash, 'i');
    const int64_t integer = value.toInt();
    hash.update(&integer, sizeof integer);
  } else if (value.isDouble()) {
    feed_tag(hash, 'd');
    const double real = value.toDouble();
    hash.update(&real, sizeof real);
  } else if (value.isString()) {
    feed_tag(hash, 's');
    feed_text(hash, value.toStringRef());
  } else if (value.isTensor()) {
    const torch::Tensor tensor = value.toTensor().cpu().contiguous();
    feed_tag(hash, 't');
    feed_text(hash, std::string(c10::toString(tensor.scalar_type())));
    feed_count(hash, static_cast<uint64_t>(tensor.dim()));
    for (const int64_t size : tensor.sizes()) hash.update(&size, sizeof size);
    hash.update(tensor.data_ptr(), tensor.nbytes());
  } else if (value.isList()) {
    const auto items = value.toListRef();
    feed_tag(hash, 'l');
    feed_count(hash, items.size());
    for (const auto& item : items) feed(hash, item, where);
  } else if (value.isGenericDict()) {
    feed_dict(hash, value.toGenericDict(), where, false);
  } else {
    throw FormatError("checkpoint entry '" + where + "' holds a " + value.tagKind() + ", which checkpoints do not store");
  }
}

// "sha256:HEX" of every entry of `root` but the digest.
std::string contents_digest(const Dict& root) {
  Sha256 hash;
  feed_dict(hash, root, "", true);
  return kDigestAlgorithm + hash.hex_digest();
}

// The archive's bytes as the zip reader reads them. LibTorch's own in-memory reader (torch::pickle_load's)
// copies whatever is asked for, past the end of the bytes when a damaged archive's directory points
// there (found by the checkpoint fuzzer); this one gives only the bytes that exist, so the zip reader
// reports a short read.
class BoundedReader final : public caffe2::serialize::ReadAdapterInterface {
 public:
  explicit BoundedReader(const std::vector<char>& bytes) : bytes_(bytes) {}
  size_t size() const override { return bytes_.size(); }
  size_t read(uint64_t position, void* out, size_t count, const char* /*what*/) const override {
    if (position >= bytes_.size()) return 0;
    const size_t available = std::min<uint64_t>(count, bytes_.size() - position);
    std::copy_n(bytes_.data() + position, available, static_cast<char*>(out));
    return available;
  }

 private:
  const std::vector<char>& bytes_;
};

// The pickle record of torch::pickle_save's archives, and the folder of its tensors' records.
constexpr const char* kPickleRecord = "data.pkl";
const std::string kTensorFolder = "data/";

// Every tensor record as a storage of the bytes it holds. The unpickler would size a storage by the
// element count the pickle claims, reading past the record where a damaged pickle claims more (found by
// the checkpoint fuzzer); given these, a tensor larger than its record is refused when it is built.
std::shared_ptr<torch::jit::DeserializationStorageContext> record_storages(caffe2::serialize::PyTorchStreamReader& reader) {
  auto storages = std::make_shared<torch::jit::DeserializationStorageContext>();
  for (const std::string& name : reader.getAllRecords()) {
    if (name.rfind(kTensorFolder, 0) != 0) continue;
    auto [bytes, size] = reader.getRecord(name);
    storages->addStorage(name.substr(kTensorFolder.size()),
                         c10::Storage(c10::Storage::use_byte_size_t(), size, std::move(bytes), nullptr, /*resizable=*/false));
  }
  return storages;
}

// Throws FormatError where `value` holds what no checkpoint stores and the readers would trip over: a
// dictionary key that is not a string, a quantized tensor (LibTorch refuses to copy one into weights),
// or a tensor reaching past the bytes of its storage (record_storages'): LibTorch builds a tensor of
// whatever type and shape the pickle gives over whatever record it names, unchecked.
void check_contents(const c10::IValue& value, const std::string& where) {
  if (value.isTensor()) {
    const torch::Tensor& tensor = value.toTensor();
    if (tensor.is_quantized()) throw FormatError("entry '" + where + "' is a quantized tensor, which checkpoints do not store");
    if (tensor.numel() == 0) return;
    // Bytes up to the last element: (offset + sum of (size - 1) * stride + 1) * element size.
    bool overflow = tensor.storage_offset() < 0;
    int64_t last = tensor.storage_offset(), bytes = 0;
    for (int64_t d = 0; d < tensor.dim() && !overflow; ++d) {
      int64_t reach = 0;
      overflow = tensor.stride(d) < 0 || __builtin_mul_overflow(tensor.size(d) - 1, tensor.stride(d), &reach) ||
                 __builtin_add_overflow(last, reach, &last);
    }
    overflow = overflow || __builtin_mul_overflow(last + 1, static_cast<int64_t>(tensor.element_size()), &bytes);
    if (overflow || static_cast<uint64_t>(bytes) > tensor.storage().nbytes())
      throw FormatError("entry '" + where + "' is a tensor of shape " + shape_of(tensor) + " reaching " +
                        (overflow ? std::string("beyond any size") : std::to_string(bytes) + " bytes") + " into a record of " +
                        std::to_string(tensor.storage().nbytes()));
  } else if (value.isList()) {
    for (const auto& item : value.toListRef()) check_contents(item, where);
  } else if (value.isGenericDict()) {
    for (const auto& entry : value.toGenericDict()) {
      if (!entry.key().isString()) throw FormatError("entry '" + where + "' has a key that is not a string");
      check_contents(entry.value(), where + (where.empty() ? "" : "/") + entry.key().toStringRef());
    }
  }
}

// torch::pickle_load's reading, through the bounded reader, after check_pickle has walked the pickle
// (LibTorch's unpickler would first allocate and fill whatever length a damaged one claims), and
// with its tensors checked against their records; only those checks throw FormatError, LibTorch c10::Error.
c10::IValue unpickle(const std::vector<char>& bytes) {
  caffe2::serialize::PyTorchStreamReader reader(std::make_shared<BoundedReader>(bytes));
  const auto [pickle, pickle_size] = reader.getRecord(kPickleRecord);
  check_pickle(static_cast<const char*>(pickle.get()), pickle_size);
  c10::IValue loaded =
      torch::jit::readArchiveAndTensors("data", /*pickle_prefix=*/"", /*tensor_prefix=*/"", c10::nullopt, c10::nullopt,
                                        c10::nullopt, reader, torch::jit::Unpickler::defaultTypeParser, record_storages(reader));
  check_contents(loaded, "");
  return loaded;
}

std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }

}  // namespace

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
  Dict stored = root.copy();
  stored.insert_or_assign(kDigestKey, contents_digest(root));
  const std::vector<char> bytes = torch::pickle_save(stored);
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
    loaded = unpickle(bytes);
  } catch (const FormatError& damaged) {
    throw FormatError(path + ": " + description + " is damaged: its record " + kPickleRecord + ", " + damaged.what() +
                      " (copy it again)");
  } catch (const std::exception& error) {
    throw FormatError(path + ": not a " + description + " (unreadable archive of " + std::to_string(bytes.size()) +
                      " bytes, truncated or damaged: " + first_line(error.what()) + ")");
  }
  if (!loaded.isGenericDict()) throw FormatError(path + ": not a " + description + " (no dictionary)");
  Dict contents = loaded.toGenericDict();
  const Reader root(path, "", contents);
  if (!root.has("format") || !root.at("format").isString() || root.text("format") != format)
    throw FormatError(path + ": not a " + description);
  if (root.has(kDigestKey)) {
    const std::string stored = root.text(kDigestKey);
    std::string computed;
    try {
      computed = contents_digest(contents);
    } catch (const FormatError& error) {
      throw FormatError(path + ": " + description + " is corrupted: " + error.what());
    }
    if (stored != computed)
      throw FormatError(path + ": " + description + " is corrupted: its contents give digest " + computed + ", the file stores " +
                        stored + " (damaged since it was written: copy it again)");
    contents.erase(contents.find(kDigestKey));
  }
  const int64_t stored = root.integer("version");
  if (stored != version)
    throw FormatError(path + ": " + description + " format version " + std::to_string(stored) + ", this build reads version " +
                      std::to_string(version));
  return contents;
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
