// The constraint projection on motions with known answers: a synthetic body's features projected onto
// keyframes, paths, loops, starts and kept parts meet them exactly, leave what lies beyond their
// reach alone, and every bad constraint is refused with its value named. Then the sampler end to end
// with a tiny model: directed motions, layers and a timeline longer than the network's window.
#include <gtest/gtest.h>

#include <cmath>

#include "flowmotion/model/constraints.hpp"
#include "flowmotion/model/sampler.hpp"
#include "flowmotion/motion/body_parts.hpp"
#include "flowmotion/motion/features.hpp"
#include "flowmotion/motion/skeleton.hpp"
#include "synthetic_body.hpp"
#include "test_support.hpp"
#include "tiny_generator.hpp"

using namespace flowmotion;
namespace body = flowmotion::testing;

namespace {

const Skeleton& kSkeleton = humanml3d_skeleton();
constexpr double kFps = 20.0;
constexpr double kFastest = 3.0;

// A body walking forward at 1 m/s while turning slowly left, drifting `sideways` metres a frame
// along +X: features [F, 263].
FloatArray walking_features(int64_t frames, double sideways = 0.0) {
  const FloatArray joints = body::motion(frames + 1, [sideways](int64_t f) {
    body::Placement p;
    p.heading = 0.004 * static_cast<double>(f);
    p.root = {0.3 * std::sin(p.heading * 10) + sideways * static_cast<double>(f), 0.0, 0.05 * static_cast<double>(f)};
    p.pose[body::kRightWrist].y += 0.2 * std::sin(0.3 * static_cast<double>(f));
    return p;
  });
  return extract_features(joints, kSkeleton);
}

torch::Tensor tensor_of(const FloatArray& a) {
  return torch::from_blob(const_cast<float*>(a.data.data()), {a.dim(0), a.dim(1)}).clone();
}

FloatArray array_of(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return FloatArray({c.size(0), c.size(1)}, std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel()));
}

// World joints [F, 22, 3] of features placed at `placement`.
FloatArray world_joints(const torch::Tensor& features, const Placement& placement) {
  FloatArray joints = recover_joints(array_of(features), kSkeleton);
  place_joints(joints, placement);
  return joints;
}

const float* joint_at(const FloatArray& joints, int64_t frame, int joint) {
  return &joints.data[static_cast<size_t>((frame * 22 + joint) * 3)];
}

double distance(const float* a, const float* b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

FloatArray pose_of(const FloatArray& joints, int64_t frame) {
  return FloatArray({22, 3}, std::vector<float>(joint_at(joints, frame, 0), joint_at(joints, frame, 0) + 66));
}

ConstraintProjection projection(const Constraints& c, int64_t frames, ConstraintWarnings* warnings = nullptr) {
  ConstraintWarnings ignored;
  return ConstraintProjection(c, frames, kSkeleton, kFps, kFastest, warnings ? *warnings : ignored);
}

std::string error_of(const Constraints& c, int64_t frames) {
  try {
    projection(c, frames);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Constraints, NoConstraintLeavesTheMotionAsItIs) {
  const torch::Tensor x = tensor_of(walking_features(60));
  const ConstraintProjection p = projection(Constraints{}, 60);
  EXPECT_TRUE(p.empty());
  EXPECT_TRUE(torch::equal(p.project(x), x));
}

TEST(Constraints, KeyframesAreMetExactlyInTheWorldAndFadeOutBeyondTheirReach) {
  const int64_t F = 100;
  const torch::Tensor x = tensor_of(walking_features(F));
  // Poses of another motion: the same walk shifted 0.4 m sideways and lifted 5 cm.
  FloatArray other = recover_joints(walking_features(F), kSkeleton);
  for (size_t i = 0; i < other.data.size(); i += 3) {
    other.data[i] += 0.4f;
    other.data[i + 1] += 0.05f;
  }
  Constraints c;
  c.keyframes = {{30, {}, pose_of(other, 30)}, {70, {}, pose_of(other, 70)}};
  const ConstraintProjection p = projection(c, F);
  EXPECT_NEAR(p.placement().x, 0.0, 1e-9);  // no key at frame 0: the motion starts at the origin
  const torch::Tensor projected = p.project(x);
  const FloatArray joints = world_joints(projected, p.placement());
  for (int64_t key : {30, 70})
    for (int j = 0; j < 22; ++j) EXPECT_LT(distance(joint_at(joints, key, j), joint_at(other, key, j)), 1e-4) << key << " " << j;
  // The pose away from the keys is the motion's own; frame 0 stays where the motion starts.
  const FloatArray before = world_joints(x, Placement{});
  EXPECT_LT(distance(joint_at(joints, 0, 0), joint_at(before, 0, 0)), 1e-6);
  const auto relative = [](const FloatArray& j, int64_t f, int joint, int c) {
    return joint_at(j, f, joint)[c] - joint_at(j, f, 0)[c];
  };
  for (int c = 0; c < 3; c += 2) EXPECT_NEAR(relative(joints, 50, body::kHead, c), relative(before, 50, body::kHead, c), 1e-4);
  // Smooth: no frame-to-frame step of the pelvis much larger than the walk's own 5 cm.
  for (int64_t f = 1; f < F; ++f) EXPECT_LT(distance(joint_at(joints, f, 0), joint_at(joints, f - 1, 0)), 0.08) << f;
}

TEST(Constraints, AJointAloneMovesOnlyThatJointNearItsKey) {
  const int64_t F = 80;
  const torch::Tensor x = tensor_of(walking_features(F));
  const FloatArray before = world_joints(x, Placement{});
  const float* wrist = joint_at(before, 40, body::kRightWrist);
  Constraints c;
  c.keyframes = {{40, {body::kRightWrist}, FloatArray({1, 3}, {wrist[0], wrist[1] + 0.3f, wrist[2] + 0.1f})}};
  const ConstraintProjection p = projection(c, F);
  const FloatArray joints = world_joints(p.project(x), p.placement());
  EXPECT_NEAR(joint_at(joints, 40, body::kRightWrist)[1], wrist[1] + 0.3f, 1e-4);
  EXPECT_NEAR(joint_at(joints, 40, body::kRightWrist)[2], wrist[2] + 0.1f, 1e-4);
  for (int64_t f : {0, 20, 29, 51, 79})  // beyond kConstraintFadeFrames of the key: untouched
    for (int j = 0; j < 22; ++j) EXPECT_LT(distance(joint_at(joints, f, j), joint_at(before, f, j)), 1e-5) << f << " " << j;
}

TEST(Constraints, AWholeKeyAtFrameZeroPlacesTheMotionWhereAndAsItStands) {
  const int64_t F = 60;
  const FloatArray pose = body::motion(1, [](int64_t) {
    body::Placement p;
    p.root = {2.0, 0.0, -1.0};
    p.heading = 0.5 * kPi;  // facing +X
    return p;
  });
  Constraints c;
  c.start_joints = pose;
  const ConstraintProjection p = projection(c, F);
  EXPECT_NEAR(p.placement().x, 2.0, 1e-6);
  EXPECT_NEAR(p.placement().z, -1.0, 1e-6);
  EXPECT_NEAR(p.placement().yaw, 0.5 * kPi, 1e-6);
  const FloatArray joints = world_joints(p.project(tensor_of(walking_features(F))), p.placement());
  for (int j = 0; j < 22; ++j) EXPECT_LT(distance(joint_at(joints, 0, j), &pose.data[static_cast<size_t>(3 * j)]), 1e-4) << j;
}

TEST(Constraints, AContinuationStartsWithTheMotionsLastFramesWhereTheyStood) {
  const FloatArray previous = walking_features(80);
  const Placement origin{1.0, 2.0, 0.3};
  const int64_t K = 4, first = 80 - K;
  Constraints c;
  c.start_features = FloatArray({K, 263}, std::vector<float>(previous.data.begin() + first * 263, previous.data.end()));
  c.start_placement = placement_at(previous, first, origin, kSkeleton);
  const ConstraintProjection p = projection(c, 50);
  const torch::Tensor next = p.project(tensor_of(walking_features(50)) * 0.5);  // another motion to carry on
  const FloatArray before = world_joints(tensor_of(previous), origin), after = world_joints(next, p.placement());
  for (int64_t k = 0; k < K; ++k)
    for (int j = 0; j < 22; ++j)
      EXPECT_LT(distance(joint_at(after, k, j), joint_at(before, first + k, j)), 1e-4) << k << " " << j;
}

TEST(Constraints, ATimedPathIsFollowedFrameByFrameAndSetsTheFacingWhereItHasHeadings) {
  const int64_t F = 80;
  Constraints c;
  c.path = {{0.0, 0.0, 0.0, 0.0}, {1.0, 1.0, 40.0, 0.5 * kPi}, {1.0, 2.0, 79.0, 0.5 * kPi}};
  const ConstraintProjection p = projection(c, F);
  const torch::Tensor projected = p.project(tensor_of(walking_features(F)));
  const FloatArray joints = world_joints(projected, p.placement());
  for (int64_t f = 0; f <= 40; f += 5) {
    const double u = static_cast<double>(f) / 40.0;
    EXPECT_NEAR(joint_at(joints, f, 0)[0], u, 1e-4) << f;
    EXPECT_NEAR(joint_at(joints, f, 0)[2], u, 1e-4) << f;
  }
  // Facing +X at frame 60 (a sidestep would face elsewhere than the path's tangent, +Z there).
  const FloatArray pose = pose_of(joints, 60);
  EXPECT_NEAR(facing_yaw(pose.data.data(), kSkeleton), 0.5 * kPi, 0.05);
}

TEST(Constraints, AnUntimedPathIsCoveredFromEndToEndTheWayThePromptTravels) {
  const int64_t F = 80;
  Constraints c;
  c.path = {{0.0, 0.0}, {0.0, 2.0}, {1.5, 2.0}};
  const ConstraintProjection p = projection(c, F);
  const torch::Tensor projected = p.project(tensor_of(walking_features(F, 0.02)));  // before placement(): it may turn
  const FloatArray joints = world_joints(projected, p.placement());
  // The walk gets farthest from its start at its last frame (79), 0.3 sin(3.16) + 1.58 m along +X
  // and 3.95 m along +Z; the path's farthest point is (1.5, 2): the body turns so that the one
  // direction runs along the other.
  EXPECT_NEAR(p.placement().yaw, std::atan2(1.5, 2.0) - std::atan2(0.3 * std::sin(3.16) + 1.58, 3.95), 0.01);
  EXPECT_LT(std::hypot(joint_at(joints, 0, 0)[0], joint_at(joints, 0, 0)[2]), 1e-4);
  EXPECT_NEAR(joint_at(joints, F - 1, 0)[0], 1.5, 1e-3);
  EXPECT_NEAR(joint_at(joints, F - 1, 0)[2], 2.0, 1e-3);
  for (int64_t f = 0; f < F; ++f) {  // on the path all along
    const float* q = joint_at(joints, f, 0);
    EXPECT_LT(std::min(std::abs(q[0]), std::abs(q[2] - 2.0f)), 1e-3) << f;
  }
}

TEST(Constraints, ALoopsLastFrameIsItsFirstFacingTheSameWayAndInPlaceItComesBack) {
  const int64_t F = 60;
  const torch::Tensor x = tensor_of(walking_features(F));
  Constraints c;
  c.loop = true;
  const torch::Tensor looped = projection(c, F).project(x);
  EXPECT_LT((looped[F - 1] - looped[0]).abs().max().item<float>(), 1e-5);
  // The middle is its own but for the turn that brings the heading back (angular velocity, entry 0).
  EXPECT_TRUE(torch::allclose(looped.slice(0, 15, 45).slice(1, 1), x.slice(0, 15, 45).slice(1, 1)));
  const FloatArray turned = recover_joints(array_of(looped), kSkeleton), own = recover_joints(array_of(x), kSkeleton);
  const FloatArray last = pose_of(turned, F - 1), first = pose_of(turned, 0);
  EXPECT_NEAR(facing_yaw(last.data.data(), kSkeleton), facing_yaw(first.data.data(), kSkeleton), 0.02);
  EXPECT_GT(std::abs(facing_yaw(pose_of(own, F - 1).data.data(), kSkeleton) - facing_yaw(pose_of(own, 0).data.data(), kSkeleton)),
            0.1);
  c.loop_in_place = true;
  const ConstraintProjection in_place = projection(c, F);
  const FloatArray joints = world_joints(in_place.project(x), in_place.placement());
  EXPECT_LT(std::hypot(joint_at(joints, F - 1, 0)[0], joint_at(joints, F - 1, 0)[2]), 1e-4);
}

TEST(Constraints, KeptPartsStayExactlyAndTheRestMovesWithTheKeptRoot) {
  const int64_t F = 50;
  const FloatArray kept = walking_features(F);
  Constraints c;
  c.keep_features = kept;
  c.keep_parts = {"lower_body"};
  const torch::Tensor other = tensor_of(walking_features(F)) * 0.3;
  const torch::Tensor projected = projection(c, F).project(other);
  const std::vector<bool> mask = joint_feature_mask(body_part_joints("lower_body", kSkeleton), kSkeleton);
  const torch::Tensor original = tensor_of(kept);
  const int v0 = kSkeleton.layout.velocities;
  for (int64_t d = 0; d < 263; ++d) {
    torch::Tensor expected = mask[static_cast<size_t>(d)] ? original.select(1, d) : other.select(1, d);
    // A generated joint's velocity carries the kept root's instead of its own prompt's root's.
    if (!mask[static_cast<size_t>(d)] && d >= v0 && d < v0 + 66) {
      const int64_t c = (d - v0) % 3;
      expected = expected + original.select(1, v0 + c) - other.select(1, v0 + c);
    }
    EXPECT_TRUE(torch::allclose(projected.select(1, d), expected, 1e-5, 1e-6)) << d;
  }
}

TEST(Constraints, UnderAKeptRootTheNetworkIsShownItsOwnPredictionOfTheKeptParts) {
  const int64_t F = 40;
  Constraints c;
  c.keep_features = walking_features(F);
  c.keep_parts = {"lower_body"};
  const ConstraintProjection p = projection(c, F);
  const torch::Tensor predicted = tensor_of(walking_features(F, 0.02)) * 0.4;
  const torch::Tensor projected = p.project(predicted);
  const torch::Tensor shown = p.shown(projected, predicted);
  const std::vector<bool> mask = joint_feature_mask(body_part_joints("lower_body", kSkeleton), kSkeleton);
  const torch::Tensor generated = on_root_of(projected, predicted, kSkeleton);  // the rest, on the prediction's root
  for (int64_t d = 0; d < 263; ++d)
    EXPECT_TRUE(
        torch::allclose(shown.select(1, d), (mask[static_cast<size_t>(d)] ? predicted : generated).select(1, d), 1e-5, 1e-6))
        << d;
  // The kept parts are the output's all the same.
  EXPECT_FALSE(torch::allclose(shown, projected, 1e-3, 1e-3));
}

TEST(Constraints, AMotionOnAnothersRootTakesItsRootAndMovesEveryJointWithIt) {
  const torch::Tensor walk = tensor_of(walking_features(30)), other = tensor_of(walking_features(30, 0.03)) * 0.5;
  const torch::Tensor moved = on_root_of(walk, other, kSkeleton);
  const FeatureLayout& l = kSkeleton.layout;
  EXPECT_TRUE(torch::equal(moved.slice(1, 0, 3), other.slice(1, 0, 3)));                       // root velocities
  EXPECT_TRUE(torch::equal(moved.slice(1, 3, l.velocities), walk.slice(1, 3, l.velocities)));  // height, ric, rotations
  const torch::Tensor change = other.slice(1, l.velocities, l.velocities + 3) - walk.slice(1, l.velocities, l.velocities + 3);
  for (int j = 0; j < 22; ++j)
    EXPECT_TRUE(torch::allclose(moved.slice(1, l.velocities + 3 * j, l.velocities + 3 * j + 3),
                                walk.slice(1, l.velocities + 3 * j, l.velocities + 3 * j + 3) + change, 1e-5, 1e-6))
        << j;
}

TEST(Constraints, ATooFastPathWarnsWithBothSpeeds) {
  Constraints c;
  c.path = {{0.0, 0.0, 0.0}, {20.0, 0.0, 39.0}};
  ConstraintWarnings warnings;
  projection(c, 40, &warnings);
  ASSERT_EQ(warnings.messages.size(), 1u);
  EXPECT_NE(warnings.messages[0].find("10.26 m/s"), std::string::npos) << warnings.messages[0];
  EXPECT_NE(warnings.messages[0].find("3 m/s"), std::string::npos) << warnings.messages[0];
}

TEST(Constraints, BadConstraintsAreRefusedNamingTheValue) {
  const FloatArray pose({22, 3}, std::vector<float>(66, 0.5f));
  Constraints c;
  c.keyframes = {{60, {}, pose}};
  EXPECT_NE(error_of(c, 60).find("frame 60"), std::string::npos);
  c.keyframes = {{10, {}, FloatArray({21, 3})}};
  EXPECT_NE(error_of(c, 60).find("(21, 3)"), std::string::npos);
  FloatArray with_nan = pose;
  with_nan.data[7] = std::nanf("");
  c.keyframes = {{10, {}, with_nan}};
  EXPECT_NE(error_of(c, 60).find("NaN"), std::string::npos);
  c.keyframes = {{10, {3, 3}, FloatArray({2, 3})}};
  EXPECT_NE(error_of(c, 60).find("twice"), std::string::npos);
  c.keyframes = {{10, {30}, FloatArray({1, 3})}};
  EXPECT_NE(error_of(c, 60).find("joint 30"), std::string::npos);

  Constraints path;
  path.path = {{0.0, 0.0, 0.0}, {1.0, 0.0, 30.0}};
  path.keyframes = {{15, {0}, FloatArray({1, 3}, {0.5f, 0.9f, 1.0f})}};  // 1 m off the path at frame 15
  EXPECT_NE(error_of(path, 60).find("from the path"), std::string::npos);
  path.keyframes.clear();
  path.path[1].frame = 90.0;
  EXPECT_NE(error_of(path, 60).find("frame 90"), std::string::npos);
  path.path[1].frame.reset();
  EXPECT_NE(error_of(path, 60).find("every path point has a time"), std::string::npos);

  Constraints keep;
  keep.keep_features = walking_features(40);
  keep.keep_parts = {"tail"};
  EXPECT_NE(error_of(keep, 40).find("unknown body part 'tail'"), std::string::npos);
  keep.keep_parts = {"legs"};
  EXPECT_NE(error_of(keep, 41).find("40 frames"), std::string::npos);

  Constraints start;
  start.start_joints = FloatArray({80, 22, 3}, std::vector<float>(80 * 66, 0.1f));
  EXPECT_NE(error_of(start, 60).find("80 frames"), std::string::npos);
}

TEST(Constraints, PlacementsComposeAsTheRecoveryDoes) {
  // A motion continued from its frame k stands where the original stood at k.
  const FloatArray features = walking_features(70);
  const Placement origin{-0.5, 0.25, 1.0};
  const FloatArray joints = world_joints(tensor_of(features), origin);
  const Placement at = placement_at(features, 45, origin, kSkeleton);
  const FloatArray tail(std::vector<int64_t>{25, 263}, std::vector<float>(features.data.begin() + 45 * 263, features.data.end()));
  const FloatArray continued = world_joints(tensor_of(tail), at);
  for (int j = 0; j < 22; ++j) EXPECT_LT(distance(joint_at(continued, 0, j), joint_at(joints, 45, j)), 1e-4) << j;
}

namespace tiny = flowmotion::testing::tiny;

TEST(DirectedGeneration, TheSamplerMeetsConstraintsLayersAndLongTimelines) {
  namespace fs = std::filesystem;
  const fs::path dir = flowmotion::testing::scratch_dir();
  const TrainOptions options = tiny::tiny_training(tiny::write_clips(dir / "data"), dir / "model.pt", 20);
  train(options);
  Sampler sampler = Sampler::load(options.out);
  GenerationRequest request;
  request.frames = {40};
  request.steps = 4;
  const FloatArray pose = pose_of(recover_joints(walking_features(40), kSkeleton), 25);
  request.constraints.keyframes = {{25, {}, pose}};
  request.constraints.loop = true;
  const Samples looped = tiny::generate(sampler, {tiny::kCaptions[0]}, request);
  const FloatArray joints = world_joints(tiny::sample_tensor(looped, 0), looped.placements[0]);
  for (int j = 0; j < 22; ++j) EXPECT_LT(distance(joint_at(joints, 25, j), joint_at(pose, 0, j)), 1e-4) << j;
  const torch::Tensor motion = tiny::sample_tensor(looped, 0);
  EXPECT_LT((motion[39] - motion[0]).abs().max().item<float>(), 1e-4);

  // Without a duration, a continuation of a motion as long as the network takes stays within it.
  GenerationRequest carry_on;
  carry_on.steps = 2;
  carry_on.constraints.start_features = FloatArray({4, 263}, std::vector<float>(4 * 263, 0.0f));
  carry_on.prompts = {tiny::kCaptions[0]};
  EXPECT_LE(sampler.generate(carry_on).features[0].dim(0), 64);

  // Layers: the right arm from one prompt, the rest from another; claiming it twice is an error.
  GenerationRequest layered;
  layered.frames = {40};
  layered.steps = 4;
  layered.layers = {{tiny::kCaptions[2], {"right_arm"}}};
  EXPECT_EQ(tiny::shape(tiny::generate(sampler, {tiny::kCaptions[0]}, layered)), (std::vector<int64_t>{1, 40, 263}));
  layered.layers.push_back({tiny::kCaptions[3], {"arms"}});
  EXPECT_THROW(tiny::generate(sampler, {tiny::kCaptions[0]}, layered), std::invalid_argument);

  // A timeline longer than the tiny network's 64 frames: windows that agree where they overlap.
  GenerationRequest timeline;
  timeline.steps = 4;
  timeline.timeline = {{tiny::kCaptions[0], 4.0}, {tiny::kCaptions[1], 3.0}, {tiny::kCaptions[2], 2.5}};
  const Samples long_one = sampler.generate(timeline);
  ASSERT_EQ(long_one.features.size(), 1u);
  EXPECT_EQ(long_one.features[0].dim(0), 190);
  EXPECT_EQ(long_one.parts[0].front(), (std::pair<int64_t, int64_t>{0, 80}));
  EXPECT_EQ(long_one.parts[0].back(), (std::pair<int64_t, int64_t>{140, 190}));
  timeline.timeline.push_back({tiny::kCaptions[3], 55.0});
  EXPECT_THROW(sampler.generate(timeline), std::invalid_argument);
  timeline.timeline.pop_back();
  timeline.constraints.loop = true;
  EXPECT_THROW(sampler.generate(timeline), std::invalid_argument);
}
