"""Reading joints back off an armature (addon/flowmotion_blender/rig_pose.py: numpy only, no bpy).

Motions go onto rigs of other proportions with retarget.retarget(), are posed with an independent
forward kinematics written here after Blender's pose formula, and come back with rig_pose.rig_joints().
"""

import os

import numpy as np
import pytest

from test_retarget import addon_module, pose_rig  # pose_rig: Blender's pose formula, every frame at once

bone_mapping, retarget, rig_pose = (addon_module(n) for n in ("bone_mapping", "retarget", "rig_pose"))

NAMES = ("pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
         "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
         "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist")
PARENTS = (-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19)
SKELETON = bone_mapping.SourceSkeleton(NAMES, PARENTS, ("left_ankle", "left_foot", "right_ankle", "right_foot"))
IDENTITY_MAPPING = {name: name for name in NAMES}
# Rigs are built Z up (Blender's way); the source is Y up.
TO_Z_UP = retarget.Y_UP_TO_Z_UP
# An FBX-like armature turned 90 degrees about X: its armature space is Y up.
FBX_ORIENTATION = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]).T @ TO_Z_UP


def rotation(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def other_body(arms_down_degrees=40.0):
    """A body unlike HumanML3D's (Y up): longer legs, a shorter spine, a wider pelvis and chest, arms
    lowered into an A-pose."""
    body = rig_pose.standard_body().copy()
    stretch = {"left_knee": 1.15, "right_knee": 1.15, "left_ankle": 1.1, "right_ankle": 1.1, "spine2": 0.8,
               "spine3": 1.3, "left_elbow": 0.9, "right_elbow": 0.9, "neck": 0.85, "left_foot": 1.2,
               "right_foot": 1.2}
    out = body.copy()
    for j in range(1, 22):
        offset = body[j] - body[PARENTS[j]]
        if NAMES[j] in ("left_hip", "right_hip", "left_collar", "right_collar"):
            offset = offset * np.array([1.4, 1.0, 0.8])
        if NAMES[j] in ("left_shoulder", "left_elbow", "left_wrist", "right_shoulder", "right_elbow",
                        "right_wrist"):
            sign = 1.0 if NAMES[j].startswith("left") else -1.0
            down = np.radians(arms_down_degrees)
            offset = np.linalg.norm(offset) * np.array([sign * np.cos(down), -np.sin(down), 0.0])
        out[j] = out[PARENTS[j]] + offset * stretch.get(NAMES[j], 1.0)
    out[:, 1] -= out[:, 1].min()
    return out


def make_rig(body_y_up, names=NAMES, seed=0, units=1.0, space=TO_Z_UP):
    """A rig shaped like body_y_up [22, 3], built in armature space space @ p * units: one bone per
    joint (random rolls), plus an undriven 'root' above the pelvis and an undriven 'upper_chest'
    between spine3 and its children, as real rigs have."""
    positions = body_y_up @ space.T * units
    up = space @ np.array([0.0, 1.0, 0.0])
    rng = np.random.default_rng(seed)
    bone_names, parents, heads, tails = ["root"], [-1], [np.zeros(3)], [up * 0.2 * units]
    index_of = {}
    for j in range(22):
        if j == 12:
            bone_names.append("upper_chest"), parents.append(index_of[9])
            heads.append(positions[9] + 0.3 * (positions[12] - positions[9])), tails.append(positions[12])
            index_of["upper_chest"] = len(bone_names) - 1
        parent = PARENTS[j]
        parent_bone = 0 if parent < 0 else index_of["upper_chest"] if parent == 9 else index_of[parent]
        child = SKELETON.primary_child(NAMES[j])
        if child is not None:
            tail = positions[NAMES.index(child)]
        else:
            along = positions[j] - positions[parent]
            tail = positions[j] + 0.3 * along
        bone_names.append(names[j]), parents.append(parent_bone), heads.append(positions[j]), tails.append(tail)
        index_of[j] = len(bone_names) - 1
    rests = []
    for head, tail in zip(heads, tails):
        y = (tail - head) / np.linalg.norm(tail - head)
        x = np.cross(y, [1.0, 0.0, 0.0] if abs(y[0]) < 0.9 else [0.0, 0.0, 1.0])
        x = rotation(y, rng.uniform(-np.pi, np.pi)) @ (x / np.linalg.norm(x))
        rests.append(np.stack([x, y, np.cross(x, y)], axis=1))
    return bone_mapping.TargetRig.create(bone_names, parents, heads, tails, rests)


def synthetic_motion(body, frames=30, seed=1):
    """Joints [F, 22, 3] (Y up) by forward kinematics of body [22, 3] from random local rotations: every
    joint's offset turns with its parent (rigid pelvis and chest, fixed bone lengths)."""
    rng = np.random.default_rng(seed)
    offsets = body - body[list(PARENTS)]
    axes, amplitude = rng.normal(size=(22, 3)), rng.uniform(0.2, 0.7, size=22)
    t = np.arange(frames) / 20.0
    joints = np.zeros((frames, 22, 3))
    for f in range(frames):
        world = [None] * 22
        for j in range(22):
            local = rotation(axes[j], amplitude[j] * np.sin(2.0 * t[f] + j))
            if j == 0:
                world[0] = rotation([0, 1, 0], 0.9 * t[f]) @ local
                joints[f, 0] = body[0] + np.array([0.4 * t[f], 0.03 * np.sin(5 * t[f]), 0.6 * t[f]])
            else:
                world[j] = world[PARENTS[j]] @ local
                joints[f, j] = joints[f, PARENTS[j]] + world[PARENTS[j]] @ offsets[j]
    return joints


@pytest.fixture
def clip(reference_data):
    return np.load(os.path.join(reference_data, "new_joints", "012314.npy")).astype(np.float64)


def round_trip(joints, rig, mapping=IDENTITY_MAPPING, orientation=TO_Z_UP, heads_only=False, **kwargs):
    result = retarget.retarget(joints, SKELETON, rig, mapping, orientation=orientation)
    poses = pose_rig(rig, result)
    if heads_only:
        pose, tails = poses[..., :3, 3], None
    else:
        pose, tails = poses, None
    back = rig_pose.rig_joints(rig, mapping, SKELETON, pose, tails, orientation=result.orientation,
                               scale=result.scale, offset=result.offset, **kwargs)
    return back, result, poses


def test_standard_body_is_the_reference_clips_body(clip):
    body = rig_pose.STANDARD_BODY
    lengths = np.linalg.norm(body[1:] - body[list(PARENTS[1:])], axis=-1)
    clip_lengths = np.linalg.norm(clip[:, 1:] - clip[:, list(PARENTS[1:])], axis=-1)
    np.testing.assert_allclose(lengths, clip_lengths.mean(0), atol=2e-5)
    # The rigid parts: every distance within the pelvis (0, 1, 2, 3) and the chest (9, 12, 13, 14).
    for part in ((0, 1, 2, 3), (9, 12, 13, 14)):
        for a in part:
            for b in part:
                want = np.linalg.norm(clip[:, a] - clip[:, b], axis=-1)
                assert abs(np.linalg.norm(body[a] - body[b]) - want.mean()) < 2e-5, (NAMES[a], NAMES[b])
    assert body[:, 1].min() == 0.0 and body[15, 1] > 1.4  # standing, head at the top
    assert rig_pose.standard_body(NAMES[::-1])[0].tolist() == body[-1].tolist()
    with pytest.raises(ValueError, match="22 joints"):
        rig_pose.standard_body(NAMES[:-1])


@pytest.mark.parametrize("heads_only", [False, True])
def test_reference_clip_comes_back_off_a_rig_of_other_proportions(clip, heads_only):
    rig = make_rig(other_body())
    back, result, _ = round_trip(clip, rig, heads_only=heads_only)
    error = np.linalg.norm(back - clip, axis=-1)
    assert error.max() < 1e-4, error.max()
    # The rig's own heads are far from the clip (its proportions are its own): the check can fail.
    posed = pose_rig(rig, result)[:, [rig.index(n) for n in NAMES]][..., :3, 3]
    naive = (posed - result.offset) @ result.orientation / result.scale
    assert np.linalg.norm(naive - clip, axis=-1).max() > 0.05


def test_round_trip_on_a_y_up_rig_in_centimetres_with_its_own_bone_names(clip):
    names = tuple("mixamorig:" + n.title().replace("_", "") for n in NAMES)
    rig = make_rig(other_body(), names=names, units=100.0, space=FBX_ORIENTATION)
    mapping = dict(zip(NAMES, names))
    back, result, _ = round_trip(clip, rig, mapping, orientation=FBX_ORIENTATION)
    assert 90.0 < result.scale < 120.0
    assert np.linalg.norm(back - clip, axis=-1).max() < 1e-4


def test_a_motion_of_another_body_needs_that_body():
    body = other_body(arms_down_degrees=0.0)
    joints = synthetic_motion(body)
    rig = make_rig(rig_pose.standard_body(), seed=3)
    back, _, _ = round_trip(joints, rig, body=joints[0])
    assert np.linalg.norm(back - joints, axis=-1).max() < 1e-6
    # With the standard body the bones keep their directions but take the standard lengths.
    standard, _, _ = round_trip(joints, rig)
    assert np.linalg.norm(standard - joints, axis=-1).max() > 0.02
    lengths = np.linalg.norm(standard[:, 1:] - standard[:, list(PARENTS[1:])], axis=-1)
    body_lengths = np.linalg.norm(rig_pose.STANDARD_BODY[1:] - rig_pose.STANDARD_BODY[list(PARENTS[1:])], axis=-1)
    np.testing.assert_allclose(lengths, np.broadcast_to(body_lengths, lengths.shape), atol=1e-9)
    for joint, child in (("left_knee", "left_ankle"), ("right_elbow", "right_wrist"), ("spine1", "spine2")):
        i, c = NAMES.index(joint), NAMES.index(child)
        got, want = standard[:, c] - standard[:, i], joints[:, c] - joints[:, i]
        cos = np.sum(got * want, -1) / np.linalg.norm(got, axis=-1) / np.linalg.norm(want, axis=-1)
        assert cos.min() > 1.0 - 1e-9


def test_default_scale_is_retargets_and_a_missing_offset_only_shifts_the_motion(clip):
    rig = make_rig(other_body())
    result = retarget.retarget(clip, SKELETON, rig, IDENTITY_MAPPING)
    poses = pose_rig(rig, result)
    back = rig_pose.rig_joints(rig, IDENTITY_MAPPING, SKELETON, poses)
    shift = result.offset @ result.orientation / result.scale
    np.testing.assert_allclose(back, clip + shift, atol=2e-4)
    # One frame without the frames axis.
    one = rig_pose.rig_joints(rig, IDENTITY_MAPPING, SKELETON, poses[7], scale=result.scale, offset=result.offset)
    assert one.shape == (1, 22, 3)
    np.testing.assert_allclose(one[0], clip[7], atol=1e-4)


def test_rest_pose_is_the_body_in_the_rigs_rest_directions():
    body = other_body()
    rig = make_rig(body)
    rest = rig_pose.rig_joints(rig, IDENTITY_MAPPING, SKELETON, rig.heads, rig.tails)[0]
    standard = rig_pose.STANDARD_BODY
    for j in range(1, 22):
        got, want = rest[j] - rest[PARENTS[j]], standard[j] - standard[PARENTS[j]]
        assert abs(np.linalg.norm(got) - np.linalg.norm(want)) < 1e-9, NAMES[j]
    # Limbs point where the rig's do (arms in its A-pose).
    for joint, child in (("left_shoulder", "left_elbow"), ("right_knee", "right_ankle")):
        i, c = NAMES.index(joint), NAMES.index(child)
        got, want = rest[c] - rest[i], body[c] - body[i]
        assert np.dot(got, want) / np.linalg.norm(got) / np.linalg.norm(want) > 1.0 - 1e-9


def test_unmapped_toes_come_back_exactly_from_the_ankle_bones_tails(clip):
    rig = make_rig(other_body())
    mapping = {j: b for j, b in IDENTITY_MAPPING.items() if j not in ("left_foot", "right_foot")}
    back, _, _ = round_trip(clip, rig, mapping)
    assert np.linalg.norm(back - clip, axis=-1).max() < 1e-4
    with pytest.raises(ValueError, match="left_foot has no bone.*tail of bone left_ankle"):
        round_trip(clip, rig, mapping, heads_only=True)


# What a rig without these bones cannot show comes back as the body has it (errors on the reference
# clip, measured: collars 2 cm and shoulders 11-13 cm, as its collars swing through up to 56 degrees;
# spine2 2.8 cm and the joints above it 1 cm; neck 7.3 cm, head and arms 4.2 cm); the rest is exact.
LEGS = ("pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_ankle", "left_foot", "right_foot")


@pytest.mark.parametrize("unmapped, exact, tolerance", [
    (("left_collar", "right_collar"), LEGS + ("spine2", "spine3", "neck", "head"), 0.15),
    (("spine2",), LEGS, 0.04),
    (("neck",), LEGS + ("spine2", "spine3"), 0.10),
])
def test_unmapped_joints_turn_with_their_mapped_ancestor(clip, unmapped, exact, tolerance):
    rig = make_rig(other_body())
    mapping = {j: b for j, b in IDENTITY_MAPPING.items() if j not in unmapped}
    back, _, _ = round_trip(clip, rig, mapping)
    error = np.linalg.norm(back - clip, axis=-1)
    assert error[:, [NAMES.index(j) for j in exact]].max() < 1e-4
    assert error.max() < tolerance, error.max(axis=0)
    # Bone lengths stay the body's, including those of the filled-in joints.
    lengths = np.linalg.norm(back[:, 1:] - back[:, list(PARENTS[1:])], axis=-1)
    body = rig_pose.STANDARD_BODY
    body_lengths = np.linalg.norm(body[1:] - body[list(PARENTS[1:])], axis=-1)
    np.testing.assert_allclose(lengths, np.broadcast_to(body_lengths, lengths.shape), atol=1e-5)


def test_bad_inputs_say_what_is_wrong(clip):
    rig = make_rig(other_body())
    with pytest.raises(ValueError, match="pose must be"):
        rig_pose.rig_joints(rig, IDENTITY_MAPPING, SKELETON, np.zeros((3, 5, 3)))
    with pytest.raises(ValueError, match=r"body must be \[22, 3\]"):
        rig_pose.rig_joints(rig, IDENTITY_MAPPING, SKELETON, rig.heads, body=np.zeros((21, 3)))
    with pytest.raises(bone_mapping.MappingError, match="left_knee"):
        rig_pose.rig_joints(rig, {j: b for j, b in IDENTITY_MAPPING.items() if j != "left_knee"}, SKELETON,
                            rig.heads)
