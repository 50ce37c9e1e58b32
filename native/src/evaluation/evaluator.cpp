#include "flowmotion/evaluation/evaluator.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <stdexcept>

#include "flowmotion/common/error.hpp"
#include "flowmotion/evaluation/metrics.hpp"
#include "flowmotion/model/checkpoint_archive.hpp"
#include "flowmotion/model/runtime.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion {
namespace {

namespace F = torch::nn::functional;
using archive::Dict;
using archive::Reader;

constexpr double kLeakySlope = 0.2;   // Guo's LeakyReLU
constexpr double kClipNorm = 1.0;     // gradient clipping keeps the GRUs stable at this learning rate
constexpr int64_t kEmbedChunk = 128;  // rows embedded at once
constexpr uint64_t kValidationSeed = 0;

// Guo et al.'s category lists (their word_vectorizer.py), in their category order after the nine
// universal tags: locations, body parts, objects, actions, manners.
const std::vector<std::vector<std::string>>& guo_word_lists() {
  static const std::vector<std::vector<std::string>> lists = {
      {"left", "right", "clockwise", "counterclockwise", "anticlockwise", "forward", "back", "backward", "up", "down", "straight",
       "curve"},
      {"arm", "chin", "foot", "feet", "face", "hand", "mouth", "leg", "waist", "eye", "knee", "shoulder", "thigh"},
      {"stair", "dumbbell", "chair", "window", "floor", "car", "ball", "handrail", "baseball", "basketball"},
      {"walk", "run",     "swing", "pick", "bring",   "kick",  "put",    "squat", "throw",  "hop",   "dance",  "jump",
       "turn", "stumble", "stop",  "sit",  "lift",    "lower", "raise",  "wash",  "stand",  "kneel", "stroll", "rub",
       "bend", "balance", "flap",  "jog",  "shuffle", "lean",  "rotate", "spin",  "spread", "climb"},
      {"slowly", "carefully", "fast", "careful", "slow", "quickly", "happy", "angry", "sad", "happily", "angrily", "sadly"},
  };
  return lists;
}

const std::vector<std::string> kUniversalTags = {"VERB", "NOUN", "DET", "ADP", "NUM", "AUX", "PRON", "ADJ", "ADV"};

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

torch::nn::GRU bidirectional_gru(int64_t input, int64_t hidden) {
  return torch::nn::GRU(torch::nn::GRUOptions(input, hidden).batch_first(true).bidirectional(true));
}

// The GRU's final forward and backward states over each sequence's valid steps.
// x: [B, L, H_in], lengths: [B] -> [B, 2 H].
torch::Tensor final_states(torch::nn::GRU& gru, const torch::Tensor& x, const torch::Tensor& lengths) {
  const auto packed = torch::nn::utils::rnn::pack_padded_sequence(x, lengths.to(torch::kLong), true, false);
  const torch::Tensor hidden = std::get<1>(gru->forward_with_packed_input(packed));  // [2, B, H]
  return torch::cat({hidden[0], hidden[1]}, 1);
}

const std::vector<archive::ConfigField<EvaluatorConfig>> kConfigFields = {
    archive::integer_field("motion_features", &EvaluatorConfig::motion_features),
    archive::integer_field("word_embedding", &EvaluatorConfig::word_embedding),
    archive::integer_field("text_hidden", &EvaluatorConfig::text_hidden),
    archive::integer_field("movement_width", &EvaluatorConfig::movement_width),
    archive::integer_field("motion_hidden", &EvaluatorConfig::motion_hidden),
    archive::integer_field("embedding", &EvaluatorConfig::embedding),
    archive::integer_field("max_words", &EvaluatorConfig::max_words),
    archive::real_field("dropout", &EvaluatorConfig::dropout)};

// Symmetric InfoNCE of paired unit rows a, b: [B, E]: the mean of the text->motion and
// motion->text cross-entropies of the scaled cosine similarities, as one cross-entropy.
torch::Tensor contrastive_loss(const torch::Tensor& a, const torch::Tensor& b, double temperature) {
  const torch::Tensor logits = torch::matmul(a, b.t()) / temperature;  // [B, B]
  const torch::Tensor targets = torch::arange(a.size(0), torch::kLong);
  return F::cross_entropy(torch::cat({logits, logits.t()}), torch::cat({targets, targets}));
}

// The captions the batch drew, with their tags.
std::vector<Caption> batch_captions(const MotionDataset& dataset, const Batch& batch) {
  std::vector<Caption> captions;
  for (size_t b = 0; b < batch.items.size(); ++b)
    captions.push_back(dataset.item(batch.items[b]).captions.at(batch.caption_indices[b]));
  return captions;
}

torch::Tensor length_tensor(const std::vector<int64_t>& lengths) { return torch::tensor(lengths, torch::kLong); }

// R-precision on the validation split of data_dir when it has a full matching batch.
void validate_on(const std::string& data_dir, Evaluator& evaluator, EvaluatorTrainResult& result) {
  if (!std::filesystem::exists(std::filesystem::path(data_dir) / "val.txt")) return;
  const MotionDataset validation = MotionDataset::load(data_dir, DatasetOptions{"val"});
  if (validation.size() < static_cast<size_t>(metrics::kMatchingBatchSize)) return;
  std::vector<size_t> all(validation.size());
  std::iota(all.begin(), all.end(), size_t{0});
  std::vector<torch::Tensor> texts, motions;
  torch::NoGradGuard no_grad;
  evaluator.text_encoder()->eval();
  evaluator.motion_encoder()->eval();
  for (size_t first = 0; first < all.size(); first += kEmbedChunk) {
    const std::vector<size_t> chunk(all.begin() + static_cast<std::ptrdiff_t>(first),
                                    all.begin() + static_cast<std::ptrdiff_t>(std::min(all.size(), first + kEmbedChunk)));
    const Batch batch = validation.gather(chunk, kValidationSeed);
    texts.push_back(evaluator.embed_texts(batch_captions(validation, batch)));
    motions.push_back(evaluator.motion_encoder()->forward(batch.motion, length_tensor(batch.lengths)));
  }
  const auto scores = metrics::matching_scores(torch::cat(texts), torch::cat(motions), kValidationSeed);
  for (int k = 0; k < 3; ++k) result.validation_r_precision[static_cast<size_t>(k)] = scores.r_precision[static_cast<size_t>(k)];
  result.validated = true;
}

}  // namespace

int64_t other_pos_category() { return kPosCategories - 1; }

int64_t pos_category(const std::string& word, const std::string& tag) {
  const std::string lowered = lower(word);
  const auto& lists = guo_word_lists();
  for (size_t list = 0; list < lists.size(); ++list)
    if (std::find(lists[list].begin(), lists[list].end(), lowered) != lists[list].end())
      return static_cast<int64_t>(kUniversalTags.size() + list);
  const auto found = std::find(kUniversalTags.begin(), kUniversalTags.end(), tag);
  return found == kUniversalTags.end() ? other_pos_category() : static_cast<int64_t>(found - kUniversalTags.begin());
}

void EvaluatorConfig::validate() const {
  for (const auto& [value, name] :
       {std::pair{motion_features, "motion_features"}, std::pair{word_embedding, "word_embedding"},
        std::pair{text_hidden, "text_hidden"}, std::pair{movement_width, "movement_width"},
        std::pair{motion_hidden, "motion_hidden"}, std::pair{embedding, "embedding"}, std::pair{max_words, "max_words"}})
    require(value >= 1, std::string("evaluator ") + name + " must be positive, got " + std::to_string(value));
  require(motion_features > kContactChannels, "evaluator motion_features must exceed the " + std::to_string(kContactChannels) +
                                                  " contact channels, got " + std::to_string(motion_features));
  require(dropout >= 0 && dropout < 1, "evaluator dropout must be in [0, 1), got " + std::to_string(dropout));
}

bool EvaluatorConfig::operator==(const EvaluatorConfig& o) const {
  return motion_features == o.motion_features && word_embedding == o.word_embedding && text_hidden == o.text_hidden &&
         movement_width == o.movement_width && motion_hidden == o.motion_hidden && embedding == o.embedding &&
         max_words == o.max_words && dropout == o.dropout;
}

EvaluatorVocabulary EvaluatorVocabulary::build(const std::vector<Caption>& captions) {
  std::map<std::string, int64_t> counts;
  for (const auto& caption : captions)
    for (const auto& word : caption.words) ++counts[lower(word)];
  std::vector<std::pair<std::string, int64_t>> ranked(counts.begin(), counts.end());
  std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  std::vector<std::string> words = {"<pad>", "<unk>", "<sos>", "<eos>"};
  for (const auto& [word, count] : ranked)
    if (word != words[kPad] && word != words[kUnknown] && word != words[kStart] && word != words[kEnd]) words.push_back(word);
  return from_words(std::move(words));
}

EvaluatorVocabulary EvaluatorVocabulary::from_words(std::vector<std::string> words) {
  const std::vector<std::string> specials = {"<pad>", "<unk>", "<sos>", "<eos>"};
  require(words.size() >= specials.size() && std::equal(specials.begin(), specials.end(), words.begin()),
          "evaluator vocabulary must start with <pad>, <unk>, <sos>, <eos>");
  EvaluatorVocabulary vocabulary;
  for (size_t i = 0; i < words.size(); ++i)
    require(vocabulary.ids_.emplace(words[i], static_cast<int64_t>(i)).second,
            "evaluator vocabulary repeats the word '" + words[i] + "'");
  vocabulary.words_ = std::move(words);
  return vocabulary;
}

int64_t EvaluatorVocabulary::id(const std::string& word) const {
  const auto found = ids_.find(lower(word));
  return found == ids_.end() ? kUnknown : found->second;
}

EvaluatorTextEncoderImpl::EvaluatorTextEncoderImpl(int64_t vocabulary_size, const EvaluatorConfig& c) {
  words = register_module("words", torch::nn::Embedding(vocabulary_size, c.word_embedding));
  input = register_module("input", torch::nn::Linear(c.word_embedding + kPosCategories, c.text_hidden));
  gru = register_module("gru", bidirectional_gru(c.text_hidden, c.text_hidden));
  output = register_module("output",
                           torch::nn::Sequential(torch::nn::Linear(2 * c.text_hidden, c.text_hidden),
                                                 torch::nn::LeakyReLU(torch::nn::LeakyReLUOptions().negative_slope(kLeakySlope)),
                                                 torch::nn::Linear(c.text_hidden, c.embedding)));
}

torch::Tensor EvaluatorTextEncoderImpl::forward(const torch::Tensor& ids, const torch::Tensor& pos,
                                                const torch::Tensor& lengths) {
  const torch::Tensor tokens =
      torch::cat({words->forward(ids), F::one_hot(pos, kPosCategories).to(torch::kFloat32)}, 2);  // [B, L, W + 15]
  const torch::Tensor state = final_states(gru, input->forward(tokens), lengths);
  return F::normalize(output->forward(state), F::NormalizeFuncOptions().dim(1));
}

EvaluatorMotionEncoderImpl::EvaluatorMotionEncoderImpl(const EvaluatorConfig& c) {
  // Kernel 4, stride 2, padding 1: each convolution halves the frames, so a unit is 4 frames.
  auto convolution = [](int64_t in, int64_t out) {
    return torch::nn::Conv1d(torch::nn::Conv1dOptions(in, out, 4).stride(2).padding(1));
  };
  first = register_module("first", convolution(c.motion_features - kContactChannels, c.movement_width));
  second = register_module("second", convolution(c.movement_width, c.movement_width));
  dropout = register_module("dropout", torch::nn::Dropout(c.dropout));
  movement_output = register_module("movement_output", torch::nn::Linear(c.movement_width, c.movement_width));
  input = register_module("input", torch::nn::Linear(c.movement_width, c.motion_hidden));
  gru = register_module("gru", bidirectional_gru(c.motion_hidden, c.motion_hidden));
  output = register_module("output",
                           torch::nn::Sequential(torch::nn::Linear(2 * c.motion_hidden, c.motion_hidden),
                                                 torch::nn::LayerNorm(torch::nn::LayerNormOptions({c.motion_hidden})),
                                                 torch::nn::LeakyReLU(torch::nn::LeakyReLUOptions().negative_slope(kLeakySlope)),
                                                 torch::nn::Linear(c.motion_hidden, c.embedding)));
}

torch::Tensor EvaluatorMotionEncoderImpl::forward(const torch::Tensor& motion, const torch::Tensor& lengths) {
  const int64_t D = motion.size(2);
  const auto activate = [this](const torch::Tensor& x) {
    return F::leaky_relu(dropout->forward(x), F::LeakyReLUFuncOptions().negative_slope(kLeakySlope));
  };
  const torch::Tensor x = motion.slice(2, 0, D - kContactChannels).transpose(1, 2);  // [B, D - 4, F]
  torch::Tensor half = activate(first->forward(x));                                  // [B, W, F / 2]
  // Zero the half-rate steps past each motion's end, as the convolution's padding would be there.
  const torch::Tensor half_valid =
      torch::arange(half.size(2)).unsqueeze(0) < torch::floor_divide(lengths, 2).unsqueeze(1);  // [B, F / 2]
  half = half * half_valid.unsqueeze(1).to(half.dtype());
  const torch::Tensor units = movement_output->forward(activate(second->forward(half)).transpose(1, 2));  // [B, U, W]
  const torch::Tensor state = final_states(gru, input->forward(units), torch::floor_divide(lengths, kMovementUnitFrames));
  return F::normalize(output->forward(state), F::NormalizeFuncOptions().dim(1));
}

Evaluator::Evaluator(EvaluatorConfig config, EvaluatorVocabulary vocabulary, torch::Tensor mean, torch::Tensor std_dev)
    : config_(config), vocabulary_(std::move(vocabulary)), mean_(std::move(mean)), std_(std::move(std_dev)) {
  config_.validate();
  for (const auto& [name, tensor] : {std::pair{"mean", mean_}, std::pair{"std", std_}})
    require(tensor.dim() == 1 && tensor.size(0) == config_.motion_features,
            std::string("evaluator ") + name + " must have shape [" + std::to_string(config_.motion_features) + "], got " +
                archive::shape_of(tensor));
  text_ = EvaluatorTextEncoder(static_cast<int64_t>(vocabulary_.size()), config_);
  motion_ = EvaluatorMotionEncoder(config_);
}

void Evaluator::save(const std::string& path) const {
  Dict root = archive::new_dict();
  root.insert("format", std::string(kEvaluatorFormat));
  root.insert("version", kEvaluatorVersion);
  root.insert("config", archive::config_dict(config_, kConfigFields));
  root.insert("vocabulary", archive::string_list(vocabulary_.words()));
  root.insert("text_encoder", archive::weights_dict(*text_));
  root.insert("motion_encoder", archive::weights_dict(*motion_));
  root.insert("mean", mean_);
  root.insert("std", std_);
  archive::write(path, root);
}

Evaluator Evaluator::load(const std::string& path) {
  const Reader root(path, "", archive::read(path, kEvaluatorFormat, kEvaluatorVersion, "FlowMotion evaluator checkpoint"));
  const EvaluatorConfig config = archive::read_config(root.dict("config"), kConfigFields);
  EvaluatorVocabulary vocabulary;
  try {
    config.validate();
    vocabulary = EvaluatorVocabulary::from_words(root.strings("vocabulary"));
  } catch (const std::invalid_argument& error) {
    throw FormatError(path + ": " + error.what());
  }
  const int64_t D = config.motion_features;
  Evaluator evaluator(config, std::move(vocabulary), archive::feature_vector(root, "mean", D),
                      archive::feature_vector(root, "std", D));
  archive::assign_weights(*evaluator.text_, root.dict("text_encoder"), "evaluator text encoder");
  archive::assign_weights(*evaluator.motion_, root.dict("motion_encoder"), "evaluator motion encoder");
  evaluator.text_->eval();
  evaluator.motion_->eval();
  return evaluator;
}

std::tuple<torch::Tensor, torch::Tensor, torch::Tensor> Evaluator::tokenize(const std::vector<Caption>& captions) const {
  const auto N = static_cast<int64_t>(captions.size());
  std::vector<int64_t> lengths;
  for (size_t i = 0; i < captions.size(); ++i) {
    require(!captions[i].words.empty(), "caption " + std::to_string(i) + " ('" + captions[i].text + "') has no words");
    require(captions[i].tags.size() == captions[i].words.size(), "caption " + std::to_string(i) + " has " +
                                                                     std::to_string(captions[i].words.size()) + " words but " +
                                                                     std::to_string(captions[i].tags.size()) + " tags");
    lengths.push_back(std::min<int64_t>(static_cast<int64_t>(captions[i].words.size()), config_.max_words) + 2);
  }
  const int64_t L = *std::max_element(lengths.begin(), lengths.end());
  torch::Tensor ids = torch::full({N, L}, EvaluatorVocabulary::kPad, torch::kLong);
  torch::Tensor pos = torch::full({N, L}, other_pos_category(), torch::kLong);
  auto id = ids.accessor<int64_t, 2>();
  auto category = pos.accessor<int64_t, 2>();
  for (int64_t i = 0; i < N; ++i) {
    const Caption& caption = captions[static_cast<size_t>(i)];
    id[i][0] = EvaluatorVocabulary::kStart;
    const int64_t words = lengths[static_cast<size_t>(i)] - 2;
    for (int64_t w = 0; w < words; ++w) {
      const auto& word = caption.words[static_cast<size_t>(w)];
      id[i][w + 1] = vocabulary_.id(word);
      // Guo's vectorizer gives an unknown word the OTHER category whatever its tag.
      category[i][w + 1] = id[i][w + 1] == EvaluatorVocabulary::kUnknown
                               ? other_pos_category()
                               : pos_category(word, caption.tags[static_cast<size_t>(w)]);
    }
    id[i][words + 1] = EvaluatorVocabulary::kEnd;
  }
  return {ids, pos, length_tensor(lengths)};
}

torch::Tensor Evaluator::embed_texts(const std::vector<Caption>& captions) {
  require(!captions.empty(), "no caption to embed");
  torch::NoGradGuard no_grad;
  text_->eval();
  std::vector<torch::Tensor> chunks;
  for (size_t first = 0; first < captions.size(); first += kEmbedChunk) {
    const std::vector<Caption> chunk(
        captions.begin() + static_cast<std::ptrdiff_t>(first),
        captions.begin() + static_cast<std::ptrdiff_t>(std::min(captions.size(), first + kEmbedChunk)));
    auto [ids, pos, lengths] = tokenize(chunk);
    chunks.push_back(text_->forward(ids, pos, lengths));
  }
  return torch::cat(chunks);
}

torch::Tensor Evaluator::embed_motions(const std::vector<FloatArray>& features) {
  require(!features.empty(), "no motion to embed");
  const int64_t D = config_.motion_features;
  for (size_t i = 0; i < features.size(); ++i) {
    const FloatArray& m = features[i];
    require(m.ndim() == 2 && m.dim(1) == D && m.dim(0) >= kMovementUnitFrames,
            "motion " + std::to_string(i) + " must have shape [frames >= " + std::to_string(kMovementUnitFrames) + ", " +
                std::to_string(D) + "] for this evaluator, got " + m.shape_string());
    require(std::all_of(m.data.begin(), m.data.end(), [](float v) { return std::isfinite(v); }),
            "motion " + std::to_string(i) + " holds a non-finite value");
  }
  torch::NoGradGuard no_grad;
  motion_->eval();
  // Embeddings do not depend on batch partners, so chunks of similar lengths waste least padding.
  std::vector<size_t> order(features.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return features[a].dim(0) < features[b].dim(0); });
  torch::Tensor out = torch::empty({static_cast<int64_t>(features.size()), config_.embedding});
  for (size_t first = 0; first < order.size(); first += kEmbedChunk) {
    const size_t last = std::min(order.size(), first + kEmbedChunk);
    const int64_t frames = features[order[last - 1]].dim(0);
    torch::Tensor batch = torch::zeros({static_cast<int64_t>(last - first), frames, D});
    std::vector<int64_t> lengths;
    for (size_t b = first; b < last; ++b) {
      const FloatArray& m = features[order[b]];
      const torch::Tensor raw = torch::from_blob(const_cast<float*>(m.data.data()), {m.dim(0), D});
      batch[static_cast<int64_t>(b - first)].slice(0, 0, m.dim(0)).copy_((raw - mean_) / std_);
      lengths.push_back(m.dim(0));
    }
    const torch::Tensor embedded = motion_->forward(batch, length_tensor(lengths));
    for (size_t b = first; b < last; ++b) out[static_cast<int64_t>(order[b])].copy_(embedded[static_cast<int64_t>(b - first)]);
  }
  return out;
}

int64_t Evaluator::parameter_count() const {
  int64_t count = 0;
  for (const auto& p : text_->parameters()) count += p.numel();
  for (const auto& p : motion_->parameters()) count += p.numel();
  return count;
}

void EvaluatorTrainOptions::validate() const {
  require(!data_dir.empty(), "evaluator training needs a data directory");
  require(!out.empty(), "evaluator training needs an output checkpoint path");
  require(steps >= 1, "steps must be at least 1, got " + std::to_string(steps));
  require(batch_size >= 2, "batch_size must be at least 2 (the loss contrasts pairs), got " + std::to_string(batch_size));
  require(learning_rate > 0, "learning_rate must be positive");
  require(temperature > 0, "temperature must be positive");
  require(threads >= 0, "threads must be 0 (all cores) or positive");
}

EvaluatorTrainResult train_evaluator(const EvaluatorTrainOptions& options, const TrainControl& control) {
  options.validate();
  set_threads(options.threads);
  const MotionDataset dataset = MotionDataset::load(options.data_dir);
  if (dataset.size() == 0) throw std::invalid_argument("no usable training clip in " + options.data_dir);
  EvaluatorConfig config = options.config;
  config.motion_features = dataset.format().features;
  config.validate();

  torch::manual_seed(options.seed);
  std::vector<Caption> captions;
  for (size_t i = 0; i < dataset.size(); ++i)
    for (const auto& caption : dataset.item(i).captions) captions.push_back(caption);
  Evaluator evaluator(config, EvaluatorVocabulary::build(captions), torch::tensor(dataset.mean().data),
                      torch::tensor(dataset.std_dev().data));
  auto& text = evaluator.text_encoder();
  auto& motion = evaluator.motion_encoder();
  std::vector<torch::Tensor> parameters = text->parameters();
  for (const auto& p : motion->parameters()) parameters.push_back(p);
  torch::optim::Adam optimizer(parameters, torch::optim::AdamOptions(options.learning_rate));
  text->train();
  motion->train();

  EvaluatorTrainResult result;
  const auto start = std::chrono::steady_clock::now();
  for (int64_t step = 0; step < options.steps;) {
    const Batch batch = dataset.batch(options.seed, step, options.batch_size);
    auto [ids, pos, lengths] = evaluator.tokenize(batch_captions(dataset, batch));
    const torch::Tensor loss = contrastive_loss(text->forward(ids, pos, lengths),
                                                motion->forward(batch.motion, length_tensor(batch.lengths)), options.temperature);
    optimizer.zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(parameters, kClipNorm);
    optimizer.step();
    ++step;

    result.step = step;
    result.last_loss = loss.item<double>();
    if (control.progress) {
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double steps_per_second = seconds > 0 ? static_cast<double>(step) / seconds : 0.0;
      control.progress({"evaluator", step, options.steps, result.last_loss,
                        steps_per_second * static_cast<double>(options.batch_size),
                        steps_per_second > 0 ? static_cast<double>(options.steps - step) / steps_per_second : 0.0});
    }
    if (control.cancel && control.cancel->load()) {
      result.cancelled = true;
      break;
    }
  }
  text->eval();
  motion->eval();
  evaluator.save(options.out);
  result.checkpoint = options.out;
  if (!result.cancelled) validate_on(options.data_dir, evaluator, result);
  return result;
}

}  // namespace flowmotion
