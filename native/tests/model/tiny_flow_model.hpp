// An untrained generator small enough to save, load and generate from in milliseconds: for the
// checkpoint tests and the checkpoint fuzzer's seed files.
#pragma once

#include <torch/torch.h>

#include <memory>

#include "flowmotion/model/flow_model.hpp"

namespace flowmotion::testing {

inline FlowModel tiny_flow_model() {
  torch::manual_seed(26);
  FlowModel model;
  model.config.text.width = 8;
  model.config.text.layers = 1;
  model.config.text.heads = 2;
  model.config.text.feedforward = 16;
  model.config.text.embedding = 8;
  model.config.text.max_tokens = 8;
  model.config.text.dropout = 0.0;
  model.text_encoder =
      std::make_shared<BuiltinTextEncoder>(Vocabulary::from_words({"<pad>", "<unk>", "a", "person", "walks"}), model.config.text);
  model.config.network.text_features = model.text_encoder->dim();
  model.config.network.word_features = model.text_encoder->word_dim();
  model.config.network.width = 16;
  model.config.network.layers = 1;
  model.config.network.heads = 2;
  model.config.network.feedforward = 16;
  model.config.network.dropout = 0.0;
  model.config.network.max_frames = 16;
  model.network = MotionTransformer(model.config.network);
  model.network->eval();
  model.mean = torch::randn({model.config.network.motion_features}) * 0.1;
  model.std_dev = torch::rand({model.config.network.motion_features}) + 0.5;
  return model;
}

}  // namespace flowmotion::testing
