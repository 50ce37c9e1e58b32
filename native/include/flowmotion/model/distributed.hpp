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

#include <torch/csrc/autograd/function.h>
#include <torch/torch.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace flowmotion {

// Gradients are summed in flat buckets of at most this many bytes (one all-reduce each): few
// enough calls that latency does not dominate, small enough that even the `cpu` preset's 13.6 MiB
// spread over several buckets, all but the last all-reduced during the backward pass.
constexpr int64_t kGradientBucketBytes = 4 * 1024 * 1024;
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
class OverlappedGradientSum;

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
  friend class OverlappedGradientSum;  // launches and waits for its buckets on the connection

  DistributedOptions options_;
  std::unique_ptr<ProcessGroupConnection> connection_;
};

// Sums the gradients of a model over the ranks while its backward pass computes them, as
// PyTorch's DistributedDataParallel does: a post-hook on each parameter's gradient accumulator
// copies the gradient autograd has just accumulated into .grad (as float32) into its bucket, and a
// bucket is all-reduced, asynchronously, as soon as all of its gradients are in and every bucket
// before it has been launched (the ranks must issue their collectives in the same order). Buckets
// follow bucket_ranges over the parameters in reverse order, the order backward produces them.
// Each element is the sum DataParallel::sum gives for the same gradients: a + b, bit for bit, with
// 2 ranks whatever the buckets; with more, Gloo may add them in another order (float rounding).
class OverlappedGradientSum {
 public:
  // `sources`: the leaves backward differentiates (float32 or bfloat16); `targets`: float32 tensors
  // of the same shapes whose .grad receives the sums: the sources themselves, or the float32 master
  // weights of a lower-precision copy. Hooks the sources' gradient accumulators until destroyed.
  OverlappedGradientSum(DataParallel& group, std::vector<torch::Tensor> sources, std::vector<torch::Tensor> targets,
                        int64_t bucket_bytes = kGradientBucketBytes);
  ~OverlappedGradientSum();
  OverlappedGradientSum(const OverlappedGradientSum&) = delete;
  OverlappedGradientSum& operator=(const OverlappedGradientSum&) = delete;

  // loss.backward(), then waits for every bucket (throwing the watchdog's verdict naming a failed
  // rank) and sets each target's .grad to the sum over the ranks of its source's .grad. A source
  // that got no gradient on this rank adds zeros, and its target is left without a gradient (the
  // optimiser skips it), as when it has none in a single process. One call per optimiser step: a
  // second backward would accumulate onto the sums.
  void backward(const torch::Tensor& loss);
  // Of the last backward(): seconds from the end of the backward pass until the sums were in place.
  double waited_seconds() const { return waited_seconds_; }

 private:
  struct Bucket;
  void take_gradient(size_t parameter);  // copies its .grad into its bucket; launches what is ready
  void launch_ready_buckets();

  DataParallel& group_;
  std::vector<torch::Tensor> sources_, targets_;
  std::vector<Bucket> buckets_;
  std::vector<size_t> bucket_of_;     // [parameter] its bucket
  std::vector<int64_t> offset_of_;    // [parameter] its first element in the bucket's flat tensor
  std::vector<bool> taken_, absent_;  // [parameter] in its bucket this backward; had no gradient
  size_t launched_ = 0;               // buckets all-reduced so far this backward, in order
  bool armed_ = false;                // within backward(): the hooks take gradients
  std::vector<std::pair<std::shared_ptr<torch::autograd::Node>, uintptr_t>> hooks_;  // accumulator, key
  double waited_seconds_ = 0;
};

}  // namespace flowmotion
