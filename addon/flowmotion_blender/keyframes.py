"""Writing retargeted motion into Blender: actions written in bulk, NLA strips, the preview skeleton.

Keyframes go in with fcurve.keyframe_points.add(n) and one foreach_set("co", ...) a curve (a
keyframe_insert call costs about 170 us; a 6-second motion on a full rig would take over a second).
"""

from __future__ import annotations

import dataclasses

import bpy
import numpy as np

from . import bone_mapping, retarget

RESULT_TARGETS = (
    ("NEW", "New action", "Make a new action and make it the armature's active action"),
    ("REPLACE", "Replace current", "Empty the armature's active action and write the motion into it"),
    ("NLA", "New NLA strip", "Make a new action and put it on a new NLA track at the start frame"),
    ("ACTIVE", "Into active action", "Write the motion into the active action over the frames it covers, "
     "keeping the action's keys before and after them (Extend and Fill between keys)"),
)
PREVIEW_NAME = "FlowMotion skeleton"
# Preview skeleton's default rest: the skeleton's own rest directions, except that the arms are held out
# sideways (a T-pose) and the head sits above the neck, which reads better in the viewport.
_PREVIEW_DIRECTIONS = {"head": (0.0, 1.0, 0.0), "left_shoulder": (1.0, 0.0, 0.0),
                       "left_elbow": (1.0, 0.0, 0.0), "left_wrist": (1.0, 0.0, 0.0),
                       "right_shoulder": (-1.0, 0.0, 0.0), "right_elbow": (-1.0, 0.0, 0.0),
                       "right_wrist": (-1.0, 0.0, 0.0)}
# Length of end bones (joints with no child) as a fraction of their parent bone.
_END_BONE_FRACTION = 0.5


def rig_of(armature: bpy.types.Object) -> bone_mapping.TargetRig:
    """The armature's rest pose in armature space, read in bulk."""
    bones = armature.data.bones
    count = len(bones)
    names = [b.name for b in bones]
    index = {n: i for i, n in enumerate(names)}
    parents = [index[b.parent.name] if b.parent else -1 for b in bones]
    heads = np.empty(count * 3, dtype=np.float32)
    tails = np.empty(count * 3, dtype=np.float32)
    matrices = np.empty(count * 16, dtype=np.float32)
    bones.foreach_get("head_local", heads)
    bones.foreach_get("tail_local", tails)
    bones.foreach_get("matrix_local", matrices)
    # foreach_get flattens matrices column by column.
    matrices = matrices.reshape(count, 4, 4).transpose(0, 2, 1)
    return bone_mapping.TargetRig.create(names, parents, heads.reshape(count, 3), tails.reshape(count, 3),
                                         matrices)


def _new_curve(action, path, index, group, frames, values):
    curve = action.fcurves.new(path, index=index, action_group=group)
    curve.keyframe_points.add(len(frames))
    co = np.empty((len(frames), 2), dtype=np.float32)
    co[:, 0], co[:, 1] = frames, values
    curve.keyframe_points.foreach_set("co", co.ravel())
    curve.update()
    return curve


def fill_action(action: bpy.types.Action, result: retarget.RetargetResult, start_frame: int) -> None:
    """Writes result's rotations (every driven bone) and root location into action's F-curves, one key a
    frame from start_frame on."""
    frames = start_frame + np.arange(result.frame_count, dtype=np.float32)
    for path, axis, group, values in _curve_paths(result):
        _new_curve(action, path, axis, group, frames, values)


def _curve_paths(result: retarget.RetargetResult):
    """(data path, index, group, values [F]) of every curve result writes."""
    for column, bone in enumerate(result.bone_names):
        path = f'pose.bones["{bpy.utils.escape_identifier(bone)}"].rotation_quaternion'
        for axis in range(4):
            yield path, axis, bone, result.rotations[:, column, axis]
    path = f'pose.bones["{bpy.utils.escape_identifier(result.root_bone)}"].location'
    for axis in range(3):
        yield path, axis, result.root_bone, result.root_locations[:, axis]


def _euler_keyed(action, bones) -> list:
    """The bones among bones whose rotation the action keys other than as quaternions."""
    keyed = set()
    for curve in action.fcurves:
        for bone in bones:
            prefix = f'pose.bones["{bpy.utils.escape_identifier(bone)}"].'
            if curve.data_path in (prefix + "rotation_euler", prefix + "rotation_axis_angle"):
                keyed.add(bone)
    return sorted(keyed)


def splice_action(armature: bpy.types.Object, action: bpy.types.Action, result: retarget.RetargetResult,
                  start_frame: float) -> None:
    """Writes result into action over the frames it covers (start_frame .. start_frame + F - 1), one key
    a frame, keeping the action's keys before and after on every curve as they are (interpolation and
    handles included); curves the action lacks are made, holding the bone's present value at the
    action's ends outside those frames. Each bone's rotations are put on the hemisphere of the action's
    own at start_frame, and its later keys on the result's last one, so that no F-curve turns the long
    way at either seam. Raises ValueError for a bone the action keys as Euler or axis-angle rotations."""
    euler = _euler_keyed(action, result.bone_names)
    if euler:
        raise ValueError(f"the action {action.name} keys {', '.join(euler)} as Euler rotations; the motion is "
                         "written as quaternions: choose New action, or key those bones as quaternions")
    count = result.frame_count
    first, last = float(start_frame), float(start_frame) + count - 1
    frames = first + np.arange(count, dtype=np.float64)
    curves = {(c.data_path, c.array_index): c for c in action.fcurves}
    rotations = result.rotations.copy()
    flip_later = set()
    for column, bone in enumerate(result.bone_names):  # decided before any curve changes
        path = f'pose.bones["{bpy.utils.escape_identifier(bone)}"].rotation_quaternion'
        existing = [curves.get((path, axis)) for axis in range(4)]
        if not all(c is not None and len(c.keyframe_points) for c in existing):
            continue
        if np.dot([c.evaluate(first) for c in existing], rotations[0, column]) < 0.0:
            rotations[:, column] *= -1.0
        later = sorted({k.co[0] for c in existing for k in c.keyframe_points if k.co[0] > last + 0.5})
        if later and np.dot([c.evaluate(later[0]) for c in existing], rotations[-1, column]) < 0.0:
            flip_later.add(path)
    lo, hi = action.frame_range
    spliced = retarget.RetargetResult(**{**result.__dict__, "rotations": rotations})
    for path, axis, group, values in _curve_paths(spliced):
        curve = curves.get((path, axis))
        if curve is None:
            held = _present_value(armature, path, axis)
            curve = action.fcurves.new(path, index=axis, action_group=group)
            for frame in {lo, hi}:
                if frame < first - 0.5 or frame > last + 0.5:
                    curve.keyframe_points.insert(frame, held, options={"FAST"})
        points = curve.keyframe_points
        for point in reversed(list(points)):
            if first - 0.5 <= point.co[0] <= last + 0.5:
                points.remove(point, fast=True)
        if path in flip_later:
            for point in points:
                if point.co[0] > last:
                    for attribute in ("co", "handle_left", "handle_right"):
                        xy = getattr(point, attribute)
                        setattr(point, attribute, (xy[0], -xy[1]))
        kept = len(points)
        points.add(count)
        co = np.empty(2 * len(points), dtype=np.float32)
        points.foreach_get("co", co)
        co = co.reshape(-1, 2)
        co[kept:, 0], co[kept:, 1] = frames, values
        points.foreach_set("co", co.ravel())
        curve.update()


def _present_value(armature, path, axis) -> float:
    try:
        return float(armature.path_resolve(path)[axis])
    except (ValueError, IndexError, TypeError):
        return 1.0 if path.endswith("rotation_quaternion") and axis == 0 else 0.0


def make_cyclic(action: bpy.types.Action, with_offset: bool) -> None:
    """Makes action a cycle: a Cycles modifier on every F-curve (the bones' location curves 'Repeat with
    Offset' when with_offset, so that root motion carries on from cycle to cycle: only the root bone's
    location is keyed) and the action's own frame range, marked cyclic (NLA strips and cycle-aware
    keying read it)."""
    for curve in action.fcurves:
        for modifier in [m for m in curve.modifiers if m.type == "CYCLES"]:
            curve.modifiers.remove(modifier)
        modifier = curve.modifiers.new("CYCLES")
        mode = "REPEAT_OFFSET" if with_offset and curve.data_path.endswith(".location") else "REPEAT"
        modifier.mode_before = modifier.mode_after = mode
    start, end = action.frame_range
    action.use_frame_range = True
    action.frame_start, action.frame_end = start, end
    action.use_cyclic = True


def store_placement(action: bpy.types.Action, result: retarget.RetargetResult) -> None:
    """Keeps on the action how its motion sits on the armature (api.armature_joints reads it back)."""
    action["flowmotion_scale"] = result.scale
    action["flowmotion_offset"] = [float(v) for v in result.offset]


def write_strips(armature: bpy.types.Object, result: retarget.RetargetResult, spans, names, *,
                 start_frame: int = 1, track_name: str = "FlowMotion") -> list:
    """Puts result on armature cut into spans [(first, last) frame of result, inclusive]: each span an
    action of its own (named from names) and a strip of it on one new NLA track, at start_frame + first,
    so that the strips lie end to end as the frames did (neighbouring spans share their boundary frame,
    where one strip ends and the next starts) -> the actions, in order."""
    for bone in result.bone_names:
        armature.pose.bones[bone].rotation_mode = "QUATERNION"
    animation = armature.animation_data or armature.animation_data_create()
    track = animation.nla_tracks.new()
    track.name = track_name
    actions = []
    for (first, last), name in zip(spans, names):
        part = dataclasses.replace(result, rotations=result.rotations[first:last + 1],
                                   root_locations=result.root_locations[first:last + 1])
        action = bpy.data.actions.new(name)
        action.id_root = "OBJECT"
        fill_action(action, part, start_frame + first)
        store_placement(action, result)
        track.strips.new(name, int(start_frame + first), action)
        actions.append(action)
    return actions


def write_action(armature: bpy.types.Object, result: retarget.RetargetResult, *, start_frame: int = 1,
                 target: str = "NEW", name: str = "FlowMotion") -> bpy.types.Action:
    """Puts result on armature as a new action, into the current one (emptied, or over the frames
    the motion covers), or as a new NLA strip. An action the new one takes the place of keeps a fake
    user when nothing else uses it, so that saving the file does not drop it."""
    if target not in {t[0] for t in RESULT_TARGETS}:
        raise ValueError(f"unknown result target {target!r}; expected one of "
                         f"{', '.join(t[0] for t in RESULT_TARGETS)}")
    animation = armature.animation_data or armature.animation_data_create()
    if target == "ACTIVE":
        if animation.action is None:
            raise ValueError(f"{armature.name} has no active action to write into: choose New action")
        action = animation.action
        splice_action(armature, action, result, start_frame)
        for bone in result.bone_names:
            armature.pose.bones[bone].rotation_mode = "QUATERNION"
        store_placement(action, result)
        return action
    for bone in result.bone_names:
        armature.pose.bones[bone].rotation_mode = "QUATERNION"
    previous = animation.action
    if target == "REPLACE" and animation.action is not None:
        action = animation.action
        for curve in list(action.fcurves):
            action.fcurves.remove(curve)
    else:
        action = bpy.data.actions.new(name)
        action.id_root = "OBJECT"
    fill_action(action, result, start_frame)
    store_placement(action, result)
    if target == "NLA":
        track = animation.nla_tracks.new()
        track.name = name
        track.strips.new(name, int(start_frame), action)
    else:
        animation.action = action
        if previous is not None and previous != action and previous.users == 0:
            previous.use_fake_user = True
    return action


def preview_rest(skeleton) -> np.ndarray:
    """A standing T-pose [J, 3] (metres, Y up) with the skeleton's bone lengths."""
    names = list(skeleton.joint_names)
    offsets = np.asarray(skeleton.target_offsets, dtype=np.float64)
    lengths = np.linalg.norm(offsets, axis=-1)
    positions = np.zeros((len(names), 3))
    for j, parent in enumerate(skeleton.parents):  # parents come before their children in HumanML3D's order
        if parent >= 0:
            direction = np.asarray(_PREVIEW_DIRECTIONS.get(names[j], offsets[j] / max(lengths[j], 1e-9)))
            positions[j] = positions[parent] + direction * lengths[j]
    return positions


def create_preview_skeleton(context, skeleton, name: str = PREVIEW_NAME, rest_pose=None) -> bpy.types.Object:
    """Builds an armature with one bone per source joint, named after the joints, standing on the
    floor at the 3D cursor. skeleton: joint_names, parents, target_offsets [J, 3] (metres, Y up).
    rest_pose [J, 3] (metres, Y up; e.g. a motion's first frame) replaces the T-pose: a rest of the
    motion's own body shape makes the skeleton follow that motion's joints exactly."""
    names = list(skeleton.joint_names)
    parents = [int(p) for p in skeleton.parents]
    rest = preview_rest(skeleton) if rest_pose is None else np.asarray(rest_pose, dtype=np.float64)
    positions = rest @ retarget.Y_UP_TO_Z_UP.T
    positions[:, :2] -= positions[0, :2]
    positions[:, 2] -= positions[:, 2].min()
    source = bone_mapping.SourceSkeleton.of(skeleton)

    data = bpy.data.armatures.new(name)
    armature = bpy.data.objects.new(name, data)
    armature.location = context.scene.cursor.location
    context.collection.objects.link(armature)
    for other in context.selected_objects:
        other.select_set(False)
    armature.select_set(True)
    context.view_layer.objects.active = armature
    bpy.ops.object.mode_set(mode="EDIT")
    edit_bones = {}
    for j, joint in enumerate(names):
        bone = data.edit_bones.new(joint)
        bone.head = positions[j]
        child = source.primary_child(joint)
        if child is not None:
            bone.tail = positions[names.index(child)]
        else:
            along = positions[j] - positions[parents[j]]
            bone.tail = positions[j] + along * _END_BONE_FRACTION
        if parents[j] >= 0:
            bone.parent = edit_bones[names[parents[j]]]
            bone.use_connect = source.primary_child(names[parents[j]]) == joint
        edit_bones[joint] = bone
    bpy.ops.object.mode_set(mode="OBJECT")
    return armature
