#include <gtest/gtest.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "flowmotion/common/error.hpp"
#include "flowmotion/motion/exr.hpp"
#include "test_support.hpp"

namespace flowmotion {
namespace {

ExrMotion sample_motion(int frames, int joints, bool with_rotations) {
  std::mt19937 random(11);
  std::uniform_real_distribution<float> value(-2.0f, 2.0f);
  ExrMotion motion;
  motion.joints = FloatArray({frames, joints, 3});
  for (float& v : motion.joints.data) v = value(random);
  if (with_rotations) {
    motion.rotations = FloatArray({frames, joints, 4});
    for (float& v : motion.rotations.data) v = value(random);
  }
  motion.fps = 20.0f;
  motion.skeleton = "humanml3d";
  for (int j = 0; j < joints; ++j) motion.joint_names.push_back("joint_" + std::to_string(j));
  motion.attributes = {{"prompt", "a person walks forward and waves"}, {"seed", "7"}};
  return motion;
}

// One channel's value at (column, row), read with OpenEXR itself rather than our reader.
float channel_value(const std::string& path, const char* channel, int column, int row) {
  Imf::InputFile file(path.c_str());
  const Imath::Box2i window = file.header().dataWindow();
  const int width = window.max.x - window.min.x + 1, height = window.max.y - window.min.y + 1;
  std::vector<float> plane(static_cast<size_t>(width * height));
  Imf::FrameBuffer frame_buffer;
  frame_buffer.insert(channel,
                      Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(plane.data()), sizeof(float), sizeof(float) * width));
  file.setFrameBuffer(frame_buffer);
  file.readPixels(window.min.y, window.max.y);
  return plane[static_cast<size_t>(row * width + column)];
}

std::string command_output(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return out;
  char buffer[4096];
  while (size_t n = fread(buffer, 1, sizeof buffer, pipe)) out.append(buffer, n);
  pclose(pipe);
  return out;
}

TEST(Exr, RoundTripsPositionsRotationsAndAttributes) {
  const auto path = (testing::scratch_dir() / "motion.exr").string();
  const ExrMotion motion = sample_motion(17, 22, true);
  write_exr(path, motion);
  const ExrMotion back = read_exr(path);
  EXPECT_EQ(back.joints.shape, motion.joints.shape);
  EXPECT_EQ(back.joints.data, motion.joints.data);  // 32-bit float, lossless compression: exact
  EXPECT_EQ(back.rotations.data, motion.rotations.data);
  EXPECT_EQ(back.fps, 20.0f);
  EXPECT_EQ(back.skeleton, "humanml3d");
  EXPECT_EQ(back.joint_names, motion.joint_names);
  EXPECT_EQ(back.attributes, motion.attributes);
}

TEST(Exr, RowsAreFramesColumnsAreJointsAndRgbIsPosition) {
  const auto path = (testing::scratch_dir() / "layout.exr").string();
  const ExrMotion motion = sample_motion(5, 4, false);
  write_exr(path, motion);
  Imf::InputFile file(path.c_str());
  const Imath::Box2i window = file.header().dataWindow();
  EXPECT_EQ(window.max.x - window.min.x + 1, 4);  // columns: joints
  EXPECT_EQ(window.max.y - window.min.y + 1, 5);  // rows: frames
  EXPECT_EQ(file.header().channels().findChannel("rotW"), nullptr);
  const int frame = 3, joint = 2;
  for (int axis = 0; axis < 3; ++axis)
    EXPECT_EQ(channel_value(path, std::string(1, "RGB"[axis]).c_str(), joint, frame),
              motion.joints.data[(frame * 4 + joint) * 3 + axis]);
  EXPECT_TRUE(read_exr(path).rotations.shape.empty());
}

TEST(Exr, ExrheaderShowsTheAttributes) {
  const auto path = (testing::scratch_dir() / "header.exr").string();
  write_exr(path, sample_motion(3, 22, true));
  const std::string header = command_output("exrheader '" + path + "' 2>&1");
  if (header.find("file format version") == std::string::npos)
    GTEST_SKIP() << "exrheader (Debian package openexr) is not available: " << header;
  for (const char* expected : {"fps (type float): 20", "skeleton (type string): \"humanml3d\"",
                               "prompt (type string): \"a person walks forward and waves\"", "jointNames", "\"joint_21\"",
                               "R, 32-bit floating-point", "rotW, 32-bit floating-point", "zip, multi-scanline blocks"})
    EXPECT_NE(header.find(expected), std::string::npos) << "missing '" << expected << "' in:\n" << header;
}

TEST(Exr, RejectsBadMotions) {
  const auto path = (testing::scratch_dir() / "bad.exr").string();
  ExrMotion motion = sample_motion(3, 22, true);
  motion.joints = FloatArray({3, 22, 4});
  EXPECT_THROW(write_exr(path, motion), std::invalid_argument);
  motion = sample_motion(3, 22, true);
  motion.rotations = FloatArray({3, 21, 4});
  EXPECT_THROW(write_exr(path, motion), std::invalid_argument);
  motion = sample_motion(3, 22, false);
  motion.joints.data[5] = std::nanf("");
  EXPECT_THROW(write_exr(path, motion), std::invalid_argument);
  motion = sample_motion(3, 22, false);
  motion.attributes["compression"] = "none";
  EXPECT_THROW(write_exr(path, motion), std::invalid_argument);
  motion = sample_motion(3, 22, false);
  motion.fps = 0.0f;
  EXPECT_THROW(write_exr(path, motion), std::invalid_argument);
  EXPECT_THROW(write_exr(path, sample_motion(0, 22, false)), std::invalid_argument);
}

// `motion` written to `path`, then `size` bytes of `value` put `skip` bytes after each of `markers` in
// the file -> what reading it raises (FormatError's message, or "no error").
std::string error_reading_patched(const std::string& path, const ExrMotion& motion, const std::vector<std::string>& markers,
                                  size_t skip, const void* value, size_t size) {
  write_exr(path, motion);
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const std::string& marker : markers) {
    const size_t at = bytes.find(marker);
    if (at == std::string::npos) return "no " + marker + " in the file";
    bytes.replace(at + marker.size() + skip, size, static_cast<const char*>(value), size);
  }
  std::ofstream(path, std::ios::binary) << bytes;
  try {
    read_exr(path);
  } catch (const FormatError& error) {
    return error.what();
  }
  return "no error";
}

// A small file whose header claims an image millions of pixels wide is refused before the reader
// allocates those pixels (it once filled 600 MB for a file of 900 bytes).
TEST(Exr, AHeaderClaimingMorePixelsThanTheFileCanHoldIsRefused) {
  ExrMotion motion = sample_motion(3, 22, false);
  motion.joint_names.clear();
  const int32_t window[4] = {0, 0, 4000000 - 1, 2};  // min x, min y, max x, max y (little-endian, as EXR)
  const std::string message = error_reading_patched(
      (testing::scratch_dir() / "wide.exr").string(), motion,
      {std::string("dataWindow\0box2i\0", 17), std::string("displayWindow\0box2i\0", 20)}, 4, window, sizeof window);
  EXPECT_NE(message.find("data window of 4000000 x 3 pixels is more than a file of"), std::string::npos) << message;
}

// OpenEXR sizes an attribute's value by the file's size field: one claiming more than the file holds
// is refused before OpenEXR reads it (it once filled 1.7 GB for a file of 1.9 KB).
TEST(Exr, AHeaderAttributeLongerThanTheFileIsRefused) {
  const int32_t claimed = 1684957454;
  const std::string message =
      error_reading_patched((testing::scratch_dir() / "long_attribute.exr").string(), sample_motion(3, 22, false),
                            {std::string("prompt\0string\0", 14)}, 0, &claimed, sizeof claimed);
  EXPECT_NE(message.find("its header attribute 'prompt' claims 1684957454 bytes"), std::string::npos) << message;
}

TEST(Exr, FileErrorsNameThePath) {
  const auto dir = testing::scratch_dir();
  const std::string unwritable = (dir / "missing_folder" / "out.exr").string();
  try {
    write_exr(unwritable, sample_motion(2, 3, false));
    FAIL() << "no error";
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find(unwritable), std::string::npos) << error.what();
  }
  EXPECT_THROW(read_exr((dir / "absent.exr").string()), IoError);

  const std::string not_exr = (dir / "text.exr").string();
  std::ofstream(not_exr) << "hello";
  try {
    read_exr(not_exr);
    FAIL() << "no error";
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find(not_exr), std::string::npos) << error.what();
  }

  // A valid EXR that is not a motion: plain RGB without the fps attribute.
  const std::string plain = (dir / "plain.exr").string();
  {
    Imf::Header header(2, 2);
    for (const char* name : {"R", "G", "B"}) header.channels().insert(name, Imf::Channel(Imf::HALF));
    Imf::OutputFile file(plain.c_str(), header);
  }
  try {
    read_exr(plain);
    FAIL() << "no error";
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("'fps'"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace flowmotion
