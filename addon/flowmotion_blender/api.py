"""The add-on's Python API, for scripts and batch runs: put a motion on an armature, get its action;
read an armature's pose back as the source's joints."""

from __future__ import annotations

import numpy as np

from . import keyframes, package, retarget, rig_pose


def scene_fps(scene) -> float:
    return scene.render.fps / scene.render.fps_base


def armature_orientation(armature) -> np.ndarray:
    """Source axes (HumanML3D, Y up) -> the armature's own axes [3, 3]: whatever way the armature
    object is turned (an FBX import's 90 degrees about X, say), the motion stands upright in the world."""
    world = np.array(armature.matrix_world.to_quaternion().to_matrix(), dtype=np.float64)
    return world.T @ retarget.Y_UP_TO_Z_UP


def retarget_onto(armature, joints, contacts=None, *, preset="AUTO", overrides=None, foot_lock=False,
                  in_place=False, fps=None, source_fps=retarget.SOURCE_FPS, skeleton=None) -> retarget.RetargetResult:
    """joints [F, 22, 3] (metres, Y up, at source_fps) -> the retargeted result for armature at fps
    (default: the source rate); nothing is written."""
    source = retarget.SourceSkeleton.of(skeleton or package.source_skeleton())
    rig = keyframes.rig_of(armature)
    _, mapping = retarget.detect_mapping(rig.bone_names, source, preset, overrides)
    return retarget.retarget(
        joints, source, rig, mapping, fps=fps if fps is not None else source_fps, source_fps=source_fps,
        contacts=contacts, foot_lock=foot_lock, in_place=in_place,
        orientation=armature_orientation(armature))


def apply_motion(armature, joints, contacts=None, *, preset="AUTO", overrides=None, foot_lock=False,
                 in_place=False, start_frame=None, target="NEW", name="FlowMotion", scene=None,
                 source_fps=retarget.SOURCE_FPS, skeleton=None):
    """Retargets joints [F, 22, 3] (metres, Y up, at source_fps; contacts [F, 4] for foot_lock) onto
    armature at the scene's frame rate from start_frame (default: the scene's start); -> the action.

    preset: AUTO, SMPL, RIGIFY, MIXAMO or CUSTOM; overrides: {joint: bone or None}; target: NEW,
    REPLACE or NLA. Raises retarget.MappingError naming unmapped required joints."""
    import bpy

    scene = scene or bpy.context.scene
    if armature is None or armature.type != "ARMATURE":
        raise ValueError("apply_motion needs an armature object; got "
                         + ("nothing" if armature is None else f"{armature.name} ({armature.type})"))
    result = retarget_onto(armature, joints, contacts, preset=preset, overrides=overrides,
                           foot_lock=foot_lock, in_place=in_place, fps=scene_fps(scene), source_fps=source_fps,
                           skeleton=skeleton)
    start = scene.frame_start if start_frame is None else int(start_frame)
    return keyframes.write_action(armature, result, start_frame=start, target=target, name=name)


def _stored_placement(armature):
    """(scale, offset) that apply_motion stored on the armature's action (the active one, else the
    first of its NLA strips' that has them), or (None, None)."""
    animation = armature.animation_data
    if animation is None:
        return None, None
    actions = [animation.action] + [s.action for t in animation.nla_tracks for s in t.strips]
    for action in actions:
        if action is not None and "flowmotion_scale" in action and "flowmotion_offset" in action:
            return float(action["flowmotion_scale"]), np.array(action["flowmotion_offset"], dtype=np.float64)
    return None, None


def _posed_heads_tails(armature, bone_names, depsgraph):
    """The evaluated pose's bone heads and tails (armature space) in bone_names' order -> 2 x [B, 3]."""
    bones = armature.evaluated_get(depsgraph).pose.bones
    count = len(bones)
    heads = np.empty(count * 3, dtype=np.float32)
    tails = np.empty(count * 3, dtype=np.float32)
    bones.foreach_get("head", heads)
    bones.foreach_get("tail", tails)
    index = {b.name: i for i, b in enumerate(bones)}
    order = [index[n] for n in bone_names]
    return heads.reshape(count, 3)[order], tails.reshape(count, 3)[order]


def armature_joints(armature, frames=None, *, rest=False, preset="AUTO", overrides=None, body=None,
                    scale=None, offset=None, scene=None, skeleton=None) -> np.ndarray:
    """The armature's pose as the source's joints -> [F, 22, 3] (metres, Y up: what apply_motion
    takes), read back through the same bone mapping (preset, overrides: as in apply_motion).

    frames: scene frames to read (subframes allowed; the scene returns to its current frame after),
    default the current pose (one frame); rest: the rest pose instead. body [22, 3]: the source body
    the joints take their bone lengths and pelvis and chest shapes from (default rig_pose.STANDARD_BODY,
    HumanML3D's). scale, offset: how the motion sits on the armature (see retarget.RetargetResult),
    default what apply_motion stored on the armature's action, else the rig-to-body leg-length ratio
    and no offset. A motion put on with apply_motion (without foot lock) comes back as it went on.
    """
    import bpy

    if armature is None or armature.type != "ARMATURE":
        raise ValueError("armature_joints needs an armature object; got "
                         + ("nothing" if armature is None else f"{armature.name} ({armature.type})"))
    scene = scene or bpy.context.scene
    source = retarget.SourceSkeleton.of(skeleton or package.source_skeleton())
    rig = keyframes.rig_of(armature)
    _, mapping = retarget.detect_mapping(rig.bone_names, source, preset, overrides)
    stored_scale, stored_offset = _stored_placement(armature)
    scale = stored_scale if scale is None else scale
    offset = stored_offset if offset is None else offset
    if rest:
        heads, tails = rig.heads[None], rig.tails[None]
    else:
        depsgraph = bpy.context.evaluated_depsgraph_get()
        if frames is None:
            posed = [_posed_heads_tails(armature, rig.bone_names, depsgraph)]
        else:
            current, subframe = scene.frame_current, scene.frame_subframe
            posed = []
            try:
                for frame in frames:
                    whole = int(np.floor(frame))
                    scene.frame_set(whole, subframe=float(frame) - whole)
                    depsgraph = bpy.context.evaluated_depsgraph_get()
                    posed.append(_posed_heads_tails(armature, rig.bone_names, depsgraph))
            finally:
                scene.frame_set(current, subframe=subframe)
            if not posed:
                raise ValueError("armature_joints needs at least one frame; got none")
        heads, tails = (np.stack(parts) for parts in zip(*posed))
    return rig_pose.rig_joints(rig, mapping, source, heads, tails, orientation=armature_orientation(armature),
                               scale=scale, offset=offset, body=body)
