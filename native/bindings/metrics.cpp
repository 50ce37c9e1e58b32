#include "flowmotion/evaluation/metrics.hpp"

#include "flowmotion/evaluation/label_accuracy.hpp"
#include "flowmotion/evaluation/measures/ground_metrics.hpp"
#include "flowmotion/motion/skeleton.hpp"

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "numpy.hpp"

namespace py = pybind11;

namespace flowmotion::bindings {
namespace {

namespace mx = flowmotion::metrics;

// A real-valued numpy array as a double tensor of `dims` dimensions; `what` names the argument.
torch::Tensor double_tensor(const py::handle& value, int64_t dims, const std::string& what) {
  const FloatArray array = from_numpy(value, what);
  if (array.ndim() != dims)
    throw std::invalid_argument(what + " must have " + std::to_string(dims) + " dimensions, got shape " + array.shape_string());
  return torch::tensor(array.data, torch::kFloat32).view(array.shape).to(torch::kFloat64);
}

// Binds a metric of random pairs, metric(embeddings, seed, pairs), taking a `dims`-d array.
void def_pair_metric(py::module_& m, const char* name, const char* argument, int64_t dims,
                     double (*metric)(const torch::Tensor&, uint64_t, int64_t)) {
  m.def(
      name,
      [metric, dims, argument](const py::handle& embeddings, uint64_t seed, int64_t pairs) {
        const torch::Tensor x = double_tensor(embeddings, dims, argument);
        py::gil_scoped_release release;
        return metric(x, seed, pairs);
      },
      py::arg(argument), py::arg("seed"), py::arg("pairs"));
}

// A label dict as read from labels/ID.json: a missing key takes the label struct's default.
template <typename T>
T field(const py::dict& d, const char* key, T fallback) {
  return d.contains(key) ? d[key].cast<T>() : fallback;
}

corpus::ClipLabels clip_labels_from_dict(const py::handle& value, size_t index) {
  if (!py::isinstance<py::dict>(value))
    throw std::invalid_argument("labels[" + std::to_string(index) + "] must be a dict (labels/ID.json)");
  const py::dict d = py::reinterpret_borrow<py::dict>(value);
  corpus::ClipLabels labels;
  labels.id = field<std::string>(d, "id", "");
  labels.frames = field<int>(d, "frames", 0);
  labels.fps = field<double>(d, "fps", labels.fps);
  if (!d.contains("actions") || !py::isinstance<py::list>(d["actions"]))
    throw std::invalid_argument("labels[" + std::to_string(index) + "] needs a list of actions");
  for (const py::handle& item : d["actions"].cast<py::list>()) {
    const py::dict a = item.cast<py::dict>();
    corpus::ActionLabel action;
    if (!a.contains("family")) throw std::invalid_argument("labels[" + std::to_string(index) + "]: an action has no family");
    action.family = a["family"].cast<std::string>();
    action.side = field<std::string>(a, "side", action.side);
    action.direction = field<std::string>(a, "direction", action.direction);
    action.speed = field<std::string>(a, "speed", action.speed);
    action.count = field<int>(a, "count", 0);
    action.turn_degrees = field<double>(a, "turn_degrees", 0.0);
    action.start_seconds = field<double>(a, "start_seconds", 0.0);
    action.end_seconds = field<double>(a, "end_seconds", 0.0);
    labels.actions.push_back(action);
  }
  return labels;
}

const char* rule_name(mx::OutlierRule rule) { return rule == mx::OutlierRule::mahalanobis ? "mahalanobis" : "robust_z"; }

}  // namespace

void init_metrics(py::module_& m) {
  auto metrics = m.def_submodule("metrics", "Evaluation statistics of the native core");
  metrics.attr("MATCHING_BATCH_SIZE") = mx::kMatchingBatchSize;
  metrics.attr("DIVERSITY_PAIRS") = mx::kDiversityPairs;
  metrics.attr("MULTIMODALITY_PAIRS") = mx::kMultimodalityPairs;
  metrics.attr("KIT_JITTER_SCALE") = mx::kKitJitterScale;

  metrics.def(
      "frechet_distance",
      [](const py::handle& a, const py::handle& b) {
        const torch::Tensor x = double_tensor(a, 2, "a"), y = double_tensor(b, 2, "b");
        py::gil_scoped_release release;
        return mx::frechet_distance(x, y);
      },
      py::arg("a"), py::arg("b"));
  metrics.def(
      "frechet_distance_from_statistics",
      [](const py::handle& mean_a, const py::handle& cov_a, const py::handle& mean_b, const py::handle& cov_b) {
        const mx::GaussianStatistics a{double_tensor(mean_a, 1, "mean_a"), double_tensor(cov_a, 2, "cov_a")};
        const mx::GaussianStatistics b{double_tensor(mean_b, 1, "mean_b"), double_tensor(cov_b, 2, "cov_b")};
        py::gil_scoped_release release;
        return mx::frechet_distance(a, b);
      },
      py::arg("mean_a"), py::arg("cov_a"), py::arg("mean_b"), py::arg("cov_b"));
  metrics.def(
      "matching_scores",
      [](const py::handle& texts, const py::handle& motions, uint64_t seed, int64_t batch_size) {
        const torch::Tensor t = double_tensor(texts, 2, "texts"), v = double_tensor(motions, 2, "motions");
        mx::MatchingScores scores;
        {
          py::gil_scoped_release release;
          scores = mx::matching_scores(t, v, seed, batch_size);
        }
        py::dict out;
        out["r_precision"] = py::make_tuple(scores.r_precision[0], scores.r_precision[1], scores.r_precision[2]);
        out["mm_dist"] = scores.mm_dist;
        out["pairs"] = scores.pairs;
        return out;
      },
      py::arg("texts"), py::arg("motions"), py::arg("seed"), py::arg("batch_size"));
  def_pair_metric(metrics, "diversity", "embeddings", 2, &mx::diversity);
  def_pair_metric(metrics, "multimodality", "generations", 3, &mx::multimodality);
  metrics.def(
      "mean_and_interval",
      [](const std::vector<double>& values) {
        const mx::Interval interval = mx::mean_and_interval(values);
        return py::make_tuple(interval.mean, interval.half_width);
      },
      py::arg("values"));
  metrics.def("scale_kit_jitter", &mx::scale_kit_jitter, py::arg("jitter_millimetres"));
  metrics.def(
      "fid_j",
      [](const std::vector<std::pair<double, double>>& methods, std::pair<double, double> reference) {
        std::vector<mx::FidJitterPoint> points;
        for (const auto& [fid, jitter] : methods) points.push_back({fid, jitter});
        const mx::FidJScores scores = mx::fid_j(points, {reference.first, reference.second});
        py::dict out;
        out["fid_j"] = scores.fid_j;
        out["outlier"] = scores.outlier;
        out["rule"] = rule_name(scores.rule);
        return out;
      },
      py::arg("methods"), py::arg("reference"));
  metrics.def(
      "foot_skating_ratio",
      [](const py::handle& joints, const std::string& skeleton) {
        const FloatArray array = from_numpy(joints, "joints");
        return mx::foot_skating_ratio(array, skeleton_by_name(skeleton));
      },
      py::arg("joints"), py::arg("skeleton"));
  metrics.def(
      "floor_penetration",
      [](const py::handle& joints, const std::string& skeleton) {
        const mx::FloorPenetration depth = mx::floor_penetration(from_numpy(joints, "joints"), skeleton_by_name(skeleton));
        py::dict out;
        out["mean_depth"] = depth.mean_depth;
        out["max_depth"] = depth.max_depth;
        return out;
      },
      py::arg("joints"), py::arg("skeleton"));
  metrics.def(
      "label_accuracy",
      [](const py::list& motions, const py::list& labels) {
        if (motions.size() != labels.size())
          throw std::invalid_argument("label_accuracy: " + std::to_string(motions.size()) + " motions but " +
                                      std::to_string(labels.size()) + " labels");
        std::vector<mx::LabelCheck> checks;
        py::list rows;
        for (size_t i = 0; i < motions.size(); ++i) {
          const FloatArray joints = from_numpy(motions[i], "motions[" + std::to_string(i) + "]");
          for (const mx::LabelCheck& check : mx::check_clip(joints, clip_labels_from_dict(labels[i], i))) {
            py::dict row;
            row["motion"] = i;
            row["action"] = check.action;
            row["attribute"] = check.attribute;
            row["expected"] = check.expected;
            row["measured"] = check.measured;
            row["passed"] = check.passed;
            rows.append(row);
            checks.push_back(check);
          }
        }
        const mx::LabelAccuracy summary = mx::summarize_checks(checks);
        py::dict per_attribute;
        for (const auto& [attribute, counts] : summary.per_attribute)
          per_attribute[py::str(attribute)] = py::make_tuple(counts.first, counts.second);
        py::dict out;
        out["checks"] = rows;
        out["per_attribute"] = per_attribute;
        out["passed"] = summary.passed;
        out["total"] = summary.total;
        out["accuracy"] = summary.accuracy();
        return out;
      },
      py::arg("motions"), py::arg("labels"));
}

}  // namespace flowmotion::bindings
