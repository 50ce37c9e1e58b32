"""The add-on's retargeting maths (addon/flowmotion_blender/retarget.py,
bone_mapping.py and foot_lock.py: numpy only, no bpy).

The expected values come from an independent forward kinematics written here after Blender's pose
formula, from motions built with known rotations, and from closed forms (scale ratios, resampled times).
"""

import importlib
import os
import sys
import types

import numpy as np
import pytest

# The add-on's pure modules as a package of their own, without its __init__ (which imports bpy), so
# that their relative imports work.
_PACKAGE = "flowmotion_blender_pure"
if _PACKAGE not in sys.modules:
    _package = types.ModuleType(_PACKAGE)
    _package.__path__ = [os.path.join(os.path.dirname(__file__), "..", "..", "addon", "flowmotion_blender")]
    sys.modules[_PACKAGE] = _package


def addon_module(name: str):
    """One of the add-on's pure modules (retarget, bone_mapping, foot_lock, rig_pose, ...)."""
    return importlib.import_module(f"{_PACKAGE}.{name}")


retarget, bone_mapping, foot_lock = (addon_module(n) for n in ("retarget", "bone_mapping", "foot_lock"))

# The HumanML3D skeleton as the spec page states it (joint names, kinematic chains, bone lengths).
NAMES = ("pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
         "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
         "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist")
CHAINS = ([0, 2, 5, 8, 11], [0, 1, 4, 7, 10], [0, 3, 6, 9, 12, 15], [9, 14, 17, 19, 21], [9, 13, 16, 18, 20])
LENGTHS = (0, 0.10307, 0.10988, 0.13157, 0.39362, 0.39019, 0.14319, 0.43243, 0.42564, 0.05736, 0.14338,
           0.14942, 0.21936, 0.13749, 0.14338, 0.10304, 0.13161, 0.12298, 0.25684, 0.26309, 0.26601, 0.26988)
PARENTS = [-1] * 22
for _chain in CHAINS:
    for _a, _b in zip(_chain, _chain[1:]):
        PARENTS[_b] = _a
CONTACT_JOINTS = ("left_ankle", "left_foot", "right_ankle", "right_foot")  # feature order
SKELETON = bone_mapping.SourceSkeleton(NAMES, tuple(PARENTS), CONTACT_JOINTS)
IDENTITY_MAPPING = {name: name for name in NAMES}
PRIMARY_CHILD = {0: 3, 9: 12, **{a: b for chain in CHAINS for a, b in zip(chain[1:], chain[2:])}}
PRIMARY_CHILD.update({1: 4, 2: 5, 13: 16, 14: 17})

X, Y, Z = np.eye(3)


def rotation(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def rest_directions(arms):
    """Unit rest directions (Z up, facing -Y, left +X) of joints 1..21 from their parents."""
    d = {1: X, 2: -X, 3: Z, 4: -Z, 5: -Z, 6: Z, 7: -Z, 8: -Z, 9: Z, 10: -Y, 11: -Y, 12: Z, 13: X, 14: -X,
         15: Z}
    down = np.radians({"T": 0.0, "A": 45.0, "down": 90.0}[arms])
    for left, right in ((16, 17), (18, 19), (20, 21)):
        d[left] = np.array([np.cos(down), 0.0, -np.sin(down)])
        d[right] = np.array([-np.cos(down), 0.0, -np.sin(down)])
    return d


def rest_positions(arms, lengths=LENGTHS, pelvis_height=0.95):
    p = np.zeros((22, 3))
    p[0] = (0, 0, pelvis_height)
    directions = rest_directions(arms)
    for j in range(1, 22):
        p[j] = p[PARENTS[j]] + directions[j] * lengths[j]
    return p


def make_rig(positions, names=NAMES, seed=0, extra_root=True):
    """A rig with one bone per joint (head at the joint, pointing at its primary child, random rolls),
    plus an undriven 'root' bone above the pelvis and an undriven bone between spine3 and neck."""
    rng = np.random.default_rng(seed)
    bone_names, parents, heads, tails = [], [], [], []
    index_of = {}
    if extra_root:
        bone_names.append("root"), parents.append(-1), heads.append(np.zeros(3)), tails.append(Z * 0.2)
    for j in range(22):
        if j == 12:
            # Undriven "upper chest" bone: spine3's children hang below it.
            bone_names.append("upper_chest"), parents.append(index_of[9])
            heads.append(positions[9] + 0.3 * (positions[12] - positions[9]))
            tails.append(positions[12])
            index_of["upper_chest"] = len(bone_names) - 1
        parent = PARENTS[j]
        if parent < 0:
            parent_bone = 0 if extra_root else -1
        elif parent == 9:
            parent_bone = index_of["upper_chest"]
        else:
            parent_bone = index_of[parent]
        child = PRIMARY_CHILD.get(j)
        if child is not None:
            tail = positions[child]
        else:
            along = positions[j] - positions[PARENTS[j]]
            tail = positions[j] + 0.08 * along / max(np.linalg.norm(along), 1e-9)
        bone_names.append(names[j]), parents.append(parent_bone), heads.append(positions[j]), tails.append(tail)
        index_of[j] = len(bone_names) - 1
    rests = []
    for head, tail in zip(heads, tails):
        y = (tail - head) / np.linalg.norm(tail - head)
        helper = X if abs(y[0]) < 0.9 else Z
        x = np.cross(y, helper)
        x /= np.linalg.norm(x)
        x = rotation(y, rng.uniform(-np.pi, np.pi)) @ x
        rests.append(np.stack([x, y, np.cross(x, y)], axis=1))
    return bone_mapping.TargetRig.create(bone_names, parents, heads, tails, rests)


def quaternion_matrices(q):
    """[..., 4] (w x y z) -> [..., 3, 3]."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def pose_rig(rig, result):
    """Blender's formula pose(b) = pose(parent) rest(parent)^-1 rest(b) basis(b), 4x4 matrices, every
    frame at once -> armature-space pose matrices [F, B, 4, 4]."""
    frames = result.frame_count
    driven = {name: i for i, name in enumerate(result.bone_names)}
    rests = np.tile(np.eye(4), (len(rig.bone_names), 1, 1))
    rests[:, :3, :3], rests[:, :3, 3] = rig.rest_rotations, rig.heads
    poses = np.zeros((frames, len(rig.bone_names), 4, 4))
    for b in sorted(range(len(rig.bone_names)), key=rig.depth):
        basis = np.tile(np.eye(4), (frames, 1, 1))
        name = rig.bone_names[b]
        if name in driven:
            basis[:, :3, :3] = quaternion_matrices(result.rotations[:, driven[name]])
        if name == result.root_bone:
            basis[:, :3, 3] = result.root_locations
        parent = rig.parents[b]
        local = rests[b] @ basis
        poses[:, b] = local if parent < 0 else poses[:, parent] @ np.linalg.inv(rests[parent]) @ local
    return poses


def posed_joints(rig, result, names=NAMES):
    """World heads of the bones mapped to each joint, every frame -> [F, 22, 3]."""
    bone = [rig.index(result.mapping[n]) for n in names]
    return pose_rig(rig, result)[:, bone][..., :3, 3]


def synthetic_motion(frames=24, arms="down", collar_motion=False, seed=1):
    """HumanML3D-style joints [F, 22, 3] (Y up, metres) made by forward kinematics from known local
    rotations; each joint's offset is turned by its parent's world rotation (rigid pelvis and chest)."""
    rng = np.random.default_rng(seed)
    to_y_up = retarget.Y_UP_TO_Z_UP.T
    rest = rest_positions(arms) @ to_y_up.T
    offsets = rest - rest[PARENTS].copy()
    offsets[0] = rest[0]
    t = np.arange(frames) / 20.0
    axes = rng.normal(size=(22, 3))
    amplitude = rng.uniform(0.2, 0.6, size=22)
    if not collar_motion:
        amplitude[[13, 14]] = 0.0
    joints = np.zeros((frames, 22, 3))
    for f in range(frames):
        world = [None] * 22
        for j in range(22):
            local = rotation(axes[j], amplitude[j] * np.sin(2.0 * t[f] + j))
            if j == 0:
                world[0] = rotation(Y, 0.8 * t[f]) @ local
                joints[f, 0] = offsets[0] + np.array([0.3 * t[f], 0.02 * np.sin(5 * t[f]), 0.5 * t[f]])
            else:
                world[j] = world[PARENTS[j]] @ local
                joints[f, j] = joints[f, PARENTS[j]] + world[PARENTS[j]] @ offsets[j]
    return joints


def expected_positions(result, joints):
    return (joints @ result.orientation.T) * result.scale + result.offset


# ---------------------------------------------------------------------------------------------------
# Mapping detection

SIDED = {"hip": 1, "knee": 4, "ankle": 7, "foot": 10, "collar": 13, "shoulder": 16, "elbow": 18, "wrist": 20}


def expected(pairs):
    return {joint: bone for joint, bone in pairs}


def sided(table, left, right):
    """{stem: base} -> [(left joint, name), (right joint, name)] with the side written by left/right."""
    out = []
    for stem, base in table.items():
        out.append((f"left_{stem}", left(base)))
        out.append((f"right_{stem}", right(base)))
    return out


RIGIFY_CENTRE = [("pelvis", "spine"), ("spine1", "spine.001"), ("spine2", "spine.002"),
                 ("spine3", "spine.003"), ("neck", "spine.004"), ("head", "spine.006")]
RIGIFY_SIDED = {"hip": "thigh", "knee": "shin", "ankle": "foot", "foot": "toe", "collar": "shoulder",
                "shoulder": "upper_arm", "elbow": "forearm", "wrist": "hand"}
MIXAMO_CENTRE = [("pelvis", "Hips"), ("spine1", "Spine"), ("spine2", "Spine1"), ("spine3", "Spine2"),
                 ("neck", "Neck"), ("head", "Head")]
MIXAMO_SIDED = {"hip": "UpLeg", "knee": "Leg", "ankle": "Foot", "foot": "ToeBase", "collar": "Shoulder",
                "shoulder": "Arm", "elbow": "ForeArm", "wrist": "Hand"}
SMPL_CENTRE = [("pelvis", "Pelvis"), ("spine1", "Spine1"), ("spine2", "Spine2"), ("spine3", "Spine3"),
               ("neck", "Neck"), ("head", "Head")]
SMPL_SIDED = {stem: stem.capitalize() for stem in SIDED}

RIGIFY_BONES = RIGIFY_CENTRE + sided(RIGIFY_SIDED, "{}.L".format, "{}.R".format)
MIXAMO_BONES = MIXAMO_CENTRE + sided(MIXAMO_SIDED, "Left{}".format, "Right{}".format)
SMPL_BONES = SMPL_CENTRE + sided(SMPL_SIDED, "L_{}".format, "R_{}".format)
CONVENTIONS = {
    "rigify metarig": ("RIGIFY", RIGIFY_BONES, []),
    "rigify ORG": ("RIGIFY", [(j, "ORG-" + b) for j, b in RIGIFY_BONES],
                   ["DEF-spine", "DEF-thigh.L", "DEF-thigh.L.001", "MCH-thigh_ik.L", "spine.005"]),
    "rigify DEF": ("RIGIFY", [(j, "DEF-" + b) for j, b in RIGIFY_BONES],
                   ["DEF-thigh.L.001", "DEF-upper_arm.R.001", "DEF-spine.005", "root", "torso"]),
    "mixamo": ("MIXAMO", [(j, "mixamorig:" + b) for j, b in MIXAMO_BONES],
               ["mixamorig:LeftHandIndex1", "mixamorig:HeadTop_End"]),
    "smpl L_": ("SMPL", SMPL_BONES, []),
    "smpl add-on": ("SMPL", [(j, "m_avg_" + b) for j, b in SMPL_BONES],
                    ["m_avg_root", "m_avg_L_Hand"]),
    "smpl-x snake case": ("SMPL", [(j, j) for j in NAMES], ["jaw", "left_eye_smplhf"]),
    "_l/_r": ("SMPL", [(j, b.lower()) for j, b in SMPL_CENTRE]
              + sided({s: s for s in SIDED}, "{}_l".format, "{}_r".format), []),
    "Left/Right words": ("MIXAMO", MIXAMO_CENTRE + sided(MIXAMO_SIDED, "Left_{}".format, "Right_{}".format), []),
}


@pytest.mark.parametrize("convention", sorted(CONVENTIONS))
def test_auto_mapping_detects_each_naming_convention(convention):
    preset, pairs, distractors = CONVENTIONS[convention]
    names = [bone for _, bone in pairs] + distractors
    used, mapping = bone_mapping.detect_mapping(list(reversed(names)), SKELETON)
    assert used == preset
    assert mapping == expected(pairs)


def test_rigify_prefers_metarig_names_over_org_and_def_copies():
    _, mapping = bone_mapping.detect_mapping(["DEF-thigh.L", "ORG-thigh.L", "thigh.L"], SKELETON, "RIGIFY")
    assert mapping["left_hip"] == "thigh.L"
    _, mapping = bone_mapping.detect_mapping(["DEF-thigh.L", "ORG-thigh.L"], SKELETON, "RIGIFY")
    assert mapping["left_hip"] == "ORG-thigh.L"


def test_user_override_replaces_and_removes_bones():
    names = [b for _, b in RIGIFY_CENTRE + sided(RIGIFY_SIDED, "{}.L".format, "{}.R".format)] + ["neck_fix"]
    _, mapping = bone_mapping.detect_mapping(names, SKELETON, overrides={"neck": "neck_fix", "left_foot": None})
    assert mapping["neck"] == "neck_fix" and "left_foot" not in mapping
    _, custom = bone_mapping.detect_mapping(names, SKELETON, "CUSTOM", overrides={"pelvis": "spine"})
    assert custom == {"pelvis": "spine"}
    with pytest.raises(bone_mapping.MappingError, match="unknown source joint 'tail'"):
        bone_mapping.detect_mapping(names, SKELETON, overrides={"tail": "spine"})


def test_mapping_that_leaves_required_joints_unmapped_names_them():
    rig = make_rig(rest_positions("T"))
    mapping = dict(IDENTITY_MAPPING)
    del mapping["left_knee"], mapping["right_wrist"], mapping["spine2"]
    with pytest.raises(bone_mapping.MappingError, match=r"required joints unmapped: left_knee, right_wrist \("):
        retarget.retarget(synthetic_motion(4), SKELETON, rig, mapping)


def test_mapping_errors_name_missing_bones_shared_bones_and_broken_hierarchy():
    rig = make_rig(rest_positions("T"))
    with pytest.raises(bone_mapping.MappingError, match="does not have: shin_typo \\(for left_knee\\)"):
        bone_mapping.validate_mapping({**IDENTITY_MAPPING, "left_knee": "shin_typo"}, SKELETON, rig)
    with pytest.raises(bone_mapping.MappingError,
                       match=r"one bone cannot follow two joints: left_elbow \(left_elbow and right_elbow\)"):
        bone_mapping.validate_mapping({**IDENTITY_MAPPING, "right_elbow": "left_elbow"}, SKELETON, rig)
    with pytest.raises(bone_mapping.MappingError,
                       match="bone right_knee \\(for left_knee\\) is not below bone left_hip"):
        bone_mapping.validate_mapping({**IDENTITY_MAPPING, "left_knee": "right_knee", "right_knee": "left_knee"},
                                      SKELETON, rig)


# ---------------------------------------------------------------------------------------------------
# Rotations


@pytest.mark.parametrize("arms", ["T", "A"])
def test_bones_follow_the_source_from_t_and_a_pose_rests(arms):
    joints = synthetic_motion(16)
    rig = make_rig(rest_positions(arms), seed=3)
    result = retarget.retarget(joints, SKELETON, rig, IDENTITY_MAPPING)
    assert result.scale == pytest.approx(1.0, abs=1e-4)  # same legs: no scaling
    # Same bone lengths and rigid pelvis and chest in both: every joint lands exactly.
    np.testing.assert_allclose(posed_joints(rig, result), expected_positions(result, joints), atol=1e-4)


def test_t_and_a_pose_rigs_end_in_the_same_pose():
    joints = synthetic_motion(8)
    rig_t, rig_a = make_rig(rest_positions("T"), seed=4), make_rig(rest_positions("A"), seed=4)
    result_t = retarget.retarget(joints, SKELETON, rig_t, IDENTITY_MAPPING)
    result_a = retarget.retarget(joints, SKELETON, rig_a, IDENTITY_MAPPING)
    np.testing.assert_allclose(posed_joints(rig_t, result_t), posed_joints(rig_a, result_a), atol=1e-6)


def test_bones_point_along_the_source_bones_on_other_proportions(reference_data):
    joints = np.load(os.path.join(reference_data, "new_joints", "012314.npy"))
    lengths = np.array(LENGTHS) * np.random.default_rng(5).uniform(0.8, 1.3, size=22)
    rig = make_rig(rest_positions("A", lengths=lengths, pelvis_height=1.1), seed=6)
    result = retarget.retarget(joints, SKELETON, rig, IDENTITY_MAPPING)
    posed = posed_joints(rig, result)
    source = joints @ result.orientation.T
    for joint, child in PRIMARY_CHILD.items():
        got = posed[:, child] - posed[:, joint]
        want = source[:, child] - source[:, joint]
        cos = np.sum(got * want, -1) / np.linalg.norm(got, axis=-1) / np.linalg.norm(want, axis=-1)
        assert np.degrees(np.arccos(np.clip(cos.min(), -1, 1))) < 0.01, NAMES[joint]


def world_delta(rig, result, bone, frame=0):
    pose = pose_rig(rig, result)[frame, rig.index(bone), :3, :3]
    return pose @ rig.rest_rotations[rig.index(bone)].T


def test_twist_comes_from_the_hip_and_shoulder_lines():
    # A standing pose whose upper body (spine3 and above) is turned 40 degrees about the vertical and
    # whose whole body is turned a further 30 degrees: the pelvis turns 30, spine1 half-way (50), the chest 70.
    rest = rest_positions("T")
    upper = [9, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21]
    pose = rest.copy()
    pose[upper] = (pose[upper] - rest[9]) @ rotation(Z, np.radians(40)).T + rest[9]
    pose = (pose - rest[0]) @ rotation(Z, np.radians(30)).T + rest[0]
    joints = (pose @ retarget.Y_UP_TO_Z_UP)[None]
    rig = make_rig(rest, seed=7)
    result = retarget.retarget(joints, SKELETON, rig, IDENTITY_MAPPING)
    for bone, degrees in (("pelvis", 30), ("spine1", 50), ("spine3", 70), ("neck", 70), ("head", 70)):
        np.testing.assert_allclose(world_delta(rig, result, bone), rotation(Z, np.radians(degrees)), atol=1e-6,
                                   err_msg=bone)


def test_feet_turn_towards_their_toes():
    rest = rest_positions("T")
    pose = rest.copy()
    # The left foot points 35 degrees outwards (about the vertical at the ankle).
    pose[10] = rest[7] + rotation(Z, np.radians(35)) @ (rest[10] - rest[7])
    rig = make_rig(rest, seed=8)
    result = retarget.retarget((pose @ retarget.Y_UP_TO_Z_UP)[None], SKELETON, rig, IDENTITY_MAPPING)
    np.testing.assert_allclose(world_delta(rig, result, "left_ankle"), rotation(Z, np.radians(35)), atol=1e-6)
    np.testing.assert_allclose(world_delta(rig, result, "left_foot"), rotation(Z, np.radians(35)), atol=1e-6)


def test_rotations_are_continuous_unit_quaternions():
    result = retarget.retarget(synthetic_motion(40), SKELETON, make_rig(rest_positions("T")), IDENTITY_MAPPING)
    np.testing.assert_allclose(np.linalg.norm(result.rotations, axis=-1), 1.0, atol=1e-9)
    assert np.all(np.sum(result.rotations[1:] * result.rotations[:-1], axis=-1) > 0.0)


# ---------------------------------------------------------------------------------------------------
# Root motion, scaling, resampling


def test_root_translation_scales_with_the_ratio_of_leg_lengths():
    joints = synthetic_motion(12)
    legs = np.array(LENGTHS)
    legs[[4, 5, 7, 8]] *= 1.5
    rig = make_rig(rest_positions("T", lengths=legs, pelvis_height=1.35))
    result = retarget.retarget(joints * 0.5, SKELETON, rig, IDENTITY_MAPPING)
    thigh_shin = (LENGTHS[4] + LENGTHS[7] + LENGTHS[5] + LENGTHS[8]) / 2
    assert result.scale == pytest.approx(1.5 * thigh_shin / (0.5 * thigh_shin), rel=1e-4)
    posed = posed_joints(rig, result)
    hips = posed[:, [1, 2]].mean(axis=1)
    source_hips = (joints[:, [1, 2]].mean(axis=1) * 0.5) @ result.orientation.T
    np.testing.assert_allclose(hips - hips[0], (source_hips - source_hips[0]) * 3.0, atol=1e-4)
    # Heights are kept from the floor; the path starts under the armature's own hips.
    np.testing.assert_allclose(hips[:, 2], source_hips[:, 2] * 3.0, atol=1e-4)
    np.testing.assert_allclose(hips[0, :2], rig.heads[[rig.index("left_hip"), rig.index("right_hip")]].mean(0)[:2],
                               atol=1e-4)


def test_in_place_keeps_the_hips_over_the_rest_position():
    joints = synthetic_motion(12)
    rig = make_rig(rest_positions("T"))
    result = retarget.retarget(joints, SKELETON, rig, IDENTITY_MAPPING, in_place=True)
    hips = posed_joints(rig, result)[:, [1, 2]].mean(axis=1)
    np.testing.assert_allclose(hips[:, :2], np.broadcast_to(hips[0, :2], hips[:, :2].shape), atol=1e-9)
    assert np.ptp(hips[:, 2]) > 0.01


def test_resampling_to_the_scene_rate_keeps_times_and_duration():
    # A root sliding at 1 m/s along X for 0.95 s at 20 fps (20 frames) becomes 29 frames at 30 fps,
    # frame k at k/30 s.
    joints = np.repeat(rest_positions("T")[None] @ retarget.Y_UP_TO_Z_UP, 20, axis=0)
    joints += (np.arange(20) / 20.0)[:, None, None] * X
    rig = make_rig(rest_positions("T"))
    result = retarget.retarget(joints, SKELETON, rig, IDENTITY_MAPPING, fps=30.0)
    assert result.frame_count == 29 and result.fps == 30.0
    hips_x = posed_joints(rig, result)[:, [1, 2]].mean(axis=1)[:, 0]
    np.testing.assert_allclose(hips_x - hips_x[0], np.arange(29) / 30.0, atol=1e-9)
    sampled, contacts = retarget.resample(joints, np.eye(20, 4), 20.0, 24.0)
    assert sampled.shape == (23, 22, 3)
    np.testing.assert_allclose(sampled[6], joints[5])  # 6/24 s = 5/20 s
    # Contacts come from the nearest source frame: 1/24 s is nearest 1/20 s, 2/24 s nearest 2/20 s.
    assert contacts[1].tolist() == [0, 1, 0, 0] and contacts[2].tolist() == [0, 0, 1, 0]


# ---------------------------------------------------------------------------------------------------
# Foot lock


def sliding_feet_motion(frames=30):
    """Standing with bent knees; both feet slide 1 cm a frame forward while marked in contact on
    frames 5-19 (left) and 10-24 (right)."""
    rest = rest_positions("down")
    joints = np.repeat(rest[None], frames, axis=0)
    knee_bend = np.array([0.0, -0.05, 0.0])
    joints[:, [4, 5]] += knee_bend
    for ankle, toe, first, last in ((7, 10, 5, 19), (8, 11, 10, 24)):
        slide = np.clip(np.arange(frames) - first, 0, last - first)[:, None] * 0.01 * -Y
        joints[:, [ankle, toe]] += slide[:, None]
    contacts = np.zeros((frames, 4))
    contacts[5:20, 0:2] = 1
    contacts[10:25, 2:4] = 1
    return joints @ retarget.Y_UP_TO_Z_UP, contacts


def knee_flexion(points, side):
    """Knee flexion (degrees, 0 straight) of points [F, J, 3] on side 0 (left) or 1 (right)."""
    hip, knee, ankle = points[:, 1 + side], points[:, 4 + side], points[:, 7 + side]
    u, v = hip - knee, ankle - knee
    cos = np.sum(u * v, -1) / np.linalg.norm(u, axis=-1) / np.linalg.norm(v, axis=-1)
    return 180.0 - np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def check_posture_kept(locked, free):
    """The body above the legs exactly as without foot lock; knees within the lock's budget."""
    body = [0, 1, 2, 3, 6, 9, 12, 15, 16, 17, 18, 19, 20, 21]
    np.testing.assert_allclose(locked[:, body], free[:, body], atol=1e-9)
    for side in (0, 1):
        change = np.abs(knee_flexion(locked, side) - knee_flexion(free, side)).max()
        assert change < foot_lock.KNEE_BUDGET_DEGREES + 1e-6


def test_foot_lock_keeps_planted_feet_still_and_the_body_its_posture():
    joints, contacts = sliding_feet_motion()
    rig = make_rig(rest_positions("T"))
    free = posed_joints(rig, retarget.retarget(joints, SKELETON, rig, IDENTITY_MAPPING))
    locked_result = retarget.retarget(joints, SKELETON, rig, IDENTITY_MAPPING, contacts=contacts, foot_lock=True)
    locked = posed_joints(rig, locked_result)
    for column, joint in enumerate((7, 10, 8, 11)):
        frames = np.flatnonzero(contacts[:, column])
        assert np.ptp(free[frames, joint], axis=0).max() > 0.1
        # Planted, a foot keeps its place on the ground; only its height gives where the leg cannot reach.
        assert np.abs(locked[frames, joint, :2] - locked[frames[0], joint, :2]).max() < 1e-4, NAMES[joint]
        assert np.abs(locked[frames, joint, 2] - locked[frames[0], joint, 2]).max() < 0.01, NAMES[joint]
    check_posture_kept(locked, free)
    # Away from contacts (and the blend around them) the feet follow the motion.
    np.testing.assert_allclose(locked[:2, [7, 8]], free[:2, [7, 8]], atol=1e-9)


def test_foot_lock_on_the_reference_clip(reference_data):
    joints = np.load(os.path.join(reference_data, "new_joints", "012314.npy"))
    contacts = np.load(os.path.join(reference_data, "new_joint_vecs", "012314.npy"))[:, 259:263]
    rig = make_rig(rest_positions("A", pelvis_height=1.0))
    _, sampled = retarget.resample(joints, contacts, 20.0, 24.0)
    posed = [posed_joints(rig, retarget.retarget(joints, SKELETON, rig, IDENTITY_MAPPING, contacts=contacts,
                                                 foot_lock=lock, fps=24.0)) for lock in (True, False)]
    check_posture_kept(*posed)
    for column, joint in enumerate((7, 10, 8, 11)):
        slides = []
        for locked in posed:
            slide = 0.0
            for start, end in foot_lock.contact_runs(sampled[:, column]):
                ground = locked[start:end, joint, :2] - locked[start, joint, :2]
                slide = max(slide, np.linalg.norm(ground, axis=-1).max())
            slides.append(slide)
        # The clip's planted ankles skate 10-16 cm on this rig, its toes 5-21 cm.
        assert slides[1] > 0.05, NAMES[joint]
        assert slides[0] < (1e-4 if joint in (7, 8) else 0.3 * slides[1]), (NAMES[joint], slides)


def test_foot_lock_needs_contacts():
    with pytest.raises(ValueError, match="foot lock needs the motion's foot contacts"):
        retarget.retarget(synthetic_motion(4), SKELETON, make_rig(rest_positions("T")), IDENTITY_MAPPING,
                          foot_lock=True)
    with pytest.raises(ValueError, match=r"contacts must be \[4, 4\]"):
        retarget.retarget(synthetic_motion(4), SKELETON, make_rig(rest_positions("T")), IDENTITY_MAPPING,
                          contacts=np.zeros((3, 4)))
