// Feature extraction and recovery against the HumanML3D reference data, plus round trips on
// motions built here.
#include "flowmotion/motion/features.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "flowmotion/motion/kinematics.hpp"
#include "flowmotion/motion/npy.hpp"
#include "test_support.hpp"

namespace flowmotion {
namespace {

const Skeleton& humanml3d() { return humanml3d_skeleton(); }

// Largest |a - b| over the entries whose last-axis index lies in [begin, end) (end < 0: to the end).
double max_difference(const FloatArray& a, const FloatArray& b, int64_t begin = 0, int64_t end = -1) {
  EXPECT_EQ(a.shape, b.shape);
  if (a.shape != b.shape) return INFINITY;
  const int64_t width = a.shape.back();
  if (end < 0) end = width;
  double worst = 0.0;
  for (size_t i = 0; i < a.data.size(); ++i) {
    const int64_t column = static_cast<int64_t>(i) % width;
    if (column >= begin && column < end) worst = std::max(worst, std::abs(double(a.data[i]) - b.data[i]));
  }
  return worst;
}

// The first `frames` frames of [F, ...].
FloatArray leading_frames(const FloatArray& a, int64_t frames) {
  FloatArray out = a;
  out.shape[0] = frames;
  out.data.resize(static_cast<size_t>(shape_numel(out.shape)));
  return out;
}

std::vector<std::string> case_names(const std::string& reference) {
  std::vector<std::string> names;
  const std::string suffix = ".joints_in.npy";
  for (const auto& entry : std::filesystem::directory_iterator(reference + "/cases")) {
    const std::string file = entry.path().filename().string();
    if (file.size() > suffix.size() && file.compare(file.size() - suffix.size(), suffix.size(), suffix) == 0)
      names.push_back(file.substr(0, file.size() - suffix.size()));
  }
  std::sort(names.begin(), names.end());
  return names;
}

TEST(FeaturesReference, RecoveryEqualsTheReferenceJoints) {
  FLOWMOTION_REQUIRE_REFERENCE_DATA(reference);
  const FloatArray features = read_npy(reference + "/new_joint_vecs/012314.npy");
  const FloatArray joints = read_npy(reference + "/new_joints/012314.npy");
  const double error = max_difference(recover_joints(features, humanml3d()), joints);
  RecordProperty("max_error", std::to_string(error));
  std::printf("recovery of new_joint_vecs/012314: max error %.3g m\n", error);
  EXPECT_LT(error, 1e-5);
}

TEST(FeaturesReference, RotationRouteReproducesTheReferenceJoints) {
  // The reference's rotations carry no twist, but each bone's direction is exact, so forward
  // kinematics of the recovered rotations lands on the same joints (up to float32 noise).
  FLOWMOTION_REQUIRE_REFERENCE_DATA(reference);
  const FloatArray features = read_npy(reference + "/new_joint_vecs/012314.npy");
  const FloatArray joints = read_npy(reference + "/new_joints/012314.npy");
  const RecoveredRotations rotations = recover_rotations(features, humanml3d());
  const double error = max_difference(rotations.joints, joints);
  std::printf("rotation route on new_joint_vecs/012314: max error %.3g m\n", error);
  EXPECT_LT(error, 1e-5);
  ASSERT_EQ(rotations.local_rotations.shape, (std::vector<int64_t>{170, 22, 4}));
  ASSERT_EQ(rotations.root_positions.shape, (std::vector<int64_t>{170, 3}));
}

TEST(FeaturesReference, ExtractionEqualsEveryReferenceCase) {
  FLOWMOTION_REQUIRE_REFERENCE_DATA(reference);
  const std::vector<std::string> names = case_names(reference);
  ASSERT_FALSE(names.empty()) << "no cases/*.joints_in.npy in " << reference;
  const FeatureLayout& layout = humanml3d().layout;
  for (const std::string& name : names) {
    const std::string base = reference + "/cases/" + name;
    const FloatArray features = extract_features(read_npy(base + ".joints_in.npy"), humanml3d());
    const FloatArray expected = read_npy(base + ".features_ref.npy");
    ASSERT_EQ(features.shape, expected.shape) << name;
    const double continuous = max_difference(features, expected, 0, layout.contacts);
    int64_t contacts = 0, agreeing = 0;
    for (int64_t f = 0; f < features.dim(0); ++f)
      for (int64_t c = layout.contacts; c < layout.dim; ++c, ++contacts) {
        const size_t i = static_cast<size_t>(f * layout.dim + c);
        agreeing += features.data[i] == expected.data[i];
      }
    const double agreement = static_cast<double>(agreeing) / static_cast<double>(contacts);
    const FloatArray joints_ref = read_npy(base + ".joints_ref.npy");
    const double recovered = max_difference(recover_joints(features, humanml3d()), joints_ref);
    const double recovered_ref = max_difference(recover_joints(expected, humanml3d()), joints_ref);
    std::printf(
        "case %s: continuous max error %.3g, contacts agreeing %.4f, recovery of ours %.3g m, "
        "recovery of features_ref %.3g m\n",
        name.c_str(), continuous, agreement, recovered, recovered_ref);
    EXPECT_LT(continuous, 1e-4) << name;
    EXPECT_GE(agreement, 0.99) << name;
    EXPECT_LT(recovered, 1e-4) << name;
    EXPECT_LT(recovered_ref, 1e-5) << name;
  }
}

TEST(FeaturesReference, ExtractionOfTheReferenceClipIsCloseToItsFeatures) {
  FLOWMOTION_REQUIRE_REFERENCE_DATA(reference);
  const FloatArray joints = read_npy(reference + "/new_joints/012314.npy");
  const FloatArray expected = read_npy(reference + "/new_joint_vecs/012314.npy");
  const FloatArray features = extract_features(joints, humanml3d());
  const double error = max_difference(features, leading_frames(expected, 169), 0, humanml3d().layout.contacts);
  std::printf("extraction of new_joints/012314: continuous max error %.3g\n", error);
  EXPECT_LT(error, 0.02);
}

TEST(FeaturesReference, ReferenceClipHasTheTargetBoneLengthsInEveryFrame) {
  FLOWMOTION_REQUIRE_REFERENCE_DATA(reference);
  const FloatArray joints = read_npy(reference + "/new_joints/012314.npy");
  const Skeleton& s = humanml3d();
  for (int64_t f = 0; f < joints.dim(0); ++f)
    for (int j = 1; j < s.joint_count(); ++j) {
      const float* a = &joints.data[static_cast<size_t>((f * 22 + j) * 3)];
      const float* b = &joints.data[static_cast<size_t>((f * 22 + s.parents[static_cast<size_t>(j)]) * 3)];
      const double length =
          std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
      ASSERT_NEAR(length, norm(s.target_offsets[static_cast<size_t>(j)]), 2e-6) << "frame " << f << " joint " << j;
    }
}

// A motion built by forward kinematics on the skeleton's target offsets, already in the format's
// canonical placement: lowest point at y = 0, frame 0's root above the origin, frame 0 facing +Z
// (in frame 0 the face joints and their ancestors rest, the root turned by frame0_yaw, which is 180
// degrees for KIT, whose face-joint roles point the other way). Later frames turn, walk and swing
// in 3-D; the other joints move from the start.
Positions canonical_motion(const Skeleton& s, int64_t frames, double frame0_yaw_deg, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 6.283), amplitude(5.0, 35.0);
  Rotations local(frames, s.joint_count());
  std::vector<double> phases(static_cast<size_t>(s.joint_count() * 3)), amplitudes(phases.size());
  for (size_t i = 0; i < phases.size(); ++i) {
    phases[i] = phase(rng);
    amplitudes[i] = amplitude(rng);
  }
  std::vector<bool> facing_joint(static_cast<size_t>(s.joint_count()), false);
  for (int joint : s.face_joints)
    for (int j = joint; j > 0; j = s.parents[static_cast<size_t>(j)]) facing_joint[static_cast<size_t>(j)] = true;
  std::vector<Vec3> root(static_cast<size_t>(frames));
  for (int64_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / s.fps;
    // An accelerating turn of 100 degrees in all: the format's angular velocity (arcsin of a
    // quaternion with no sign fix) is only faithful while the body does not face backwards.
    const double progress = static_cast<double>(f) / static_cast<double>(frames - 1);
    const double yaw = frame0_yaw_deg + 100.0 * progress * progress;
    local.at(f, 0) = from_euler({yaw, 0.0, 0.0}, "YXZ");
    for (int j = 1; j < s.joint_count(); ++j) {
      const size_t k = static_cast<size_t>(3 * j);
      const double grow = facing_joint[static_cast<size_t>(j)] ? std::min(1.0, t) : 1.0;
      local.at(f, j) = from_euler(
          {grow * amplitudes[k] * std::sin(2.0 * t + phases[k]), grow * amplitudes[k + 1] * std::sin(3.0 * t + phases[k + 1]),
           grow * amplitudes[k + 2] * std::sin(1.5 * t + phases[k + 2])},
          "XYZ");
    }
    const double scale = norm(s.target_offsets[static_cast<size_t>(s.leg_joints[0])]);
    root[static_cast<size_t>(f)] = Vec3{0.3 * t * t, 2.0 + 0.05 * std::sin(5.0 * t), 1.1 * t} * scale;
  }
  Positions p = forward_kinematics(local, root, s, s.target_offsets);
  double floor = INFINITY;
  for (const Vec3& v : p.values) floor = std::min(floor, v.y);
  const Vec3 start{p.at(0, 0).x, floor, p.at(0, 0).z};
  for (Vec3& v : p.values) v -= start;
  return p;
}

// p scaled about the origin, turned about Y and moved: a placement extraction must undo.
FloatArray displaced(const Positions& p, double scale, double yaw_deg, const Vec3& shift) {
  Positions out = p;
  const Quat turn = from_euler({yaw_deg, 0.0, 0.0}, "YXZ");
  for (Vec3& v : out.values) v = rotate(turn, v * scale) + shift;
  return to_array(out);
}

struct RoundTripCase {
  const char* skeleton;
  double frame0_yaw_deg;
  double scale, yaw_deg;
  Vec3 shift;
};

TEST(FeaturesRoundTrip, RecoveryReturnsTheUniformFlooredFrontFacingJoints) {
  const std::vector<RoundTripCase> cases = {
      {"humanml3d", 0.0, 1.0, 0.0, {0, 0, 0}},           {"humanml3d", 0.0, 1.3, 120.0, {2.0, 0.7, -3.0}},
      {"humanml3d", 0.0, 0.8, -75.0, {-1.0, -0.4, 0.5}}, {"kit", 180.0, 1.0, 0.0, {0, 0, 0}},
      {"kit", 180.0, 1.2, 40.0, {300.0, 50.0, -800.0}},
  };
  for (const RoundTripCase& c : cases) {
    const Skeleton& s = skeleton_by_name(c.skeleton);
    const Positions canonical = canonical_motion(s, 60, c.frame0_yaw_deg, 42);
    const FloatArray input = displaced(canonical, c.scale, c.yaw_deg, c.shift);
    const FloatArray features = extract_features(input, s);
    ASSERT_EQ(features.shape, (std::vector<int64_t>{59, s.feature_dim()}));
    const FloatArray expected = leading_frames(to_array(canonical), 59);
    // Tolerance relative to the skeleton's size (metres for HumanML3D, millimetres for KIT).
    const double size = norm(s.target_offsets[static_cast<size_t>(s.leg_joints[0])]);
    const double by_positions = max_difference(recover_joints(features, s), expected) / size;
    const double by_rotations = max_difference(recover_rotations(features, s).joints, expected) / size;
    EXPECT_LT(by_positions, 1e-5) << c.skeleton << " scale " << c.scale << " yaw " << c.yaw_deg;
    EXPECT_LT(by_rotations, 1e-5) << c.skeleton << " scale " << c.scale << " yaw " << c.yaw_deg;
  }
}

TEST(FeaturesRoundTrip, ContactsMarkTheStillFeet) {
  // A motion standing still but for its root sliding along x: only frames where the feet move
  // faster than the threshold allows are non-contacts.
  const Skeleton& s = humanml3d();
  Positions p = canonical_motion(s, 2, 0.0, 1);
  Positions motion(10, s.joint_count());
  for (int64_t f = 0; f < motion.frames; ++f)
    for (int j = 0; j < s.joint_count(); ++j)
      motion.at(f, j) = p.at(0, j) + Vec3{f < 5 ? 0.0 : 0.1 * static_cast<double>(f - 4), 0.0, 0.0};
  // The step from frame 4 to 5 is 0.1 m (squared 0.01 > 0.002); before it the feet are still.
  const FloatArray features = extract_features(to_array(motion), s);
  for (int64_t f = 0; f < features.dim(0); ++f)
    for (int c = 0; c < 4; ++c)
      EXPECT_EQ(features.data[static_cast<size_t>(f * 263 + 259 + c)], f < 4 ? 1.0f : 0.0f) << f << " " << c;
}

TEST(FeaturesBadInput, ExtractionRejectsWhatItCannotUse) {
  const Skeleton& s = humanml3d();
  const FloatArray good = to_array(canonical_motion(s, 5, 0.0, 3));
  EXPECT_NO_THROW(extract_features(good, s));
  auto message_of = [&](const FloatArray& joints) -> std::string {
    try {
      extract_features(joints, s);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no exception";
  };
  EXPECT_NE(message_of(leading_frames(good, 1)).find("at least 2 frames"), std::string::npos);
  EXPECT_NE(message_of(leading_frames(good, 0)).find("at least 2 frames"), std::string::npos);
  EXPECT_NE(message_of(FloatArray({5, 21, 3})).find("(frames, 22, 3)"), std::string::npos);
  EXPECT_NE(message_of(FloatArray({5, 66})).find("(frames, 22, 3)"), std::string::npos);
  EXPECT_NE(message_of(FloatArray({5, 22, 4})).find("(frames, 22, 3)"), std::string::npos);
  FloatArray with_nan = good;
  with_nan.data[17] = NAN;
  EXPECT_NE(message_of(with_nan).find("NaN"), std::string::npos);
  FloatArray with_inf = good;
  with_inf.data[3] = INFINITY;
  EXPECT_NE(message_of(with_inf).find("infinite"), std::string::npos);
  EXPECT_NE(message_of(FloatArray({5, 22, 3})).find("zero length"), std::string::npos);
}

TEST(FeaturesBadInput, RecoveryRejectsWhatItCannotUse) {
  const Skeleton& s = humanml3d();
  EXPECT_THROW(recover_joints(FloatArray({4, 251}), s), std::invalid_argument);
  EXPECT_THROW(recover_joints(FloatArray({0, 263}), s), std::invalid_argument);
  EXPECT_THROW(recover_joints(FloatArray({263}), s), std::invalid_argument);
  FloatArray with_nan({3, 263});
  with_nan.data[100] = NAN;
  EXPECT_THROW(recover_joints(with_nan, s), std::invalid_argument);
  EXPECT_THROW(recover_rotations(with_nan, s), std::invalid_argument);
  // All-zero 6-D entries are no rotation.
  EXPECT_THROW(recover_rotations(FloatArray({3, 263}), s), std::invalid_argument);
  EXPECT_NO_THROW(recover_joints(FloatArray({3, 263}), s));
}

}  // namespace
}  // namespace flowmotion
