#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <string>

#include "flowmotion/common/error.hpp"
#include "flowmotion/motion/bvh.hpp"
#include "flowmotion/motion/npy.hpp"
#include "flowmotion/motion/skeleton.hpp"
#include "test_support.hpp"

namespace flowmotion {
namespace {

constexpr double kOneCentimetre = 0.01;
const char kCmuClip[] = "/usr/share/assimp/models/BVH/01_01.bvh";

Vec3 at(const FloatArray& positions, int64_t frame, int64_t joint) {
  const float* p = &positions.data[static_cast<size_t>((frame * positions.dim(1) + joint) * 3)];
  return {p[0], p[1], p[2]};
}

std::string format_error_of(const std::string& text) {
  try {
    parse_bvh(text, "test.bvh");
  } catch (const FormatError& error) {
    return error.what();
  }
  return "";
}

// Largest distance, over frames and the skeleton's joints, between `joints` and the world positions of
// the equally named joints of `motion`.
double max_error(const FloatArray& joints, const BvhMotion& motion, const Skeleton& skeleton) {
  const FloatArray world = bvh_world_positions(motion);
  double worst = 0.0;
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    const int column = motion.find_joint(skeleton.joint_names[static_cast<size_t>(j)]);
    EXPECT_GE(column, 0) << skeleton.joint_names[static_cast<size_t>(j)];
    for (int64_t f = 0; f < joints.dim(0); ++f) worst = std::max(worst, norm(at(world, f, column) - at(joints, f, j)));
  }
  return worst;
}

// Joints other than the root that have position channels in `rig`.
std::vector<std::string> translating_joints(const BvhMotion& rig) {
  std::vector<std::string> names;
  for (const BvhJoint& joint : rig.joints)
    if (joint.parent >= 0)
      for (BvhChannel channel : joint.channels)
        if (channel == BvhChannel::x_position) names.push_back(joint.name);
  return names;
}

// Writes and re-reads through the file format, so formatting precision counts too.
BvhMotion through_file(const BvhMotion& motion, const std::string& name) {
  const auto path = (testing::scratch_dir() / name).string();
  write_bvh(path, motion);
  return read_bvh(path);
}

// A motion of `skeleton` where every bone turns on its own (world-space rotations, independent per
// bone, so the three children of each branching joint move independently), the root travels and
// turns, and each bone's length is its target length times (1 + stretch sin(...)).
FloatArray synthetic_motion(const Skeleton& skeleton, int frames, double stretch) {
  std::mt19937 random(5);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const int count = skeleton.joint_count();
  std::vector<Vec3> axes(static_cast<size_t>(count));
  std::vector<double> speeds(static_cast<size_t>(count)), phases(static_cast<size_t>(count));
  for (int j = 0; j < count; ++j) {
    axes[static_cast<size_t>(j)] = normalized(Vec3{uniform(random), uniform(random), uniform(random)});
    speeds[static_cast<size_t>(j)] = 0.05 + 0.1 * std::abs(uniform(random));
    phases[static_cast<size_t>(j)] = 3.0 * uniform(random);
  }
  FloatArray joints({frames, count, 3});
  for (int f = 0; f < frames; ++f) {
    std::vector<Vec3> p(static_cast<size_t>(count));
    p[0] = {0.02 * f, 0.9 + 0.05 * std::sin(0.2 * f), -0.01 * f};
    for (int j = 1; j < count; ++j) {  // parents precede children in both skeletons
      const auto sj = static_cast<size_t>(j);
      const double angle = 1.5 * std::sin(speeds[sj] * f + phases[sj]);
      const double scale = 1.0 + stretch * std::sin(0.3 * f + phases[sj]);
      p[sj] = p[static_cast<size_t>(skeleton.parents[sj])] +
              rotate(from_axis_angle(axes[sj], angle), skeleton.target_offsets[sj] * scale);
    }
    for (int j = 0; j < count; ++j)
      for (int axis = 0; axis < 3; ++axis)
        joints.data[static_cast<size_t>((f * count + j) * 3 + axis)] =
            static_cast<float>(axis == 0   ? p[static_cast<size_t>(j)].x
                               : axis == 1 ? p[static_cast<size_t>(j)].y
                                           : p[static_cast<size_t>(j)].z);
  }
  return joints;
}

// ---- reader ----------------------------------------------------------------------------------

const char kTwoJointsHeader[] =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Upper Arm\n"  // line 6: names may hold spaces
    "  {\n"
    "    OFFSET 0 0 1\n"
    "    CHANNELS 2 Xrotation Zrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 0 2\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: .0083333\n";

TEST(Bvh, ParsesHierarchyChannelsAndFrames) {
  const BvhMotion motion = parse_bvh(std::string(kTwoJointsHeader) +
                                         "1 2 3 0 0 0 0 0\n"
                                         "\n"
                                         "1 2 3 90 90 0 0 0\n",
                                     "test.bvh");
  ASSERT_EQ(motion.joints.size(), 2u);
  EXPECT_EQ(motion.joints[1].name, "Upper Arm");
  EXPECT_EQ(motion.joints[1].parent, 0);
  EXPECT_TRUE(motion.joints[1].has_end_site);
  EXPECT_EQ(motion.joints[1].end_site.z, 2.0);
  EXPECT_EQ(motion.joints[0].channels.size(), 6u);
  EXPECT_EQ(motion.joints[1].channels[1], BvhChannel::z_rotation);
  EXPECT_EQ(motion.frame_count(), 2);
  EXPECT_DOUBLE_EQ(motion.frame_time, 0.0083333);
  EXPECT_EQ(motion.channel_count(), 8);
  EXPECT_EQ(motion.ignored_frame_lines, 0);
}

TEST(Bvh, FrameLinesBeyondTheDeclaredCountAreCountedAndIgnored) {
  const BvhMotion motion = parse_bvh(std::string(kTwoJointsHeader) +
                                         "1 2 3 0 0 0 0 0\n"
                                         "1 2 3 90 90 0 0 0\n"
                                         "7 7 7 7 7 7 7 7\n",
                                     "test.bvh");
  EXPECT_EQ(motion.frame_count(), 2);
  EXPECT_EQ(motion.ignored_frame_lines, 1);
  EXPECT_EQ(motion.channel_values.data.back(), 0.0f);  // the last declared frame's last value
}

TEST(Bvh, ForwardKinematicsAppliesRotationsInChannelOrder) {
  // Hand-derived: Rz(90) Rx(90) takes the offset (0,0,1) to (1,0,0); Rx(90) Rz(90) takes it to (0,-1,0).
  const std::string zx = std::string(kTwoJointsHeader) + "1 2 3 0 0 0 0 0\n1 2 3 90 90 0 0 0\n";
  const FloatArray world = bvh_world_positions(parse_bvh(zx, "zx.bvh"));
  EXPECT_NEAR(norm(at(world, 0, 1) - Vec3{1, 2, 4}), 0.0, 1e-6);
  EXPECT_NEAR(norm(at(world, 1, 0) - Vec3{1, 2, 3}), 0.0, 1e-6);
  EXPECT_NEAR(norm(at(world, 1, 1) - Vec3{2, 2, 3}), 0.0, 1e-6);

  std::string xz = zx;
  xz.replace(xz.find("Zrotation Xrotation Yrotation"), 29, "Xrotation Zrotation Yrotation");
  EXPECT_NEAR(norm(at(bvh_world_positions(parse_bvh(xz, "xz.bvh")), 1, 1) - Vec3{1, 1, 3}), 0.0, 1e-6);

  // The child's own channels turn only what hangs below it, never its own position.
  const std::string own = std::string(kTwoJointsHeader) + "0 0 0 0 0 0 45 45\n0 0 0 0 0 0 0 0\n";
  EXPECT_NEAR(norm(at(bvh_world_positions(parse_bvh(own, "own.bvh")), 0, 1) - Vec3{0, 0, 1}), 0.0, 1e-6);
}

TEST(Bvh, PositionChannelsGiveTheirCoordinateInPlaceOfTheOffsets) {
  // As Blender reads them: the root at its channels (1,2,3), not OFFSET + channels (6,2,3); the child's
  // Yposition 4 replaces its OFFSET's y, its x and z stay: (0,4,1) from the root, turned by the root's
  // Xrotation 90 (y -> z, z -> -y): (0,-1,4), so (1,1,7).
  const std::string text =
      "HIERARCHY\nROOT A\n{\n OFFSET 5 0 0\n CHANNELS 4 Xposition Yposition Zposition Xrotation\n"
      " JOINT B\n {\n  OFFSET 0 0 1\n  CHANNELS 1 Yposition\n  End Site\n  {\n   OFFSET 0 0 1\n  }\n }\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.05\n1 2 3 90 4\n";
  const FloatArray world = bvh_world_positions(parse_bvh(text, "positions.bvh"));
  EXPECT_NEAR(norm(at(world, 0, 0) - Vec3{1, 2, 3}), 0.0, 1e-6);
  EXPECT_NEAR(norm(at(world, 0, 1) - Vec3{1, 1, 7}), 0.0, 1e-6);
}

TEST(Bvh, MalformedFilesGiveLineAndReason) {
  const std::string header = kTwoJointsHeader;
  const std::string frames = "1 2 3 0 0 0 0 0\n1 2 3 0 0 0 0 0\n";
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string text = header + frames;
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  const struct {
    std::string text;
    std::string expected;
  } cases[] = {
      {"HIERARCHY\nMOTION\n", "test.bvh:2: expected ROOT after HIERARCHY"},
      {"ROOT Hips\n", "test.bvh:1: expected 'HIERARCHY', found 'ROOT'"},
      {replaced("Xrotation Zrotation", "Xrotation Wrotation"), "test.bvh:9: unknown channel 'Wrotation'"},
      {replaced("Xrotation Zrotation", "Xrotation Xrotation"), "test.bvh:9: channel 'Xrotation' listed twice"},
      {replaced("CHANNELS 2", "CHANNELS 7"), "test.bvh:9: channel count must be a whole number from 0 to 6"},
      {replaced("OFFSET 0 0 1", "OFFSET 0 zero 1"), "test.bvh:8: 'zero' is not a number"},
      {replaced("JOINT Upper Arm", "JOINT Hips"), "test.bvh:6: joint name 'Hips' is used twice"},
      {replaced("JOINT Upper Arm", "JOINT"), "test.bvh:6: JOINT without a name"},
      {replaced("    End Site", "    Bone Site"), "test.bvh:10: expected JOINT, End Site or '}' in joint 'Upper Arm'"},
      {replaced("Frames: 2", "Frames: two"), "test.bvh:17: 'two' is not a frame count"},
      {replaced("Frame Time: .0083333", "Frame Time: 0"), "test.bvh:18: frame time must be positive"},
      {header + "1 2 3 0 0 0 0 0\n1 2 3 0 0 0 0\n", "test.bvh:20: frame 1 has 7 values, the hierarchy has 8 channels"},
      {header + "1 2 3 0 0 0 0 0\n1 2 3 0 nan 0 0 0\n", "test.bvh:20: 'nan' is not a finite number"},
      {header + "1 2 3 0 0 0 0 0\n", "file ends after 1 of 2 frames"},
      {header + "1 2 3 0 0 0 0 0\n1e300 2 3 0 0 0 0 0\n", "test.bvh:20: '1e300' is too large for a channel value"},
      {header.substr(0, header.find("  }\n}")), "unexpected end of file"},
      {replaced("Frames: 2", "Frames: 999999999"), "test.bvh:17: Frames: 999999999 but the file has only"},
  };
  for (const auto& c : cases)
    EXPECT_NE(format_error_of(c.text).find(c.expected), std::string::npos)
        << "expected '" << c.expected << "', got '" << format_error_of(c.text) << "'";
}

TEST(Bvh, ReadsTheCmuClipWithRigidBones) {
  if (!std::ifstream(kCmuClip)) GTEST_SKIP() << kCmuClip << " (Debian package assimp-testmodels) is absent";
  const BvhMotion motion = read_bvh(kCmuClip);
  // Facts of CMU clip 01_01: 31 joints rooted at Hips, 2752 frames at 120 frames a second.
  ASSERT_EQ(motion.joints.size(), 31u);
  EXPECT_EQ(motion.joints[0].name, "Hips");
  EXPECT_EQ(motion.frame_count(), 2752);
  EXPECT_NEAR(1.0 / motion.frame_time, 120.0, 0.01);
  EXPECT_EQ(motion.channel_count(), 6 + 30 * 3);
  EXPECT_GE(motion.find_joint("LeftUpLeg"), 0);
  // Rotations keep bones rigid: every joint stays |OFFSET| from its parent on every frame.
  const FloatArray world = bvh_world_positions(motion);
  for (size_t j = 1; j < motion.joints.size(); ++j)
    for (int64_t f = 0; f < motion.frame_count(); f += 97)
      EXPECT_NEAR(norm(at(world, f, static_cast<int64_t>(j)) - at(world, f, motion.joints[j].parent)),
                  norm(motion.joints[j].offset), 1e-3);
}

TEST(Bvh, ReadsTheBoxingTakeThatHasOneFrameLineTooMany) {
  const char boxing[] = "/usr/share/assimp/models/BVH/Boxing_Toes.bvh";
  if (!std::ifstream(boxing)) GTEST_SKIP() << boxing << " (Debian package assimp-testmodels) is absent";
  const BvhMotion motion = read_bvh(boxing);
  // The file declares 3069 frames at 100 frames a second and holds 3070 frame lines.
  EXPECT_EQ(motion.frame_count(), 3069);
  EXPECT_EQ(motion.ignored_frame_lines, 1);
  EXPECT_NEAR(1.0 / motion.frame_time, 100.0, 1e-6);
}

TEST(Bvh, WriterRoundTripsAParsedFile) {
  if (!std::ifstream(kCmuClip)) GTEST_SKIP() << kCmuClip << " is absent";
  BvhMotion motion = read_bvh(kCmuClip);
  motion.channel_values.shape[0] = 50;
  motion.channel_values.data.resize(static_cast<size_t>(50 * motion.channel_count()));
  const BvhMotion back = through_file(motion, "cmu.bvh");
  ASSERT_EQ(back.joints.size(), motion.joints.size());
  for (size_t j = 0; j < motion.joints.size(); ++j) {
    EXPECT_EQ(back.joints[j].name, motion.joints[j].name);
    EXPECT_EQ(back.joints[j].parent, motion.joints[j].parent);
    EXPECT_EQ(back.joints[j].channels, motion.joints[j].channels);
    EXPECT_EQ(back.joints[j].has_end_site, motion.joints[j].has_end_site);
  }
  ASSERT_EQ(back.channel_values.shape, motion.channel_values.shape);
  for (size_t i = 0; i < motion.channel_values.data.size(); ++i)
    ASSERT_NEAR(back.channel_values.data[i], motion.channel_values.data[i], 1e-5);
}

TEST(Bvh, FileErrorsNameThePath) {
  const auto dir = testing::scratch_dir();
  EXPECT_THROW(read_bvh((dir / "absent.bvh").string()), IoError);
  const std::string unwritable = (dir / "no_folder" / "out.bvh").string();
  try {
    write_bvh(unwritable, bvh_from_joints(synthetic_motion(humanml3d_skeleton(), 2, 0.0), 20.0, "humanml3d"));
    FAIL() << "no error";
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find(unwritable), std::string::npos) << error.what();
  }
}

// Random damage to a valid file must only ever produce FormatError (or a different valid motion),
// never a crash or another exception. Run under ASan/UBSan to catch memory errors too.
TEST(Bvh, RandomlyDamagedFilesGiveFormatErrorsOnly) {
  std::mt19937 random(99);
  const std::string seed = std::string(kTwoJointsHeader) + "1 2 3 0 0 0 0 0\n1 2 3 90 90 0 0 0\n";
  const std::vector<std::string> words = {"{",  "}",         "JOINT",  "ROOT",    "End", "Site", "OFFSET", "CHANNELS", "7",
                                          "-1", "Xrotation", "MOTION", "Frames:", "\n",  " ",    "1e400",  "x"};
  int format_errors = 0;
  constexpr int kMutations = 3000;
  for (int round = 0; round < kMutations; ++round) {
    std::string text = seed;
    const int edits = 1 + static_cast<int>(random() % 3);
    for (int e = 0; e < edits && !text.empty(); ++e) {
      const size_t at = random() % text.size();
      switch (random() % 4) {
        case 0:
          text.erase(at, 1 + random() % 12);
          break;
        case 1:
          text.insert(at, words[random() % words.size()]);
          break;
        case 2:
          text[at] = static_cast<char>(random());
          break;
        default:
          text.resize(at);
          break;
      }
    }
    try {
      const BvhMotion motion = parse_bvh(text, "damaged.bvh");
      EXPECT_EQ(motion.channel_values.numel(), static_cast<int64_t>(motion.frame_count()) * motion.channel_count());
      bvh_world_positions(motion);
    } catch (const FormatError&) {
      ++format_errors;
    }
  }
  EXPECT_GT(format_errors, kMutations / 2);
}

// ---- joint positions -> rig ------------------------------------------------------------------

TEST(BvhRig, HasTheNamedJointsAndZeroLengthBranchJoints) {
  const Skeleton& skeleton = humanml3d_skeleton();
  const BvhMotion rig = bvh_from_joints(synthetic_motion(skeleton, 3, 0.0), 20.0, "humanml3d");
  // 22 joints, plus one branch joint for each non-spine child of pelvis (2) and spine3 (2).
  ASSERT_EQ(rig.joints.size(), 26u);
  EXPECT_EQ(rig.joints[0].name, "pelvis");
  EXPECT_EQ(rig.joints[0].channels.size(), 6u);
  EXPECT_DOUBLE_EQ(rig.frame_time, 0.05);
  for (const char* name : {"pelvis_to_left_hip", "pelvis_to_right_hip", "spine3_to_left_collar", "spine3_to_right_collar"}) {
    const int j = rig.find_joint(name);
    ASSERT_GE(j, 0) << name;
    EXPECT_EQ(norm(rig.joints[static_cast<size_t>(j)].offset), 0.0);
  }
  EXPECT_EQ(rig.joints[static_cast<size_t>(rig.find_joint("spine1"))].parent, 0);
  EXPECT_EQ(rig.joints[static_cast<size_t>(rig.find_joint("neck"))].parent, rig.find_joint("spine3"));
  // Offsets: rest direction (0,-1,0) times the bone length, constant here: the spec's 0.39362.
  const Vec3 knee = rig.joints[static_cast<size_t>(rig.find_joint("left_knee"))].offset;
  EXPECT_NEAR(knee.y, -0.39362, 1e-5);
  EXPECT_EQ(knee.x, 0.0);
  EXPECT_EQ(knee.z, 0.0);
}

TEST(BvhRig, RestPoseHasNoRotationAndATurnedRestPoseOnlyTurnsTheRoot) {
  const Skeleton& skeleton = humanml3d_skeleton();
  for (double heading_deg : {0.0, 90.0, -135.0}) {
    const Quat turn = from_axis_angle({0, 1, 0}, heading_deg * M_PI / 180.0);
    FloatArray joints({2, 22, 3});
    std::vector<Vec3> p(22);
    for (int f = 0; f < 2; ++f)
      for (int j = 0; j < 22; ++j) {
        p[static_cast<size_t>(j)] = j == 0 ? Vec3{0.3 * f, 1.0, 0.0}
                                           : p[static_cast<size_t>(skeleton.parents[static_cast<size_t>(j)])] +
                                                 rotate(turn, skeleton.target_offsets[static_cast<size_t>(j)]);
        for (int axis = 0; axis < 3; ++axis)
          joints.data[static_cast<size_t>((f * 22 + j) * 3 + axis)] =
              static_cast<float>(axis == 0   ? p[static_cast<size_t>(j)].x
                                 : axis == 1 ? p[static_cast<size_t>(j)].y
                                             : p[static_cast<size_t>(j)].z);
      }
    const BvhMotion rig = bvh_from_joints(joints, 20.0, "humanml3d");
    const int64_t channels = rig.channel_count();
    for (int f = 0; f < 2; ++f) {
      // Root: position, then Y (heading), X, Z.
      EXPECT_NEAR(rig.channel_values.data[static_cast<size_t>(f * channels) + 3], heading_deg, 1e-3);
      for (int64_t c = 4; c < channels; ++c)
        EXPECT_NEAR(rig.channel_values.data[static_cast<size_t>(f * channels + c)], 0.0, 1e-3)
            << "channel " << c << " at heading " << heading_deg;
    }
  }
}

TEST(BvhRig, ReproducesTheReferenceClipWithinOneCentimetre) {
  FLOWMOTION_REQUIRE_REFERENCE_DATA(reference);
  const FloatArray joints = read_npy(reference + "/new_joints/012314.npy");
  const BvhMotion back = through_file(bvh_from_joints(joints, 20.0, "humanml3d"), "reference.bvh");
  const double error = max_error(joints, back, humanml3d_skeleton());
  std::cout << "max BVH round-trip error, reference clip 012314: " << error * 100.0 << " cm\n";
  EXPECT_LT(error, kOneCentimetre);
  // Its bones are rigid (HumanML3D's uniform skeleton): an ordinary rig, positions at the root only.
  EXPECT_TRUE(translating_joints(back).empty());
  EXPECT_NEAR(1.0 / back.frame_time, 20.0, 1e-9);
}

TEST(BvhRig, ReproducesIndependentlyMovingBranchesWithinOneCentimetre) {
  for (const char* name : {"humanml3d", "kit"}) {
    const Skeleton& skeleton = skeleton_by_name(name);
    const FloatArray joints = synthetic_motion(skeleton, 120, 0.0);
    const BvhMotion back = through_file(bvh_from_joints(joints, skeleton.fps, name), std::string(name) + ".bvh");
    const double error = max_error(joints, back, skeleton);
    // KIT is in millimetres: 1 cm = 10 units.
    const double centimetre = skeleton.name == "kit" ? 10.0 : kOneCentimetre;
    std::cout << "max BVH round-trip error, synthetic " << name << ": " << error / centimetre << " cm\n";
    EXPECT_LT(error, centimetre);
  }
}

TEST(BvhRig, StretchingBonesComeBackExactlyThroughPositionChannels) {
  for (const char* name : {"humanml3d", "kit"}) {
    const Skeleton& skeleton = skeleton_by_name(name);
    // KIT is in millimetres. The file keeps 6 decimals, so the positions come back to well under 0.1 mm.
    const double tenth_of_a_millimetre = skeleton.name == "kit" ? 0.1 : 1e-4;
    for (double stretch : {0.05, 0.2}) {
      const FloatArray joints = synthetic_motion(skeleton, 120, stretch);
      const BvhMotion rig = bvh_from_joints(joints, skeleton.fps, name);
      // Every bone stretches, so every joint but the root translates (as position, then rotation);
      // the zero-length branch joints never do.
      std::vector<std::string> expected(skeleton.joint_names.begin() + 1, skeleton.joint_names.end());
      std::vector<std::string> translating = translating_joints(rig);
      std::sort(expected.begin(), expected.end());
      std::sort(translating.begin(), translating.end());
      EXPECT_EQ(translating, expected) << name;
      for (const BvhJoint& joint : rig.joints)
        if (joint.parent >= 0 && joint.channels.size() == 6u) {
          EXPECT_EQ(joint.channels[0], BvhChannel::x_position);
          EXPECT_EQ(joint.channels[2], BvhChannel::z_position);
          EXPECT_TRUE(joint.channels[3] >= BvhChannel::x_rotation) << joint.name;
        }
      const double error = max_error(joints, through_file(rig, "stretch.bvh"), skeleton);
      std::cout << "max BVH round-trip error, " << name << " with bone lengths varying by +-" << stretch * 100
                << "%: " << error / tenth_of_a_millimetre / 10.0 << " mm\n";
      EXPECT_LT(error, tenth_of_a_millimetre);
    }
  }
}

// `joints` [F, J, 3] with the bone ending at `joint` lengthened by `amount` sin(0.4 f) of itself on frame
// f: the joint and everything below it move along the bone.
FloatArray stretch_bone(FloatArray joints, const Skeleton& skeleton, int joint, double amount) {
  std::vector<bool> below(static_cast<size_t>(skeleton.joint_count()), false);
  below[static_cast<size_t>(joint)] = true;
  for (int j = joint + 1; j < skeleton.joint_count(); ++j)  // parents precede children
    below[static_cast<size_t>(j)] = below[static_cast<size_t>(skeleton.parents[static_cast<size_t>(j)])];
  for (int64_t f = 0; f < joints.dim(0); ++f) {
    const Vec3 shift = (at(joints, f, joint) - at(joints, f, skeleton.parents[static_cast<size_t>(joint)])) *
                       (amount * std::sin(0.4 * static_cast<double>(f)));
    for (int j = 0; j < skeleton.joint_count(); ++j)
      if (below[static_cast<size_t>(j)]) {
        float* p = &joints.data[static_cast<size_t>((f * skeleton.joint_count() + j) * 3)];
        p[0] += static_cast<float>(shift.x);
        p[1] += static_cast<float>(shift.y);
        p[2] += static_cast<float>(shift.z);
      }
  }
  return joints;
}

TEST(BvhRig, OnlyBonesStretchingBeyondATenthOfAPercentGetPositionChannels) {
  const Skeleton& skeleton = humanml3d_skeleton();
  auto index = [&](const std::string& name) {
    return static_cast<int>(std::find(skeleton.joint_names.begin(), skeleton.joint_names.end(), name) -
                            skeleton.joint_names.begin());
  };
  const FloatArray rigid = synthetic_motion(skeleton, 60, 0.0);
  EXPECT_TRUE(translating_joints(bvh_from_joints(rigid, 20.0, "humanml3d")).empty());
  // The knee's bone stretches by 3%, the elbow's by 0.04% (its length stays within 0.1% of its mean).
  const FloatArray joints =
      stretch_bone(stretch_bone(rigid, skeleton, index("left_knee"), 0.03), skeleton, index("right_elbow"), 0.0004);
  const BvhMotion rig = bvh_from_joints(joints, 20.0, "humanml3d");
  EXPECT_EQ(translating_joints(rig), std::vector<std::string>{"left_knee"});
  // What is left is the elbow's deviation from its mean length, under 2 x 0.04% of 0.27 m.
  EXPECT_LT(max_error(joints, through_file(rig, "one_stretch.bvh"), skeleton), 0.25e-3);
}

TEST(BvhRig, RejectsBadInput) {
  EXPECT_THROW(bvh_from_joints(FloatArray({4, 21, 3}), 20.0, "humanml3d"), std::invalid_argument);
  EXPECT_THROW(bvh_from_joints(FloatArray({0, 22, 3}), 20.0, "humanml3d"), std::invalid_argument);
  EXPECT_THROW(bvh_from_joints(FloatArray({4, 22, 3}), 0.0, "humanml3d"), std::invalid_argument);
  EXPECT_THROW(bvh_from_joints(FloatArray({4, 22, 3}), 20.0, "smpl"), std::invalid_argument);
  FloatArray with_nan({4, 22, 3});
  with_nan.data[7] = std::nanf("");
  EXPECT_THROW(bvh_from_joints(with_nan, 20.0, "humanml3d"), std::invalid_argument);
}

}  // namespace
}  // namespace flowmotion
