"""Reading the source's joints back off real armatures (api.armature_joints, rig_pose.rig_joints): the
reference clip put on Rigify's metarigs, a Mixamo-named rig turned like an FBX import and the preview
skeleton with apply_motion comes back as the clip, though every rig has proportions of its own."""

import numpy as np
import pytest
import bpy

import addon_support
from addon_support import addon, addon_zip, installed, skeleton, tiny_checkpoint  # noqa: F401  (fixtures)
from test_addon_retarget import add_rig
from test_addon_directing import mapped_bones, placed_rig, pose_by_hand, static_heads

# The issue asks for joints -> rig -> joints within 1 cm on every rig.
ROUND_TRIP_TOLERANCE = 0.01
RIGS = ["basic_human", "human", "mixamo", "preview"]


@pytest.fixture
def motion(reference_data):
    return addon_support.reference_motion(reference_data)


def round_trip(armature, skeleton, motion, fps):
    """Applies the clip at the scene rate fps and reads every keyed frame back -> (joints read back
    [N, 22, 3], the source resampled to fps [N, 22, 3])."""
    from flowmotion_blender import api, retarget

    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = int(fps), 1.0
    action = api.apply_motion(armature, motion.joints, start_frame=1, skeleton=skeleton)
    count = addon_support.expected_frames(motion.joints.shape[0], fps)
    assert tuple(action.frame_range) == (1.0, float(count))
    scene.frame_set(7)
    back = api.armature_joints(armature, range(1, count + 1), skeleton=skeleton)
    assert back.shape == (count, 22, 3) and scene.frame_current == 7
    want, _ = retarget.resample(motion.joints, None, addon_support.SOURCE_FPS, fps)
    return back, want


def report(name, back, want, names):
    error = np.linalg.norm(back - want, axis=-1)
    frame, joint = np.unravel_index(np.argmax(error), error.shape)
    print(f"\n{name}: joints read back against the clip: max {error.max() * 100:.4f} cm ({names[joint]}, "
          f"frame {frame + 1}), mean {error.mean() * 100:.4f} cm")
    return error


@pytest.mark.parametrize("kind", RIGS)
def test_clip_comes_back_off_the_rig(addon, skeleton, motion, kind):
    armature, _ = add_rig(kind, skeleton)
    # At the source's own rate every key is a source frame: nothing is resampled.
    back, want = round_trip(armature, skeleton, motion, fps=20.0)
    error = report(f"{kind} at 20 fps", back, want, skeleton.joint_names)
    assert error.max() < ROUND_TRIP_TOLERANCE
    if kind == "preview":
        return  # the preview skeleton has the source's own proportions: its heads are the clip
    # The rig's heads themselves are not the clip (they keep the rig's proportions): the check can fail.
    from flowmotion_blender import api

    mapping = api.retarget_onto(armature, motion.joints[:2], skeleton=skeleton).mapping
    action = armature.animation_data.action
    bones = [mapping[j] for j in skeleton.joint_names]
    heads = []
    for frame in range(1, back.shape[0] + 1):
        bpy.context.scene.frame_set(frame)
        heads.append([tuple(armature.pose.bones[b].head) for b in bones])
    naive = (np.array(heads) - np.array(action["flowmotion_offset"])) @ api.armature_orientation(armature) \
        / action["flowmotion_scale"]
    print(f"{kind}: the rig's own heads, scaled back, are up to "
          f"{np.linalg.norm(naive - want, axis=-1).max() * 100:.1f} cm from the clip")
    assert np.linalg.norm(naive - want, axis=-1).max() > 2 * ROUND_TRIP_TOLERANCE


@pytest.mark.parametrize("kind", ["human", "mixamo"])
def test_clip_comes_back_at_another_frame_rate(addon, skeleton, motion, kind):
    armature, _ = add_rig(kind, skeleton)
    back, want = round_trip(armature, skeleton, motion, fps=30.0)
    # Every third key at 30 fps is a frame of the clip: those come back as the clip.
    on_source = np.arange(0, back.shape[0], 3)
    error = report(f"{kind} at 30 fps, keys on the clip's frames", back[on_source], want[on_source],
                   skeleton.joint_names)
    assert error.max() < ROUND_TRIP_TOLERANCE
    # The keys between are the clip interpolated linearly, whose bones are shorter than the body's where
    # they turn fast (a chord of their arc; this clip's right forearm turns 66 degrees in one frame):
    # the joints read back keep the body's lengths along the interpolated bones' directions.
    report(f"{kind} at 30 fps, every key", back, want, skeleton.joint_names)
    names = list(skeleton.joint_names)
    for j, joint in enumerate(names):
        parent = int(skeleton.parents[j])
        if parent < 0 or joint in ("left_hip", "right_hip", "left_collar", "right_collar"):
            continue  # the pelvis and chest turn as one piece
        got, expected = back[:, j] - back[:, parent], want[:, j] - want[:, parent]
        cos = np.sum(got * expected, -1) / np.linalg.norm(got, axis=-1) / np.linalg.norm(expected, axis=-1)
        assert np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))).max() < 0.1, joint


def test_current_pose_rest_pose_and_an_explicit_body(addon, skeleton, motion):
    from flowmotion_blender import api, rig_pose

    armature, _ = add_rig("human", skeleton)
    bpy.context.scene.render.fps, bpy.context.scene.render.fps_base = 20, 1.0
    api.apply_motion(armature, motion.joints, start_frame=1, skeleton=skeleton)
    bpy.context.scene.frame_set(31)
    current = api.armature_joints(armature, skeleton=skeleton)
    assert current.shape == (1, 22, 3)
    assert np.linalg.norm(current[0] - motion.joints[30], axis=-1).max() < ROUND_TRIP_TOLERANCE
    # A subframe halfway between two keys lies between them (the F-curves interpolate rotations, not
    # joint positions, so it is not their midpoint exactly).
    half = api.armature_joints(armature, [31.5], skeleton=skeleton)[0]
    middle = 0.5 * (motion.joints[30] + motion.joints[31])
    assert np.linalg.norm(half - middle, axis=-1).max() < np.linalg.norm(motion.joints[30] - middle, axis=-1).max()
    # The clip's own first frame as the body gives what the standard body gives (they are one body).
    own = api.armature_joints(armature, [31], skeleton=skeleton, body=motion.joints[0])
    assert np.abs(own - current).max() < 1e-3
    # The rest pose: the standard body's bone lengths along the rig's rest directions.
    rest = api.armature_joints(armature, rest=True, skeleton=skeleton)[0]
    parents = list(skeleton.parents[1:])
    body = rig_pose.STANDARD_BODY
    np.testing.assert_allclose(np.linalg.norm(rest[1:] - rest[parents], axis=-1),
                               np.linalg.norm(body[1:] - body[parents], axis=-1), atol=1e-5)
    with pytest.raises(ValueError, match="needs an armature"):
        api.armature_joints(bpy.data.objects["Cube"], skeleton=skeleton)


@pytest.mark.parametrize("kind", ["human", "mixamo"])
def test_a_pose_set_by_hand_comes_back_onto_the_rig(addon, skeleton, kind):
    """rig -> joints -> rig: a pose read off the rig and put back on it with the placement it was read
    with lands where it was (the bones' heads, in the world)."""
    from flowmotion_blender import api

    armature, _ = placed_rig(kind, skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    pose_by_hand(armature, mapping)
    bones = list(mapping.values())
    posed = static_heads(armature, bones)
    joints = api.armature_joints(armature, skeleton=skeleton)
    scale, offset = api.reading_placement(armature, skeleton=skeleton)
    for bone in armature.pose.bones:  # back to rest: the action alone has to bring the pose back
        bone.rotation_quaternion, bone.location = (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    bpy.context.view_layer.update()
    assert np.linalg.norm(static_heads(armature, bones) - posed, axis=-1).max() > 0.1
    api.apply_motion(armature, np.repeat(joints, 2, axis=0), start_frame=1, scale=scale, offset=offset,
                     skeleton=skeleton)
    bpy.context.scene.frame_set(1)
    error = np.linalg.norm(static_heads(armature, bones) - posed, axis=-1)
    print(f"\n{kind}: a pose by hand put back on the rig: max {error.max() * 100:.3f} cm "
          f"({bones[int(np.argmax(error))]})")
    assert error.max() < ROUND_TRIP_TOLERANCE
