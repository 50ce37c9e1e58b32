// The evaluator (training, loading, embedding) and the dataset access the evaluation driver needs.
// Long calls release the GIL; the training progress callback re-acquires it.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <atomic>

#include "bindings.hpp"
#include "flowmotion/evaluation/evaluator.hpp"
#include "flowmotion/model/network.hpp"
#include "flowmotion/model/sampler.hpp"
#include "numpy.hpp"
#include "tensor_numpy.hpp"
#include "train_progress.hpp"

namespace py = pybind11;

namespace flowmotion::bindings {
namespace {

EvaluatorTrainOptions evaluator_options(const py::dict& given) {
  EvaluatorTrainOptions o;
  for (const auto& [key, value] : given) {
    const std::string name = key.cast<std::string>();
    if (name == "data_dir") o.data_dir = value.cast<std::string>();
    else if (name == "out") o.out = value.cast<std::string>();
    else if (name == "steps") o.steps = value.cast<int64_t>();
    else if (name == "batch_size") o.batch_size = value.cast<int64_t>();
    else if (name == "learning_rate") o.learning_rate = value.cast<double>();
    else if (name == "temperature") o.temperature = value.cast<double>();
    else if (name == "seed") o.seed = value.cast<uint64_t>();
    else if (name == "threads") o.threads = value.cast<int>();
    else if (name == "word_embedding") o.config.word_embedding = value.cast<int64_t>();
    else if (name == "text_hidden") o.config.text_hidden = value.cast<int64_t>();
    else if (name == "movement_width") o.config.movement_width = value.cast<int64_t>();
    else if (name == "motion_hidden") o.config.motion_hidden = value.cast<int64_t>();
    else if (name == "embedding") o.config.embedding = value.cast<int64_t>();
    else if (name == "max_words") o.config.max_words = value.cast<int64_t>();
    else if (name == "dropout") o.config.dropout = value.cast<double>();
    else throw std::invalid_argument("unknown evaluator training option '" + name + "'");
  }
  return o;
}

std::vector<Caption> captions_from(const std::vector<std::vector<std::string>>& words,
                                   const std::vector<std::vector<std::string>>& tags) {
  if (words.size() != tags.size())
    throw std::invalid_argument("embed_texts: " + std::to_string(words.size()) + " word lists but " +
                                std::to_string(tags.size()) + " tag lists");
  std::vector<Caption> captions;
  for (size_t i = 0; i < words.size(); ++i) {
    std::string text;
    for (const auto& word : words[i]) text += (text.empty() ? "" : " ") + word;
    captions.push_back({text, words[i], tags[i]});
  }
  return captions;
}

py::dict config_dict(const EvaluatorConfig& c) {
  py::dict d;
  d["motion_features"] = c.motion_features;
  d["word_embedding"] = c.word_embedding;
  d["text_hidden"] = c.text_hidden;
  d["movement_width"] = c.movement_width;
  d["motion_hidden"] = c.motion_hidden;
  d["embedding"] = c.embedding;
  d["max_words"] = c.max_words;
  d["dropout"] = c.dropout;
  return d;
}

// The samples of `batch` in data units (the normalised motion mapped back with the dataset's
// statistics), each cut to its length, with its drawn caption.
py::dict gathered(const MotionDataset& dataset, const Batch& batch) {
  const int64_t D = dataset.format().features;
  const torch::Tensor mean = torch::tensor(dataset.mean().data), std_dev = torch::tensor(dataset.std_dev().data);
  py::list features, words, tags, texts;
  for (size_t b = 0; b < batch.items.size(); ++b) {
    const int64_t length = batch.lengths[b];
    const torch::Tensor motion = (batch.motion[static_cast<int64_t>(b)].slice(0, 0, length) * std_dev + mean).contiguous();
    features.append(to_numpy(
        FloatArray({length, D}, std::vector<float>(motion.data_ptr<float>(), motion.data_ptr<float>() + motion.numel()))));
    const Caption& caption = dataset.item(batch.items[b]).captions.at(batch.caption_indices[b]);
    texts.append(caption.text);
    words.append(caption.words);
    tags.append(caption.tags);
  }
  py::dict out;
  out["ids"] = batch.ids;
  out["items"] = batch.items;
  out["lengths"] = batch.lengths;
  out["texts"] = texts;
  out["words"] = words;
  out["tags"] = tags;
  out["features"] = features;
  return out;
}

}  // namespace

void init_evaluation(py::module_& m) {
  auto evaluation = m.def_submodule("evaluation", "The evaluator (Guo et al. 2022 encoders) and split access");

  evaluation.def(
      "train_evaluator",
      [](const py::dict& options, py::object progress, py::object cancel) {
        const EvaluatorTrainOptions parsed = evaluator_options(options);
        // The cancel token is polled with the GIL held, after each step's progress report.
        std::atomic<bool> cancelled{false};
        TrainControl control;
        control.cancel = &cancelled;
        control.progress = [&](const TrainProgress& p) {
          py::gil_scoped_acquire gil;
          if (!progress.is_none()) progress(progress_dict(p));
          if (!cancel.is_none() && cancel.attr("cancelled").cast<bool>()) cancelled = true;
        };
        EvaluatorTrainResult result;
        {
          py::gil_scoped_release release;
          result = train_evaluator(parsed, control);
        }
        py::dict out;
        out["step"] = result.step;
        out["cancelled"] = result.cancelled;
        out["last_loss"] = result.last_loss;
        out["checkpoint"] = result.checkpoint;
        out["validation_r_precision"] =
            result.validated ? py::object(py::make_tuple(result.validation_r_precision[0], result.validation_r_precision[1],
                                                         result.validation_r_precision[2]))
                             : py::object(py::none());
        return out;
      },
      py::arg("options"), py::arg("progress") = py::none(), py::arg("cancel") = py::none());

  py::class_<Evaluator>(evaluation, "Evaluator")
      .def_static(
          "load",
          [](const std::string& path) {
            py::gil_scoped_release release;
            return Evaluator::load(path);
          },
          py::arg("path"))
      .def_property_readonly("config", [](const Evaluator& e) { return config_dict(e.config()); })
      .def_property_readonly("parameters", &Evaluator::parameter_count)
      .def_property_readonly("vocabulary_size", [](const Evaluator& e) { return e.vocabulary().size(); })
      .def(
          "embed_texts",
          [](Evaluator& e, const std::vector<std::vector<std::string>>& words,
             const std::vector<std::vector<std::string>>& tags) {
            const std::vector<Caption> captions = captions_from(words, tags);
            torch::Tensor out;
            {
              py::gil_scoped_release release;
              out = e.embed_texts(captions);
            }
            return tensor_to_numpy(out);
          },
          py::arg("words"), py::arg("tags"))
      .def(
          "embed_motions",
          [](Evaluator& e, const py::list& motions) {
            std::vector<FloatArray> arrays;
            for (size_t i = 0; i < motions.size(); ++i)
              arrays.push_back(from_numpy(motions[i], "motions[" + std::to_string(i) + "]"));
            torch::Tensor out;
            {
              py::gil_scoped_release release;
              out = e.embed_motions(arrays);
            }
            return tensor_to_numpy(out);
          },
          py::arg("motions"));

  py::class_<MotionDataset>(evaluation, "Dataset")
      .def_static(
          "load",
          [](const std::string& directory, const std::string& split) {
            py::gil_scoped_release release;
            return MotionDataset::load(directory, DatasetOptions{split});
          },
          py::arg("directory"), py::arg("split"))
      .def_property_readonly("size", &MotionDataset::size)
      .def_property_readonly("name", [](const MotionDataset& d) { return d.format().name; })
      .def_property_readonly("fps", [](const MotionDataset& d) { return d.format().fps; })
      .def_property_readonly("features", [](const MotionDataset& d) { return d.format().features; })
      .def_property_readonly("problems", &MotionDataset::problems)
      .def(
          "gather",
          [](const MotionDataset& d, const std::vector<size_t>& items, uint64_t seed) {
            return gathered(d, d.gather(items, seed));
          },
          py::arg("items"), py::arg("seed"),
          "The items with a caption and window drawn from (seed, item): ids, items, lengths, texts, words, "
          "tags and features (a list of [F, D] arrays in data units)");

  evaluation.def(
      "generator_parameters", [](const Sampler& sampler) { return parameter_count(*sampler.model().network); },
      py::arg("sampler"), "Trainable scalars of a loaded generator's network");
}

}  // namespace flowmotion::bindings
