// The generation request and its constraints, bound once as classes with the core's field names:
// Python fills one in and hands it to Sampler.generate (flowmotion/generate.py builds it from keywords).
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "flowmotion/model/constraints.hpp"
#include "flowmotion/model/sampler.hpp"
#include "flowmotion/motion/body_parts.hpp"
#include "numpy.hpp"

namespace py = pybind11;

namespace flowmotion::bindings {
namespace {

// An optional FloatArray member as a numpy property (None when unset).
template <typename Class>
void optional_array(py::class_<Class>& c, const char* name, std::optional<FloatArray> Class::*member, const char* doc) {
  c.def_property(
      name,
      [member](const Class& self) -> py::object {
        if (!(self.*member)) return py::none();
        return to_numpy(*(self.*member));
      },
      [member, name](Class& self, const py::object& value) {
        if (value.is_none()) (self.*member).reset();
        else self.*member = from_numpy(value, name);
      },
      doc);
}

}  // namespace

void init_generation(py::module_& m) {
  auto model = m.def_submodule("model");

  py::class_<Placement>(model, "Placement",
                        "Where a motion's canonical coordinates lie in the world: x, z (metres), yaw (radians)")
      .def(py::init([](double x, double z, double yaw) {
             return Placement{x, z, yaw};
           }),
           py::arg("x") = 0.0, py::arg("z") = 0.0, py::arg("yaw") = 0.0)
      .def_readwrite("x", &Placement::x)
      .def_readwrite("z", &Placement::z)
      .def_readwrite("yaw", &Placement::yaw)
      .def("__repr__", [](const Placement& p) {
        return "Placement(x=" + std::to_string(p.x) + ", z=" + std::to_string(p.z) + ", yaw=" + std::to_string(p.yaw) + ")";
      });

  py::class_<JointKey> key(model, "JointKey", "Joint positions at one frame (world metres)");
  key.def(py::init([](int64_t frame, const py::object& positions, std::vector<int> joints) {
            return JointKey{frame, std::move(joints), from_numpy(positions, "keyframe positions")};
          }),
          py::arg("frame"), py::arg("positions"), py::arg("joints") = std::vector<int>{})
      .def_readwrite("frame", &JointKey::frame)
      .def_readwrite("joints", &JointKey::joints)
      .def_property(
          "positions", [](const JointKey& k) { return to_numpy(k.positions); },
          [](JointKey& k, const py::object& v) { k.positions = from_numpy(v, "keyframe positions"); });

  py::class_<PathPoint>(model, "PathPoint", "A point of the pelvis's path on the ground")
      .def(py::init([](double x, double z, std::optional<double> frame, std::optional<double> heading) {
             return PathPoint{x, z, frame, heading};
           }),
           py::arg("x"), py::arg("z"), py::arg("frame") = py::none(), py::arg("heading") = py::none())
      .def_readwrite("x", &PathPoint::x)
      .def_readwrite("z", &PathPoint::z)
      .def_readwrite("frame", &PathPoint::frame)
      .def_readwrite("heading", &PathPoint::heading);

  py::class_<Constraints> constraints(model, "Constraints", "What a motion must do besides what its prompt says");
  constraints.def(py::init<>())
      .def_readwrite("start_placement", &Constraints::start_placement)
      .def_readwrite("keyframes", &Constraints::keyframes)
      .def_readwrite("path", &Constraints::path)
      .def_readwrite("loop", &Constraints::loop)
      .def_readwrite("loop_in_place", &Constraints::loop_in_place)
      .def_readwrite("keep_parts", &Constraints::keep_parts)
      .def("empty", &Constraints::empty);
  optional_array(constraints, "start_features", &Constraints::start_features, "[K, D] features the motion starts with");
  optional_array(constraints, "start_joints", &Constraints::start_joints, "[K, J, 3] world joints the motion starts with");
  optional_array(constraints, "keep_features", &Constraints::keep_features, "[F, D] the motion whose keep_parts stay");

  py::class_<TimelineSegment>(model, "TimelineSegment")
      .def(py::init([](std::string prompt, double seconds) {
             return TimelineSegment{std::move(prompt), seconds};
           }),
           py::arg("prompt"), py::arg("seconds"))
      .def_readwrite("prompt", &TimelineSegment::prompt)
      .def_readwrite("seconds", &TimelineSegment::seconds);

  py::class_<Layer>(model, "Layer", "A prompt for some body parts of the same motion")
      .def(py::init([](std::string prompt, std::vector<std::string> parts) {
             return Layer{std::move(prompt), std::move(parts)};
           }),
           py::arg("prompt"), py::arg("parts"))
      .def_readwrite("prompt", &Layer::prompt)
      .def_readwrite("parts", &Layer::parts);

  py::class_<GenerationRequest>(model, "GenerationRequest", "One generation: what, how, and under which constraints")
      .def(py::init<>())
      .def_readwrite("prompts", &GenerationRequest::prompts)
      .def_readwrite("timeline", &GenerationRequest::timeline)
      .def_readwrite("frames", &GenerationRequest::frames)
      .def_readwrite("seconds", &GenerationRequest::seconds)
      .def_readwrite("seed", &GenerationRequest::seed)
      .def_readwrite("guidance", &GenerationRequest::guidance)
      .def_readwrite("steps", &GenerationRequest::steps)
      .def_readwrite("solver", &GenerationRequest::solver)
      .def_readwrite("time_exponent", &GenerationRequest::time_exponent)
      .def_readwrite("per_prompt", &GenerationRequest::per_prompt)
      .def_property(
          "precision", [](const GenerationRequest& r) { return r.precision == Precision::float32 ? "float32" : "bfloat16"; },
          [](GenerationRequest& r, const std::string& name) { r.precision = parse_precision(name); })
      .def_readwrite("compose", &GenerationRequest::compose)
      .def_readwrite("smoothing", &GenerationRequest::smoothing)
      .def_readwrite("layers", &GenerationRequest::layers)
      .def_readwrite("constraints", &GenerationRequest::constraints)
      .def("validate", &GenerationRequest::validate);

  model.attr("min_seconds") = kMinSeconds;
  model.attr("max_seconds") = kMaxSeconds;
  model.attr("max_timeline_seconds") = kMaxTimelineSeconds;
  model.attr("fallback_seconds") = kFallbackSeconds;
  model.attr("constraint_fade_frames") = kConstraintFadeFrames;
  model.def("body_part_names", &body_part_names);
  model.def(
      "body_part_joints",
      [](const std::string& part, const std::string& skeleton) { return body_part_joints(part, skeleton_by_name(skeleton)); },
      py::arg("part"), py::arg("skeleton") = "humanml3d");
  model.def(
      "placement_at",
      [](const py::object& features, int64_t frame, const Placement& origin, const std::string& skeleton) {
        return placement_at(from_numpy(features, "features"), frame, origin, skeleton_by_name(skeleton));
      },
      py::arg("features"), py::arg("frame"), py::arg("origin"), py::arg("skeleton") = "humanml3d",
      "The world placement of a frame of a motion placed at `origin` (where a motion continuing from there starts)");
  model.def(
      "facing_yaw",
      [](const py::object& joints, const std::string& skeleton) {
        const Skeleton& s = skeleton_by_name(skeleton);
        const FloatArray pose = from_numpy(joints, "joints");
        if (pose.ndim() != 2 || pose.dim(0) != s.joint_count() || pose.dim(1) != 3)
          throw std::invalid_argument("joints must have shape (" + std::to_string(s.joint_count()) + ", 3), got " +
                                      pose.shape_string());
        return facing_yaw(pose.data.data(), s);
      },
      py::arg("joints"), py::arg("skeleton") = "humanml3d", "A pose's facing (radians about +Y, 0 facing +Z)");
  model.def(
      "place_joints",
      [](const py::object& joints, const Placement& placement) {
        FloatArray out = from_numpy(joints, "joints");
        place_joints(out, placement);
        return to_numpy(out);
      },
      py::arg("joints"), py::arg("placement"), "Canonical joints [.., 3] -> world under the placement");
}

}  // namespace flowmotion::bindings
