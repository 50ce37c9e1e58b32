// The generator: training, loading and sampling. Long calls release the GIL; progress callbacks
// re-acquire it, and a CancelToken may be set from any Python thread.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <atomic>
#include <memory>

#include "bindings.hpp"
#include "flowmotion/model/length_estimator.hpp"
#include "flowmotion/model/prompt_clauses.hpp"
#include "flowmotion/model/sampler.hpp"
#include "flowmotion/model/trainer.hpp"
#include "numpy.hpp"
#include "tensor_numpy.hpp"
#include "train_progress.hpp"

namespace py = pybind11;

namespace flowmotion::bindings {
namespace {

struct CancelToken {
  std::atomic<bool> flag{false};
};

TrainOptions train_options(const py::dict& given) {
  TrainOptions o;
  const std::string preset = given.contains("preset") ? given["preset"].cast<std::string>() : "cpu";
  o.network = NetworkConfig::preset(preset);
  for (const auto& [key, value] : given) {
    const std::string name = key.cast<std::string>();
    if (name == "preset") continue;
    else if (name == "data_dir") o.data_dir = value.cast<std::string>();
    else if (name == "out") o.out = value.cast<std::string>();
    else if (name == "resume") o.resume = value.cast<std::string>();
    else if (name == "log") o.log = value.cast<std::string>();
    else if (name == "text_encoder_from") o.text_encoder_from = value.cast<std::string>();
    else if (name == "init_from") o.init_from = value.cast<std::string>();
    else if (name == "guidance_teacher") o.guidance_teacher = value.cast<std::string>();
    else if (name == "reflow_teacher") o.reflow_teacher = value.cast<std::string>();
    else if (name == "reflow_teacher_steps") o.reflow_teacher_steps = value.cast<int>();
    else if (name == "word_tokens") o.word_tokens = value.cast<bool>();
    else if (name == "objective") o.objective = parse_objective(value.cast<std::string>());
    else if (name == "precision") o.precision = parse_precision(value.cast<std::string>());
    else if (name == "sigma_min") o.sigma_min = value.cast<double>();
    else if (name == "width") o.network.width = value.cast<int64_t>();
    else if (name == "layers") o.network.layers = value.cast<int64_t>();
    else if (name == "heads") o.network.heads = value.cast<int64_t>();
    else if (name == "feedforward") o.network.feedforward = value.cast<int64_t>();
    else if (name == "dropout") o.network.dropout = value.cast<double>();
    else if (name == "text_width") o.text.width = value.cast<int64_t>();
    else if (name == "text_layers") o.text.layers = value.cast<int64_t>();
    else if (name == "text_heads") o.text.heads = value.cast<int64_t>();
    else if (name == "text_feedforward") o.text.feedforward = value.cast<int64_t>();
    else if (name == "text_embedding") o.text.embedding = value.cast<int64_t>();
    else if (name == "text_max_tokens") o.text.max_tokens = value.cast<int64_t>();
    else if (name == "text_steps") o.text_pretrain.steps = value.cast<int64_t>();
    else if (name == "text_batch_size") o.text_pretrain.batch_size = value.cast<int64_t>();
    else if (name == "steps") o.steps = value.cast<int64_t>();
    else if (name == "batch_size") o.batch_size = value.cast<int64_t>();
    else if (name == "learning_rate") o.learning_rate = value.cast<double>();
    else if (name == "decay_steps") o.decay_steps = value.cast<int64_t>();
    else if (name == "weight_decay") o.weight_decay = value.cast<double>();
    else if (name == "clip_norm") o.clip_norm = value.cast<double>();
    else if (name == "ema_decay") o.ema_decay = value.cast<double>();
    else if (name == "condition_dropout") o.condition_dropout = value.cast<double>();
    else if (name == "checkpoint_every") o.checkpoint_every = value.cast<int64_t>();
    else if (name == "log_every") o.log_every = value.cast<int64_t>();
    else if (name == "seed") o.seed = value.cast<uint64_t>();
    else if (name == "threads") o.threads = value.cast<int>();
    else if (name == "world_size") o.distributed.world_size = value.cast<int>();
    else if (name == "rank") o.distributed.rank = value.cast<int>();
    else if (name == "master_addr") o.distributed.master_addr = value.cast<std::string>();
    else if (name == "master_port") o.distributed.master_port = value.cast<int>();
    else if (name == "interface") o.distributed.interface = value.cast<std::string>();
    else if (name == "timeout") o.distributed.timeout_seconds = value.cast<double>();
    else if (name == "agent_store_prefix") o.distributed.agent_store_prefix = value.cast<std::string>();
    else throw std::invalid_argument("unknown training option '" + name + "'");
  }
  return o;
}

}  // namespace

void init_model(py::module_& m) {
  auto model = m.def_submodule("model", "Training and sampling of the FlowMotion generator");
  model.attr("gradient_bucket_bytes") = kGradientBucketBytes;  // data-parallel training's all-reduce buckets

  py::class_<CancelToken, std::shared_ptr<CancelToken>>(model, "CancelToken", "Set from any thread to stop a running call")
      .def(py::init<>())
      .def("cancel", [](CancelToken& t) { t.flag = true; })
      .def_property_readonly("cancelled", [](const CancelToken& t) { return t.flag.load(); });

  model.def(
      "train",
      [](const py::dict& options, py::object progress, std::shared_ptr<CancelToken> cancel) {
        const TrainOptions parsed = train_options(options);
        TrainControl control;
        if (!progress.is_none())
          control.progress = [progress](const TrainProgress& p) {
            py::gil_scoped_acquire gil;
            progress(progress_dict(p));
          };
        if (cancel) control.cancel = &cancel->flag;
        TrainResult result;
        {
          py::gil_scoped_release release;
          result = train(parsed, control);
        }
        py::dict out;
        out["step"] = result.step;
        out["cancelled"] = result.cancelled;
        out["last_loss"] = result.last_loss;
        out["checkpoint"] = result.checkpoint;
        return out;
      },
      py::arg("options"), py::arg("progress") = py::none(), py::arg("cancel") = nullptr,
      "Trains a generator; options as keyword names of TrainOptions (see flowmotion.train)");

  model.def("frames_for_seconds", &frames_for_seconds, py::arg("seconds"), py::arg("fps"));
  model.def(
      "split_simultaneous",
      [](const std::string& clause) -> py::object {
        const std::optional<SimultaneousActions> split = split_simultaneous(clause);
        if (!split) return py::none();
        return py::make_tuple(split->whole_body, split->alongside, split->parts);
      },
      py::arg("clause"), "A clause of two actions at once as (whole body's, upper body's, its parts), else None");
  model.def("split_into_clauses", &split_into_clauses, py::arg("prompt"),
            "The clauses a prompt of several actions in a row is composed of (the prompt alone for one action)");
  model.attr("distilled_guidance_range") = py::make_tuple(kMinDistilledGuidance, kMaxDistilledGuidance);
  model.attr("default_smoothing") = kDefaultSmoothing;
  model.attr("default_time_exponent") = kDefaultTimeExponent;
  model.attr("diffusion_steps") = diffusion::kTrainingSteps;

  model.def(
      "export_checkpoint",
      [](const std::string& source, const std::string& out) {
        py::gil_scoped_release release;
        save_checkpoint(out, load_checkpoint(source));  // without the trainer's state
      },
      py::arg("source"), py::arg("out"),
      "Writes a generation-only copy of a checkpoint: weights (the EMA ones when kept) and configuration, "
      "without the optimiser state a resumed training needs");

  model.attr("default_length_ridge") = kDefaultLengthRidge;
  model.def(
      "fit_lengths",
      [](const std::string& checkpoint, const std::string& data_dir, const std::string& out, double ridge) {
        LengthFitReport report;
        {
          py::gil_scoped_release release;
          report = fit_checkpoint_lengths(checkpoint, data_dir, out, ridge);
        }
        const auto score = [](const LengthScore& s) {
          py::dict d;
          d["captions"] = s.captions;
          d["r_squared"] = s.r_squared;
          d["median_error_frames"] = s.median_error_frames;
          return d;
        };
        py::dict result;
        result["train"] = score(report.train);
        result["validation"] = score(report.validation);
        return result;
      },
      py::arg("checkpoint"), py::arg("data_dir"), py::arg("out"), py::arg("ridge") = kDefaultLengthRidge,
      "Fits a checkpoint's length estimator to its dataset's single-action captions and writes a generation-only "
      "copy with it: {'train': score, 'validation': score}, score = {'captions', 'r_squared', 'median_error_frames'}");

  py::class_<Sampler>(model, "Sampler")
      .def_static(
          "load",
          [](const std::string& path) {
            py::gil_scoped_release release;
            return Sampler::load(path);
          },
          py::arg("path"))
      .def_property_readonly("fps", [](const Sampler& s) { return s.model().config.fps; })
      .def_property_readonly("skeleton", [](const Sampler& s) { return s.model().config.skeleton; })
      .def_property_readonly("objective", [](const Sampler& s) { return objective_name(s.model().config.objective); })
      .def_property_readonly("parameters", [](const Sampler& s) { return parameter_count(*s.model().network); })
      .def_property_readonly("has_length_estimator", [](const Sampler& s) { return s.model().length_estimator.fitted(); })
      .def_property_readonly("guides_in_one_pass", [](const Sampler& s) { return s.model().config.network.guidance_input != 0; })
      .def(
          "estimated_frames",
          [](Sampler& sampler, const std::vector<std::string>& prompts, bool compose) {
            py::gil_scoped_release release;
            return sampler.estimated_frames(prompts, compose);
          },
          py::arg("prompts"), py::arg("compose") = true,
          "Per prompt, the length in frames its words imply (the sum of its clauses' when composed)")
      .def(
          "text_embeddings",
          [](Sampler& sampler, const std::vector<std::string>& prompts) {
            torch::Tensor embeddings;
            {
              py::gil_scoped_release release;
              torch::NoGradGuard no_grad;
              embeddings = sampler.model().text_encoder->encode(prompts).embeddings;
            }
            return tensor_to_numpy(embeddings);
          },
          py::arg("prompts"), "The frozen text encoder's sentence embeddings of the prompts: [N, E], unit length")
      .def_property_readonly("fastest_speed", &Sampler::fastest_speed)
      .def_property_readonly("joint_names",
                             [](const Sampler& s) { return skeleton_by_name(s.model().config.skeleton).joint_names; })
      .def(
          "generate",
          [](Sampler& sampler, const GenerationRequest& request, py::object progress, std::shared_ptr<CancelToken> cancel) {
            flow::StepCallback callback = [progress, cancel](int done, int total) {
              if (!progress.is_none()) {
                py::gil_scoped_acquire gil;
                progress(done, total);
              }
              return !(cancel && cancel->flag.load());
            };
            Samples samples;
            {
              py::gil_scoped_release release;
              samples = sampler.generate(request, callback);
            }
            py::list features;
            for (const FloatArray& f : samples.features) features.append(to_numpy(f));
            py::dict out;
            out["features"] = features;
            out["prompts"] = samples.prompts;
            out["seeds"] = samples.seeds;
            out["warnings"] = samples.warnings;
            out["clauses"] = samples.clauses;
            out["parts"] = samples.parts;
            out["placements"] = samples.placements;
            return out;
          },
          py::arg("request"), py::arg("progress") = py::none(), py::arg("cancel") = nullptr,
          "Generates what the GenerationRequest asks: {'features': N arrays [F_i, D] denormalised, 'prompts', "
          "'seeds', 'warnings', 'clauses', 'parts' (each clause's frames, [begin, end)), 'placements'}");

  py::register_exception<flow::Cancelled>(model, "Cancelled", PyExc_RuntimeError);
}

}  // namespace flowmotion::bindings
