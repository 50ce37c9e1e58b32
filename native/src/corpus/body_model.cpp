#include "flowmotion/corpus/body_model.hpp"

#include <algorithm>
#include <cmath>

namespace flowmotion::corpus {

namespace {

// Rest directions of each bone in a relaxed standing posture (body frame, before scaling to the
// skeleton's bone lengths). Proportions follow the SMPL template's standing pose.
const std::array<Vec3, kJointCount> kRestDirections = {{
    {0, 0, 0},              // 0 pelvis
    {0.55, -0.83, -0.05},   // 1 left hip
    {-0.55, -0.83, -0.05},  // 2 right hip
    {0, 0.98, -0.15},       // 3 spine1
    {0.02, -1, 0.01},       // 4 left knee
    {-0.02, -1, 0.01},      // 5 right knee
    {0, 1, 0.04},           // 6 spine2
    {0, -1, -0.04},         // 7 left ankle
    {0, -1, -0.04},         // 8 right ankle
    {0, 1, 0.05},           // 9 spine3
    {0.08, -0.36, 0.93},    // 10 left foot
    {-0.08, -0.36, 0.93},   // 11 right foot
    {0, 1, 0.12},           // 12 neck
    {0.6, 0.78, -0.1},      // 13 left collar
    {-0.6, 0.78, -0.1},     // 14 right collar
    {0, 0.9, 0.45},         // 15 head
    {1, -0.2, -0.05},       // 16 left shoulder
    {-1, -0.2, -0.05},      // 17 right shoulder
    {0, -1, 0},             // 18 left elbow
    {0, -1, 0},             // 19 right elbow
    {0, -1, 0},             // 20 left wrist
    {0, -1, 0},             // 21 right wrist
}};

// Where the heel touches the floor, from the ankle, in the foot's frame (metres).
const Vec3 kHeelFromAnkle = {0.0, -0.05, -0.05};
// Fraction of the spine's bend taken by spine1, spine2, spine3.
constexpr double kSpineShare[3] = {0.4, 0.35, 0.25};
// Knees stay this fraction of full extension when standing.
constexpr double kStandingLegExtension = 0.97;
constexpr double kKneePoleLift = 0.6;
// How much the collar lifts for each metre the hand is above the shoulder (radians / metre).
constexpr double kShrugPerMetre = 0.35;

constexpr int kHip[2] = {1, 2}, kKnee[2] = {4, 5}, kAnkle[2] = {7, 8}, kToe[2] = {10, 11};
constexpr int kCollar[2] = {13, 14}, kShoulder[2] = {16, 17}, kElbow[2] = {18, 19}, kWrist[2] = {20, 21};

Quat euler_yxz(double yaw, double pitch, double roll) { return yaw_rotation(yaw) * pitch_rotation(pitch) * roll_rotation(roll); }

}  // namespace

Quat yaw_rotation(double angle) { return {std::cos(angle / 2), 0, std::sin(angle / 2), 0}; }
Quat pitch_rotation(double angle) { return {std::cos(angle / 2), std::sin(angle / 2), 0, 0}; }
Quat roll_rotation(double angle) { return {std::cos(angle / 2), 0, 0, std::sin(angle / 2)}; }

BodyModel::BodyModel(const Skeleton& skeleton) {
  for (int j = 0; j < kJointCount; ++j) bone_[j] = normalized(kRestDirections[j]) * norm(skeleton.target_offsets.at(j));
}

Vec3 two_bone_ik(const Vec3& root, const Vec3& target, const Vec3& pole, double upper, double lower, Vec3* end) {
  const Vec3 to_target = target - root;
  const double distance = norm(to_target);
  const Vec3 dir = distance > 1e-9 ? to_target / distance : Vec3{0, -1, 0};
  // Soft limit: beyond 99.2% of full reach the extension approaches, but never hits, 99.9%.
  const double reach = upper + lower;
  const double knee_start = 0.992 * reach, limit = 0.999 * reach;
  double d = std::max(distance, std::fabs(upper - lower) + 1e-4);
  if (d > knee_start) d = knee_start + (limit - knee_start) * std::tanh((d - knee_start) / (limit - knee_start));
  *end = root + dir * d;
  const double along = (upper * upper - lower * lower + d * d) / (2 * d);
  const double across = std::sqrt(std::max(0.0, upper * upper - along * along));
  Vec3 bend = pole - dir * dot(pole, dir);
  const double bend_norm = norm(bend);
  bend = bend_norm > 1e-9 ? bend / bend_norm : Vec3{0, 0, 1};
  return root + dir * along + bend * across;
}

Vec3 BodyModel::foot_vector(int side, double yaw, double pitch) const {
  return rotate(yaw_rotation(yaw) * pitch_rotation(pitch), bone_[kToe[side]]);
}

Vec3 BodyModel::heel_vector(double yaw, double pitch) const {
  return rotate(yaw_rotation(yaw) * pitch_rotation(pitch), kHeelFromAnkle);
}

double BodyModel::flat_ankle_height(int side) const { return -bone_[kToe[side]].y; }
Vec3 BodyModel::hip_offset(int side) const { return bone_[kHip[side]]; }
double BodyModel::leg_length(int side) const { return norm(bone_[kKnee[side]]) + norm(bone_[kAnkle[side]]); }
double BodyModel::arm_length(int side) const { return norm(bone_[kElbow[side]]) + norm(bone_[kWrist[side]]); }

double BodyModel::standing_pelvis_height(double half_width) const {
  double sum = 0.0;
  for (int side : {kLeft, kRight}) {
    const double reach = kStandingLegExtension * leg_length(side);
    const double lateral = half_width - std::fabs(bone_[kHip[side]].x);
    sum += flat_ankle_height(side) + std::sqrt(reach * reach - lateral * lateral) - bone_[kHip[side]].y;
  }
  return sum / 2;
}

Quat BodyModel::pelvis_rotation(const Pose& pose) {
  return yaw_rotation(pose[kHeading]) * euler_yxz(pose[kPelvisYaw], pose[kPelvisPitch], pose[kPelvisRoll]);
}

double BodyModel::reachable_root_height(const Pose& pose, int side, double extension) const {
  const Vec3 hip = rotate(pelvis_rotation(pose), bone_[kHip[side]]);
  const double dx = pose[kRootX] + hip.x - pose[leg_channel(side, kAnkleX)];
  const double dz = pose[kRootZ] + hip.z - pose[leg_channel(side, kAnkleZ)];
  const double reach = extension * leg_length(side);
  const double vertical = std::sqrt(std::max(0.0, reach * reach - dx * dx - dz * dz));
  return pose[leg_channel(side, kAnkleY)] - hip.y + vertical;
}

JointPositions BodyModel::joints(const Pose& pose) const {
  JointPositions p;
  const Quat pelvis = pelvis_rotation(pose);
  p[0] = {pose[kRootX], pose[kRootY], pose[kRootZ]};

  // Trunk: spine1..3 share the spine's bend; each bone hangs from its parent's rotation.
  Quat trunk = pelvis;
  const int spine[3] = {3, 6, 9};
  int parent = 0;
  for (int k = 0; k < 3; ++k) {
    p[spine[k]] = p[parent] + rotate(trunk, bone_[spine[k]]);
    trunk = trunk *
            euler_yxz(pose[kSpineYaw] * kSpineShare[k], pose[kSpinePitch] * kSpineShare[k], pose[kSpineRoll] * kSpineShare[k]);
    parent = spine[k];
  }
  const Quat chest = trunk;
  p[12] = p[9] + rotate(chest, bone_[12]);
  p[15] = p[12] + rotate(chest * euler_yxz(pose[kNeckYaw], pose[kNeckPitch], pose[kNeckRoll]), bone_[15]);

  for (int side : {kLeft, kRight}) {
    const double s = side_sign(side);
    const Vec3 hand = {s * pose[arm_channel(side, kHandOut)], pose[arm_channel(side, kHandUp)],
                       pose[arm_channel(side, kHandForward)]};
    // The collar lifts a little when the hand goes above the shoulder.
    const double shrug = kShrugPerMetre * std::max(0.0, hand.y);
    const Quat collar = chest * roll_rotation(s * shrug);
    p[kCollar[side]] = p[9] + rotate(collar, bone_[kCollar[side]]);
    p[kShoulder[side]] = p[kCollar[side]] + rotate(collar, bone_[kShoulder[side]]);
    const double elbow_out = pose[arm_channel(side, kElbowOut)];
    const Vec3 pole_local = {s * std::sin(elbow_out), -0.4, -std::cos(elbow_out)};
    p[kElbow[side]] = two_bone_ik(p[kShoulder[side]], p[kShoulder[side]] + rotate(chest, hand), rotate(chest, pole_local),
                                  norm(bone_[kElbow[side]]), norm(bone_[kWrist[side]]), &p[kWrist[side]]);
  }

  for (int side : {kLeft, kRight}) {
    const double s = side_sign(side);
    p[kHip[side]] = p[0] + rotate(pelvis, bone_[kHip[side]]);
    const Vec3 ankle = {pose[leg_channel(side, kAnkleX)], pose[leg_channel(side, kAnkleY)], pose[leg_channel(side, kAnkleZ)]};
    const double foot_yaw = pose[leg_channel(side, kFootYaw)];
    const double knee_yaw = foot_yaw + s * pose[leg_channel(side, kKneeOut)];
    // Knees point forward, and up when the ankle is in front of the hip (sitting, kicking), where
    // a purely forward pole would be parallel to the leg and leave the bend undefined.
    // Kneeling, the ankle lies behind and below the hip, across that lifted pole: it is lowered.
    const Vec3 pole = {std::sin(knee_yaw), kKneePoleLift * (1.0 - pose[leg_channel(side, kKneeDown)]), std::cos(knee_yaw)};
    p[kKnee[side]] =
        two_bone_ik(p[kHip[side]], ankle, pole, norm(bone_[kKnee[side]]), norm(bone_[kAnkle[side]]), &p[kAnkle[side]]);
    p[kToe[side]] = p[kAnkle[side]] + foot_vector(side, foot_yaw, pose[leg_channel(side, kFootPitch)]);
  }
  return p;
}

}  // namespace flowmotion::corpus
