#include "flowmotion/motion/exr.hpp"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfStringVectorAttribute.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "flowmotion/common/error.hpp"

namespace flowmotion {

namespace {

const std::array<const char*, 3> kPositionChannels = {"R", "G", "B"};
const std::array<const char*, 4> kRotationChannels = {"rotW", "rotX", "rotY", "rotZ"};
const char kFpsAttribute[] = "fps";
const char kSkeletonAttribute[] = "skeleton";
const char kJointNamesAttribute[] = "jointNames";
const char kLayoutAttribute[] = "flowmotionLayout";
const char kLayoutDescription[] =
    "one row a frame (top = frame 0), one column a joint; R,G,B = position x,y,z (metres, Y up); "
    "rotW,rotX,rotY,rotZ = local rotation quaternion (optional)";

void check_finite(const FloatArray& array, const std::string& what) {
  for (float value : array.data)
    if (!std::isfinite(value)) throw std::invalid_argument(what + " holds NaN or infinite values");
}

// Channel `channel` of every pixel of `array` ([F, N, C]), as a separate plane in row-major order.
std::vector<float> plane(const FloatArray& array, int64_t channel) {
  const int64_t channels = array.dim(2);
  std::vector<float> out(static_cast<size_t>(array.numel() / channels));
  for (size_t i = 0; i < out.size(); ++i) out[i] = array.data[i * channels + channel];
  return out;
}

void check_motion(const ExrMotion& motion) {
  const FloatArray& joints = motion.joints;
  if (joints.ndim() != 3 || joints.dim(2) != 3)
    throw std::invalid_argument("joints must have shape (frames, joints, 3), got " + joints.shape_string());
  if (joints.dim(0) < 1 || joints.dim(1) < 1)
    throw std::invalid_argument("joints must hold at least one frame and one joint, got " +
                                joints.shape_string());
  check_finite(joints, "joints");
  if (!motion.rotations.shape.empty()) {
    const std::vector<int64_t> expected = {joints.dim(0), joints.dim(1), 4};
    if (motion.rotations.shape != expected)
      throw std::invalid_argument("rotations must have shape " + shape_string(expected) + " to match joints, got " +
                                  motion.rotations.shape_string());
    check_finite(motion.rotations, "rotations");
  }
  if (!(motion.fps > 0.0f) || !std::isfinite(motion.fps))
    throw std::invalid_argument("fps must be a positive number, got " + std::to_string(motion.fps));
  if (!motion.joint_names.empty() && static_cast<int64_t>(motion.joint_names.size()) != joints.dim(1))
    throw std::invalid_argument(std::to_string(motion.joint_names.size()) + " joint names given for " +
                                std::to_string(joints.dim(1)) + " joints");
}

}  // namespace

void write_exr(const std::string& path, const ExrMotion& motion) {
  check_motion(motion);
  const int width = static_cast<int>(motion.joints.dim(1));
  const int height = static_cast<int>(motion.joints.dim(0));
  Imf::Header header(width, height, 1.0f, Imath::V2f(0, 0), 1.0f, Imf::INCREASING_Y, Imf::ZIP_COMPRESSION);
  header.insert(kFpsAttribute, Imf::FloatAttribute(motion.fps));
  header.insert(kSkeletonAttribute, Imf::StringAttribute(motion.skeleton));
  header.insert(kLayoutAttribute, Imf::StringAttribute(kLayoutDescription));
  if (!motion.joint_names.empty()) header.insert(kJointNamesAttribute, Imf::StringVectorAttribute(motion.joint_names));
  for (const auto& [name, text] : motion.attributes) {
    if (name.empty()) throw std::invalid_argument("EXR attribute names must not be empty");
    if (header.find(name) != header.end() || name == kJointNamesAttribute)
      throw std::invalid_argument("attribute name '" + name + "' is reserved by the EXR motion format");
    header.insert(name, Imf::StringAttribute(text));
  }

  // Planes outlive the frame buffer that points into them.
  std::vector<std::vector<float>> planes;
  std::vector<const char*> names;
  for (size_t c = 0; c < kPositionChannels.size(); ++c) {
    planes.push_back(plane(motion.joints, static_cast<int64_t>(c)));
    names.push_back(kPositionChannels[c]);
  }
  if (!motion.rotations.shape.empty())
    for (size_t c = 0; c < kRotationChannels.size(); ++c) {
      planes.push_back(plane(motion.rotations, static_cast<int64_t>(c)));
      names.push_back(kRotationChannels[c]);
    }
  Imf::FrameBuffer frame_buffer;
  for (size_t c = 0; c < planes.size(); ++c) {
    header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
    frame_buffer.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes[c].data()), sizeof(float),
                                             sizeof(float) * static_cast<size_t>(width)));
  }
  try {
    Imf::OutputFile file(path.c_str(), header);
    file.setFrameBuffer(frame_buffer);
    file.writePixels(height);
  } catch (const std::exception& error) {
    throw IoError("cannot write EXR file '" + path + "': " + error.what());
  }
}

ExrMotion read_exr(const std::string& path) {
  if (std::filesystem::is_directory(path) || !std::ifstream(path, std::ios::binary))
    throw IoError("cannot open EXR file '" + path + "'" +
                  (std::filesystem::exists(path) ? std::string(): ": no such file"));
  auto fail = [&](const std::string& problem) -> FormatError {
    return FormatError("'" + path + "' is not a FlowMotion motion EXR file: " + problem);
  };
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    const Imath::Box2i window = header.dataWindow();
    const int64_t width = window.max.x - window.min.x + 1;
    const int64_t height = window.max.y - window.min.y + 1;

    ExrMotion motion;
    const auto* fps = header.findTypedAttribute<Imf::FloatAttribute>(kFpsAttribute);
    if (!fps) throw fail("it lacks the float attribute 'fps'");
    motion.fps = fps->value();
    if (!(motion.fps > 0.0f)) throw fail("its fps attribute is not positive");
    if (const auto* skeleton = header.findTypedAttribute<Imf::StringAttribute>(kSkeletonAttribute))
      motion.skeleton = skeleton->value();
    if (const auto* names = header.findTypedAttribute<Imf::StringVectorAttribute>(kJointNamesAttribute)) {
      motion.joint_names = names->value();
      if (static_cast<int64_t>(motion.joint_names.size()) != width)
        throw fail(std::to_string(motion.joint_names.size()) + " joint names for an image " +
                   std::to_string(width) + " columns wide");
    }
    for (auto it = header.begin(); it != header.end(); ++it) {
      const auto* text = dynamic_cast<const Imf::StringAttribute*>(&it.attribute());
      if (text && it.name() != std::string(kSkeletonAttribute) && it.name() != std::string(kLayoutAttribute))
        motion.attributes[it.name()] = text->value();
    }

    const Imf::ChannelList& channels = header.channels();
    for (const char* name : kPositionChannels)
      if (!channels.findChannel(name)) throw fail(std::string("it lacks the position channel '") + name + "'");
    int rotation_channels = 0;
    for (const char* name : kRotationChannels) rotation_channels += channels.findChannel(name) != nullptr;
    if (rotation_channels != 0 && rotation_channels != 4)
      throw fail("it has " + std::to_string(rotation_channels) + " of the 4 rotation channels rotW/X/Y/Z");

    const size_t pixels = static_cast<size_t>(width * height);
    std::vector<std::vector<float>> planes(3 + rotation_channels, std::vector<float>(pixels));
    Imf::FrameBuffer frame_buffer;
    for (size_t c = 0; c < planes.size(); ++c) {
      const char* name = c < 3 ? kPositionChannels[c] : kRotationChannels[c - 3];
      // The slice's base is where pixel (0, 0) would be, so the data window may start anywhere.
      char* base = reinterpret_cast<char*>(planes[c].data()) -
                   (static_cast<ptrdiff_t>(window.min.x) + static_cast<ptrdiff_t>(window.min.y) * width) *
                       static_cast<ptrdiff_t>(sizeof(float));
      frame_buffer.insert(name, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * static_cast<size_t>(width)));
    }
    file.setFrameBuffer(frame_buffer);
    file.readPixels(window.min.y, window.max.y);

    auto interleave = [&](size_t first, int64_t count) {
      FloatArray out({height, width, count});
      for (size_t i = 0; i < pixels; ++i)
        for (int64_t c = 0; c < count; ++c) out.data[i * count + c] = planes[first + c][i];
      return out;
    };
    motion.joints = interleave(0, 3);
    if (rotation_channels) motion.rotations = interleave(3, 4);
    return motion;
  } catch (const FormatError&) {
    throw;
  } catch (const std::exception& error) {
    throw fail(error.what());
  }
}

}  // namespace flowmotion
