"""Retargeting the reference clip onto real armatures inside Blender (Rigify metarigs, a Mixamo-named
rig turned like an FBX import, the preview skeleton): bones follow the source, feet stay planted, the
action has the expected curves and frames."""

import numpy as np
import pytest
import bpy
from mathutils import Matrix, Vector

import addon_support
from addon_support import addon, addon_zip, installed, model, skeleton, tiny_checkpoint  # noqa: F401  (fixtures)

# HumanML3D joint -> Mixamo bone (the names Mixamo's auto-rigger writes).
MIXAMO = {"pelvis": "Hips", "spine1": "Spine", "spine2": "Spine1", "spine3": "Spine2", "neck": "Neck",
          "head": "Head", "left_hip": "LeftUpLeg", "left_knee": "LeftLeg", "left_ankle": "LeftFoot",
          "left_foot": "LeftToeBase", "left_collar": "LeftShoulder", "left_shoulder": "LeftArm",
          "left_elbow": "LeftForeArm", "left_wrist": "LeftHand"}
MIXAMO.update({k.replace("left", "right"): v.replace("Left", "Right") for k, v in list(MIXAMO.items())
               if k.startswith("left")})
# Heads follow the source re-proportioned to the rig (proportioned_source) within this on every frame,
# on every rig (m); the issue asks for "a few centimetres".
POSITION_TOLERANCE = 0.01
# Bones point where the source bones point within this (degrees), on every rig.
DIRECTION_TOLERANCE = 0.5
FOOT_LOCK_TOLERANCE = 0.01
# Foot lock keeps the body's posture: knee and elbow flexion within this of the source's (degrees), the
# pelvis height's range within this many times the source's (both in the rig's proportions).
FLEXION_TOLERANCE = 5.0
PELVIS_RANGE_RATIO = 1.2


@pytest.fixture
def motion(reference_data):
    return addon_support.reference_motion(reference_data)


def world_heads(armature, bones, frames):
    """World positions of the bones' heads on each frame -> [F, len(bones), 3]."""
    scene = bpy.context.scene
    out = np.empty((len(frames), len(bones), 3))
    for i, frame in enumerate(frames):
        scene.frame_set(frame)
        world = armature.matrix_world
        out[i] = [tuple(world @ armature.pose.bones[b].head) for b in bones]
    return out


def source_in_world(armature, joints, action, fps):
    """The source joints resampled to fps and mapped as the action says (scale, offset), in world space."""
    from flowmotion_blender import api, retarget

    sampled, _ = retarget.resample(joints, None, addon_support.SOURCE_FPS, fps)
    local = sampled @ api.armature_orientation(armature).T * action["flowmotion_scale"] \
        + np.array(action["flowmotion_offset"])
    world = np.array(armature.matrix_world)
    return local @ world[:3, :3].T + world[:3, 3]


def rest_heads_in_world(armature, bones):
    world = np.array(armature.matrix_world)
    return np.array([tuple(armature.data.bones[b].head_local) for b in bones]) @ world[:3, :3].T + world[:3, 3]


def body_frames(up, across):
    """Orthonormal frames [..., 3, 3] of a body part: columns the up line, the across line made
    perpendicular to it, and their cross product."""
    up = up / np.linalg.norm(up, axis=-1, keepdims=True)
    across = across - np.sum(across * up, axis=-1, keepdims=True) * up
    across = across / np.linalg.norm(across, axis=-1, keepdims=True)
    return np.stack([up, across, np.cross(up, across)], axis=-1)


def proportioned_source(source, rest, joints, skeleton):
    """The source in the rig's proportions, built from the source joints and the rig's rest heads alone.
    The pelvis (pelvis and hips, about the hips' midpoint) and the chest (the joints hanging from spine3)
    are rigid: they keep the rig's rest shape and turn as the source's part turns (its up line: to the
    next spine joint; its across line: left minus right hip or collar). Every other source bone between
    mapped joints keeps its direction and takes the rig's rest length. The hips' midpoint follows the
    source's. source [F, len(joints), 3] (already scaled by the leg ratio) and rest [len(joints), 3],
    both in world space -> [F, len(joints), 3]."""
    column = {j: i for i, j in enumerate(joints)}
    names = list(skeleton.joint_names)

    def mapped_parent(joint):
        parent = skeleton.parents[names.index(joint)]
        while parent >= 0 and names[parent] not in column:
            parent = skeleton.parents[parent]
        return names[parent] if parent >= 0 else None

    out = np.empty_like(source)

    def place_rigid(members, up, across, rest_anchor, placed_anchor):
        """members turn with the part whose up and across lines are given as joint pairs (to, from)."""
        def line(points, pair):
            return points[..., column[pair[0]], :] - points[..., column[pair[1]], :]

        turn = body_frames(line(source, up), line(source, across)) @ body_frames(line(rest, up), line(rest, across)).T
        columns = [column[m] for m in members]
        out[:, columns] = placed_anchor[:, None] + np.einsum("fij,mj->fmi", turn, rest[columns] - rest_anchor)

    hips = [column["left_hip"], column["right_hip"]]
    place_rigid(["pelvis", "left_hip", "right_hip"], ("spine1", "pelvis"), ("left_hip", "right_hip"),
                rest[hips].mean(0), source[:, hips].mean(1))
    placed = {"pelvis", "left_hip", "right_hip"}
    for joint in sorted(joints, key=names.index):  # parents come first in HumanML3D's order
        if joint in placed:
            continue
        parent = mapped_parent(joint)
        i, p = column[joint], column[parent]
        if parent == "spine3":
            chest = [j for j in joints if mapped_parent(j) == "spine3"]
            place_rigid(chest, ("neck", "spine3"), ("left_collar", "right_collar"), rest[p], out[:, p])
            placed.update(chest)
            continue
        direction = source[:, i] - source[:, p]
        direction /= np.maximum(np.linalg.norm(direction, axis=-1, keepdims=True), 1e-9)
        out[:, i] = out[:, p] + np.linalg.norm(rest[i] - rest[p]) * direction
    return out


def primary_pairs(skeleton, mapping):
    from flowmotion_blender import bone_mapping

    source = bone_mapping.SourceSkeleton.of(skeleton)
    pairs = []
    for joint in mapping:
        child = source.primary_child(joint)
        if child in mapping:
            pairs.append((joint, child))
    return pairs


def check_follows(armature, skeleton, motion, fps=24.0):
    """Applies the motion and checks, on every frame, that the bones point along the source's bones and
    that their heads follow the source re-proportioned to the rig. -> (action, mapping)."""
    from flowmotion_blender import api

    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = int(fps), 1.0
    action = api.apply_motion(armature, motion.joints, start_frame=1, skeleton=skeleton)
    frames_count = addon_support.expected_frames(motion.joints.shape[0], fps)
    assert tuple(action.frame_range) == (1.0, float(frames_count))
    mapping = api.retarget_onto(armature, motion.joints[:2], skeleton=skeleton).mapping
    joints = list(mapping)
    bones = [mapping[j] for j in joints]
    heads = world_heads(armature, bones, range(1, frames_count + 1))
    names = list(skeleton.joint_names)
    source = source_in_world(armature, motion.joints, action, fps)[:, [names.index(j) for j in joints]]
    for joint, child in primary_pairs(skeleton, mapping):
        got = heads[:, joints.index(child)] - heads[:, joints.index(joint)]
        want = source[:, joints.index(child)] - source[:, joints.index(joint)]
        cos = np.sum(got * want, -1) / np.linalg.norm(got, axis=-1) / np.linalg.norm(want, axis=-1)
        assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < DIRECTION_TOLERANCE, (joint, child)
    hips = [joints.index("left_hip"), joints.index("right_hip")]
    np.testing.assert_allclose(heads[:, hips].mean(1), source[:, hips].mean(1), atol=2e-3)
    want = proportioned_source(source, rest_heads_in_world(armature, bones), joints, skeleton)
    error = np.linalg.norm(heads - want, axis=-1)
    worst = np.unravel_index(np.argmax(error), error.shape)
    uniform = np.linalg.norm(heads - source, axis=-1).max()
    print(f"\n{armature.name}: head error against the re-proportioned source: max {error.max() * 1000:.2f} mm "
          f"({joints[worst[1]]}, frame {worst[0] + 1}), mean {error.mean() * 1000:.3f} mm; against the "
          f"uniformly scaled source (not the rig's proportions) up to {uniform * 100:.1f} cm")
    assert error.max() < POSITION_TOLERANCE, (joints[worst[1]], worst[0] + 1)
    return action, mapping


def expect_curves(action, mapping, root_bone, frames):
    paths = {(c.data_path, c.array_index) for c in action.fcurves}
    for bone in mapping.values():
        for axis in range(4):
            assert (f'pose.bones["{bone}"].rotation_quaternion', axis) in paths
    for axis in range(3):
        assert (f'pose.bones["{root_bone}"].location', axis) in paths
    assert len(paths) == 4 * len(mapping) + 3
    assert all(len(c.keyframe_points) == frames for c in action.fcurves)


@pytest.mark.parametrize("metarig", ["armature_basic_human_metarig_add", "armature_human_metarig_add"])
def test_rigify_metarigs_follow_the_reference_clip(addon, skeleton, motion, metarig):
    addon_support.enable_rigify()
    getattr(bpy.ops.object, metarig)()
    armature = bpy.context.active_object
    action, mapping = check_follows(armature, skeleton, motion)
    assert mapping["pelvis"] == "spine" and mapping["left_shoulder"] == "upper_arm.L"
    expect_curves(action, mapping, "spine", addon_support.expected_frames(170, 24.0))


def build_mixamo_rig(skeleton, body):
    """A Mixamo-named armature with the shape of body [22, 3] (a standing frame, metres, Y up) but its
    arms lowered into an A-pose, built Y up in centimetres and turned 90 degrees about X at 1/100
    scale, as Mixamo's FBX files import."""
    from flowmotion_blender import bone_mapping

    names = list(skeleton.joint_names)
    source = bone_mapping.SourceSkeleton.of(skeleton)
    body = np.asarray(body, dtype=np.float64) * 100.0
    arm_down = np.radians(40.0)
    positions = body.copy()
    for side, sign in (("left", 1.0), ("right", -1.0)):
        for joint in ("shoulder", "elbow", "wrist"):
            j = names.index(f"{side}_{joint}")
            parent = skeleton.parents[j]
            length = np.linalg.norm(body[j] - body[parent])
            positions[j] = positions[parent] + length * np.array([sign * np.cos(arm_down), -np.sin(arm_down), 0.0])
    positions[:, 1] -= positions[:, 1].min()
    data = bpy.data.armatures.new("mixamo")
    armature = bpy.data.objects.new("mixamo", data)
    bpy.context.collection.objects.link(armature)
    bpy.context.view_layer.objects.active = armature
    bpy.ops.object.mode_set(mode="EDIT")
    bones = {}
    for j, joint in enumerate(names):
        bone = data.edit_bones.new("mixamorig:" + MIXAMO[joint])
        bone.head = positions[j]
        child = source.primary_child(joint)
        bone.tail = positions[names.index(child)] if child else positions[j] + np.array([0.0, 5.0, 0.0])
        if skeleton.parents[j] >= 0:
            bone.parent = bones[names[skeleton.parents[j]]]
        bones[joint] = bone
    end = data.edit_bones.new("mixamorig:HeadTop_End")  # an unmapped end bone, as Mixamo has
    end.head, end.tail, end.parent = bones["head"].tail, bones["head"].tail + Vector((0.0, 3.0, 0.0)), bones["head"]
    bpy.ops.object.mode_set(mode="OBJECT")
    armature.matrix_world = Matrix.Rotation(np.pi / 2, 4, "X") @ Matrix.Scale(0.01, 4)
    return armature


def test_mixamo_rig_imported_from_fbx_follows_the_reference_clip(addon, skeleton, motion):
    armature = build_mixamo_rig(skeleton, motion.joints[0])
    action, mapping = check_follows(armature, skeleton, motion, fps=30.0)
    assert len(mapping) == 22
    expect_curves(action, mapping, "mixamorig:Hips", addon_support.expected_frames(170, 30.0))


def test_preview_skeleton_follows_the_reference_clip(addon, skeleton, motion):
    # Shaped like the clip's first frame (what the operator does once a motion was generated).
    addon.jobs.LAST_MOTIONS[bpy.context.scene.name] = [motion]
    bpy.ops.flowmotion.create_preview_skeleton()
    del addon.jobs.LAST_MOTIONS[bpy.context.scene.name]
    check_follows(bpy.context.active_object, skeleton, motion)


def test_t_pose_preview_skeleton_follows_the_reference_clip(addon, skeleton, motion):
    bpy.ops.flowmotion.create_preview_skeleton()
    check_follows(bpy.context.active_object, skeleton, motion)


def add_rig(kind, skeleton, body=None):
    """An armature of the given kind (basic_human, human: Rigify's metarigs; mixamo: shaped like body
    [22, 3], default the preview's T-pose; preview), active and selected -> (object, root bone)."""
    if kind in ("basic_human", "human"):
        addon_support.enable_rigify()
        getattr(bpy.ops.object, f"armature_{kind}_metarig_add")()
        return bpy.context.active_object, "spine"
    if kind == "mixamo":
        from flowmotion_blender import keyframes

        armature = build_mixamo_rig(skeleton, keyframes.preview_rest(skeleton) if body is None else body)
        armature.select_set(True)
        return armature, "mixamorig:Hips"
    bpy.ops.flowmotion.create_preview_skeleton()
    return bpy.context.active_object, "pelvis"


def contact_runs(flags):
    """flags [F] -> [(start, end)] of the runs where it is set (end exclusive)."""
    edges = np.diff(np.concatenate([[0], (flags > 0.5).astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))


def largest_slide(heads, sampled):
    """The farthest a planted foot joint gets along the ground from where it was planted, over every
    contact run: heads [F, C, 3] (world, Z up), sampled contacts [F, C] -> metres [C]."""
    worst = np.zeros(heads.shape[1])
    for column in range(heads.shape[1]):
        for start, end in contact_runs(sampled[:, column]):
            ground = heads[start:end, column, :2] - heads[start, column, :2]
            worst[column] = max(worst[column], np.linalg.norm(ground, axis=-1).max())
    return worst


@pytest.mark.parametrize("kind", ["basic_human", "human", "mixamo", "preview"])
def test_foot_lock_keeps_planted_feet_still(addon, skeleton, motion, kind):
    from flowmotion_blender import api, retarget

    armature, _ = add_rig(kind, skeleton)
    contacts = motion.features[:, skeleton.layout["contacts"]]
    fps = bpy.context.scene.render.fps
    _, sampled = retarget.resample(motion.joints, contacts, addon_support.SOURCE_FPS, fps)
    mapping = api.retarget_onto(armature, motion.joints[:2], skeleton=skeleton).mapping
    feet = [mapping[skeleton.joint_names[j]] for j in skeleton.contact_joints]
    slides = []
    for foot_lock in (True, False):
        action = api.apply_motion(armature, motion.joints, contacts if foot_lock else None, foot_lock=foot_lock,
                                  start_frame=1, skeleton=skeleton)
        slides.append(largest_slide(world_heads(armature, feet, range(1, int(action.frame_range[1]) + 1)), sampled))
    print(f"\n{armature.name}: planted ankles and toes slide at most {np.round(slides[0] * 100, 2)} cm with foot "
          f"lock, {np.round(slides[1] * 100, 1)} cm without")
    ankles = [skeleton.contact_joints.index(skeleton.joint_names.index(n)) for n in ("left_ankle", "right_ankle")]
    toes = [c for c in range(len(feet)) if c not in ankles]
    assert slides[0][ankles].max() < FOOT_LOCK_TOLERANCE
    assert np.all(slides[0][toes] < 0.3 * slides[1][toes])
    assert slides[1].min() > 2 * FOOT_LOCK_TOLERANCE  # the clip's feet do slide without it: the check can fail


def flexion(points, first, middle, last):
    """The bend at middle (degrees, 0 straight) of points [F, J, 3] between the given joint columns."""
    u, v = points[:, first] - points[:, middle], points[:, last] - points[:, middle]
    cos = np.sum(u * v, -1) / np.linalg.norm(u, axis=-1) / np.linalg.norm(v, axis=-1)
    return 180.0 - np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


@pytest.fixture(scope="module")
def generated_walk(model):
    """A walk of the default model, where the issue saw foot lock turn it into a lunge."""
    return model.generate(["a person walks forward"], seed=0, steps=50)[0]


@pytest.mark.parametrize("clip", ["reference", "generated walk"])
@pytest.mark.parametrize("foot_lock", [True, False])
@pytest.mark.parametrize("kind", ["basic_human", "human", "mixamo"])
def test_foot_lock_keeps_the_bodys_posture(addon, skeleton, request, kind, foot_lock, clip):
    from flowmotion_blender import api, jobs

    motion = request.getfixturevalue("motion" if clip == "reference" else "generated_walk")
    contacts = jobs.contacts_of(motion, skeleton)
    armature, _ = add_rig(kind, skeleton)
    action = api.apply_motion(armature, motion.joints, contacts, foot_lock=foot_lock, start_frame=1,
                              skeleton=skeleton)
    mapping = api.retarget_onto(armature, motion.joints[:2], skeleton=skeleton).mapping
    names = list(skeleton.joint_names)
    heads = world_heads(armature, [mapping[n] for n in names], range(1, int(action.frame_range[1]) + 1))
    source = source_in_world(armature, motion.joints, action, bpy.context.scene.render.fps)
    errors = {}
    for limb in ("left_hip left_knee left_ankle", "right_hip right_knee right_ankle",
                 "left_shoulder left_elbow left_wrist", "right_shoulder right_elbow right_wrist"):
        columns = [names.index(n) for n in limb.split()]
        errors[limb.split()[1]] = np.abs(flexion(heads, *columns) - flexion(source, *columns)).max()
    hips = [names.index("left_hip"), names.index("right_hip")]
    pelvis_range, source_range = (np.ptp(points[:, hips].mean(1)[:, 2]) for points in (heads, source))
    print(f"\n{armature.name}, {clip}, foot lock {foot_lock}: flexion error (degrees) "
          f"{ {k: round(v, 1) for k, v in errors.items()} }, pelvis height range {pelvis_range * 100:.1f} cm "
          f"against the source's {source_range * 100:.1f} cm")
    assert max(errors.values()) < FLEXION_TOLERANCE, errors
    assert pelvis_range < PELVIS_RANGE_RATIO * source_range


def test_nla_strip_and_replace_modes(addon, skeleton, motion):
    from flowmotion_blender import api

    bpy.ops.flowmotion.create_preview_skeleton()
    armature = bpy.context.active_object
    first = api.apply_motion(armature, motion.joints[:40], skeleton=skeleton, start_frame=1)
    replaced = api.apply_motion(armature, motion.joints[:60], skeleton=skeleton, start_frame=5, target="REPLACE")
    assert replaced == first and armature.animation_data.action == first
    assert tuple(first.frame_range) == (5.0, 5.0 + addon_support.expected_frames(60, 24.0) - 1)
    strip_action = api.apply_motion(armature, motion.joints[:40], skeleton=skeleton, start_frame=100,
                                    target="NLA", name="walk strip")
    assert armature.animation_data.action == first
    track = armature.animation_data.nla_tracks[-1]
    assert track.strips[0].action == strip_action and track.strips[0].frame_start == 100.0
