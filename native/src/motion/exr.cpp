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
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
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
// The most times OpenEXR's compressions expand data: deflate (ZIP, and after PXR24's 4:3 and DWA's
// stages) at most 1032:1, RLE and PIZ less; a header claiming more pixels than that is refused
// before anything is allocated, so that a small file cannot make the reader fill gigabytes.
constexpr double kMaxDecodedBytesPerFileByte = 2048.0;

// OpenEXR (3.1) sizes a header attribute's value by the size field the file gives before it reads
// the value: a string attribute claiming 1.7 GB in a file of 1.9 KB made the reader fill 1.7 GB and
// read it byte by byte for 30 s (found by the EXR fuzzer). So the headers are walked first, as the
// OpenEXR file layout has them (name, type name, 32-bit size, value; a header ends with an empty name,
// a multi-part file's list of headers with an empty header), refusing a value that reaches past the
// end of the file. Types whose values OpenEXR reads at their own length, whatever the size field says,
// must have that length, so that this walk and OpenEXR's read stay in step.
const std::map<std::string, int64_t> kFixedAttributeSizes = {{"box2i", 16},
                                                             {"box2f", 16},
                                                             {"chromaticities", 32},
                                                             {"compression", 1},
                                                             {"deepImageState", 1},
                                                             {"double", 8},
                                                             {"envmap", 1},
                                                             {"float", 4},
                                                             {"int", 4},
                                                             {"keycode", 28},
                                                             {"lineOrder", 1},
                                                             {"m33f", 36},
                                                             {"m33d", 72},
                                                             {"m44f", 64},
                                                             {"m44d", 128},
                                                             {"rational", 8},
                                                             {"tiledesc", 9},
                                                             {"timecode", 8},
                                                             {"v2i", 8},
                                                             {"v2f", 8},
                                                             {"v2d", 16},
                                                             {"v3i", 12},
                                                             {"v3f", 12},
                                                             {"v3d", 24}};

uint32_t little_endian_u32(const unsigned char* bytes) {
  return uint32_t{bytes[0]} | uint32_t{bytes[1]} << 8 | uint32_t{bytes[2]} << 16 | uint32_t{bytes[3]} << 24;
}

// What is wrong with the headers of the file `bytes`, or "" (what else is malformed OpenEXR reports).
std::string header_problem(const std::string& bytes) {
  size_t at = 8;
  if (bytes.size() < at || little_endian_u32(reinterpret_cast<const unsigned char*>(bytes.data())) != 20000630u) return "";
  const bool multipart = little_endian_u32(reinterpret_cast<const unsigned char*>(bytes.data()) + 4) & 0x1000u;
  auto text = [&](std::string& out) {
    const size_t end = bytes.find('\0', at);
    if (end == std::string::npos) return false;
    out = bytes.substr(at, end - at);
    at = end + 1;
    return true;
  };
  for (std::string name, type;;) {
    if (multipart && at < bytes.size() && bytes[at] == '\0') return "";
    while (true) {
      if (!text(name)) return "";
      if (name.empty()) break;
      if (!text(type) || bytes.size() - at < 4) return "";
      const auto size = static_cast<int32_t>(little_endian_u32(reinterpret_cast<const unsigned char*>(bytes.data()) + at));
      at += 4;
      const size_t left = bytes.size() - at;
      if (size < 0 || static_cast<size_t>(size) > left)
        return "its header attribute '" + name + "' claims " + std::to_string(size) + " bytes, and " + std::to_string(left) +
               " follow it";
      const auto fixed = kFixedAttributeSizes.find(type);
      int64_t expected = fixed == kFixedAttributeSizes.end() ? size : fixed->second;
      if (type == "chlist") {  // channels (name, 16 bytes) up to an empty name
        const size_t end = at + static_cast<size_t>(size);
        size_t channel = at;
        while (channel < end && bytes[channel] != '\0') {
          const size_t name_end = bytes.find('\0', channel);
          channel = name_end == std::string::npos || name_end >= end ? end : name_end + 17;
        }
        expected = static_cast<int64_t>(channel + 1 - at);
      } else if (type == "preview" && size >= 8) {  // width, height, then 4 bytes a pixel
        const auto* dims = reinterpret_cast<const unsigned char*>(bytes.data()) + at;
        const uint64_t width = little_endian_u32(dims), height = little_endian_u32(dims + 4);
        expected = width != 0 && height > uint64_t(size) / width ? -1 : int64_t(8 + 4 * width * height);
      }
      if (expected != size)
        return "its header attribute '" + name + "' of type " + type + " holds " + std::to_string(size) +
               " bytes where its value takes " + std::to_string(expected);
      at += static_cast<size_t>(size);
    }
    if (!multipart) return "";
  }
}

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
    throw std::invalid_argument("joints must hold at least one frame and one joint, got " + joints.shape_string());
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
    throw IoError("cannot open EXR file '" + path + "'" + (std::filesystem::exists(path) ? std::string() : ": no such file"));
  auto fail = [&](const std::string& problem) -> FormatError {
    return FormatError("'" + path + "' is not a FlowMotion motion EXR file: " + problem);
  };
  {
    std::ifstream in(path, std::ios::binary);
    const std::string problem = header_problem(std::string(std::istreambuf_iterator<char>(in), {}));
    if (!problem.empty()) throw fail(problem);
  }
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    const Imath::Box2i window = header.dataWindow();
    const int64_t width = int64_t{window.max.x} - window.min.x + 1;
    const int64_t height = int64_t{window.max.y} - window.min.y + 1;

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
        throw fail(std::to_string(motion.joint_names.size()) + " joint names for an image " + std::to_string(width) +
                   " columns wide");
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

    const double decoded_bytes = double(width) * double(height) * double(3 + rotation_channels) * sizeof(float);
    const auto file_bytes = std::filesystem::file_size(path);
    if (decoded_bytes > double(file_bytes) * kMaxDecodedBytesPerFileByte)
      throw fail("its data window of " + std::to_string(width) + " x " + std::to_string(height) +
                 " pixels is more than a file of " + std::to_string(file_bytes) + " bytes can hold");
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
