// Data-parallel training on LibTorch's c10d: one process per rank, joined through a TCPStore that
// rank 0 (the master) hosts, gradients summed over ranks by ProcessGroupGloo.
//
// Faults end every rank instead of hanging it. Each rank's watchdog thread bumps its heartbeat in
// the store every kHeartbeatPeriod and watches the others'; a rank whose heartbeat has not moved for
// `timeout_seconds`, a rank that reported an error, or a master whose store stops answering makes
// every rank's next collective throw a std::runtime_error naming that rank. A rank busy computing
// notices at its next collective, so every rank ends within timeout_seconds plus the step in
// progress. Connecting to an unreachable master, or waiting for a rank that never joins, fails after
// timeout_seconds.
#pragma once

#include <torch/torch.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace flowmotion {

// Gradients are summed in flat buckets of at most this many bytes (one all-reduce each): few
// enough calls that latency does not dominate, small enough that building one bucket overlaps the
// previous bucket's all-reduce. 25 MiB is DistributedDataParallel's default.
constexpr int64_t kGradientBucketBytes = 25 * 1024 * 1024;
// How often each rank's watchdog bumps its heartbeat and looks at the others'.
constexpr std::chrono::milliseconds kHeartbeatPeriod{500};

struct DistributedOptions {
  int world_size = 1;  // 1: a single process, no process group
  int rank = 0;        // 0 .. world_size - 1; rank 0 hosts the store and writes checkpoints and logs
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  // Network interface Gloo binds to (GLOO_SOCKET_IFNAME); "": the loopback interface when the
  // master is a loopback address, otherwise the address this machine's hostname resolves to.
  std::string interface;
  double timeout_seconds = 60;  // see the file comment; also bounds each collective
  // Non-empty where torchrun's agent already hosts the store at the master's address
  // (TORCHELASTIC_USE_AGENT_STORE): every rank is then its client, its keys under this prefix.
  std::string agent_store_prefix;

  bool enabled() const { return world_size > 1; }
  // Throws std::invalid_argument naming the option out of range.
  void validate() const;
};

// What must be equal on every rank for them to train one model: (name, value) pairs in a fixed order.
using RunDescription = std::vector<std::pair<std::string, std::string>>;

// "name: rank R has X, rank 0 has Y" for each entry that differs between `theirs` (rank `rank`) and
// rank 0's `master`; empty when they agree.
std::vector<std::string> description_differences(const RunDescription& master, const RunDescription& theirs, int rank);

// The rows [first, last) of a global batch of `batch` samples that `rank` of `world_size` trains on:
// contiguous, disjoint, covering the batch, sizes differing by at most one. Throws
// std::invalid_argument when batch < world_size (a rank would get no sample).
std::pair<int64_t, int64_t> shard_rows(int64_t batch, int world_size, int rank);

// Consecutive runs of `tensors` (in order) whose bytes add up to at most `bucket_bytes` (a tensor
// larger than that is a bucket of its own): [begin, end) index ranges covering every tensor.
std::vector<std::pair<size_t, size_t>> bucket_ranges(const std::vector<torch::Tensor>& tensors, int64_t bucket_bytes);

// 64-bit FNV-1a of `bytes`, continuing from `hash` (Fowler, Noll, Vo): a fingerprint of a file list
// or a file's content for comparing ranks, not a cryptographic hash.
uint64_t fingerprint(const void* bytes, size_t size, uint64_t hash = 0xcbf29ce484222325ull);
// The fingerprint of a file's bytes as 16 hex digits; throws IoError when it cannot be read.
std::string file_fingerprint(const std::string& path);

class ProcessGroupConnection;

// This process's membership in the group. Constructing it joins: connects to the master's store
// (rank 0 creates it), publishes `description`, waits for every rank's and refuses to start when
// any differs from rank 0's (std::invalid_argument listing description_differences), then creates
// the Gloo process group. Destroying it leaves the group. Not copyable.
class DataParallel {
 public:
  DataParallel(const DistributedOptions& options, const RunDescription& description);
  ~DataParallel();
  DataParallel(const DataParallel&) = delete;
  DataParallel& operator=(const DataParallel&) = delete;

  int rank() const { return options_.rank; }
  int world_size() const { return options_.world_size; }
  bool is_master() const { return options_.rank == 0; }

  // Replaces each float32 tensor by its sum over the ranks, in flat buckets (bucket_ranges with
  // kGradientBucketBytes), each all-reduced asynchronously as soon as it is packed.
  void sum(const std::vector<torch::Tensor>& tensors);
  // Replaces each float32 tensor by rank 0's (bucketed as sum()).
  void broadcast_from_master(const std::vector<torch::Tensor>& tensors);
  // Rank 0 announces that it reached `milestone`; every other rank waits until it has, however long
  // (rank 0 may compute first, e.g. pre-train the text encoder), until the watchdog's verdict if
  // rank 0 dies meanwhile.
  void wait_for_master(const std::string& milestone);
  // Tells the other ranks that this one fails with `message` (their next collective throws it).
  void report_failure(const std::string& message) noexcept;
  // Waits until every rank got here (rank 0 having written the final checkpoint), then stops
  // watching: the ranks may exit in any order.
  void finish();

 private:
  DistributedOptions options_;
  std::unique_ptr<ProcessGroupConnection> connection_;
};

}  // namespace flowmotion
