// The procedural corpus: generation of a dataset directory, single clips (drawn, or of named
// families), and the plausibility report. Generation releases the GIL (it runs its own worker threads).
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "numpy.hpp"

#include <algorithm>

#include "flowmotion/corpus/actions.hpp"
#include "flowmotion/corpus/bvh_import.hpp"
#include "flowmotion/corpus/clip.hpp"
#include "flowmotion/corpus/corpus.hpp"
#include "flowmotion/corpus/plausibility.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion::bindings {

namespace {

namespace py = pybind11;

py::dict report_to_dict(const corpus::PlausibilityReport& r) {
  py::dict d;
  d["clips"] = r.clips;
  d["frames"] = r.frames;
  d["clips_with_nan"] = r.clips_with_nan;
  d["max_floor_penetration"] = r.max_floor_penetration;
  d["frames_below_floor"] = r.frames_below_floor;
  d["stance_phases"] = r.stance_phases;
  d["slide_mean"] = r.slide_mean;
  d["slide_p95"] = r.slide_p95;
  d["slide_max"] = r.slide_max;
  d["slides_over_tolerance"] = r.slides_over_tolerance;
  d["frames_beyond_limits"] = r.frames_beyond_limits;
  d["jitter"] = r.jitter;
  return d;
}

}  // namespace

void init_corpus(py::module_& m) {
  m.attr("CORPUS_FLOOR_TOLERANCE") = corpus::kFloorTolerance;
  m.attr("CORPUS_SLIDE_TOLERANCE") = corpus::kSlideTolerance;
  m.attr("CORPUS_DEFAULT_REPERTOIRE") = corpus::kDefaultRepertoire;
  m.attr("CORPUS_LATEST_REPERTOIRE") = corpus::kLatestRepertoire;
  m.def(
      "corpus_synthesize",
      [](const std::string& out_dir, int clips, uint64_t seed, int threads, int repertoire) {
        corpus::CorpusSummary summary;
        {
          py::gil_scoped_release release;
          summary = corpus::synthesize_corpus({out_dir, clips, seed, threads, repertoire});
        }
        py::dict d;
        d["clips"] = summary.clips;
        d["frames"] = summary.frames;
        d["train"] = summary.train;
        d["val"] = summary.val;
        d["test"] = summary.test;
        d["seconds"] = summary.seconds;
        d["actions_by_family"] = summary.actions_by_family;
        return d;
      },
      py::arg("out_dir"), py::arg("clips"), py::arg("seed"), py::arg("threads"), py::arg("repertoire"));
  m.def(
      "corpus_clip",
      [](uint64_t seed, int index, int repertoire) {
        corpus::SynthesizedClip clip;
        {
          py::gil_scoped_release release;
          clip = corpus::synthesize_clip(seed, index, repertoire);
        }
        py::list captions;
        for (const auto& caption : clip.captions) captions.append(corpus::caption_line(caption));
        py::dict d;
        d["joints"] = to_numpy(clip.joints);
        d["features"] = to_numpy(clip.features);
        d["captions"] = captions;
        d["labels_json"] = corpus::labels_to_json(clip.labels);
        return d;
      },
      py::arg("seed"), py::arg("index"), py::arg("repertoire"));
  m.def(
      "corpus_family_clip",
      [](const std::vector<std::string>& families, uint64_t seed) {
        corpus::ClipLabels labels;
        FloatArray joints;
        {
          py::gil_scoped_release release;
          static const corpus::BodyModel body(humanml3d_skeleton());
          std::mt19937_64 rng(seed);
          const corpus::ClipMotion motion(body, families, rng);
          joints = motion.joints();
          labels.frames = motion.frames();
          labels.fps = corpus::kCorpusFps;
          labels.actions = motion.actions();
        }
        py::dict d;
        d["joints"] = to_numpy(joints);
        d["labels_json"] = corpus::labels_to_json(labels);
        return d;
      },
      py::arg("families"), py::arg("seed"));
  m.def(
      "corpus_stats",
      [](const std::string& data_dir, double fps) {
        corpus::PlausibilityReport report;
        {
          py::gil_scoped_release release;
          report = corpus::corpus_stats(data_dir, fps);
        }
        return report_to_dict(report);
      },
      py::arg("data_dir"), py::arg("fps"));
  m.def(
      "corpus_families", [](int repertoire) { return corpus::family_names(repertoire); }, py::arg("repertoire"));
  m.def("corpus_mapping_presets", [] { return corpus::mapping_preset_names(); });
  m.def(
      "corpus_import_bvh",
      [](const std::string& path, const std::string& mapping, double fps) {
        FloatArray joints;
        std::string used = mapping;
        {
          py::gil_scoped_release release;
          const BvhMotion motion = read_bvh(path);
          const auto presets = corpus::mapping_preset_names();
          if (used.empty()) used = corpus::detect_mapping_preset(motion, path);
          const corpus::JointMapping map = std::find(presets.begin(), presets.end(), used) != presets.end()
                                               ? corpus::mapping_preset(used)
                                               : corpus::read_mapping(used);
          joints = corpus::import_bvh_joints(motion, map, fps, path);
        }
        py::dict d;
        d["joints"] = to_numpy(joints);
        d["mapping"] = used;
        return d;
      },
      py::arg("path"), py::arg("mapping"), py::arg("fps"));
}

}  // namespace flowmotion::bindings
