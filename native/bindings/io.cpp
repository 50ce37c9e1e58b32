// flowmotion._native.io: NPY, BVH and OpenEXR files. Arrays are converted while holding the GIL;
// parsing, kinematics and file work run without it.
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "flowmotion/motion/bvh.hpp"
#include "flowmotion/motion/exr.hpp"
#include "flowmotion/motion/npy.hpp"
#include "flowmotion/motion/skeleton.hpp"
#include "numpy.hpp"

namespace py = pybind11;

namespace flowmotion::bindings {

namespace {

const char* const kChannelNames[] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};

py::dict bvh_to_dict(const BvhMotion& motion, const FloatArray& positions) {
  py::list names, parents, channels;
  FloatArray offsets({static_cast<int64_t>(motion.joints.size()), 3});
  for (size_t j = 0; j < motion.joints.size(); ++j) {
    const BvhJoint& joint = motion.joints[j];
    names.append(joint.name);
    parents.append(joint.parent);
    py::list joint_channels;
    for (BvhChannel channel : joint.channels) joint_channels.append(kChannelNames[static_cast<int>(channel)]);
    channels.append(joint_channels);
    offsets.data[j * 3] = static_cast<float>(joint.offset.x);
    offsets.data[j * 3 + 1] = static_cast<float>(joint.offset.y);
    offsets.data[j * 3 + 2] = static_cast<float>(joint.offset.z);
  }
  py::dict out;
  out["joint_names"] = names;
  out["parents"] = parents;
  out["offsets"] = to_numpy(offsets);
  out["channels"] = channels;
  out["frame_time"] = motion.frame_time;
  out["channel_values"] = to_numpy(motion.channel_values);
  out["ignored_frame_lines"] = motion.ignored_frame_lines;
  out["positions"] = to_numpy(positions);
  // The first of our skeletons whose joints all appear by name, and where they are.
  out["skeleton"] = py::none();
  out["skeleton_columns"] = py::none();
  for (const std::string& name : skeleton_names()) {
    std::vector<int> columns;
    for (const std::string& joint : skeleton_by_name(name).joint_names)
      if (const int column = motion.find_joint(joint); column >= 0) columns.push_back(column);
    if (columns.size() == skeleton_by_name(name).joint_names.size()) {
      out["skeleton"] = name;
      out["skeleton_columns"] = columns;
      break;
    }
  }
  return out;
}

}  // namespace

void init_io(py::module_& parent) {
  py::module_ m = parent.def_submodule("io", "NPY, BVH and OpenEXR motion files");

  m.def("read_npy", [](const std::string& path) {
    FloatArray array;
    {
      py::gil_scoped_release release;
      array = read_npy(path);
    }
    return to_numpy(array);
  });
  m.def("write_npy", [](const std::string& path, const py::handle& array) {
    const FloatArray values = from_numpy(array, "array");
    py::gil_scoped_release release;
    write_npy(path, values);
  });

  m.def("write_bvh", [](const std::string& path, const py::handle& joints, double fps, const std::string& skeleton) {
    const FloatArray positions = from_numpy(joints, "joints");
    py::gil_scoped_release release;
    write_bvh(path, bvh_from_joints(positions, fps, skeleton));
  });
  m.def("read_bvh", [](const std::string& path) {
    BvhMotion motion;
    FloatArray positions;
    {
      py::gil_scoped_release release;
      motion = read_bvh(path);
      positions = bvh_world_positions(motion);
    }
    return bvh_to_dict(motion, positions);
  });

  m.def("write_exr", [](const std::string& path, const py::handle& joints, const py::handle& rotations, float fps,
                        const std::string& skeleton, const std::map<std::string, std::string>& attributes) {
    ExrMotion motion;
    motion.joints = from_numpy(joints, "joints");
    const Skeleton& definition = skeleton_by_name(skeleton);
    if (motion.joints.ndim() != 3 || motion.joints.dim(1) != definition.joint_count())
      throw std::invalid_argument("joints must have shape (frames, " + std::to_string(definition.joint_count()) +
                                  ", 3) for skeleton '" + skeleton + "', got " + motion.joints.shape_string());
    if (!rotations.is_none()) motion.rotations = from_numpy(rotations, "rotations");
    motion.fps = fps;
    motion.skeleton = skeleton;
    motion.joint_names = definition.joint_names;
    motion.attributes = attributes;
    py::gil_scoped_release release;
    write_exr(path, motion);
  });
  m.def("read_exr", [](const std::string& path) {
    ExrMotion motion;
    {
      py::gil_scoped_release release;
      motion = read_exr(path);
    }
    py::dict out;
    out["joints"] = to_numpy(motion.joints);
    out["rotations"] = motion.rotations.shape.empty() ? py::object(py::none()) : py::object(to_numpy(motion.rotations));
    out["fps"] = motion.fps;
    out["skeleton"] = motion.skeleton;
    out["joint_names"] = motion.joint_names;
    out["attributes"] = motion.attributes;
    return out;
  });
}

}  // namespace flowmotion::bindings
