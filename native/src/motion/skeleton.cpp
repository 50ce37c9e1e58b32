#include "flowmotion/motion/skeleton.hpp"

#include <stdexcept>

namespace flowmotion {

namespace {

// Foot contacts close each frame's feature vector: two feet, two joints each.

std::vector<int> parents_from_chains(int joint_count, const std::vector<std::vector<int>>& chains) {
  std::vector<int> parents(static_cast<size_t>(joint_count), -1);
  for (const auto& chain : chains)
    for (size_t i = 1; i < chain.size(); ++i) parents[static_cast<size_t>(chain[i])] = chain[i - 1];
  return parents;
}

std::vector<Vec3> scaled_offsets(const std::vector<Vec3>& raw, const std::vector<double>& lengths) {
  std::vector<Vec3> offsets(raw.size());
  for (size_t i = 0; i < raw.size(); ++i) offsets[i] = raw[i] * lengths[i];
  return offsets;
}

std::vector<std::pair<int, int>> std_groups_of(const FeatureLayout& l) {
  return {{l.angular_velocity, l.linear_velocity},
          {l.linear_velocity, l.root_height},
          {l.root_height, l.ric},
          {l.ric, l.rotations},
          {l.rotations, l.velocities},
          {l.velocities, l.contacts},
          {l.contacts, l.dim}};
}

// The joints and constants the feature algorithm gives a role to (see Skeleton).
struct Roles {
  std::array<int, 4> face_joints;
  std::array<int, 2> leg_joints, left_foot, right_foot;
  double contact_threshold, fps;
};

Skeleton make_skeleton(std::string name, std::vector<std::string> joint_names, std::vector<std::vector<int>> chains,
                       std::vector<Vec3> raw_offsets, const std::vector<double>& bone_lengths, const Roles& roles) {
  Skeleton s;
  s.face_joints = roles.face_joints;
  s.leg_joints = roles.leg_joints;
  s.left_foot = roles.left_foot;
  s.right_foot = roles.right_foot;
  s.contact_threshold = roles.contact_threshold;
  s.fps = roles.fps;
  s.name = std::move(name);
  s.joint_names = std::move(joint_names);
  s.parents = parents_from_chains(s.joint_count(), chains);
  s.chains = std::move(chains);
  s.target_offsets = scaled_offsets(raw_offsets, bone_lengths);
  s.raw_offsets = std::move(raw_offsets);
  s.layout = FeatureLayout(s.joint_count());
  s.std_groups = std_groups_of(s.layout);
  return s;
}

Skeleton build_humanml3d() {
  // Bone lengths (metres) of joints 0..21 to their parents, measured on frame 0 of the dataset's
  // new_joints/012314.npy in double precision from its float32 values (every frame of that file has
  // the same lengths to within 5e-7): the dataset's uniform target skeleton.
  const std::vector<double> lengths = {0.0,
                                       0.10307394505151823,
                                       0.10988335504849174,
                                       0.13156824671869402,
                                       0.3936231630973135,
                                       0.39018813700839355,
                                       0.1431902572116255,
                                       0.4324330136277304,
                                       0.42564334314593744,
                                       0.05736470379552807,
                                       0.1433817490635658,
                                       0.14941865895754458,
                                       0.21936000077687126,
                                       0.1374868334767643,
                                       0.14338282657104925,
                                       0.10303926990413989,
                                       0.13161398833271948,
                                       0.12298430820238543,
                                       0.2568398541914396,
                                       0.2630918673198665,
                                       0.26601185386251236,
                                       0.2698762985784732};
  return make_skeleton("humanml3d", {"pelvis",     "left_hip",    "right_hip",    "spine1",     "left_knee",     "right_knee",
                                     "spine2",     "left_ankle",  "right_ankle",  "spine3",     "left_foot",     "right_foot",
                                     "neck",       "left_collar", "right_collar", "head",       "left_shoulder", "right_shoulder",
                                     "left_elbow", "right_elbow", "left_wrist",   "right_wrist"},
                       {{0, 2, 5, 8, 11}, {0, 1, 4, 7, 10}, {0, 3, 6, 9, 12, 15}, {9, 14, 17, 19, 21}, {9, 13, 16, 18, 20}},
                       {{0, 0, 0},  {1, 0, 0},  {-1, 0, 0}, {0, 1, 0},  {0, -1, 0}, {0, -1, 0}, {0, 1, 0},  {0, -1, 0},
                        {0, -1, 0}, {0, 1, 0},  {0, 0, 1},  {0, 0, 1},  {0, 1, 0},  {1, 0, 0},  {-1, 0, 0}, {0, 0, 1},
                        {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}},
                       lengths, Roles{{2, 1, 17, 16}, {5, 8}, {7, 10}, {8, 11}, 0.002, 20.0});
}

Skeleton build_kit() {
  // KIT-ML's target skeleton (the dataset's clip 03950) is not available here, so these bone
  // lengths (millimetres, KIT-ML's unit) are a plausible adult of about 1.75 m, not the dataset's.
  const std::vector<double> lengths = {
      0.0,   40.0,  220.0, 260.0, 150.0,   // root -> pelvis -> torso -> lower neck -> upper neck
      180.0, 290.0, 250.0,                 // lower neck -> left shoulder -> elbow -> wrist
      180.0, 290.0, 250.0,                 // lower neck -> right shoulder -> elbow -> wrist
      95.0,  420.0, 410.0, 60.0,  130.0,   // root -> left hip -> knee -> ankle -> metatarsal -> toe
      95.0,  420.0, 410.0, 60.0,  130.0};  // the same on the right
  // Joint names are those of the MMM model KIT-ML uses (root, BP, BT, BLN, BUN, LS, LE, LW, RS, RE,
  // RW, LH, LK, LA, LMrot, LF, RH, RK, RA, RMrot, RF), spelt out.
  // The reference's role labels for KIT are mirrored against the MMM names (it calls joint 11,
  // LH, the right hip, and feet 14/15 the right foot); the format depends on the roles, so they are
  // kept as the reference has them.
  return make_skeleton("kit",
                       {"root",        "pelvis",           "torso",           "lower_neck",  "upper_neck",  "left_shoulder",
                        "left_elbow",  "left_wrist",       "right_shoulder",  "right_elbow", "right_wrist", "left_hip",
                        "left_knee",   "left_ankle",       "left_metatarsal", "left_toe",    "right_hip",   "right_knee",
                        "right_ankle", "right_metatarsal", "right_toe"},
                       {{0, 11, 12, 13, 14, 15}, {0, 16, 17, 18, 19, 20}, {0, 1, 2, 3, 4}, {3, 5, 6, 7}, {3, 8, 9, 10}},
                       {{0, 0, 0},  {0, 1, 0},  {0, 1, 0},  {0, 1, 0},  {0, 1, 0},  {1, 0, 0},  {0, -1, 0},
                        {0, -1, 0}, {-1, 0, 0}, {0, -1, 0}, {0, -1, 0}, {1, 0, 0},  {0, -1, 0}, {0, -1, 0},
                        {0, 0, 1},  {0, 0, 1},  {-1, 0, 0}, {0, -1, 0}, {0, -1, 0}, {0, 0, 1},  {0, 0, 1}},
                       lengths, Roles{{11, 16, 5, 8}, {17, 18}, {19, 20}, {14, 15}, 0.05, 12.5});
}

}  // namespace

FeatureLayout::FeatureLayout(int joint_count)
    : joints(joint_count),
      rotations(ric + 3 * (joint_count - 1)),
      velocities(rotations + 6 * (joint_count - 1)),
      contacts(velocities + 3 * joint_count),
      dim(contacts + kContactChannels) {}

const Skeleton& humanml3d_skeleton() {
  static const Skeleton skeleton = build_humanml3d();
  return skeleton;
}

const Skeleton& kit_skeleton() {
  static const Skeleton skeleton = build_kit();
  return skeleton;
}

std::vector<std::string> skeleton_names() { return {"humanml3d", "kit"}; }

const Skeleton& skeleton_by_name(const std::string& name) {
  if (name == "humanml3d") return humanml3d_skeleton();
  if (name == "kit") return kit_skeleton();
  std::string known;
  for (const auto& n : skeleton_names()) known += (known.empty() ? "'" : ", '") + n + "'";
  throw std::invalid_argument("unknown skeleton '" + name + "': known skeletons are " + known);
}

}  // namespace flowmotion
