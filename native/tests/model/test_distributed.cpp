#include "flowmotion/model/distributed.hpp"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <future>
#include <optional>
#include <string>

namespace flowmotion {
namespace {

// A loopback TCP port that nothing listens on now.
int free_port() {
  const int probe = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(probe, reinterpret_cast<sockaddr*>(&address), sizeof address);
  socklen_t length = sizeof address;
  getsockname(probe, reinterpret_cast<sockaddr*>(&address), &length);
  close(probe);
  return ntohs(address.sin_port);
}

DistributedOptions rank_of_two(int rank, int port) {
  DistributedOptions options;
  options.world_size = 2;
  options.rank = rank;
  options.master_port = port;
  options.timeout_seconds = 10;
  return options;
}

TEST(ShardRows, DisjointContiguousBalancedAndCovering) {
  for (int world = 1; world <= 5; ++world)
    for (int64_t batch = world; batch <= 13; ++batch) {
      int64_t next = 0;
      for (int rank = 0; rank < world; ++rank) {
        const auto [first, last] = shard_rows(batch, world, rank);
        EXPECT_EQ(first, next);
        EXPECT_GE(last - first, batch / world);
        EXPECT_LE(last - first, batch / world + 1);
        next = last;
      }
      EXPECT_EQ(next, batch);
    }
  EXPECT_THROW(shard_rows(3, 4, 0), std::invalid_argument);
}

TEST(BucketRanges, ConsecutiveRunsUnderTheCap) {
  const std::vector<torch::Tensor> tensors{torch::zeros({10}), torch::zeros({10}), torch::zeros({30}), torch::zeros({5})};
  // 40, 40, 120, 20 bytes under an 80-byte cap: the 120-byte tensor is a bucket of its own.
  const std::vector<std::pair<size_t, size_t>> expected{{0, 2}, {2, 3}, {3, 4}};
  EXPECT_EQ(bucket_ranges(tensors, 80), expected);
  EXPECT_TRUE(bucket_ranges({}, 80).empty());
}

TEST(DescriptionDifferences, NamesEachEntryThatDiffers) {
  const RunDescription master{{"seed", "0"}, {"steps", "10"}};
  EXPECT_TRUE(description_differences(master, master, 1).empty());
  const auto found = description_differences(master, {{"seed", "3"}, {"steps", "10"}, {"extra", "x"}}, 2);
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0], "seed: rank 2 has 3, rank 0 has 0");
  EXPECT_EQ(found[1], "extra: rank 2 has x, rank 0 has none");
}

TEST(Fingerprint, IsFnv1a64) {
  EXPECT_EQ(fingerprint("a", 1), 0xaf63dc4c8601ec8cull);  // the published FNV-1a test vector
  EXPECT_EQ(fingerprint(nullptr, 0), 0xcbf29ce484222325ull);
}

TEST(DataParallel, TwoRanksSumAndBroadcast) {
  const int port = free_port();
  auto rank_work = [port](int rank) {
    DataParallel group(rank_of_two(rank, port), {{"seed", "0"}});
    // Bucketed over several tensors: rank r holds r + 1 everywhere, so the sum is 3.
    std::vector<torch::Tensor> tensors{torch::full({3, 2}, rank + 1.0), torch::full({5}, rank + 1.0)};
    group.sum(tensors);
    std::vector<torch::Tensor> from_master{torch::full({4}, rank == 0 ? 7.0 : -1.0)};
    group.wait_for_master("ready");
    group.broadcast_from_master(from_master);
    group.finish();
    return torch::cat({tensors[0].reshape({-1}), tensors[1], from_master[0]});
  };
  auto other = std::async(std::launch::async, rank_work, 1);
  const torch::Tensor mine = rank_work(0);
  const torch::Tensor theirs = other.get();
  const torch::Tensor expected = torch::cat({torch::full({11}, 3.0), torch::full({4}, 7.0)});
  EXPECT_TRUE(torch::equal(mine, expected));
  EXPECT_TRUE(torch::equal(theirs, expected));
}

// How a rank's gradients reach the optimiser in train_two_steps.
enum class Summing { overlapped, sequential, alone };

// Two AdamW steps of a tiny two-layer network whose parameter `unused` the loss never reaches, on
// rows [first, last) of a fixed 8-row batch, the loss divided by the whole batch's rows (as the
// trainer divides by the global batch's frames). `compute` is float32 or bfloat16: bfloat16 runs
// forward and backward on a copy whose gradients go to float32 master weights, as the trainer's
// bfloat16 precision does. Returns the master weights, flattened.
torch::Tensor train_two_steps(DataParallel* group, Summing summing, torch::ScalarType compute, int64_t first, int64_t last,
                              int64_t bucket_bytes = kGradientBucketBytes) {
  auto values = [](std::vector<int64_t> shape, double phase) {
    const int64_t n = torch::empty(shape).numel();
    return torch::sin(torch::arange(n, torch::kFloat32) * 0.7 + phase).reshape(shape);
  };
  std::vector<torch::Tensor> master{values({6, 4}, 0), values({6}, 1), values({3, 6}, 2), values({3}, 3), values({2}, 4)};
  for (auto& p : master) p.requires_grad_();
  std::vector<torch::Tensor> copies = master;
  if (compute != torch::kFloat32)
    for (auto& p : copies) p = p.detach().to(compute).requires_grad_();
  const torch::Tensor x = values({8, 4}, 5).slice(0, first, last), y = values({8, 3}, 6).slice(0, first, last);
  torch::optim::AdamW optimizer(master, torch::optim::AdamWOptions(0.05).weight_decay(0.1));
  std::optional<OverlappedGradientSum> overlapped;
  if (summing == Summing::overlapped) overlapped.emplace(*group, copies, master, bucket_bytes);
  for (int step = 0; step < 2; ++step) {
    optimizer.zero_grad();
    {
      torch::NoGradGuard no_grad;
      for (size_t i = 0; i < master.size(); ++i) {
        if (copies[i].grad().defined()) copies[i].mutable_grad().zero_();
        if (compute != torch::kFloat32) copies[i].copy_(master[i]);
      }
    }
    const torch::Tensor hidden = torch::tanh(x.to(compute).matmul(copies[0].t()) + copies[1]);
    const torch::Tensor loss = (hidden.matmul(copies[2].t()) + copies[3] - y).to(torch::kFloat32).pow(2).sum() / 8;
    if (overlapped) {
      overlapped->backward(loss);
    } else {
      loss.backward();
      std::vector<torch::Tensor> summed;
      for (size_t i = 0; i < master.size(); ++i) {
        if (!copies[i].grad().defined()) continue;
        if (compute != torch::kFloat32) master[i].mutable_grad() = copies[i].grad().to(torch::kFloat32);
        summed.push_back(master[i].mutable_grad());
      }
      if (summing == Summing::sequential) group->sum(summed);
    }
    EXPECT_FALSE(master[4].grad().defined()) << "the unused parameter got a gradient";
    optimizer.step();
  }
  if (overlapped) {
    std::vector<std::shared_ptr<torch::autograd::Node>> accumulators;
    for (const auto& p : copies) accumulators.push_back(torch::autograd::impl::grad_accumulator(p));
    EXPECT_FALSE(accumulators[0]->post_hooks().empty());
    overlapped.reset();
    for (const auto& accumulator : accumulators) EXPECT_TRUE(accumulator->post_hooks().empty()) << "a hook outlived its owner";
  }
  std::vector<torch::Tensor> flat;
  for (const auto& p : master) flat.push_back(p.detach().reshape({-1}));
  return torch::cat(flat);
}

TEST(OverlappedGradientSum, TrainsTheWeightsOfTheSequentialSumBitForBit) {
  for (const auto compute : {torch::kFloat32, torch::kBFloat16}) {
    const int port = free_port();
    auto rank_work = [port, compute](int rank) {
      DataParallel group(rank_of_two(rank, port), {{"seed", "0"}});
      const auto [first, last] = shard_rows(8, 2, rank);
      std::vector<torch::Tensor> out{train_two_steps(&group, Summing::sequential, compute, first, last),
                                     train_two_steps(&group, Summing::overlapped, compute, first, last),
                                     // 24-byte buckets: one a parameter, several in flight at once
                                     train_two_steps(&group, Summing::overlapped, compute, first, last, 24)};
      group.finish();
      return out;
    };
    auto other = std::async(std::launch::async, rank_work, 1);
    const auto mine = rank_work(0), theirs = other.get();
    for (size_t run = 0; run < mine.size(); ++run) {
      EXPECT_TRUE(torch::equal(mine[run], mine[0])) << "run " << run << " on rank 0, " << compute;
      EXPECT_TRUE(torch::equal(theirs[run], mine[0])) << "run " << run << " on rank 1, " << compute;
    }
    if (compute != torch::kFloat32) continue;
    // The sum is the whole batch's gradient: one process training on the whole batch gets the same
    // weights to float rounding, which a rank training on its own rows alone does not.
    const torch::Tensor whole = train_two_steps(nullptr, Summing::alone, compute, 0, 8);
    const torch::Tensor own_rows = train_two_steps(nullptr, Summing::alone, compute, 0, 4);
    EXPECT_TRUE(torch::allclose(mine[0], whole, 0, 1e-6)) << (mine[0] - whole).abs().max().item<double>();
    EXPECT_FALSE(torch::allclose(own_rows, whole, 0, 1e-6));
  }
}

TEST(DataParallel, RanksWithDifferentConfigurationsRefuseToStart) {
  const int port = free_port();
  auto join = [port](int rank) -> std::string {
    try {
      DataParallel group(rank_of_two(rank, port), {{"seed", std::to_string(rank)}});
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  auto other = std::async(std::launch::async, join, 1);
  const std::string mine = join(0), theirs = other.get();
  EXPECT_NE(mine.find("seed: rank 1 has 1, rank 0 has 0"), std::string::npos) << mine;
  EXPECT_EQ(mine, theirs);
}

TEST(DataParallel, UnreachableMasterIsNamed) {
  DistributedOptions options = rank_of_two(1, free_port());
  options.timeout_seconds = 1;
  try {
    DataParallel group(options, {});
    FAIL() << "joined a group without a master";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("rank 1 cannot reach the master (rank 0) at 127.0.0.1:"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flowmotion
