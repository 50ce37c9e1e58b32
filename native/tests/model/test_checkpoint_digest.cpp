// The checkpoint digest: a damaged or truncated file is refused with a FormatError naming it, a
// byte that no tensor or setting depends on changes nothing, and files written before the digest
// existed still load. A damaged length in the pickle is refused before LibTorch allocates it.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <torch/csrc/jit/serialization/pickle.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "flowmotion/common/error.hpp"
#include "flowmotion/model/checkpoint_archive.hpp"
#include "flowmotion/model/flow_model.hpp"
#include "flowmotion/model/sampler.hpp"
#include "flowmotion/model/sha256.hpp"
#include "test_support.hpp"
#include "tiny_flow_model.hpp"

namespace {

namespace fs = std::filesystem;
using flowmotion::FlowModel;
using flowmotion::FormatError;
using flowmotion::testing::tiny_flow_model;

std::string sha256_of(const std::string& text) {
  flowmotion::Sha256 hash;
  hash.update(text.data(), text.size());
  return hash.hex_digest();
}

std::vector<float> motion_of(FlowModel model) {
  flowmotion::GenerationRequest request;
  request.prompts = {"a person walks"};
  request.frames = {8};
  request.steps = 2;
  request.seed = 3;
  const auto samples = flowmotion::Sampler(std::move(model)).generate(request);
  return samples.features.at(0).data;
}

std::vector<char> bytes_of(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void write_bytes(const fs::path& path, const std::vector<char>& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

std::string load_error(const fs::path& path) {
  try {
    flowmotion::load_checkpoint(path.string());
  } catch (const FormatError& error) {
    return error.what();
  }
  return "loaded";
}

TEST(Sha256, GivesTheStandardsExampleDigests) {
  // FIPS 180-4's examples (NIST, "SHA256.pdf" of the example algorithms).
  EXPECT_EQ(sha256_of("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_of(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_of("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(Sha256, FedInPiecesGivesTheDigestOfTheWhole) {
  const std::string text(1000, 'x');
  flowmotion::Sha256 pieces;
  for (size_t at = 0; at < text.size(); at += 37) pieces.update(text.data() + at, std::min<size_t>(37, text.size() - at));
  EXPECT_EQ(pieces.hex_digest(), sha256_of(text));
}

TEST(CheckpointDigest, ATensorChangedAfterWritingIsRefusedNamingTheFile) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const fs::path path = dir / "model.pt";
  flowmotion::save_checkpoint(path.string(), tiny_flow_model());
  auto root = torch::pickle_load(bytes_of(path)).toGenericDict();
  ASSERT_TRUE(root.contains(flowmotion::archive::kDigestKey));
  root.at("mean").toTensor()[0] += 1e-6;  // the stored digest kept
  const auto edited = torch::pickle_save(root);
  write_bytes(path, edited);
  const std::string message = load_error(path);
  EXPECT_NE(message.find(path.string() + ": FlowMotion checkpoint is corrupted"), std::string::npos) << message;
}

TEST(CheckpointDigest, ACheckpointWithoutADigestLoadsAsBefore) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const fs::path path = dir / "model.pt";
  const FlowModel model = tiny_flow_model();
  flowmotion::save_checkpoint(path.string(), model);
  const std::vector<float> expected = motion_of(flowmotion::load_checkpoint(path.string()));
  auto root = torch::pickle_load(bytes_of(path)).toGenericDict();
  ASSERT_EQ(root.erase(flowmotion::archive::kDigestKey), 1u);
  write_bytes(path, torch::pickle_save(root));
  EXPECT_EQ(motion_of(flowmotion::load_checkpoint(path.string())), expected);
}

TEST(CheckpointDigest, ATruncatedFileIsRefusedNamingTheFile) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const fs::path path = dir / "model.pt";
  flowmotion::save_checkpoint(path.string(), tiny_flow_model());
  std::vector<char> bytes = bytes_of(path);
  bytes.resize(bytes.size() / 2);
  write_bytes(path, bytes);
  const std::string message = load_error(path);
  EXPECT_NE(message.find(path.string() + ": not a FlowMotion checkpoint (unreadable archive"), std::string::npos) << message;
}

long peak_resident_kilobytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

TEST(CheckpointDigest, AStringLengthBeyondThePickleIsRefusedBeforeItIsAllocated) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const fs::path path = dir / "model.pt";
  flowmotion::save_checkpoint(path.string(), tiny_flow_model());
  std::vector<char> bytes = bytes_of(path);
  // The "format" key, stored uncompressed in data.pkl: BINUNICODE, its 4-byte length, its text.
  const std::string key = std::string("X\x06\0\0\0format", 11);
  const auto found = std::search(bytes.begin(), bytes.end(), key.begin(), key.end());
  ASSERT_NE(found, bytes.end());
  const uint32_t claimed = 0x7ffffff0;  // 2 GB, which LibTorch's unpickler would fill before reading
  for (int i = 0; i < 4; ++i) found[1 + i] = char((claimed >> (8 * i)) & 0xff);  // little-endian
  write_bytes(path, bytes);
  const long peak_before = peak_resident_kilobytes();
  const std::string message = load_error(path);
  EXPECT_NE(message.find(path.string() + ": FlowMotion checkpoint is damaged: its record data.pkl, at byte "), std::string::npos)
      << message;
  EXPECT_NE(message.find("a string (BINUNICODE) claims " + std::to_string(claimed) + " bytes where "), std::string::npos)
      << message;
  EXPECT_LT(peak_resident_kilobytes() - peak_before, 256 * 1024) << "kilobytes resident beyond the peak before loading";
}

// 1000 copies of a checkpoint, each with one byte at a random position replaced by another value:
// each either is refused or, where no stored value depends on that byte, generates the very same motion.
TEST(CheckpointDigest, EveryFlippedByteIsRefusedOrChangesNothing) {
  const fs::path dir = flowmotion::testing::scratch_dir();
  const fs::path original = dir / "model.pt", damaged = dir / "damaged.pt";
  flowmotion::save_checkpoint(original.string(), tiny_flow_model());
  const std::vector<char> bytes = bytes_of(original);
  const std::vector<float> expected = motion_of(flowmotion::load_checkpoint(original.string()));
  std::mt19937_64 random(26);
  std::uniform_int_distribution<size_t> position(0, bytes.size() - 1);
  std::uniform_int_distribution<int> change(1, 255);
  int refused = 0, unchanged = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    std::vector<char> copy = bytes;
    const size_t at = position(random);
    copy[at] = char(uint8_t(copy[at]) ^ uint8_t(change(random)));
    write_bytes(damaged, copy);
    FlowModel loaded;
    try {
      loaded = flowmotion::load_checkpoint(damaged.string());
    } catch (const FormatError& error) {
      ++refused;
      EXPECT_EQ(std::string(error.what()).rfind(damaged.string() + ": ", 0), 0u) << error.what();
      continue;
    }
    ++unchanged;
    EXPECT_EQ(motion_of(std::move(loaded)), expected) << "byte " << at << " of " << bytes.size();
  }
  std::cout << "1000 single-byte flips in a checkpoint of " << bytes.size() << " bytes: " << refused << " refused, " << unchanged
            << " loaded with the same motion\n";
  EXPECT_GT(refused, 0);
}

}  // namespace
