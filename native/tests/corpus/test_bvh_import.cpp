#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "flowmotion/common/error.hpp"
#include "flowmotion/corpus/bvh_import.hpp"
#include "flowmotion/corpus/corpus.hpp"
#include "flowmotion/corpus/plausibility.hpp"
#include "flowmotion/motion/features.hpp"
#include "flowmotion/motion/skeleton.hpp"

namespace flowmotion::corpus {
namespace {

const std::string kBvhDir = "/usr/share/assimp/models/BVH/";

#define REQUIRE_BVH(name) \
  if (!std::filesystem::exists(kBvhDir + name)) GTEST_SKIP() << kBvhDir << name << " not found (Debian package assimp-testmodels)"

Vec3 at(const FloatArray& a, int64_t f, int64_t j) {
  const float* p = &a.data[static_cast<size_t>((f * a.dim(1) + j) * 3)];
  return {p[0], p[1], p[2]};
}

// A one-frame rig with the given joint names in a chain (enough for preset detection).
BvhMotion chain_named(const std::vector<std::string>& names) {
  std::string text = "HIERARCHY\nROOT " + names[0] + "\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n";
  for (size_t i = 1; i < names.size(); ++i) text += "JOINT " + names[i] + "\n{\nOFFSET 0 1 0\nCHANNELS 0\n";
  text += "End Site\n{\nOFFSET 0 1 0\n}\n";
  for (size_t i = 0; i < names.size(); ++i) text += "}\n";
  return parse_bvh(text + "MOTION\nFrames: 1\nFrame Time: 0.05\n0 0 0\n", "chain");
}

TEST(BvhImport, DetectsThePresetFromTheJointNames) {
  REQUIRE_BVH("01_01.bvh");
  EXPECT_EQ(detect_mapping_preset(read_bvh(kBvhDir + "01_01.bvh"), "01_01"), "cmu");
  for (const std::string& preset : {"mixamo", "biovision"}) {
    std::vector<std::string> names;
    for (const MappedPoint& p : mapping_preset(preset))
      for (const std::string& n : {p.from, p.to})
        if (!n.empty() && std::find(names.begin(), names.end(), n) == names.end())
          names.push_back(preset == "mixamo" ? "mixamorig:" + n : n);
    EXPECT_EQ(detect_mapping_preset(chain_named(names), "chain"), preset);
  }
  try {
    detect_mapping_preset(chain_named({"Root", "Thing"}), "odd.bvh");
    FAIL() << "no preset should fit";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("odd.bvh: no joint mapping preset fits"), std::string::npos);
  }
}

// The 22 joints are the BVH's own forward kinematics of the mapped joints: undoing the leg
// rescaling and the floor shift gives them back within 1 cm, at every 20 fps frame (frame 6k of
// the 120 fps take).
TEST(BvhImport, JointsFollowTheBvhForwardKinematics) {
  REQUIRE_BVH("01_03.bvh");
  const BvhMotion motion = read_bvh(kBvhDir + "01_03.bvh");
  const JointMapping mapping = mapping_preset("cmu");
  const FloatArray joints = import_bvh_joints(motion, mapping, 20.0, "01_03");
  const FloatArray world = bvh_world_positions(motion);
  const int step = static_cast<int>(std::lround(1.0 / (20.0 * motion.frame_time)));
  ASSERT_EQ(step, 6);
  ASSERT_EQ(joints.dim(0), (motion.frame_count() - 1) / step + 1);
  const int hips = motion.find_joint("Hips"), knee = motion.find_joint("RightLeg"), ankle = motion.find_joint("RightFoot"),
            up_leg = motion.find_joint("RightUpLeg");
  const double source_leg = norm(at(world, 0, knee) - at(world, 0, up_leg)) + norm(at(world, 0, ankle) - at(world, 0, knee));
  const Skeleton& s = humanml3d_skeleton();
  const double scale = (norm(s.target_offsets[5]) + norm(s.target_offsets[8])) / source_leg;
  // Floor shift: pelvis height in the import minus the scaled BVH pelvis height on frame 0.
  const double shift = at(joints, 0, 0).y - scale * at(world, 0, hips).y;
  const int direct[] = {0, 1, 2, 4, 5, 7, 8, 10, 11, 15, 16, 17, 18, 19, 20, 21};
  for (int64_t k = 0; k < joints.dim(0); k += 7) {
    for (int j : direct) {
      const Vec3 expected = at(world, k * step, motion.find_joint(mapping[j].from));
      const Vec3 got = at(joints, k, j);
      const Vec3 back = {got.x / scale, (got.y - shift) / scale, got.z / scale};
      EXPECT_LT(norm(back - expected) * scale, 0.01) << "frame " << k << " joint " << j;
    }
  }
}

TEST(BvhImport, ConvertedClipsRoundTripThroughTheFeatureFormat) {
  REQUIRE_BVH("01_01.bvh");
  for (const char* name : {"01_01.bvh", "01_03.bvh"}) {
    const BvhMotion motion = read_bvh(kBvhDir + name);
    const FloatArray joints = import_bvh_joints(motion, mapping_preset(detect_mapping_preset(motion, name)), 20.0, name);
    const Skeleton& s = humanml3d_skeleton();
    const FloatArray features = extract_features(joints, s);
    const FloatArray again = extract_features(recover_joints(features, s), s);
    ASSERT_EQ(again.dim(0), features.dim(0) - 1);
    // Positions, height and velocities (the spec's re-extraction agreement, about 0.015).
    double worst = 0.0;
    for (int64_t f = 0; f < again.dim(0); ++f)
      for (int64_t c = 1; c < 67; ++c)
        worst = std::max(worst, std::fabs(double(again.data[f * 263 + c]) - features.data[f * 263 + c]));
    EXPECT_LT(worst, 0.03) << name;
  }
}

TEST(BvhImport, MappingFilesAreParsedAndErrorsNameTheLine) {
  std::string text;
  const Skeleton& s = humanml3d_skeleton();
  const JointMapping cmu = mapping_preset("cmu");
  for (int j = 0; j < 22; ++j) {
    text += s.joint_names[j] + " = " + cmu[j].from;
    if (!cmu[j].to.empty()) text += " " + cmu[j].to + " " + std::to_string(cmu[j].t);
    text += j == 3 ? "   # a comment\n" : "\n";
  }
  const JointMapping parsed = parse_mapping(text, "map.txt");
  for (int j = 0; j < 22; ++j) {
    EXPECT_EQ(parsed[j].from, cmu[j].from);
    EXPECT_EQ(parsed[j].to, cmu[j].to);
    EXPECT_NEAR(parsed[j].t, cmu[j].t, 1e-6);
  }
  auto message = [](const std::string& t) {
    try {
      parse_mapping(t, "map.txt");
    } catch (const FormatError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("pelvis = Hips\nknee_of_doom = X\n").find("map.txt:2:"), std::string::npos);
  EXPECT_NE(message("pelvis Hips\n").find("map.txt:1: expected"), std::string::npos);
  EXPECT_NE(message("pelvis = A B 1.5\n").find("map.txt:1: share"), std::string::npos);
  EXPECT_NE(message("pelvis = Hips\npelvis = Hips\n").find("mapped twice"), std::string::npos);
  EXPECT_NE(message("pelvis = Hips\n").find("'left_hip' is not mapped"), std::string::npos);
  EXPECT_THROW(mapping_preset("nope"), std::invalid_argument);
}

TEST(BvhImport, CorpusJitterIsWithinAFactorTwoOfRealMotionCapture) {
  REQUIRE_BVH("01_03.bvh");
  PlausibilityAccumulator real(20.0);
  for (const char* name : {"01_01.bvh", "01_03.bvh"})
    real.add(import_bvh_joints(read_bvh(kBvhDir + name), mapping_preset("cmu"), 20.0, name));
  PlausibilityAccumulator synthetic(20.0);
  for (int i = 0; i < 120; ++i) synthetic.add(synthesize_clip(2026, i).joints);
  const double ratio = synthetic.report().jitter / real.report().jitter;
  EXPECT_GT(ratio, 0.5) << synthetic.report().jitter << " vs " << real.report().jitter;
  EXPECT_LT(ratio, 2.0) << synthetic.report().jitter << " vs " << real.report().jitter;
}

}  // namespace
}  // namespace flowmotion::corpus
