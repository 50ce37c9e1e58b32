#include "flowmotion/model/distributed.hpp"

#include <torch/csrc/autograd/utils/lambda_post_hook.h>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "flowmotion/common/error.hpp"

namespace flowmotion {
namespace {

using Clock = std::chrono::steady_clock;
using c10d::Work;

std::string serialise(const RunDescription& description) {
  std::string out;
  for (const auto& [name, value] : description) out += name + "=" + value + "\n";
  return out;
}

RunDescription deserialise(const std::vector<uint8_t>& bytes) {
  RunDescription out;
  std::istringstream in(std::string(bytes.begin(), bytes.end()));
  for (std::string line; std::getline(in, line);) {
    const size_t split = line.find('=');
    out.emplace_back(line.substr(0, split), split == std::string::npos ? "" : line.substr(split + 1));
  }
  return out;
}

std::vector<uint8_t> bytes_of(const std::string& text) { return {text.begin(), text.end()}; }

bool is_loopback(const std::string& address) {
  return address == "localhost" || address.rfind("127.", 0) == 0 || address == "::1";
}

std::string joined(const std::vector<std::string>& lines, const std::string& separator) {
  std::string out;
  for (size_t i = 0; i < lines.size(); ++i) out += (i ? separator : "") + lines[i];
  return out;
}

std::string seconds_text(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", seconds);
  return text;
}

std::string heartbeat_key(int rank) { return "heartbeat/" + std::to_string(rank); }
std::string finished_key(int rank) { return "finished/" + std::to_string(rank); }
const std::string kFaultKey = "fault";

// The run's store: hosted by rank 0's first connection (`host`), or by torchrun's agent.
c10::intrusive_ptr<c10d::Store> connect_store(const DistributedOptions& options, bool host) {
  host = host && options.agent_store_prefix.empty();
  c10d::TCPStoreOptions store_options;
  store_options.port = static_cast<uint16_t>(options.master_port);
  store_options.isServer = host;
  store_options.waitWorkers = false;  // the join below names the ranks that do not come
  store_options.timeout = std::chrono::milliseconds(static_cast<int64_t>(options.timeout_seconds * 1000));
  try {
    auto store = c10::make_intrusive<c10d::TCPStore>(options.master_addr, store_options);
    if (options.agent_store_prefix.empty()) return store;
    return c10::make_intrusive<c10d::PrefixStore>(options.agent_store_prefix, store);
  } catch (const std::exception& e) {
    const std::string where = options.master_addr + ":" + std::to_string(options.master_port);
    throw std::runtime_error(host ? "rank 0 cannot host the store at " + where + " (is the port in use?): " + e.what()
                                  : "rank " + std::to_string(options.rank) + " cannot reach the master (rank 0) at " + where +
                                        " within " + seconds_text(options.timeout_seconds) + ": " + e.what());
  }
}

}  // namespace

void DistributedOptions::validate() const {
  require(world_size >= 1, "world_size must be at least 1, got " + std::to_string(world_size));
  require(rank >= 0 && rank < world_size,
          "rank must be in [0, world_size - 1] = [0, " + std::to_string(world_size - 1) + "], got " + std::to_string(rank));
  require(master_port >= 1 && master_port <= 65535, "master port must be in [1, 65535], got " + std::to_string(master_port));
  require(!master_addr.empty(), "the master's address must not be empty");
  require(timeout_seconds > 0, "the distributed timeout must be positive (seconds)");
}

std::vector<std::string> description_differences(const RunDescription& master, const RunDescription& theirs, int rank) {
  std::vector<std::string> out;
  auto value_in = [](const RunDescription& description, const std::string& name) -> std::optional<std::string> {
    for (const auto& [key, value] : description)
      if (key == name) return value;
    return std::nullopt;
  };
  const std::string who = "rank " + std::to_string(rank);
  for (const auto& [name, value] : master) {
    const auto other = value_in(theirs, name);
    if (!other) out.push_back(name + ": " + who + " has none, rank 0 has " + value);
    else if (*other != value) out.push_back(name + ": " + who + " has " + *other + ", rank 0 has " + value);
  }
  for (const auto& [name, value] : theirs)
    if (!value_in(master, name)) out.push_back(name + ": " + who + " has " + value + ", rank 0 has none");
  return out;
}

std::pair<int64_t, int64_t> shard_rows(int64_t batch, int world_size, int rank) {
  require(world_size >= 1 && rank >= 0 && rank < world_size, "shard_rows: rank out of range");
  require(batch >= world_size, "the global batch size (" + std::to_string(batch) + ") must be at least the number of ranks (" +
                                   std::to_string(world_size) + ")");
  const int64_t base = batch / world_size, extra = batch % world_size;
  const int64_t first = rank * base + std::min<int64_t>(rank, extra);
  return {first, first + base + (rank < extra ? 1 : 0)};
}

std::vector<std::pair<size_t, size_t>> bucket_ranges(const std::vector<torch::Tensor>& tensors, int64_t bucket_bytes) {
  std::vector<std::pair<size_t, size_t>> out;
  size_t begin = 0;
  int64_t bytes = 0;
  for (size_t i = 0; i < tensors.size(); ++i) {
    const int64_t size = tensors[i].numel() * static_cast<int64_t>(tensors[i].element_size());
    if (i > begin && bytes + size > bucket_bytes) {
      out.emplace_back(begin, i);
      begin = i;
      bytes = 0;
    }
    bytes += size;
  }
  if (begin < tensors.size()) out.emplace_back(begin, tensors.size());
  return out;
}

uint64_t fingerprint(const void* bytes, size_t size, uint64_t hash) {
  const auto* p = static_cast<const unsigned char*>(bytes);
  for (size_t i = 0; i < size; ++i) hash = (hash ^ p[i]) * 0x100000001b3ull;
  return hash;
}

std::string file_fingerprint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read " + path + " to compare it across ranks");
  uint64_t hash = fingerprint(nullptr, 0);
  std::vector<char> chunk(1 << 20);
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    hash = fingerprint(chunk.data(), static_cast<size_t>(in.gcount()), hash);
  }
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
  return text;
}

// The store, the Gloo process group and the watchdog of one rank.
class ProcessGroupConnection {
 public:
  ProcessGroupConnection(const DistributedOptions& options, const RunDescription& description)
      : options_(options), timeout_(static_cast<int64_t>(options.timeout_seconds * 1000)) {
    store_ = connect_store(options, options.rank == 0);
    join(description);
    auto gloo_options = c10d::ProcessGroupGloo::Options::create(timeout_);
    gloo_options->devices.push_back(device());
    gloo_options->threads = 2;  // two buckets in flight at once
    try {
      group_ = c10::make_intrusive<c10d::ProcessGroupGloo>(c10::make_intrusive<c10d::PrefixStore>("gloo", store_), options.rank,
                                                           options.world_size, gloo_options);
    } catch (const std::exception& e) {
      throw std::runtime_error("rank " + std::to_string(options.rank) + " cannot connect to the other ranks: " + e.what() +
                               " (set GLOO_SOCKET_IFNAME to the interface the machines share)");
    }
    watchdog_ = std::thread([this] { watch(); });
  }

  ~ProcessGroupConnection() { stop_watching(); }

  c10d::ProcessGroupGloo& group() { return *group_; }

  // Waits for `work`, throwing the watchdog's verdict as soon as it has one.
  void wait(const c10::intrusive_ptr<Work>& work, const std::string& what) {
    while (true) {
      if (auto found = verdict()) throw std::runtime_error(*found);
      try {
        work->wait(kHeartbeatPeriod);
        return;
      } catch (const std::exception&) {
        if (work->isCompleted()) break;  // else only this slice of the wait ran out
      }
    }
    // The work may have completed just as the slice ran out: waiting on completed work returns at
    // once, with the work's own outcome rather than the slice's.
    try {
      work->wait(kHeartbeatPeriod);
    } catch (const std::exception& e) {
      throw std::runtime_error(named_failure(what + " failed on rank " + std::to_string(options_.rank) + ": " + e.what()));
    }
  }

  void report_failure(const std::string& message) noexcept {
    if (verdict()) return;  // the failure came from another rank
    try {
      store_->set(kFaultKey, bytes_of("rank " + std::to_string(options_.rank) + " failed: " + message));
    } catch (const std::exception&) {
      // The store is gone: the other ranks learn of this rank's end from its heartbeat.
    }
  }

  // Polls with check() rather than a blocking wait: a TCPStore client cannot abandon a wait it
  // started, and this one must give way to the watchdog's verdict.
  void wait_for_master(const std::string& key) {
    if (options_.rank == 0) return store_->set(key, bytes_of("1"));
    while (!store_->check({key})) {
      std::unique_lock<std::mutex> lock(mutex_);
      if (wake_.wait_for(lock, kHeartbeatPeriod, [&] { return verdict_.has_value(); })) throw std::runtime_error(*verdict_);
    }
  }

  void mark_finished() { store_->set(finished_key(options_.rank), bytes_of("1")); }

  void stop_watching() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    if (watchdog_.joinable()) watchdog_.join();
  }

 private:
  std::optional<std::string> verdict() {
    std::lock_guard<std::mutex> lock(mutex_);
    return verdict_;
  }

  // A collective failed (typically a peer's connection closed): wait for the watchdog to tell
  // which rank ended, so that the message names it.
  std::string named_failure(const std::string& failure) {
    std::unique_lock<std::mutex> lock(mutex_);
    wake_.wait_for(lock, timeout_ + 2 * kHeartbeatPeriod, [&] { return verdict_.has_value() || stopping_; });
    return verdict_ ? *verdict_ + " (" + failure + ")" : failure;
  }

  // Publishes this rank's description, waits for every rank's (naming those that do not come) and
  // refuses to go on when any differs from rank 0's. Every rank reads all descriptions before any
  // leaves, so that rank 0 keeps the store up until each rank has its verdict.
  void join(const RunDescription& description) {
    const int W = options_.world_size;
    store_->add(heartbeat_key(options_.rank), 1);
    store_->set("description/" + std::to_string(options_.rank), bytes_of(serialise(description)));
    wait_for_every_rank("description/", "did not join");
    const RunDescription master = deserialise(store_->get("description/0"));
    std::vector<std::string> differences;
    for (int rank = 1; rank < W; ++rank) {
      const auto found = description_differences(master, deserialise(store_->get("description/" + std::to_string(rank))), rank);
      differences.insert(differences.end(), found.begin(), found.end());
    }
    store_->set("checked/" + std::to_string(options_.rank), bytes_of("1"));
    wait_for_every_rank("checked/", "did not finish comparing the configurations");
    if (differences.empty()) return;
    // Rank 0 hosts the store: it leaves last, once no rank is still waiting for an answer from it.
    if (options_.rank != 0) store_->set("refused/" + std::to_string(options_.rank), bytes_of("1"));
    else
      for (int rank = 1; rank < W; ++rank) store_->wait({"refused/" + std::to_string(rank)}, timeout_);
    throw std::invalid_argument(
        "the ranks were started with different configurations or data, so they refuse to "
        "train together; start every rank with the same options and files:\n  " +
        joined(differences, "\n  "));
  }

  void wait_for_every_rank(const std::string& prefix, const std::string& otherwise) {
    std::vector<std::string> keys;
    for (int rank = 0; rank < options_.world_size; ++rank) keys.push_back(prefix + std::to_string(rank));
    try {
      store_->wait(keys, timeout_);
    } catch (const std::exception& e) {
      std::vector<std::string> missing;
      for (int rank = 0; rank < options_.world_size; ++rank)
        if (!store_->check({keys[static_cast<size_t>(rank)]})) missing.push_back(std::to_string(rank));
      if (missing.empty()) throw;
      throw std::runtime_error("rank(s) " + joined(missing, ", ") + " of " + std::to_string(options_.world_size) + " " +
                               otherwise + " within " + seconds_text(options_.timeout_seconds) +
                               " (started with the same --world-size and --master?): " + e.what());
    }
  }

  std::shared_ptr<::gloo::transport::Device> device() const {
    if (!options_.interface.empty()) return c10d::ProcessGroupGloo::createDeviceForInterface(options_.interface);
    if (is_loopback(options_.master_addr)) return c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
    return c10d::ProcessGroupGloo::createDefaultDevice();
  }

  // The watchdog's loop, on its own store connection (a TCPStore client serves one thread).
  void watch() {
    const int W = options_.world_size;
    std::vector<int64_t> beats(static_cast<size_t>(W), -1);
    std::vector<Clock::time_point> moved(static_cast<size_t>(W), Clock::now());
    try {
      const auto store = connect_store(options_, false);
      while (true) {
        {
          std::unique_lock<std::mutex> lock(mutex_);
          if (wake_.wait_for(lock, kHeartbeatPeriod, [&] { return stopping_; })) return;
        }
        store->add(heartbeat_key(options_.rank), 1);
        if (store->check({kFaultKey})) {
          const auto message = store->get(kFaultKey);
          return conclude(std::string(message.begin(), message.end()));
        }
        for (int rank = 0; rank < W; ++rank) {
          if (rank == options_.rank) continue;
          const auto index = static_cast<size_t>(rank);
          const int64_t beat = store->add(heartbeat_key(rank), 0);
          if (beat != beats[index]) {
            beats[index] = beat;
            moved[index] = Clock::now();
          } else if (Clock::now() - moved[index] > timeout_ && !store->check({finished_key(rank)})) {
            return conclude("rank " + std::to_string(rank) + " stopped responding: no heartbeat for " +
                            seconds_text(options_.timeout_seconds) +
                            " (the process ended, hung, or its machine is "
                            "unreachable); every rank stops");
          }
        }
      }
    } catch (const std::exception& e) {
      conclude("the master (rank 0 at " + options_.master_addr + ":" + std::to_string(options_.master_port) +
               ") stopped answering: " + e.what() + "; every rank stops");
    }
  }

  void conclude(const std::string& message) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;  // the run ended; the master may already have left
      verdict_ = message;
    }
    wake_.notify_all();
  }

  DistributedOptions options_;
  std::chrono::milliseconds timeout_;
  c10::intrusive_ptr<c10d::Store> store_;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group_;
  std::thread watchdog_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::optional<std::string> verdict_;
};

namespace {

c10d::AllreduceOptions summing() {
  c10d::AllreduceOptions options;
  options.reduceOp = c10d::ReduceOp::SUM;
  return options;
}

// Packs each bucket of `tensors` into one flat tensor, runs `collective` on it as soon as it is
// packed, then waits for each and unpacks the results into the tensors.
void bucketed(ProcessGroupConnection& connection, const std::vector<torch::Tensor>& tensors, const std::string& what,
              const std::function<c10::intrusive_ptr<Work>(std::vector<at::Tensor>&)>& collective) {
  for (const auto& tensor : tensors)
    require(tensor.scalar_type() == torch::kFloat32, what + ": only float32 tensors are exchanged");
  torch::NoGradGuard no_grad;
  const auto ranges = bucket_ranges(tensors, kGradientBucketBytes);
  std::vector<std::vector<at::Tensor>> flats;
  std::vector<c10::intrusive_ptr<Work>> works;
  flats.reserve(ranges.size());
  for (const auto& [begin, end] : ranges) {
    std::vector<torch::Tensor> pieces;
    for (size_t i = begin; i < end; ++i) pieces.push_back(tensors[i].reshape({-1}));
    flats.push_back({torch::cat(pieces)});
    works.push_back(collective(flats.back()));
  }
  for (size_t bucket = 0; bucket < ranges.size(); ++bucket) {
    connection.wait(works[bucket], what);
    int64_t offset = 0;
    for (size_t i = ranges[bucket].first; i < ranges[bucket].second; ++i) {
      const int64_t n = tensors[i].numel();
      tensors[i].copy_(flats[bucket][0].slice(0, offset, offset + n).view_as(tensors[i]));
      offset += n;
    }
  }
}

}  // namespace

DataParallel::DataParallel(const DistributedOptions& options, const RunDescription& description) : options_(options) {
  options_.validate();
  require(options_.enabled(), "DataParallel needs a world of at least 2 ranks");
  connection_ = std::make_unique<ProcessGroupConnection>(options_, description);
}

DataParallel::~DataParallel() = default;

void DataParallel::sum(const std::vector<torch::Tensor>& tensors) {
  bucketed(*connection_, tensors, "the all-reduce",
           [&](std::vector<at::Tensor>& flat) { return connection_->group().allreduce(flat, summing()); });
}

void DataParallel::broadcast_from_master(const std::vector<torch::Tensor>& tensors) {
  c10d::BroadcastOptions from_master;
  from_master.rootRank = 0;
  bucketed(*connection_, tensors, "the broadcast from rank 0",
           [&](std::vector<at::Tensor>& flat) { return connection_->group().broadcast(flat, from_master); });
}

void DataParallel::wait_for_master(const std::string& milestone) { connection_->wait_for_master("milestone/" + milestone); }

void DataParallel::report_failure(const std::string& message) noexcept { connection_->report_failure(message); }

void DataParallel::finish() {
  connection_->mark_finished();
  connection_->wait(connection_->group().barrier(), "the final barrier");
  connection_->stop_watching();
}

struct OverlappedGradientSum::Bucket {
  std::vector<size_t> parameters;  // in the order backward produces them
  int64_t elements = 0;
  std::vector<at::Tensor> flat;  // [elements] float32, one tensor: what Gloo all-reduces
  size_t pending = 0;            // gradients still to come this backward
  c10::intrusive_ptr<Work> work;
};

OverlappedGradientSum::OverlappedGradientSum(DataParallel& group, std::vector<torch::Tensor> sources,
                                             std::vector<torch::Tensor> targets, int64_t bucket_bytes)
    : group_(group),
      sources_(std::move(sources)),
      targets_(std::move(targets)),
      bucket_of_(sources_.size()),
      offset_of_(sources_.size()),
      taken_(sources_.size()),
      absent_(sources_.size()) {
  require(sources_.size() == targets_.size(), "OverlappedGradientSum: one target per source");
  for (size_t i = 0; i < sources_.size(); ++i) {
    require(sources_[i].is_leaf() && sources_[i].requires_grad(), "OverlappedGradientSum: the sources must be trainable leaves");
    require(targets_[i].scalar_type() == torch::kFloat32 && targets_[i].sizes() == sources_[i].sizes(),
            "OverlappedGradientSum: each target must be a float32 tensor of its source's shape");
  }
  const std::vector<torch::Tensor> reversed(targets_.rbegin(), targets_.rend());
  for (const auto& [begin, end] : bucket_ranges(reversed, bucket_bytes)) {
    Bucket bucket;
    for (size_t r = begin; r < end; ++r) {
      const size_t i = sources_.size() - 1 - r;
      bucket_of_[i] = buckets_.size();
      offset_of_[i] = bucket.elements;
      bucket.elements += sources_[i].numel();
      bucket.parameters.push_back(i);
    }
    buckets_.push_back(std::move(bucket));
  }
  // A leaf holds its accumulator weakly: holding it here keeps it, and its hook, across steps.
  for (size_t i = 0; i < sources_.size(); ++i) {
    auto accumulator = torch::autograd::impl::grad_accumulator(sources_[i]);
    const uintptr_t key = accumulator->add_post_hook(std::make_unique<torch::autograd::utils::LambdaPostHook>(
        [this, i](const torch::autograd::variable_list& outputs, const torch::autograd::variable_list&) {
          if (armed_) take_gradient(i);
          return outputs;
        }));
    hooks_.emplace_back(std::move(accumulator), key);
  }
}

OverlappedGradientSum::~OverlappedGradientSum() {
  for (auto& [accumulator, key] : hooks_) accumulator->del_post_hook(key);
}

void OverlappedGradientSum::backward(const torch::Tensor& loss) {
  for (auto& bucket : buckets_) {
    bucket.flat = {torch::empty({bucket.elements}, torch::kFloat32)};
    bucket.pending = bucket.parameters.size();
    bucket.work.reset();
  }
  std::fill(taken_.begin(), taken_.end(), false);
  std::fill(absent_.begin(), absent_.end(), false);
  launched_ = 0;
  armed_ = true;
  try {
    loss.backward();
  } catch (...) {
    armed_ = false;
    throw;
  }
  armed_ = false;
  const auto backward_end = Clock::now();
  for (const auto& bucket : buckets_)  // the parameters backward did not reach
    for (const size_t i : bucket.parameters)
      if (!taken_[i]) take_gradient(i);
  torch::NoGradGuard no_grad;
  for (auto& bucket : buckets_) {
    group_.connection_->wait(bucket.work, "the all-reduce of the gradients");
    for (const size_t i : bucket.parameters) {
      torch::Tensor& grad = targets_[i].mutable_grad();
      if (absent_[i]) {
        grad = torch::Tensor();
        continue;
      }
      const torch::Tensor sum = bucket.flat[0].slice(0, offset_of_[i], offset_of_[i] + sources_[i].numel()).view_as(targets_[i]);
      if (grad.defined()) grad.copy_(sum);
      else grad = sum.clone();
    }
  }
  waited_seconds_ = std::chrono::duration<double>(Clock::now() - backward_end).count();
}

void OverlappedGradientSum::take_gradient(size_t parameter) {
  require(!taken_[parameter], "a gradient was accumulated twice in one backward pass (one pass a step is summed)");
  torch::NoGradGuard no_grad;
  Bucket& bucket = buckets_[bucket_of_[parameter]];
  torch::Tensor slot = bucket.flat[0].slice(0, offset_of_[parameter], offset_of_[parameter] + sources_[parameter].numel());
  const torch::Tensor& grad = sources_[parameter].grad();
  absent_[parameter] = !grad.defined();
  if (grad.defined()) slot.copy_(grad.reshape({-1}));  // a bfloat16 gradient converts exactly
  else slot.zero_();
  taken_[parameter] = true;
  --bucket.pending;
  launch_ready_buckets();
}

void OverlappedGradientSum::launch_ready_buckets() {
  for (; launched_ < buckets_.size() && buckets_[launched_].pending == 0; ++launched_)
    buckets_[launched_].work = group_.connection_->group().allreduce(buckets_[launched_].flat, summing());
}

}  // namespace flowmotion
