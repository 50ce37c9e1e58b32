// A trained FlowMotion model and its checkpoint file: generator weights (and their EMA), the full
// configuration, the text encoder with its vocabulary, the dataset's Mean/Std, skeleton and fps, so
// that a checkpoint alone is enough to generate; plus, for resuming, the trainer's state.
// The file is a LibTorch pickle archive (torch::pickle_save) of a dictionary, which Python's
// torch.load also reads.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "flowmotion/model/length_estimator.hpp"
#include "flowmotion/model/network.hpp"
#include "flowmotion/model/text_encoder.hpp"

namespace flowmotion {

constexpr int64_t kCheckpointVersion = 1;
constexpr const char* kCheckpointFormat = "flowmotion-checkpoint";

// How the network is trained: on the flow path to output the clean motion x1 (the paper's
// target-predictive objective) or the path's velocity x1 - (1 - s) x0 (the MFM baseline), or as an
// MDM-style DDPM that outputs x1 (the diffusion baseline, diffusion.hpp).
enum class Objective { target, velocity, diffusion };
Objective parse_objective(const std::string& name);  // "target", "velocity" or "diffusion"
std::string objective_name(Objective objective);

struct FlowModelConfig {
  NetworkConfig network;
  Objective objective = Objective::target;
  double sigma_min = 0.0;
  TextEncoderConfig text;
  std::string skeleton = "humanml3d";
  double fps = 20.0;
};

struct FlowModel {
  FlowModelConfig config;
  MotionTransformer network{nullptr};  // the weights to generate with (the EMA ones when kept)
  std::shared_ptr<BuiltinTextEncoder> text_encoder;
  torch::Tensor mean, std_dev;  // [D] the dataset's statistics
  // Fitted after training (flowmotion fit-lengths) on the text encoder's embeddings; checkpoints
  // without one generate at the length asked for and compose on equal windows.
  LengthEstimator length_estimator;
};

// The trainer's state beyond the generation weights, so a resumed run continues bit-identically.
struct TrainingState {
  int64_t step = 0;  // completed steps
  uint64_t seed = 0;
  std::vector<torch::Tensor> raw_weights;              // the optimised weights when `network` holds their EMA
  std::vector<torch::Tensor> adam_first, adam_second;  // AdamW moments, in parameter order
  std::vector<int64_t> adam_steps;
};

// Writes atomically (a temporary file, then a rename), so an interrupted save leaves the previous
// checkpoint intact. Throws IoError naming the path.
void save_checkpoint(const std::string& path, const FlowModel& model, const TrainingState* state = nullptr);

// Throws IoError when the file cannot be read, FormatError naming the path when it is not a FlowMotion
// checkpoint (a truncated file included), was damaged since it was written (its digest,
// checkpoint_archive.hpp), has another version, or a tensor whose name or shape differs from what its
// configuration implies (each mismatch named with both shapes). `state` receives the training state when present.
FlowModel load_checkpoint(const std::string& path, TrainingState* state = nullptr);

}  // namespace flowmotion
