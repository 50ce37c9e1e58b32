"""Directed generation on an armature: what the rig already does becomes the generator's constraints
(flowmotion.Generator.generate's start, keyframes, path, loop, layers and keep), and the motion goes
back onto the rig where those constraints were.

Coordinate frames are the crux. The generator works in the source's world (metres, Y up); an armature
point x stands for the source point orientation^T @ (x - offset) / scale (api.armature_joints reads
the rig so, with the scale and offset apply_motion stored on its action, else the rig-to-body leg
ratio and no offset: api.reading_placement). Every pose, key and curve point read off the scene goes
through that one transform, and the generated motion (whose joints already stand where its
constraints put them) is written back with the same scale and offset, so it lands where the
constraint was. The generator runs at its own rate (20 fps); the scene's frames are mapped onto its
frames by a time map (Plan.output_times) that puts every key the motion is held to on a frame of both.

plan() reads the scene (main thread); jobs.GenerationJob runs the generator with Plan.options; apply()
writes a generated motion with the plan. Nothing here draws or registers anything.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
from typing import Optional

import numpy as np

from . import api, bone_mapping, keyframes, package


@functools.lru_cache(maxsize=None)
def source_fps() -> float:
    """The generator's frame rate, read from the core (its skeleton's table)."""
    return package.source_skeleton().fps


# The generator's body parts (flowmotion.directing.BODY_PARTS), restated: the panel's menus are defined
# when the add-on registers, before its engine (which the preferences may locate) can be imported; a test
# checks they agree.
BODY_PARTS = ("root", "spine", "head", "left_arm", "right_arm", "arms", "left_leg", "right_leg", "legs",
              "upper_body", "lower_body")
_LEG_PARTS = {"root", "left_leg", "right_leg", "legs", "lower_body"}
BODY_PART_ITEMS = tuple((part, part.replace("_", " ").capitalize(), f"The {part.replace('_', ' ')}")
                        for part in BODY_PARTS)
START_ITEMS = (
    ("NONE", "Free", "The motion starts as the prompt has it, over the armature's rest position"),
    ("POSE", "Current pose", "The motion starts in the pose the rig has at the start frame, where it stands"),
    ("ACTION", "Continue action", "The motion takes over from the end of the active action, carrying on "
     "its last 0.2 s (pose and speed), from its last frame"),
)
END_ITEMS = (
    ("NONE", "Free", "The motion ends as the prompt has it"),
    ("FRAME", "Pose at frame", "The motion ends in the pose the rig has at the end pose frame, where it "
     "stands then"),
    ("REST", "Rest pose", "The motion ends in the rig's rest pose, wherever it arrives (generated twice: "
     "once to find where, once to end there)"),
    ("ACTION", "Pose asset", "The motion ends in the pose an action holds at its first frame (a Pose "
     "Library asset), wherever it arrives (generated twice)"),
)
PATH_SPEED_ITEMS = (
    ("PROMPT", "From prompt", "The pelvis covers the curve at the speed the prompt's motion has"),
    ("CONSTANT", "Constant", "The pelvis covers the curve at a constant speed over the duration"),
)
PATH_FACING_ITEMS = (
    ("PROMPT", "From prompt", "The facing is the prompt's ('walks forward' faces along the curve)"),
    ("ALONG", "Along curve", "The body faces along the curve (constant speed)"),
    ("KEEP", "Keep facing", "The body keeps the rig's present facing and sidesteps along the curve "
     "(constant speed)"),
)
LOOP_ITEMS = (
    ("NONE", "No loop", "The motion does not repeat"),
    ("CYCLE", "Cycle", "The last frame flows into the first and the motion travels on from cycle to cycle "
     "(Cycles modifier: Repeat with Offset on the root's location)"),
    ("IN_PLACE", "In place", "The last frame flows into the first and the pelvis comes back to where it "
     "started (Cycles modifier: Repeat)"),
)
# Points a curve is followed by at most (its evaluated points are thinned evenly beyond that).
MAX_PATH_POINTS = 200
# A curve starting farther than this (metres, source) from where the motion starts is joined to it.
PATH_JOIN_DISTANCE = 0.1
_FACE_JOINTS = (2, 1, 17, 16)  # HumanML3D's right hip, left hip, right shoulder, left shoulder
_BONE_PATH = re.compile(r'pose\.bones\["((?:[^"\\]|\\.)*)"\]')  # a pose bone's data path, its name escaped


@dataclasses.dataclass
class Direction:
    """What the motion must do besides what its prompt says (the panel's Directing settings)."""

    start_from: str = "NONE"
    end_pose: str = "NONE"
    end_frame: int = 1
    end_pose_action: object = None  # a bpy Action (Pose Library asset)
    fill_keys: bool = False
    fill_keyed_only: bool = False  # only the joints of the bones keyed at each key (pinned_joints)
    fill_start: int = 0  # 0 and 0 (or end <= start): the active action's keyed frames
    fill_end: int = 0
    path_object: object = None  # a curve object
    path_speed: str = "PROMPT"
    path_facing: str = "PROMPT"
    loop: str = "NONE"
    cycles_modifier: bool = True
    keep_parts: tuple = ()
    layer_prompt: str = ""
    layer_parts: tuple = ()
    use_timeline: bool = False
    timeline: tuple = ()  # ((prompt, seconds), ...)
    timeline_strips: bool = False  # each row its own action and NLA strip

    @classmethod
    def of(cls, values) -> "Direction":
        """From a namespace of settings (operators.generation_values), missing ones at their defaults;
        a timeline given as rows with prompt and seconds (the panel's list) becomes pairs."""
        fields = {}
        for field in dataclasses.fields(cls):
            if hasattr(values, field.name):
                fields[field.name] = getattr(values, field.name)
        if "timeline" in fields:
            fields["timeline"] = tuple(
                (row.prompt, float(row.seconds)) if hasattr(row, "prompt") else (str(row[0]), float(row[1]))
                for row in fields["timeline"])
        for name in ("keep_parts", "layer_parts"):
            if name in fields:
                parts = fields[name]
                parts = (parts,) if isinstance(parts, str) else tuple(parts)
                fields[name] = tuple(sorted(parts, key=lambda p: BODY_PARTS.index(p) if p in BODY_PARTS else 99))
        return cls(**fields)

    @property
    def timeline_rows(self) -> tuple:
        return self.timeline if self.use_timeline else ()

    def directed(self) -> bool:
        return (self.start_from != "NONE" or self.end_pose != "NONE" or self.fill_keys or self.path_object is not None
                or self.loop != "NONE" or bool(self.keep_parts) or bool(self.layer_prompt.strip())
                or bool(self.timeline_rows))


@dataclasses.dataclass
class Plan:
    """How one directed generation runs and lands (plain numbers and arrays: kept with the motions for
    the variations list)."""

    options: dict  # generate()'s directing keywords: start, keyframes, path, loop, layers, keep
    seconds: Optional[float]  # None: the duration the prompt implies
    timeline: tuple = ()
    timeline_strips: bool = False  # the written motion cut where the rows meet (row_spans)
    end_shape: Optional[np.ndarray] = None  # a pose [22, 3] to end on where the motion arrives
    start_frame: float = 1.0  # the scene frame of the first written frame
    first_written: int = 0  # the motion's frames before it are the rig's own (a continuation's)
    scene_frames: Optional[int] = None  # written frames when the motion is stretched over a range
    key_times: tuple = ()  # ((scene frames after start_frame, source frame), ...) the time map meets
    scale: Optional[float] = None  # None: apply_motion's own (the motion starts over the rest hips)
    offset: Optional[np.ndarray] = None
    pinned: tuple = ()  # source frames held to the rig's poses (foot lock leaves them)
    target: str = "NEW"
    loop: str = "NONE"
    cycles: bool = False
    keep_placement: Optional[tuple] = None  # (x, z, yaw) of the kept motion, and its floor
    keep_floor: float = 0.0
    # Joints put back from the kept motion after generating (world, source frame): [F, J, 3] and the
    # joint indices. A rig's pelvis bone turns with the line to spine1, which the generator counts
    # in the spine: kept with the root, so that the rig's hips and legs stay the action's.
    keep_joints: Optional[np.ndarray] = None
    keep_joint_indices: tuple = ()
    # The kept bones' own F-curves ((data path, index, group, keys [K, 2]), ...), written back over the
    # result: the generator keeps the parts at its own 20 fps, the action keeps them at every frame.
    keep_curves: tuple = ()
    foot_lock: bool = True  # False where locking the feet would move what the motion is held to
    notes: list = dataclasses.field(default_factory=list)

    def output_times(self, frames: int, fps: float) -> np.ndarray:
        """The source frame (fractional) of each written scene frame, for a motion of `frames`. The
        written part (from first_written to the last frame) goes on a whole number of scene frames, its
        last frame on the last one, so that what the motion is held to at its end (a pose, a path's
        end, a loop's seam) is on a key: the tempo is off by less than half a scene frame over it.
        Fill between keys maps each key's frame onto its source frame, linearly between keys."""
        last = frames - 1
        if self.key_times:
            offsets, sources = zip(*self.key_times)
            return np.interp(np.arange(self.scene_frames, dtype=np.float64), offsets, sources)
        count = self.scene_frames
        if count is None:
            count = int(round((last - self.first_written) * fps / source_fps())) + 1
        return np.linspace(self.first_written, last, max(count, 1))


def _flowmotion():
    return package.import_flowmotion()


def scene_fps(scene) -> float:
    return scene.render.fps / scene.render.fps_base


def facing_yaw(joints: np.ndarray) -> np.ndarray:
    """Facing yaw (radians, 0 facing +Z, pi/2 facing +X) of poses [..., 22, 3], as the core takes it
    from the hips and shoulders."""
    r, l, rs, ls = _FACE_JOINTS
    across = joints[..., r, :] - joints[..., l, :] + joints[..., rs, :] - joints[..., ls, :]
    return np.arctan2(across[..., 2], -across[..., 0])


def _turn(points: np.ndarray, yaw) -> np.ndarray:
    """points [..., 3] turned about +Y by yaw (R (0, 0, 1) = (sin yaw, 0, cos yaw))."""
    c, s = np.cos(yaw), np.sin(yaw)
    out = np.array(points, dtype=np.float64, copy=True)
    x, z = points[..., 0], points[..., 2]
    out[..., 0] = c * x + s * z
    out[..., 2] = -s * x + c * z
    return out


def place_pose(shape: np.ndarray, x: float, z: float, yaw: float) -> np.ndarray:
    """A pose [22, 3] moved so that its pelvis stands over (x, z) facing yaw (heights kept)."""
    canonical = _turn(shape - np.array([shape[0, 0], 0.0, shape[0, 2]]), -facing_yaw(shape))
    return _turn(canonical, yaw) + np.array([x, 0.0, z])


def _keyed_bones(action, low: float, high: float) -> dict:
    """{whole frame in [low, high]: names of the pose bones the action keys on it (any property)}."""
    import bpy

    bones = {}
    for curve in action.fcurves:
        match = _BONE_PATH.match(curve.data_path)
        if match:
            bone = bpy.utils.unescape_identifier(match.group(1))
            for point in curve.keyframe_points:
                if low - 0.5 <= point.co[0] <= high + 0.5:
                    bones.setdefault(int(round(point.co[0])), set()).add(bone)
    return bones


def _keyed_frames(action, low: float, high: float) -> list:
    """The whole frames in [low, high] on which the action keys a pose bone."""
    return sorted(_keyed_bones(action, low, high))


def _action_keyed_range(action) -> tuple:
    frames = _keyed_frames(action, -1e9, 1e9)
    if not frames:
        raise ValueError(f"the action {action.name} keys no bone")
    return frames[0], frames[-1]


def curve_points(curve_object) -> np.ndarray:
    """The first spline of a curve object as world points [N, 3] in order: a Bezier spline sampled at its
    resolution (the segments Blender draws), a poly or NURBS spline by its points (a NURBS spline's
    control polygon); a cyclic spline comes back closed (its first point again at the end). Bevel,
    extrusion and the object's modifiers play no part: the path is the spline itself."""
    from mathutils import geometry

    if curve_object is None or curve_object.type != "CURVE":
        raise ValueError("the path must be a curve object; got "
                         + ("nothing" if curve_object is None else f"{curve_object.name} ({curve_object.type})"))
    splines = curve_object.data.splines
    if not len(splines):
        raise ValueError(f"the curve {curve_object.name} has no spline")
    spline = splines[0]
    if spline.type == "BEZIER":
        knots = list(spline.bezier_points)
        if spline.use_cyclic_u and len(knots) > 1:
            knots.append(knots[0])
        resolution = max(int(spline.resolution_u), 1) + 1
        points = [tuple(knots[0].co)]
        for a, b in zip(knots[:-1], knots[1:]):
            segment = geometry.interpolate_bezier(a.co, a.handle_right, b.handle_left, b.co, resolution)
            points += [tuple(p) for p in segment[1:]]
    else:
        points = [tuple(p.co)[:3] for p in spline.points]
        if spline.use_cyclic_u and len(points) > 1:
            points.append(points[0])
    if len(points) < 2:
        raise ValueError(f"the curve {curve_object.name} has fewer than 2 points")
    world = np.array(curve_object.matrix_world, dtype=np.float64)
    return np.asarray(points, dtype=np.float64) @ world[:3, :3].T + world[:3, 3]


def world_to_source(armature, points: np.ndarray, scale: float, offset: np.ndarray) -> np.ndarray:
    """World points [N, 3] -> the source's frame (metres, Y up) under the armature's scale and offset:
    orientation^T @ (x - offset) / scale, x in armature space."""
    inverse = np.linalg.inv(np.array(armature.matrix_world, dtype=np.float64))
    local = points @ inverse[:3, :3].T + inverse[:3, 3]
    return (local - offset) @ api.armature_orientation(armature) / scale


def source_to_world(armature, points: np.ndarray, scale: float, offset: np.ndarray) -> np.ndarray:
    """The inverse of world_to_source."""
    local = points @ api.armature_orientation(armature).T * scale + offset
    world = np.array(armature.matrix_world, dtype=np.float64)
    return local @ world[:3, :3].T + world[:3, 3]


def _thin(points: np.ndarray, most: int) -> np.ndarray:
    """Consecutive duplicates dropped, then at most `most` points kept evenly (the ends kept)."""
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-6])
    points = points[keep]
    if len(points) > most:
        points = points[np.unique(np.round(np.linspace(0, len(points) - 1, most)).astype(int))]
    return points


def pose_asset_joints(armature, action, read) -> np.ndarray:
    """The pose [22, 3] an action (a Pose Library asset) gives the armature at its first frame: the
    action is put on the armature for the reading and taken off again (NLA muted meanwhile)."""
    animation = armature.animation_data or armature.animation_data_create()
    previous, use_nla = animation.action, animation.use_nla
    try:
        animation.action, animation.use_nla = action, False
        return read([action.frame_range[0]])[0]
    finally:
        animation.action, animation.use_nla = previous, use_nla


def part_of_joint(index: int, name: str) -> str:
    """The single body part a joint belongs to, by the core's rule (native/src/motion/body_parts.cpp)."""
    if index == 0:
        return "root"
    side = name.startswith("left_") or name.startswith("right_")
    if side and any(w in name for w in ("collar", "shoulder", "elbow", "wrist")):
        return "left_arm" if name.startswith("left_") else "right_arm"
    if side and any(w in name for w in ("hip", "knee", "ankle", "foot", "metatarsal", "toe")):
        return "left_leg" if name.startswith("left_") else "right_leg"
    if "neck" in name or "head" in name:
        return "head"
    return "spine"


_GROUPS = {"arms": ("left_arm", "right_arm"), "legs": ("left_leg", "right_leg"),
           "upper_body": ("spine", "head", "left_arm", "right_arm"), "lower_body": ("root", "left_leg", "right_leg")}


def part_joints(parts, joint_names) -> list:
    """The joint names of body parts (BODY_PARTS), in the skeleton's order."""
    wanted = {single for part in parts for single in _GROUPS.get(part, (part,))}
    return [name for i, name in enumerate(joint_names) if part_of_joint(i, name) in wanted]


def rig_mapping(armature, preset, overrides, skeleton) -> dict:
    """{joint: bone} of the armature's bone mapping."""
    source = bone_mapping.SourceSkeleton.of(skeleton)
    return bone_mapping.detect_mapping(keyframes.rig_of(armature).bone_names, source, preset, overrides)[1]


def kept_curves(armature, action, joints, preset, overrides, skeleton) -> tuple:
    """The quaternion and location F-curves of the bones that joints drive, as they are in action."""
    mapping = rig_mapping(armature, preset, overrides, skeleton)
    paths = {}
    for joint in joints:
        bone = mapping.get(joint)
        if bone:
            prefix = f'pose.bones["{bpy_escape(bone)}"].'
            paths[prefix + "rotation_quaternion"] = bone
            paths[prefix + "location"] = bone
    out = []
    for curve in action.fcurves:
        if curve.data_path in paths:
            co = np.empty(2 * len(curve.keyframe_points), dtype=np.float32)
            curve.keyframe_points.foreach_get("co", co)
            out.append((curve.data_path, curve.array_index, paths[curve.data_path], co.reshape(-1, 2)))
    return tuple(out)


def bpy_escape(name: str) -> str:
    import bpy

    return bpy.utils.escape_identifier(name)


def restore_curves(action, curves, first: float, last: float) -> None:
    """Puts saved F-curve keys (kept_curves) back into action between frames first and last."""
    for path, index, group, co in curves:
        curve = action.fcurves.find(path, index=index) or action.fcurves.new(path, index=index, action_group=group)
        points = curve.keyframe_points
        for point in reversed(list(points)):
            if first - 0.5 <= point.co[0] <= last + 0.5:
                points.remove(point, fast=True)
        inside = co[(co[:, 0] >= first - 0.5) & (co[:, 0] <= last + 0.5)]
        kept = len(points)
        points.add(len(inside))
        values = np.empty(2 * len(points), dtype=np.float32)
        points.foreach_get("co", values)
        values = values.reshape(-1, 2)
        values[kept:] = inside
        points.foreach_set("co", values.ravel())
        curve.update()


def estimated_seconds(generator, prompt: str) -> float:
    flowmotion = _flowmotion()
    if generator.has_length_estimator:
        return float(generator.estimate_seconds([prompt])[0])
    return float(flowmotion.generate.FALLBACK_SECONDS)


def _frames_of(seconds: float) -> int:
    """The generator's frames for a duration, rounded as the core rounds (half away from zero)."""
    return int(math.floor(seconds * source_fps() + 0.5))


def _check_frames(frames: int, what: str) -> None:
    flowmotion = _flowmotion()
    low, high = flowmotion.generate.MIN_SECONDS, flowmotion.generate.MAX_SECONDS
    if not low * source_fps() <= frames <= high * source_fps():
        raise ValueError(f"{what} lasts {frames / source_fps():.2f} s; one motion lasts {low} to {high} s "
                         "(a timeline makes longer ones)")


def plan(armature, direction: Direction, *, generator, prompt: str, seconds: Optional[float], start_frame: int,
         target: str, root_motion: str = "KEEP", preset="AUTO", overrides=None, scene=None, skeleton=None) -> Plan:
    """Reads what direction asks for off the armature and the scene -> the Plan (raises ValueError
    saying what does not fit). seconds: the motion's duration (None: the prompt's; with a
    continuation, the seconds appended)."""
    import bpy

    scene = scene or bpy.context.scene
    fps = scene_fps(scene)
    d = direction
    skeleton = skeleton or package.source_skeleton()
    animation = armature.animation_data
    action = animation.action if animation is not None else None
    out = Plan(options={}, seconds=seconds, start_frame=float(start_frame), target=target, loop=d.loop)
    timeline = d.timeline_rows
    if timeline:
        if d.fill_keys or d.keep_parts or d.loop != "NONE":
            raise ValueError("a timeline takes its duration from its rows: it does not loop, fill between keys "
                             "or keep parts of an action")
        out.timeline = tuple((str(p).strip(), float(s)) for p, s in timeline)
        for i, (row_prompt, row_seconds) in enumerate(out.timeline):
            if not row_prompt:
                raise ValueError(f"timeline row {i + 1} has no prompt")
        frames = sum(_frames_of(s) for _, s in out.timeline)
        limit = _flowmotion().generate.MAX_TIMELINE_SECONDS
        if frames > limit * source_fps() + 1e-6:
            raise ValueError(f"the timeline lasts {frames / source_fps():.1f} s; at most {limit:.0f} s")
        out.seconds = None
        out.timeline_strips = d.timeline_strips
        if d.timeline_strips:
            out.notes.append(f"one NLA strip per row: {len(out.timeline)} strips on a new track")
    world_anchored = (d.start_from != "NONE" or d.end_pose == "FRAME" or d.fill_keys or d.path_object is not None
                      or bool(d.keep_parts))
    if world_anchored:
        out.scale, out.offset = api.reading_placement(armature, preset=preset, overrides=overrides,
                                                      skeleton=skeleton)
    scale = out.scale if out.scale is not None else api.reading_placement(
        armature, preset=preset, overrides=overrides, skeleton=skeleton)[0]
    offset = out.offset if out.offset is not None else np.zeros(3)

    def read(frames=None, rest=False):
        return api.armature_joints(armature, frames, rest=rest, preset=preset, overrides=overrides, scale=scale,
                                   offset=offset, scene=scene, skeleton=skeleton)

    def need_action(what):
        if action is None:
            raise ValueError(f"{what} needs an active action on {armature.name}")
        return action

    keyframes_ = {}
    frames = None  # the motion's source frames, where the constraints need them known
    start_pose = None
    if d.fill_keys and d.start_from != "NONE":
        raise ValueError("Fill between keys starts on the range's first key: set Start to Free")
    if d.loop != "NONE":
        if target == "ACTIVE":
            raise ValueError("a loop is an action of its own: choose New action or Replace current as the result")
        if d.start_from == "ACTION":
            raise ValueError("a loop cannot continue an action (its first frame must be its last): start from the "
                             "current pose instead")
        if d.fill_keys or d.keep_parts:
            raise ValueError("a loop neither fills between keys nor keeps parts of an action")

    # The start.
    if d.start_from == "POSE":
        start_pose = read([start_frame])[0]
        out.options["start"] = start_pose
        out.pinned = (0,)
    elif d.start_from == "ACTION":
        need_action("Continue action")
        end = float(action.frame_range[1])
        carried = _flowmotion().directing.DEFAULT_START_FRAMES  # source frames the continuation carries on
        times = [end - (carried - 1 - i) * fps / source_fps() for i in range(carried)]
        joints = read(times)
        start_pose = joints[-1]
        out.options["start"] = joints
        out.first_written = carried - 1
        out.start_frame = end
        out.pinned = (carried - 1,)
        appended = seconds if seconds is not None else (None if timeline else estimated_seconds(generator, prompt))
        if not timeline:
            frames = carried + _frames_of(appended)
            _check_frames(frames, f"the continuation ({appended:.2f} s after {carried} frames of the action)")
    elif d.start_from != "NONE":
        raise ValueError(f"unknown start {d.start_from!r}; expected NONE, POSE or ACTION")

    # Fill between keys: the range's keyed poses, each on a frame of both rates.
    if d.fill_keys:
        need_action("Fill between keys")
        low, high = (d.fill_start, d.fill_end) if d.fill_end > d.fill_start else _action_keyed_range(action)
        low, high = int(low), int(high)
        keyed = [f for f in _keyed_frames(action, low, high) if low < f < high]
        frames = int(round((high - low) * source_fps() / fps)) + 1
        _check_frames(frames, f"frames {low} to {high}")
        pairs, used = [], set()
        for frame in [low, high] + keyed:  # the range's ends first: they always hold
            source = int(round((frame - low) * (frames - 1) / (high - low)))
            if source in used:
                out.notes.append(f"the key at frame {frame} is less than a frame of the generator's "
                                 f"{source_fps():.0f} fps from another: left out")
                continue
            used.add(source)
            pairs.append((frame, source))
        pairs.sort()
        poses = read([frame for frame, _ in pairs])
        # Only keyed bones: each later key holds the joints of the bones keyed on its frame; the first
        # holds the whole pose, which places the motion (the generator's frame 0 needs every joint).
        bones_at = _keyed_bones(action, low, high) if d.fill_keyed_only else {}
        mapping = rig_mapping(armature, preset, overrides, skeleton) if d.fill_keyed_only else {}
        source_skeleton, names = bone_mapping.SourceSkeleton.of(skeleton), list(skeleton.joint_names)
        for (frame, source), pose in zip(pairs, poses):
            if source == 0 or not d.fill_keyed_only:
                keyframes_[source] = pose
                continue
            held = bone_mapping.joints_held_by(bones_at.get(frame, ()), mapping, source_skeleton)
            if held:
                keyframes_[source] = {joint: pose[names.index(joint)] for joint in held}
        out.key_times = tuple((float(frame - low), float(source)) for frame, source in pairs)
        out.scene_frames = int(high - low) + 1
        out.start_frame = float(low)
        out.pinned = tuple(source for _, source in pairs if source in keyframes_)

    # Keep parts of the active action.
    if d.keep_parts:
        need_action("Keep")
        if d.start_from != "NONE":
            raise ValueError("Keep takes the whole of the action's frames: set Start to Free")
        low, high = action.frame_range
        frames = int(round((high - low) * source_fps() / fps)) + 1
        _check_frames(frames, f"the active action ({low:g} to {high:g})")
        step = (high - low) / (frames - 1)
        joints = read([low + t * step for t in range(frames)])
        extended = np.concatenate([joints, 2.0 * joints[-1:] - joints[-2:-1]])
        flowmotion = _flowmotion()
        features = flowmotion.features.extract(extended)
        floor = float(extended[..., 1].min())
        placement = flowmotion.directing.Placement(float(joints[0, 0, 0]), float(joints[0, 0, 2]),
                                                   float(facing_yaw(joints[0])))
        kept = flowmotion.generate.Motion(features=features, fps=source_fps(), skeleton=skeleton.name,
                                          prompt="kept", seed=0, placement=placement)
        out.options["keep"] = (kept, list(d.keep_parts))
        out.keep_placement, out.keep_floor = (placement.x, placement.z, placement.yaw), floor
        if {"root", "lower_body"} & set(d.keep_parts):
            out.keep_joints, out.keep_joint_indices = joints, (skeleton.joint_names.index("spine1"),)
        out.keep_curves = kept_curves(armature, action, part_joints(d.keep_parts, skeleton.joint_names),
                                      preset, overrides, skeleton)
        out.scene_frames = int(round(high - low)) + 1
        out.start_frame = float(low)
        out.seconds = None
        frames = None
        if set(d.keep_parts) & _LEG_PARTS:
            out.foot_lock = False
            out.notes.append("foot lock is off: the legs are the action's")

    # The motion's length where a constraint needs it before generating.
    needs_length = d.end_pose != "NONE" or (d.path_object is not None
                                            and (d.path_speed == "CONSTANT" or d.path_facing != "PROMPT"))
    if frames is None and needs_length and not d.keep_parts:
        if timeline:
            frames = sum(_frames_of(s) for _, s in out.timeline)
        else:
            length = seconds if seconds is not None else estimated_seconds(generator, prompt)
            frames = _frames_of(length)
            _check_frames(frames, "the motion")
    if frames is not None and not timeline and not d.keep_parts:
        out.seconds = frames / source_fps()

    # The end.
    if d.end_pose != "NONE":
        if d.fill_keys:
            raise ValueError("Fill between keys ends on the range's last key: set End to Free")
        if d.end_pose == "FRAME":
            keyframes_[frames - 1] = read([d.end_frame])[0]
        elif d.end_pose == "REST":
            out.end_shape = read(rest=True)[0]
        elif d.end_pose == "ACTION":
            if d.end_pose_action is None:
                raise ValueError("End on a pose asset needs the pose's action (a Pose Library asset)")
            out.end_shape = pose_asset_joints(armature, d.end_pose_action, read)
        else:
            raise ValueError(f"unknown end {d.end_pose!r}; expected NONE, FRAME, REST or ACTION")
        out.pinned = tuple(out.pinned) + (frames - 1,)

    # The path.
    if d.path_object is not None:
        points = world_to_source(armature, curve_points(d.path_object), scale, offset)[:, [0, 2]]
        points = _thin(points, MAX_PATH_POINTS)
        if len(points) < 2:
            raise ValueError(f"the curve {d.path_object.name} has no length")
        if start_pose is not None:
            begin = start_pose[0, [0, 2]]
            if np.linalg.norm(points[0] - begin) > PATH_JOIN_DISTANCE:
                out.notes.append(f"the curve starts {np.linalg.norm(points[0] - begin):.2f} m from the rig's pelvis: "
                                 "the motion goes there first")
                points = np.concatenate([begin[None], points])
            else:
                points[0] = begin
        timed = d.path_speed == "CONSTANT" or d.path_facing != "PROMPT"
        if timed:
            arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
            begin_time = out.first_written / source_fps()
            times = begin_time + arc / arc[-1] * ((frames - 1) / source_fps() - begin_time)
            rows = [times, points[:, 0], points[:, 1]]
            if d.path_facing == "ALONG":
                step = np.diff(points, axis=0)
                heading = np.arctan2(step[:, 0], step[:, 1])
                rows.append(np.concatenate([heading, heading[-1:]]))
            elif d.path_facing == "KEEP":
                pose = start_pose if start_pose is not None else read([start_frame])[0]
                rows.append(np.full(len(points), float(facing_yaw(pose))))
            out.options["path"] = np.stack(rows, axis=1)
        else:
            out.options["path"] = points

    # The loop.
    if d.loop == "CYCLE":
        out.options["loop"] = True
    elif d.loop == "IN_PLACE":
        out.options["loop"] = "in_place"
    elif d.loop != "NONE":
        raise ValueError(f"unknown loop {d.loop!r}; expected NONE, CYCLE or IN_PLACE")
    out.cycles = d.loop != "NONE" and d.cycles_modifier

    # A layer.
    if d.layer_prompt.strip():
        if not d.layer_parts:
            raise ValueError("the layer's prompt needs the body parts it moves (e.g. Right arm)")
        out.options["layers"] = [(d.layer_prompt.strip(), list(d.layer_parts))]

    if keyframes_:
        out.options["keyframes"] = keyframes_
    if root_motion == "IN_PLACE" and world_anchored:
        out.notes.append("root motion is In place: the motion's path over the ground is dropped")
    return out


def end_options(plan_: Plan, motion) -> dict:
    """The second pass of an end on a pose without a place (rest pose, pose asset): plan_'s options
    with that pose at the last frame, where the first pass's motion arrived and facing as it faced."""
    joints = motion.joints
    last = joints.shape[0] - 1
    pose = place_pose(plan_.end_shape, float(joints[last, 0, 0]), float(joints[last, 0, 2]),
                      float(facing_yaw(joints[last])))
    keys = dict(plan_.options.get("keyframes", {}))
    keys[last] = pose
    return {**plan_.options, "keyframes": keys}


def loop_heading_fixed(joints: np.ndarray, features: np.ndarray, in_place: bool) -> np.ndarray:
    """A loop's joints [F, J, 3] whose facing comes back to where it started: the generator's loop meets
    its first frame in the body's own frame, but its root may have turned (a few degrees) by the last,
    which a Cycles modifier cannot carry on. Frame t turns about its pelvis by -turn * t / (F - 1), and
    the pelvis's steps with it; an in-place loop's pelvis is brought back to its start."""
    frames = joints.shape[0]
    if frames < 2:
        return joints
    turned = -2.0 * float(np.sum(features[:frames - 1, 0]))  # the root's yaw at F-1 against frame 0
    turned = math.remainder(turned, 2.0 * math.pi)
    share = -turned * np.arange(frames) / (frames - 1)
    pelvis = joints[:, 0].copy()
    pelvis[:, 1] = 0.0
    steps = np.diff(pelvis, axis=0)
    path = np.concatenate([pelvis[:1], pelvis[:1] + np.cumsum(
        np.stack([_turn(step, a) for step, a in zip(steps, share[1:])]), axis=0)])
    if in_place:
        path -= (np.arange(frames) / (frames - 1))[:, None] * (path[-1] - path[0])
    out = np.empty_like(joints, dtype=np.float64)
    for t in range(frames):
        out[t] = _turn(joints[t] - pelvis[t], share[t]) + path[t]
    return out


def placed_joints(plan_: Plan, motion) -> np.ndarray:
    """The motion's joints [F, 22, 3] as they go on the rig: a kept motion's placement and floor put
    back, a loop's turn taken out."""
    if plan_.keep_placement is not None:
        flowmotion = _flowmotion()
        x, z, yaw = plan_.keep_placement
        motion = dataclasses.replace(motion, placement=flowmotion.directing.Placement(x, z, yaw))
        joints = np.array(motion.joints, dtype=np.float64)
        joints[..., 1] += plan_.keep_floor
        if plan_.keep_joints is not None:
            indices = list(plan_.keep_joint_indices)
            joints[:, indices] = plan_.keep_joints[:joints.shape[0], indices]
    else:
        joints = np.array(motion.joints, dtype=np.float64)
    if plan_.loop != "NONE":
        joints = loop_heading_fixed(joints, motion.features, plan_.loop == "IN_PLACE")
    return joints


def row_spans(plan_: Plan, frames: int, times: np.ndarray) -> list:
    """(first, last) written frame of each timeline row of a motion of `frames` written at `times`
    (Plan.output_times): cut at the written frame nearest each row's first source frame, which both
    neighbours keep (one strip ends on it, the next starts on it). The rows' frames are the motion's
    last ones (a continuation's carried frames come first)."""
    counts = [_frames_of(s) for _, s in plan_.timeline]
    starts = frames - sum(counts) + np.cumsum([0] + counts[:-1])
    cuts = np.round(np.interp(starts, times, np.arange(len(times)))).astype(int)
    cuts[0] = 0
    ends = list(cuts[1:]) + [len(times) - 1]
    return [(int(first), int(last)) for first, last in zip(cuts, ends)]


def apply(plan_: Plan, armature, motion, *, preset="AUTO", overrides=None, foot_lock=True, root_motion="KEEP",
          target=None, name="FlowMotion", row_names=None, scene=None, skeleton=None, contacts=None) -> list:
    """Writes one generated motion with plan_ onto armature -> [the action], or with timeline strips
    the rows' actions (named row_names, default the rows' prompts; the track named name). contacts
    [F, 4]: the motion's foot contacts (for foot lock)."""
    import bpy

    scene = scene or bpy.context.scene
    fps = scene_fps(scene)
    joints = placed_joints(plan_, motion)
    frames = joints.shape[0]
    times = plan_.output_times(frames, fps)
    if times[-1] > frames - 1 + 1e-6:
        raise ValueError(f"the motion has {frames} frames; the plan needs {times[-1]:.1f}")
    pinned = list(plan_.pinned)
    if plan_.loop != "NONE":
        pinned += [0, frames - 1]
    pinned_output = [float(np.interp(p, times, np.arange(len(times)))) for p in pinned
                     if times[0] - 1e-6 <= p <= times[-1] + 1e-6]
    lock = foot_lock and plan_.foot_lock and contacts is not None
    placing = dict(preset=preset, overrides=overrides, foot_lock=lock, in_place=root_motion == "IN_PLACE",
                   skeleton=skeleton, scale=plan_.scale, offset=plan_.offset, times=times, pinned=pinned_output)
    if plan_.timeline_strips:
        result = api.retarget_onto(armature, joints, contacts if lock else None, fps=fps, **placing)
        names = row_names or [prompt for prompt, _ in plan_.timeline]
        return keyframes.write_strips(armature, result, row_spans(plan_, frames, times), names,
                                      start_frame=plan_.start_frame, track_name=name)
    action = api.apply_motion(armature, joints, contacts if lock else None, start_frame=plan_.start_frame,
                              target=target or plan_.target, name=name, scene=scene, **placing)
    if plan_.keep_curves:
        restore_curves(action, plan_.keep_curves, plan_.start_frame, plan_.start_frame + len(times) - 1)
    if plan_.cycles:
        keyframes.make_cyclic(action, with_offset=plan_.loop == "CYCLE" and root_motion != "IN_PLACE")
    return [action]


def request_for(values, generator, *, scene, skeleton):
    """(jobs.GenerationRequest, Plan or None, notes) for a namespace of the Generate operator's
    settings (operators.generation_values): the scene read for what the directing settings ask."""
    from . import jobs, properties

    timeline_given = bool(getattr(values, "use_timeline", False) and len(getattr(values, "timeline", ())))
    if not values.prompt and not timeline_given:
        raise ValueError("the prompt is empty: describe the motion, e.g. 'a person jumps forward'")
    steps, solver = properties.QUALITY_PRESETS[values.quality]
    seconds = None if values.auto_duration else values.seconds
    direction = Direction.of(values)
    plan_ = None
    if direction.directed():
        if values.armature is None:
            raise ValueError("directing needs an armature: select one, or pick it as the target")
        plan_ = plan(values.armature, direction, generator=generator, prompt=values.prompt or "a person",
                     seconds=seconds, start_frame=values.start_frame, target=values.result_target,
                     root_motion=values.root_motion, preset=values.mapping_preset, overrides=values.overrides,
                     scene=scene, skeleton=skeleton)
        seconds = plan_.seconds
    prompt = " | ".join(p for p, _ in plan_.timeline) if plan_ is not None and plan_.timeline else values.prompt
    second = None
    if plan_ is not None and plan_.end_shape is not None:
        def second(motion, plan_=plan_):
            return end_options(plan_, motion)
    request = jobs.GenerationRequest(
        prompt=prompt, seconds=seconds, seed=values.seed, variations=values.variations, guidance=values.guidance,
        steps=steps, solver=solver, compose=values.compose, smooth=values.smooth,
        precision=properties.network_precision(), options=dict(plan_.options) if plan_ is not None else {},
        timeline=plan_.timeline if plan_ is not None else (), second_pass=second)
    return request, plan_, list(plan_.notes) if plan_ is not None else []


def write_take(values, motion, plan_: Optional[Plan], *, name: str, scene, skeleton):
    """Puts one generated motion on values.armature with the retargeting settings in values, as plan_
    says (None: a plain motion, from values.start_frame) -> the action (with timeline strips, the first
    row's), each action made given a fake user so that a take replaced by the next one stays in the
    saved file."""
    from . import jobs, operators

    contacts = jobs.contacts_of(motion, skeleton) if values.foot_lock else None
    if plan_ is not None:
        row_names = [operators.take_name(prompt, motion.seed) for prompt, _ in plan_.timeline]
        actions = apply(plan_, values.armature, motion, preset=values.mapping_preset, overrides=values.overrides,
                        foot_lock=values.foot_lock, root_motion=values.root_motion, name=name, row_names=row_names,
                        scene=scene, skeleton=skeleton, contacts=contacts)
    else:
        actions = [api.apply_motion(
            values.armature, motion.joints, contacts, preset=values.mapping_preset, overrides=values.overrides,
            foot_lock=values.foot_lock and contacts is not None, in_place=values.root_motion == "IN_PLACE",
            start_frame=values.start_frame, target=values.result_target, source_fps=motion.fps,
            name=name, scene=scene, skeleton=skeleton)]
    for action in actions:
        action.use_fake_user = True
    if getattr(values, "fit_frame_range", False):
        start, end = actions[0].frame_range[0], actions[-1].frame_range[1]
        scene.frame_start, scene.frame_end = int(round(start)), max(int(round(end)), int(round(start)))
    return actions[0]
