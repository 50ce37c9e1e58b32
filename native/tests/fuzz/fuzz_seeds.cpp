// Writes small valid files for the fuzz targets to start from: DIR/bvh, DIR/npy, DIR/exr and
// DIR/checkpoint (a generator's and an evaluator's, each with and without the digest, as files
// written before it existed have none).
//   fuzz_seeds DIR
#include <torch/csrc/jit/serialization/pickle.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <stdexcept>

#include "flowmotion/evaluation/evaluator.hpp"
#include "flowmotion/model/checkpoint_archive.hpp"
#include "flowmotion/motion/bvh.hpp"
#include "flowmotion/motion/exr.hpp"
#include "flowmotion/motion/npy.hpp"
#include "model/tiny_flow_model.hpp"
#include "synthetic_body.hpp"

namespace fs = std::filesystem;
using namespace flowmotion;

namespace {

// `path` written again as it would have been before checkpoints held a digest.
void write_without_digest(const fs::path& path, const fs::path& target) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto root = torch::pickle_load(bytes).toGenericDict();
  if (root.erase(archive::kDigestKey) != 1) throw std::logic_error(path.string() + " holds no digest");
  const std::vector<char> out = torch::pickle_save(root);
  std::ofstream(target, std::ios::binary).write(out.data(), static_cast<std::streamsize>(out.size()));
}

Evaluator tiny_evaluator() {
  EvaluatorConfig config;
  config.word_embedding = 4;
  config.text_hidden = 4;
  config.movement_width = 4;
  config.motion_hidden = 4;
  config.embedding = 4;
  config.max_words = 4;
  return Evaluator(config, EvaluatorVocabulary::from_words({"<pad>", "<unk>", "<sos>", "<eos>", "walk"}),
                   torch::zeros({config.motion_features}), torch::ones({config.motion_features}));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_seeds DIR\n";
    return 2;
  }
  const fs::path dir = argv[1];
  for (const char* kind : {"bvh", "npy", "exr", "checkpoint"}) fs::create_directories(dir / kind);

  const FloatArray joints = testing::motion(3, [](int64_t f) {
    testing::Placement p;
    p.root = {0.1 * static_cast<double>(f), 0.0, 0.0};
    return p;
  });
  write_bvh((dir / "bvh" / "walk.bvh").string(), bvh_from_joints(joints, 20.0, "humanml3d"));
  write_npy((dir / "npy" / "walk.npy").string(), joints);
  ExrMotion exr;
  exr.joints = joints;
  exr.rotations = FloatArray({3, 22, 4});
  for (size_t i = 0; i < exr.rotations.data.size(); i += 4) exr.rotations.data[i] = 1.0f;
  exr.skeleton = "humanml3d";
  exr.attributes = {{"prompt", "a person walks"}};
  write_exr((dir / "exr" / "walk.exr").string(), exr);

  const fs::path checkpoints = dir / "checkpoint";
  save_checkpoint((checkpoints / "generator.pt").string(), testing::tiny_flow_model());
  write_without_digest(checkpoints / "generator.pt", checkpoints / "generator-without-digest.pt");
  tiny_evaluator().save((checkpoints / "evaluator.pt").string());
  write_without_digest(checkpoints / "evaluator.pt", checkpoints / "evaluator-without-digest.pt");
  return 0;
}
