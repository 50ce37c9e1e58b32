#include "flowmotion/model/distributed.hpp"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <future>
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
