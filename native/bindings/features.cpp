#include "flowmotion/motion/features.hpp"

#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "bindings.hpp"
#include "flowmotion/evaluation/measures/jitter.hpp"
#include "flowmotion/motion/kinematics.hpp"
#include "flowmotion/motion/motion_arrays.hpp"
#include "flowmotion/motion/normalization.hpp"
#include "flowmotion/motion/skeleton.hpp"
#include "numpy.hpp"

namespace py = pybind11;

namespace flowmotion::bindings {

namespace {

py::array_t<float> vectors_to_numpy(const std::vector<Vec3>& vectors) { return to_numpy(to_array(vectors)); }

std::vector<Vec3> vectors_from_numpy(const py::handle& value, const std::string& what) {
  const FloatArray array = from_numpy(value, what);
  return points_from_array(array, what);
}

py::dict skeleton_table(const Skeleton& s) {
  py::dict out;
  out["name"] = s.name;
  out["joint_names"] = s.joint_names;
  out["parents"] = s.parents;
  out["chains"] = s.chains;
  out["raw_offsets"] = vectors_to_numpy(s.raw_offsets);
  out["target_offsets"] = vectors_to_numpy(s.target_offsets);
  out["face_joints"] = s.face_joints;
  out["leg_joints"] = s.leg_joints;
  out["left_foot"] = s.left_foot;
  out["right_foot"] = s.right_foot;
  out["contact_joints"] = s.contact_joints();
  out["contact_threshold"] = s.contact_threshold;
  out["fps"] = s.fps;
  out["feature_dim"] = s.feature_dim();
  out["std_groups"] = s.std_groups;
  py::dict layout;
  const FeatureLayout& l = s.layout;
  layout["angular_velocity"] = py::slice(l.angular_velocity, l.linear_velocity, 1);
  layout["linear_velocity"] = py::slice(l.linear_velocity, l.root_height, 1);
  layout["root_height"] = py::slice(l.root_height, l.ric, 1);
  layout["ric"] = py::slice(l.ric, l.rotations, 1);
  layout["rotations"] = py::slice(l.rotations, l.velocities, 1);
  layout["velocities"] = py::slice(l.velocities, l.contacts, 1);
  layout["contacts"] = py::slice(l.contacts, l.dim, 1);
  out["layout"] = layout;
  return out;
}

}  // namespace

void init_features(py::module_& m) {
  auto skeletons = m.def_submodule("skeletons", "The skeleton tables of the motion core");
  skeletons.def("names", &skeleton_names, "Names of the known skeletons");
  skeletons.def(
      "get", [](const std::string& name) { return skeleton_table(skeleton_by_name(name)); }, py::arg("name"),
      "The tables of one skeleton as a dict (offsets as float32 arrays [J, 3])");

  auto features = m.def_submodule("features", "HumanML3D feature extraction and recovery");
  features.def(
      "extract",
      [](const py::handle& joints, const std::string& skeleton) {
        return to_numpy(extract_features(from_numpy(joints, "joints"), skeleton_by_name(skeleton)));
      },
      py::arg("joints"), py::arg("skeleton"), "joints [F, J, 3] -> features [F-1, dim]");
  features.def(
      "recover_joints",
      [](const py::handle& values, const std::string& skeleton) {
        return to_numpy(recover_joints(from_numpy(values, "features"), skeleton_by_name(skeleton)));
      },
      py::arg("features"), py::arg("skeleton"), "features [T, dim] -> joints [T, J, 3]");
  features.def(
      "recover_rotations",
      [](const py::handle& values, const std::string& skeleton) {
        const RecoveredRotations r = recover_rotations(from_numpy(values, "features"), skeleton_by_name(skeleton));
        return py::make_tuple(to_numpy(r.local_rotations), to_numpy(r.root_positions), to_numpy(r.joints));
      },
      py::arg("features"), py::arg("skeleton"),
      "features [T, dim] -> (local rotations [T, J, 4] wxyz, root positions [T, 3], joints [T, J, 3])");
  features.def(
      "inverse_kinematics",
      [](const py::handle& joints, const std::string& skeleton, bool smooth) {
        return to_numpy(inverse_kinematics(from_numpy(joints, "joints"), skeleton_by_name(skeleton), smooth));
      },
      py::arg("joints"), py::arg("skeleton"), py::arg("smooth"), "joints [F, J, 3] -> local rotations [F, J, 4]");
  features.def(
      "forward_kinematics",
      [](const py::handle& local, const py::handle& root, const std::string& skeleton, const py::object& offsets) {
        const std::vector<Vec3> bones = offsets.is_none() ? std::vector<Vec3>{} : vectors_from_numpy(offsets, "offsets");
        return to_numpy(forward_kinematics(from_numpy(local, "local rotations"), from_numpy(root, "root positions"),
                                           skeleton_by_name(skeleton), bones));
      },
      py::arg("local"), py::arg("root_positions"), py::arg("skeleton"), py::arg("offsets") = py::none(),
      "local rotations [F, J, 4], root positions [F, 3] -> joints [F, J, 3]");
  features.def(
      "normalize",
      [](const py::handle& values, const py::handle& mean, const py::handle& std) {
        return to_numpy(normalize(from_numpy(values, "features"), from_numpy(mean, "mean"), from_numpy(std, "std")));
      },
      py::arg("features"), py::arg("mean"), py::arg("std"));
  features.def(
      "denormalize",
      [](const py::handle& values, const py::handle& mean, const py::handle& std) {
        return to_numpy(denormalize(from_numpy(values, "normalized features"), from_numpy(mean, "mean"), from_numpy(std, "std")));
      },
      py::arg("features"), py::arg("mean"), py::arg("std"));
  features.def(
      "compute_statistics",
      [](const py::sequence& clips, const std::string& skeleton) {
        std::vector<FloatArray> arrays;
        arrays.reserve(clips.size());
        for (size_t i = 0; i < clips.size(); ++i) arrays.push_back(from_numpy(clips[i], "clip " + std::to_string(i)));
        const Skeleton& s = skeleton_by_name(skeleton);
        FeatureStatistics stats;
        {
          py::gil_scoped_release release;
          stats = compute_statistics(arrays, s);
        }
        return py::make_tuple(to_numpy(stats.mean), to_numpy(stats.std));
      },
      py::arg("clips"), py::arg("skeleton"), "clips: each [T, dim] -> (mean [dim], std [dim])");
  features.def(
      "jitter", [](const py::handle& joints, double fps) { return mean_jitter(from_numpy(joints, "joints"), fps); },
      py::arg("joints"), py::arg("fps"), "joints [F, J, 3] -> mean jerk magnitude, m/s^3");
}

}  // namespace flowmotion::bindings
