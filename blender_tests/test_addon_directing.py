"""Directed generation on real armatures with a real (tiny) model, checked by measurement in the
scene: a motion started from the rig's pose starts in it, a continuation takes over from the action's
end, keyed poses are passed through at their keys, a curve is followed, a loop's seam closes through
the Cycles modifier, kept parts stay the action's, a timeline becomes one action; one undo step takes
each back, and saving keeps everything. Rigs: Rigify's human metarig (Z up, metres) and a Mixamo-named
rig turned and scaled as an FBX import (Y up, centimetres), both moved and turned in the world so that
every coordinate frame between the scene and the generator is exercised."""

import json
import math

import bpy
import numpy as np
import pytest
from mathutils import Matrix, Quaternion, Vector

from addon_support import addon, addon_zip, installed, model, skeleton, tiny_checkpoint  # noqa: F401  (fixtures)
from test_addon_retarget import add_rig

SCENE_FPS = 24
RIGS = ["human", "mixamo"]
# What the issue asks for (metres).
START_TOLERANCE = 0.01   # the first frame's bones against the pose it started from
KEY_TOLERANCE = 0.02     # keyed bones at their keys
PATH_TOLERANCE = 0.05    # the pelvis against the curve
SEAM_TOLERANCE = 0.01    # a loop's seam
QUICK = dict(quality="DRAFT", seed=3)


@pytest.fixture
def scene(addon):
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = SCENE_FPS, 1.0
    scene.frame_start, scene.frame_current = 1, 1
    addon.preferences.get().model_path = ""  # the bundled (tiny) model
    return scene


def placed_rig(kind, skeleton):
    """A rig of kind, moved off the origin and turned about the world's up axis (an FBX-like Mixamo rig
    keeps its 90-degree turn about X and 1/100 scale under that) -> (armature, root bone)."""
    armature, root = add_rig(kind, skeleton)
    turn = Matrix.Translation((1.5, -0.8, 0.0)) @ Matrix.Rotation(math.radians(35.0), 4, "Z")
    armature.matrix_world = turn @ armature.matrix_world
    bpy.context.view_layer.update()
    return armature, root


def mapped_bones(addon, armature, skeleton):
    """{joint: bone} of the rig's mapping."""
    return addon.api.retarget_onto(armature, np.zeros((2, 22, 3)), skeleton=skeleton).mapping


def heads(armature, bones, frames):
    """World positions of the bones' heads at each scene frame (subframes allowed) -> [F, B, 3]."""
    scene = bpy.context.scene
    out = np.empty((len(frames), len(bones), 3))
    for i, frame in enumerate(frames):
        whole = int(math.floor(frame))
        scene.frame_set(whole, subframe=frame - whole)
        world = armature.matrix_world
        out[i] = [tuple(world @ armature.pose.bones[b].head) for b in bones]
    return out


def static_heads(armature, bones):
    bpy.context.view_layer.update()
    world = armature.matrix_world
    return np.array([tuple(world @ armature.pose.bones[b].head) for b in bones])


def pose_by_hand(armature, mapping):
    """A pose an animator might set: the hips moved and turned, a leg lifted, an arm raised, the spine
    bent (on the mapped bones, in their own local axes)."""
    bones = armature.pose.bones
    root = bones[mapping["pelvis"]]
    root.rotation_mode = "QUATERNION"
    root.rotation_quaternion = Quaternion((0.0, 1.0, 0.0), math.radians(20.0))
    root.location = Vector((0.0, 0.08, 0.0)) * (100.0 if armature.name.startswith("mixamo") else 1.0)
    for joint, axis, degrees in (("left_hip", (1.0, 0.0, 0.0), 35.0), ("left_knee", (1.0, 0.0, 0.0), 50.0),
                                 ("right_shoulder", (0.0, 0.0, 1.0), 60.0), ("right_elbow", (1.0, 0.0, 0.0), 40.0),
                                 ("spine2", (1.0, 0.0, 0.0), 12.0), ("head", (0.0, 0.0, 1.0), 15.0)):
        bone = bones[mapping[joint]]
        bone.rotation_mode = "QUATERNION"
        bone.rotation_quaternion = Quaternion(axis, math.radians(degrees))
    bpy.context.view_layer.update()


def error_line(name, error, bones=None):
    worst = np.unravel_index(np.argmax(error), error.shape)
    where = f" ({bones[worst[-1]]})" if bones is not None else ""
    print(f"\n{name}: max {error.max() * 100:.3f} cm{where}, mean {error.mean() * 100:.3f} cm")
    return error.max()


# ----------------------------------------------------------------------------------------------------
# Start from the rig's pose; continue the active action (Extend)


@pytest.mark.parametrize("kind", RIGS)
def test_a_motion_started_from_the_rigs_pose_starts_in_it(addon, scene, skeleton, kind):
    armature, _ = placed_rig(kind, skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    pose_by_hand(armature, mapping)
    bones = list(mapping.values())
    before = static_heads(armature, bones)
    action = addon.api.generate(armature, "a person walks forward", seconds=2.0, start_from="POSE",
                                start_frame=10, **QUICK)
    assert action.frame_range[0] == 10.0
    after = heads(armature, bones, [10, 11])
    error = np.linalg.norm(after[0] - before, axis=-1)
    assert error_line(f"{kind}: first frame against the pose it started from", error, bones) < START_TOLERANCE
    # The motion moves on from there (not a frozen pose), without a jump: the next frame stays near.
    step = np.linalg.norm(after[1] - after[0], axis=-1).max()
    print(f"{kind}: the first frame's step {step * 100:.2f} cm")
    assert step < 0.1


@pytest.mark.parametrize("kind", RIGS)
def test_extend_appends_to_the_active_action_without_a_pop(addon, scene, skeleton, model, kind):
    armature, _ = placed_rig(kind, skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    bones = list(mapping.values())
    first = addon.api.generate(armature, "a person walks forward", seconds=1.5, generator=model, **QUICK)
    start, end = first.frame_range
    keys_before = {(c.data_path, c.array_index): [tuple(k.co) for k in c.keyframe_points] for c in first.fcurves}
    end_heads = heads(armature, bones, [end - 2, end - 1, end])
    action = addon.api.extend(armature, "a person jumps", seconds=1.0, generator=model, **QUICK)
    assert action == first and armature.animation_data.action == first
    assert action.frame_range[0] == start and action.frame_range[1] == end + 24  # 1 s at 24 fps
    for curve in action.fcurves:  # the action's own keys up to its old end are as they were
        kept = [tuple(k.co) for k in curve.keyframe_points if k.co[0] < end]
        assert kept == keys_before[(curve.data_path, curve.array_index)][:-1]
    after = heads(armature, bones, [end, end + 1, end + 2])
    error = np.linalg.norm(after[0] - end_heads[2], axis=-1)
    assert error_line(f"{kind}: extended action at the old end frame", error, bones) < START_TOLERANCE
    # The speed carries on: the step across the seam changes no more than the motion's own steps do.
    whole = heads(armature, bones, range(int(start), int(action.frame_range[1]) + 1))
    steps = np.linalg.norm(np.diff(whole, axis=0), axis=-1)  # [F - 1, B]
    change = np.abs(np.diff(steps, axis=0)).max(axis=1)  # [F - 2]: the largest change of a bone's step
    seam = int(end - start) - 1  # the change from the step into the old end to the step out of it
    print(f"{kind}: a bone's step changes by {change[seam] * 100:.2f} cm across the seam; the old "
          f"action's own steps by up to {change[:seam].max() * 100:.2f} cm, the new part's by up to "
          f"{change[seam + 1:].max() * 100:.2f} cm")
    assert change[seam] <= max(change[:seam].max(), change[seam + 1:].max())


# ----------------------------------------------------------------------------------------------------
# Fill between keys


def sparse_action(addon, armature, mapping, frames, dense_prompt="a person walks forward", joints=None):
    """A blocking pass: a generated motion's poses keyed on a few frames only (rotations of the mapped
    bones, or of those of joints, and the root's location, Bezier between) -> the action, active. The
    bones left unkeyed hold the pose of the last frame read."""
    dense = addon.api.generate(armature, dense_prompt, seconds=3.0, quality="DRAFT", seed=11)
    sparse = bpy.data.actions.new("blocking")
    armature.animation_data.action = sparse
    values = {}
    for frame in frames:
        armature.animation_data.action = dense
        bpy.context.scene.frame_set(frame)
        values[frame] = {b: (tuple(armature.pose.bones[b].rotation_quaternion), tuple(armature.pose.bones[b].location))
                         for b in mapping.values()}
    armature.animation_data.action = sparse
    root = mapping["pelvis"]
    keyed = {mapping[j] for j in joints} if joints is not None else set(mapping.values())
    for frame in frames:
        for bone, (rotation, location) in values[frame].items():
            pose_bone = armature.pose.bones[bone]
            if bone not in keyed:
                continue
            pose_bone.rotation_quaternion = rotation
            pose_bone.keyframe_insert("rotation_quaternion", frame=frame, group=bone)
            if bone == root:
                pose_bone.location = location
                pose_bone.keyframe_insert("location", frame=frame, group=bone)
    bpy.data.actions.remove(dense)
    return sparse


@pytest.mark.parametrize("kind", RIGS)
def test_fill_between_keys_passes_through_the_keyed_poses(addon, scene, skeleton, kind):
    armature, _ = placed_rig(kind, skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    bones = list(mapping.values())
    keys = [1, 10, 25, 37, 49]  # 10 and 37 fall between the generator's frames at 24 fps
    sparse = sparse_action(addon, armature, mapping, keys + [60])
    keyed = heads(armature, bones, keys)
    take = addon.api.generate_take(armature, "a person walks forward", fill_keys=True, fill_start=1, fill_end=49,
                                   result_target="ACTIVE", **QUICK)
    action = take.action
    assert action == sparse and action.frame_range[1] == 60.0
    root_curve = action.fcurves.find(f'pose.bones["{mapping["pelvis"]}"].location', index=0)
    frames = sorted(int(k.co[0]) for k in root_curve.keyframe_points)
    assert frames == list(range(1, 50)) + [60]  # every frame of the range, the key after it kept
    got = heads(armature, bones, keys)
    error = np.linalg.norm(got - keyed, axis=-1)
    assert error_line(f"{kind}: keyed bones at their keys {keys}", error, bones) < KEY_TOLERANCE


# The bones of a blocking pass that keys the hips and the left leg only (rotations; the root's location).
KEYED_LEG = ("pelvis", "left_hip", "left_knee", "left_ankle")
# The joints those bones hold: their heads, and what their poses carry (the pelvis's hips and spine1,
# the ankle's toe), whether a bone is keyed on rotation only or not.
HELD_BY_KEYED_LEG = ("pelvis", "left_hip", "right_hip", "spine1", "left_knee", "left_ankle", "left_foot")


@pytest.mark.parametrize("kind", RIGS)
def test_fill_between_only_the_keyed_bones_holds_their_joints_and_frees_the_rest(addon, scene, skeleton, model,
                                                                                 kind):
    from flowmotion_blender import bone_mapping

    armature, _ = placed_rig(kind, skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    keys = [1, 10, 25, 37, 49]
    sparse = sparse_action(addon, armature, mapping, keys, joints=KEYED_LEG)
    held = bone_mapping.joints_held_by([mapping[j] for j in KEYED_LEG], mapping,
                                       bone_mapping.SourceSkeleton.of(skeleton))
    assert held == HELD_BY_KEYED_LEG
    held_bones = [mapping[j] for j in held]
    free_bones = [b for j, b in mapping.items() if j not in held]
    keyed, takes = {}, {}
    for keyed_only in (True, False):
        armature.animation_data.action = sparse
        for bone in free_bones:  # the unkeyed bones as the blocking left them, whatever the take before did
            armature.pose.bones[bone].rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
        keyed[keyed_only] = heads(armature, held_bones + free_bones, keys)
        action = addon.api.fill_between_keys(armature, "a person walks forward", 1, 49, keyed_only=keyed_only,
                                             generator=model, **QUICK)
        takes[keyed_only] = heads(armature, held_bones + free_bones, keys)
        assert action != sparse and tuple(action.frame_range) == (1.0, 49.0)
    error = np.linalg.norm(takes[True][:, :len(held)] - keyed[True][:, :len(held)], axis=-1)
    assert error_line(f"{kind}: the keyed bones' joints at their keys, only keyed bones", error,
                      held_bones) < KEY_TOLERANCE
    whole = np.linalg.norm(takes[False] - keyed[False], axis=-1)
    assert error_line(f"{kind}: every bone at the keys, whole body", whole, held_bones + free_bones) < KEY_TOLERANCE
    # The range's first key holds the whole pose (it places the motion); the later ones leave the rest free.
    free = np.linalg.norm(takes[True][1:, len(held):] - takes[False][1:, len(held):], axis=-1)
    print(f"{kind}: the unkeyed bones at the keys up to {free.max() * 100:.1f} cm (mean {free.mean() * 100:.1f} cm) "
          "from the whole-body fill's")
    assert free.max() > 5 * KEY_TOLERANCE, "the unkeyed bones follow the prompt, not the blocking's pose"


# ----------------------------------------------------------------------------------------------------
# Follow a curve


def forward_of(armature, mapping, frames):
    """The body's facing in the world at each frame, as a unit vector on the ground [F, 2]: the hips'
    and shoulders' across line (left minus right) crossed with up."""
    names = [mapping[j] for j in ("left_hip", "right_hip", "left_shoulder", "right_shoulder")]
    h = heads(armature, names, frames)
    across = (h[:, 0] - h[:, 1]) + (h[:, 2] - h[:, 3])
    forward = np.stack([across[:, 1], -across[:, 0]], axis=1)  # across x up (Z)
    return forward / np.linalg.norm(forward, axis=1, keepdims=True)


def ground_curve(armature, mapping, name="Path"):
    """A Bezier curve on the ground from under the rig's hips, ahead of it for 1.2 m, then bending 1 m
    to its left over 1.5 m (world metres, whatever the rig's own units) -> the curve object."""
    hips = static_heads(armature, [mapping["left_hip"], mapping["right_hip"]]).mean(axis=0)
    forward = forward_of(armature, mapping, [bpy.context.scene.frame_current])[0]
    left = np.array([-forward[1], forward[0]])
    start = hips[:2]
    points = [start, start + 1.2 * forward, start + 2.4 * forward + 1.0 * left]
    data = bpy.data.curves.new(name, "CURVE")
    data.dimensions = "3D"
    spline = data.splines.new("BEZIER")
    spline.bezier_points.add(len(points) - 1)
    for point, xy in zip(spline.bezier_points, points):
        point.co = (xy[0], xy[1], 0.0)
        point.handle_left_type = point.handle_right_type = "AUTO"
    curve = bpy.data.objects.new(name, data)
    bpy.context.collection.objects.link(curve)
    bpy.context.view_layer.update()
    return curve


def polyline_distance(points, line):
    """Horizontal distance [N] of points [N, 2] from a polyline [M, 2], and arc length along it [N]."""
    a, b = line[:-1], line[1:]
    ab = b - a
    u = np.clip(np.einsum("nmk,mk->nm", points[:, None] - a[None], ab) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    nearest = a[None] + u[..., None] * ab[None]
    distance = np.linalg.norm(points[:, None] - nearest, axis=-1)
    best = np.argmin(distance, axis=1)
    lengths = np.concatenate([[0.0], np.cumsum(np.linalg.norm(ab, axis=1))])
    along = lengths[best] + u[np.arange(len(points)), best] * np.linalg.norm(ab, axis=1)[best]
    return distance[np.arange(len(points)), best], along


def test_a_curve_is_its_first_spline_whatever_its_bevel(addon):
    from flowmotion_blender import directing

    data = bpy.data.curves.new("square", "CURVE")
    data.bevel_depth, data.extrude = 0.2, 0.1  # a tube: its mesh is no path, the spline is
    spline = data.splines.new("POLY")
    spline.points.add(3)
    for point, xy in zip(spline.points, [(0, 0), (1, 0), (1, 1), (0, 1)]):
        point.co = (xy[0], xy[1], 0.0, 1.0)
    spline.use_cyclic_u = True
    curve = bpy.data.objects.new("square", data)
    curve.location = (2.0, 3.0, 0.0)
    bpy.context.collection.objects.link(curve)
    bpy.context.view_layer.update()
    points = directing.curve_points(curve)
    np.testing.assert_allclose(points[:, :2], [(2, 3), (3, 3), (3, 4), (2, 4), (2, 3)], atol=1e-6)
    with pytest.raises(ValueError, match="must be a curve object"):
        directing.curve_points(bpy.data.objects["Cube"])


@pytest.mark.parametrize("kind", RIGS)
@pytest.mark.parametrize("speed, facing", [("PROMPT", "PROMPT"), ("CONSTANT", "ALONG"), ("CONSTANT", "KEEP")])
def test_the_pelvis_follows_a_curve(addon, scene, skeleton, model, kind, speed, facing):
    from flowmotion_blender import directing

    armature, _ = placed_rig(kind, skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    curve = ground_curve(armature, mapping)
    line = directing.curve_points(curve)[:, :2]
    facing_before = forward_of(armature, mapping, [1])[0]
    prompt = "a person walks sideways to the left" if facing == "KEEP" else "a person walks forward"
    action = addon.api.follow_curve(armature, prompt, curve, speed=speed, facing=facing, seconds=3.0,
                                    generator=model, **QUICK)
    frames = list(range(int(action.frame_range[0]), int(action.frame_range[1]) + 1))
    pelvis = heads(armature, [mapping["pelvis"]], frames)[:, 0, :2]
    distance, along = polyline_distance(pelvis, line)
    length = np.sum(np.linalg.norm(np.diff(line, axis=0), axis=1))
    label = f"{kind}, speed {speed}, facing {facing}"
    error_line(f"{label}: the pelvis bone off the curve", distance)
    ends = np.linalg.norm(pelvis[[0, -1]] - line[[0, -1]], axis=1)
    print(f"{label}: first and last frame {ends[0] * 100:.2f} and {ends[1] * 100:.2f} cm from the curve's ends")
    assert distance.max() < PATH_TOLERANCE and ends.max() < PATH_TOLERANCE
    if speed == "CONSTANT":  # along the curve in proportion to time
        expected = length * np.arange(len(frames)) / (len(frames) - 1)
        lag = np.abs(along - expected)
        print(f"{label}: ahead of or behind constant speed by at most {lag.max() * 100:.2f} cm")
        assert lag.max() < PATH_TOLERANCE
    forward = forward_of(armature, mapping, frames)
    if facing == "KEEP":
        off = np.degrees(np.arccos(np.clip(forward @ facing_before, -1.0, 1.0)))
        print(f"{label}: facing off the rig's own by at most {off.max():.1f} degrees")
        assert off.max() < 15.0
    if facing == "ALONG":
        tangent = np.gradient(pelvis, axis=0)
        tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-9)
        off = np.degrees(np.arccos(np.clip(np.sum(forward * tangent, axis=1), -1.0, 1.0)))
        print(f"{label}: facing off the way the pelvis goes by {np.median(off):.1f} degrees (median), "
              f"at most {off.max():.1f}")
        assert np.median(off) < 15.0


# ----------------------------------------------------------------------------------------------------
# Loops


@pytest.mark.parametrize("kind", RIGS)
@pytest.mark.parametrize("loop", ["CYCLE", "IN_PLACE"])
def test_a_loop_closes_through_the_cycles_modifier(addon, scene, skeleton, model, kind, loop):
    armature, _ = placed_rig(kind, skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    bones = list(mapping.values())
    action = addon.api.generate_loop(armature, "a person walks forward", loop=loop, seconds=2.0, generator=model,
                                     **QUICK)
    assert action.use_cyclic and action.use_frame_range
    first, last = (int(f) for f in action.frame_range)
    assert last - first == round(39 * SCENE_FPS / 20)  # 2 s: 40 frames, 39 steps, on whole 24 fps frames
    root_location = f'pose.bones["{mapping["pelvis"]}"].location'
    for curve in action.fcurves:
        modes = {(m.mode_before, m.mode_after) for m in curve.modifiers if m.type == "CYCLES"}
        offset = loop == "CYCLE" and curve.data_path == root_location
        assert modes == {("REPEAT_OFFSET",) * 2 if offset else ("REPEAT",) * 2}, curve.data_path
    period = last - first
    cycle = heads(armature, bones, [first + j for j in range(4)])
    next_cycle = heads(armature, bones, [last + j for j in range(4)])  # through the Cycles modifier
    pelvis = bones.index(mapping["pelvis"])
    travel = next_cycle[0, pelvis] - cycle[0, pelvis]
    error = np.linalg.norm(next_cycle - cycle - travel, axis=-1)
    print(f"\n{kind}, {loop}: a cycle of {period} frames travels {np.linalg.norm(travel[:2]) * 100:.1f} cm")
    assert error_line(f"{kind}, {loop}: the next cycle's first frames against the first cycle's", error,
                      bones) < SEAM_TOLERANCE
    if loop == "IN_PLACE":
        assert np.linalg.norm(travel) < SEAM_TOLERANCE
    else:
        assert np.linalg.norm(travel[:2]) > 0.3  # it walks on
    # The seam is no jump: a bone's step changes over it no more than the cycle's own steps do.
    whole = heads(armature, bones, range(first, last + 3))
    steps = np.linalg.norm(np.diff(whole, axis=0), axis=-1)
    change = np.abs(np.diff(steps, axis=0)).max(axis=1)
    seam = period - 1  # from the step into the last frame to the step out of it into the next cycle
    print(f"{kind}, {loop}: a bone's step changes by {change[seam] * 100:.2f} cm over the seam, by up to "
          f"{change[:seam].max() * 100:.2f} cm within the cycle")
    assert change[seam] <= change[:seam].max()


def test_a_loop_from_the_rigs_pose_starts_and_ends_in_it(addon, scene, skeleton, model):
    armature, _ = placed_rig("human", skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    pose_by_hand(armature, mapping)
    bones = list(mapping.values())
    before = static_heads(armature, bones)
    action = addon.api.generate_loop(armature, "a person waves with both hands", loop="IN_PLACE", seconds=2.0,
                                     start_from="POSE", generator=model, **QUICK)
    first, last = (int(f) for f in action.frame_range)
    ends = heads(armature, bones, [first, last, last + 1, first + 1])
    assert error_line("a loop from the rig's pose: its first frame against the pose",
                      np.linalg.norm(ends[0] - before, axis=-1), bones) < START_TOLERANCE
    assert error_line("a loop from the rig's pose: its last frame against the pose",
                      np.linalg.norm(ends[1] - before, axis=-1), bones) < SEAM_TOLERANCE
    assert np.linalg.norm(ends[2] - ends[3], axis=-1).max() < SEAM_TOLERANCE  # the next cycle, via the modifier


# ----------------------------------------------------------------------------------------------------
# Layers: keep parts of the action; a second prompt on some body parts


LOWER_BODY = ("pelvis", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle",
              "left_foot", "right_foot")


@pytest.mark.parametrize("kind", RIGS)
def test_keep_the_lower_body_and_regenerate_the_rest(addon, scene, skeleton, model, kind):
    armature, _ = placed_rig(kind, skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    lower = [mapping[j] for j in LOWER_BODY]
    upper = [mapping[j] for j in ("left_wrist", "right_wrist", "head", "left_elbow", "right_elbow")]
    base = addon.api.generate(armature, "a person walks forward", seconds=3.0, generator=model, **QUICK)
    frames = list(range(int(base.frame_range[0]), int(base.frame_range[1]) + 1))
    before = heads(armature, lower + upper, frames)
    action = addon.api.regenerate_parts(armature, "a person waves with both hands above the head",
                                        keep=("lower_body",), generator=model, **QUICK)
    assert action != base and tuple(action.frame_range) == tuple(base.frame_range)
    after = heads(armature, lower + upper, frames)
    kept = np.linalg.norm(after[:, :len(lower)] - before[:, :len(lower)], axis=-1)
    assert error_line(f"{kind}: the kept lower body against the action's", kept, lower) < KEY_TOLERANCE / 2
    changed = np.linalg.norm(after[:, len(lower):] - before[:, len(lower):], axis=-1)
    print(f"{kind}: the regenerated upper body moves up to {changed.max() * 100:.1f} cm from the action's")
    assert changed.max() > 0.1


def test_a_layer_moves_its_body_parts_to_its_own_prompt(addon, scene, skeleton, model):
    armature, _ = placed_rig("human", skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    arm = [mapping[j] for j in ("right_elbow", "right_wrist")]
    take = addon.api.generate_take(armature, "a person walks forward", seconds=3.0, generator=model,
                                   layer_prompt="a person waves with the right hand", layer_parts={"right_arm"},
                                   **QUICK)
    assert take.plan.options["layers"] == [("a person waves with the right hand", ["right_arm"])]
    frames = list(range(int(take.action.frame_range[0]), int(take.action.frame_range[1]) + 1))
    waving = heads(armature, arm + [mapping["head"]], frames)
    addon.api.generate(armature, "a person walks forward", seconds=3.0, generator=model, **QUICK)
    walking = heads(armature, arm + [mapping["head"]], frames)
    # The wrist rises above the head in the layered take, not in the walk alone (Z up).
    raised = (waving[:, 1, 2] - waving[:, 2, 2]).max(), (walking[:, 1, 2] - walking[:, 2, 2]).max()
    print(f"\nthe right wrist at most {raised[0] * 100:.0f} cm above the head with the layer, "
          f"{raised[1] * 100:.0f} cm without")
    assert raised[0] > raised[1] + 0.1


# ----------------------------------------------------------------------------------------------------
# End on a pose


def bone_angles(armature, bones, frame, reference):
    """Degrees between each bone's pose rotation at frame and reference {bone: quaternion}."""
    bpy.context.scene.frame_set(frame)
    return np.array([math.degrees(armature.pose.bones[b].rotation_quaternion.rotation_difference(
        reference[b]).angle) for b in bones])


@pytest.mark.parametrize("kind", RIGS)
def test_end_on_the_pose_at_a_frame(addon, scene, skeleton, model, kind):
    armature, _ = placed_rig(kind, skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    bones = list(mapping.values())
    addon.api.generate(armature, "a person walks forward", seconds=3.0, generator=model, **QUICK)
    start, end = heads(armature, bones, [1, 50])
    action = addon.api.generate(armature, "a person jumps forward", seconds=2.0, start_from="POSE", start_frame=1,
                                end_pose="FRAME", end_frame=50, generator=model, **QUICK)
    last = int(action.frame_range[1])
    assert last == 1 + round(39 * SCENE_FPS / 20)
    got = heads(armature, bones, [1, last])
    assert error_line(f"{kind}: the first frame against the pose at frame 1", np.linalg.norm(got[0] - start, axis=-1),
                      bones) < START_TOLERANCE
    assert error_line(f"{kind}: the last frame against the pose at frame 50", np.linalg.norm(got[1] - end, axis=-1),
                      bones) < KEY_TOLERANCE


@pytest.mark.parametrize("end", ["REST", "ACTION"])
def test_end_on_the_rest_pose_or_a_pose_asset_where_the_motion_arrives(addon, scene, skeleton, model, end):
    armature, _ = placed_rig("human", skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    # The bones whose direction the generator's 22 joints carry: not the pelvis (it turns to face where
    # the motion goes), nor the head's, hands' and toes' own turn (no joint beyond them says it).
    unsaid = {"pelvis", "head", "left_wrist", "right_wrist", "left_foot", "right_foot"}
    joints = [j for j in mapping if j not in unsaid]
    bones = [mapping[j] for j in joints]
    asset = None
    if end == "ACTION":  # a Pose Library asset: an action holding a pose on its first frame
        pose_by_hand(armature, mapping)
        asset = bpy.data.actions.new("arms up")
        armature.animation_data_create().action = asset
        for bone in mapping.values():
            armature.pose.bones[bone].keyframe_insert("rotation_quaternion", frame=1, group=bone)
        asset.asset_mark()
        armature.animation_data.action = None
        for bone in armature.pose.bones:  # back to rest, as the asset is applied to a rig at rest
            bone.rotation_quaternion, bone.location = Quaternion(), Vector()
    reference = {b: (asset.fcurves and Quaternion([asset.fcurves.find(
        f'pose.bones["{b}"].rotation_quaternion', index=i).evaluate(1) for i in range(4)])) if asset else Quaternion()
        for b in bones}
    action = addon.api.generate(armature, "a person walks forward", seconds=2.0, end_pose=end,
                                end_pose_action=asset, generator=model, **QUICK)
    off = bone_angles(armature, bones, int(action.frame_range[1]), reference)
    print(f"\nending on the {end.lower()} pose: the last frame's bones turned at most {off.max():.2f} degrees "
          f"({bones[int(np.argmax(off))]}) from it, {np.median(off):.2f} median")
    # The body's shape: the bones that carry the pose (the pelvis turns to face where the motion goes).
    assert np.median(off) < 3.0 and off.max() < 10.0
    # Where it arrives: not back at the start (it walked on), standing on the floor.
    first, last = heads(armature, [mapping["pelvis"]], [1, int(action.frame_range[1])])[:, 0]
    assert np.linalg.norm(last[:2] - first[:2]) > 0.3


# ----------------------------------------------------------------------------------------------------
# Timeline


def test_a_timeline_of_rows_becomes_one_action(addon, scene, skeleton, model):
    armature, _ = placed_rig("mixamo", skeleton)
    rows = [("a person walks forward", 4.0), ("a person jumps", 3.0), ("a person waves", 5.0)]
    take = addon.api.generate_take(armature, use_timeline=True, timeline=rows, generator=model, **QUICK)
    assert take.motions[0].joints.shape[0] == 240
    assert tuple(take.action.frame_range) == (1.0, 1.0 + round(239 * SCENE_FPS / 20))  # its last frame on a key
    assert take.action.name.startswith("a person walks forward | a person jumps")
    with pytest.raises(ValueError, match="at most 60 s"):
        addon.api.generate_timeline(armature, [("a person walks", 9.0)] * 7, generator=model, **QUICK)
    # 60 s, the longest, with the tiny model (the default one takes about 8 s for it here).
    rows = [("a person walks forward", 9.5), ("a person jumps", 9.5)] * 3 + [("a person waves", 3.0)]
    action = addon.api.generate_timeline(armature, rows, **QUICK)
    assert tuple(action.frame_range) == (1.0, 1.0 + round(1199 * SCENE_FPS / 20))


@pytest.mark.parametrize("kind", RIGS)
def test_a_timeline_as_one_strip_per_row_plays_as_the_one_action(addon, scene, skeleton, model, kind):
    from flowmotion_blender import operators

    armature, _ = placed_rig(kind, skeleton)
    bones = list(mapped_bones(addon, armature, skeleton).values())
    rows = [("a person walks forward", 2.0), ("a person jumps", 1.5), ("a person waves", 2.5)]
    one = addon.api.generate_timeline(armature, rows, generator=model, **QUICK)
    first, last = (int(f) for f in one.frame_range)
    joined = heads(armature, bones, range(first, last + 1))
    armature.animation_data.action = None
    action = addon.api.generate_timeline(armature, rows, strip_per_row=True, generator=model, **QUICK)
    animation = armature.animation_data
    assert animation.action is None and len(animation.nla_tracks) == 1
    strips = list(animation.nla_tracks[0].strips)
    assert [s.action.name for s in strips] == [operators.take_name(p, QUICK["seed"]) for p, _ in rows]
    assert [s.name for s in strips] == [s.action.name for s in strips] and strips[0].action == action
    assert all(s.action.use_fake_user and s.action.users == 2 for s in strips)  # the strip's and the fake user
    # End to end over the one action's frames, each as long as its row (to a scene frame).
    assert strips[0].frame_start == first and strips[-1].frame_end == last
    for strip, after in zip(strips, strips[1:]):
        assert strip.frame_end == after.frame_start
    for strip, (_, seconds) in zip(strips, rows):
        assert abs((strip.frame_end - strip.frame_start) - seconds * SCENE_FPS) <= 1.0
    # Played through the NLA, the strips are the one action's motion frame by frame: no pop where they meet.
    played = heads(armature, bones, range(first, last + 1))
    assert error_line(f"{kind}: the strips against the one action", np.linalg.norm(played - joined, axis=-1),
                      bones) < 1e-4


# ----------------------------------------------------------------------------------------------------
# The operators: arguments, one undo step, saving


@pytest.fixture
def panel(scene):
    """The panel's settings for quick generations with the bundled (tiny) model."""
    settings = scene.flowmotion
    settings.quality, settings.seed, settings.auto_duration, settings.seconds = "DRAFT", 3, False, 1.5
    return settings


def keys_of(action):
    return {(c.data_path, c.array_index): [tuple(k.co) for k in c.keyframe_points] for c in action.fcurves}


def test_body_parts_are_the_generators(addon):
    import flowmotion

    from flowmotion_blender import directing

    assert directing.BODY_PARTS == tuple(flowmotion.directing.BODY_PARTS)
    names = list(flowmotion.skeletons.get("humanml3d").joint_names)
    if hasattr(flowmotion.directing, "body_part_joints"):
        for part in directing.BODY_PARTS:
            assert directing.part_joints([part], names) == [names[j] for j in
                                                            flowmotion.directing.body_part_joints(part)], part


def test_every_directing_setting_is_an_operator_argument(addon, panel, skeleton):
    armature, _ = placed_rig("mixamo", skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    curve = ground_curve(armature, mapping)
    # A collection argument's rows are dicts with a name (Blender asks for one; it is not used).
    rows = [{"name": "", "prompt": "a person walks forward", "seconds": 2.0},
            {"name": "", "prompt": "a person jumps", "seconds": 1.5}]
    assert bpy.ops.flowmotion.generate(prompt="a person walks", path_object=curve.name, path_speed="CONSTANT",
                                       path_facing="ALONG", timeline=rows, use_timeline=True) == {"FINISHED"}
    plan = addon.jobs.LAST_PLANS[bpy.context.scene.name]
    assert plan.timeline == (("a person walks forward", 2.0), ("a person jumps", 1.5))
    assert plan.options["path"].shape[1] == 4  # timed, with headings
    assert panel.path_object is None and len(panel.timeline) == 0  # the panel's own settings untouched
    action = armature.animation_data.action
    assert action.frame_range[1] == 1 + round(69 * SCENE_FPS / 20)  # 3.5 s: 70 frames
    # Every argument's value reaches the plan: a loop, a layer, kept parts.
    assert bpy.ops.flowmotion.generate(prompt="a person walks", loop="IN_PLACE", cycles_modifier=False,
                                       layer_prompt="a person waves", layer_parts={"right_arm"}) == {"FINISHED"}
    plan = addon.jobs.LAST_PLANS[bpy.context.scene.name]
    assert plan.options["loop"] == "in_place" and not plan.cycles
    assert plan.options["layers"] == [("a person waves", ["right_arm"])]
    assert not any(m.type == "CYCLES" for c in armature.animation_data.action.fcurves for m in c.modifiers)
    assert bpy.ops.flowmotion.generate(prompt="a person waves", keep_parts={"lower_body", "spine"}) == {"FINISHED"}
    assert addon.jobs.LAST_PLANS[bpy.context.scene.name].options["keep"][1] == ["spine", "lower_body"]
    # What does not fit is said in one line.
    with pytest.raises(RuntimeError, match="no curve object named 'Nowhere'"):
        bpy.ops.flowmotion.generate(prompt="a person walks", path_object="Nowhere")
    with pytest.raises(RuntimeError, match="a loop cannot continue an action"):
        bpy.ops.flowmotion.generate(prompt="a person walks", loop="CYCLE", start_from="ACTION")
    with pytest.raises(RuntimeError, match="the layer's prompt needs the body parts"):
        bpy.ops.flowmotion.generate(prompt="a person walks", layer_prompt="a person waves")


def test_a_new_action_filled_between_keys_keeps_the_blocking_and_variations_land_alike(addon, panel, skeleton):
    armature, _ = placed_rig("mixamo", skeleton)
    mapping = mapped_bones(addon, armature, skeleton)
    bones = list(mapping.values())
    keys = [5, 17, 29]
    sparse = sparse_action(addon, armature, mapping, keys)
    keyed = heads(armature, bones, keys)
    assert bpy.ops.flowmotion.generate(prompt="a person walks forward", fill_keys=True, variations=2) == {"FINISHED"}
    action = armature.animation_data.action
    assert action != sparse and tuple(action.frame_range) == (5.0, 29.0)
    assert sparse.use_fake_user  # the blocking, no longer on the rig, stays in the file
    for index in (1, 0):  # each variation from the list lands on the keys as the first did
        if index == 1:
            assert bpy.ops.flowmotion.apply_variation(index=1) == {"FINISHED"}
            assert armature.animation_data.action.name.endswith("[seed 4]")
        error = np.linalg.norm(heads(armature, bones, keys) - keyed, axis=-1)
        assert error_line(f"variation {index} at the keys", error, bones) < KEY_TOLERANCE
        armature.animation_data.action = action


PANEL_OPTIONS = ["start_from_pose", "extend", "end_on_pose", "fill_between_keys", "fill_keyed_bones", "follow_curve",
                 "loop", "keep_parts", "layer", "timeline", "timeline_strips"]


def set_up_option(option, addon, armature, mapping):
    """The scene an animator has before using the panel option -> (the operator, its arguments). Only
    keyed bones and one strip per row are set in the panel: an argument left out takes the panel's."""
    generate, walk = bpy.ops.flowmotion.generate, "a person walks forward"
    rows = [{"name": "", "prompt": walk, "seconds": 2.0}, {"name": "", "prompt": "a person jumps", "seconds": 1.5}]
    if option == "start_from_pose":
        pose_by_hand(armature, mapping)
        return generate, dict(start_from="POSE")
    if option == "extend":
        addon.api.generate(armature, walk, **QUICK)
        return bpy.ops.flowmotion.extend, dict(extend_seconds=1.0)
    if option == "end_on_pose":
        return generate, dict(end_pose="REST")
    if option == "fill_between_keys":
        sparse_action(addon, armature, mapping, [1, 13, 25, 37])
        return generate, dict(fill_keys=True, result_target="ACTIVE")
    if option == "fill_keyed_bones":
        sparse_action(addon, armature, mapping, [1, 13, 25, 37], joints=KEYED_LEG)
        bpy.context.scene.flowmotion.fill_keyed_only = True
        return generate, dict(fill_keys=True, result_target="ACTIVE")
    if option == "timeline_strips":
        bpy.context.scene.flowmotion.timeline_strips = True
        return generate, dict(use_timeline=True, timeline=rows)
    if option == "follow_curve":
        return generate, dict(path_object=ground_curve(armature, mapping).name, path_speed="CONSTANT",
                              path_facing="ALONG")
    if option == "loop":
        return generate, dict(loop="CYCLE")
    if option == "keep_parts":
        addon.api.generate(armature, walk, **QUICK)
        return generate, dict(keep_parts={"lower_body"})
    if option == "layer":
        return generate, dict(layer_prompt="a person waves", layer_parts={"right_arm"})
    assert option == "timeline"
    return generate, dict(use_timeline=True, timeline=rows)


def file_state(rig_name):
    """What the file holds for the rig: its active action and NLA strips by name, and every action's
    keys, Cycles modifiers, cyclic range, fake user and stored placement."""
    animation = bpy.data.objects[rig_name].animation_data
    actions = {a.name: (keys_of(a), [[m.type for m in c.modifiers] for c in a.fcurves], a.use_cyclic,
                        a.use_frame_range, a.use_fake_user, a.get("flowmotion_scale")) for a in bpy.data.actions}
    active = animation.action.name if animation and animation.action else None
    strips = [s.action.name for t in animation.nla_tracks for s in t.strips] if animation else []
    return active, strips, actions


@pytest.mark.parametrize("kind", RIGS)
@pytest.mark.parametrize("option", PANEL_OPTIONS)
def test_each_panel_option_is_one_undo_step_and_survives_saving(addon, panel, skeleton, tmp_path, kind, option):
    armature, _ = placed_rig(kind, skeleton)
    name = armature.name
    operator, arguments = set_up_option(option, addon, armature, mapped_bones(addon, armature, skeleton))
    bpy.ops.ed.undo_push(message="set-up")  # a click pushes one; a script's operators do not
    before = file_state(name)
    assert operator(prompt="a person walks", **arguments) == {"FINISHED"}
    bpy.ops.ed.undo_push(message="Generate")  # what the interface does after an operator with UNDO
    made = file_state(name)
    plan = addon.jobs.LAST_PLANS[bpy.context.scene.name]
    if option == "timeline_strips":  # two rows: two actions, two strips, the active action untouched
        assert plan.timeline_strips and made[0] == before[0] and len(made[1]) == len(before[1]) + 2
        assert len(made[2]) == len(before[2]) + 2
    else:
        assert made[0] is not None and made[2][made[0]] != before[2].get(made[0]), "the option changed nothing"
    if option in ("extend", "fill_between_keys", "fill_keyed_bones"):
        assert made[0] == before[0] and len(made[2]) == len(before[2])  # into the active action
    if option == "fill_keyed_bones":  # the keys after the first hold the keyed leg's joints only
        names = list(skeleton.joint_names)
        later = [key for frame, key in plan.options["keyframes"].items() if frame > 0]
        assert later and all(tuple(sorted(key, key=names.index)) == HELD_BY_KEYED_LEG for key in later)
    bpy.ops.ed.undo()
    assert file_state(name) == before, "one undo step leaves the rig and its actions as they were"
    assert operator(prompt="a person walks", **arguments) == {"FINISHED"}
    made = file_state(name)
    path = str(tmp_path / f"{option}.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    assert file_state(name) == made, "saving and reopening keeps every action as it was"


def test_directed_takes_and_settings_survive_saving(addon, panel, skeleton, tmp_path):
    armature, _ = placed_rig("human", skeleton)
    rig_name = armature.name
    mapping = mapped_bones(addon, armature, skeleton)
    curve = ground_curve(armature, mapping)
    assert bpy.ops.flowmotion.generate(prompt="a person walks forward", loop="CYCLE", seconds=2.0) == {"FINISHED"}
    loop_name = armature.animation_data.action.name
    assert bpy.ops.flowmotion.generate(prompt="a person walks forward", path_object=curve.name) == {"FINISHED"}
    assert bpy.ops.flowmotion.extend(prompt="a person jumps", extend_seconds=1.0) == {"FINISHED"}
    extended = armature.animation_data.action
    extended_name, extended_keys = extended.name, keys_of(extended)
    curve_name = curve.name
    # The panel's directing settings, as an animator leaves them.
    panel.start_from, panel.end_pose, panel.end_frame, panel.path_object = "POSE", "FRAME", 30, curve
    panel.path_speed, panel.path_facing, panel.loop = "CONSTANT", "KEEP", "IN_PLACE"
    panel.keep_parts, panel.layer_prompt, panel.layer_parts = {"lower_body"}, "a person waves", {"right_arm"}
    for prompt, seconds in (("a person walks", 3.0), ("a person sits down", 2.5)):
        row = panel.timeline.add()
        row.prompt, row.seconds = prompt, seconds
    panel.use_timeline, panel.extend_seconds, panel.timeline_strips, panel.fill_keyed_only = True, 1.25, True, True
    path = str(tmp_path / "directed.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    loop = bpy.data.actions[loop_name]
    assert loop.use_cyclic and loop.use_frame_range and loop.use_fake_user
    assert all(any(m.type == "CYCLES" for m in c.modifiers) for c in loop.fcurves)
    action = bpy.data.objects[rig_name].animation_data.action
    assert action.name == extended_name and keys_of(action) == extended_keys
    assert action["flowmotion_scale"] > 0 and len(action["flowmotion_offset"]) == 3
    settings = bpy.context.scene.flowmotion
    assert (settings.start_from, settings.end_pose, settings.end_frame) == ("POSE", "FRAME", 30)
    assert settings.path_object.name == curve_name
    assert (settings.path_speed, settings.path_facing) == ("CONSTANT", "KEEP")
    assert settings.loop == "IN_PLACE"
    assert settings.keep_parts == {"lower_body"} and settings.layer_parts == {"right_arm"}
    assert [(r.prompt, r.seconds) for r in settings.timeline] == [("a person walks", 3.0), ("a person sits down", 2.5)]
    assert settings.use_timeline and settings.extend_seconds == 1.25
    assert settings.timeline_strips and settings.fill_keyed_only


def test_a_json_batch_directs_each_entry(addon, scene, skeleton, tiny_checkpoint, tmp_path):
    from flowmotion_blender import batch

    armature, _ = placed_rig("human", skeleton)
    armature.name = "Hero"
    mapping = mapped_bones(addon, armature, skeleton)
    ground_curve(armature, mapping, name="Road")
    entries = [{"prompt": "a person walks forward", "seconds": 2, "loop": "CYCLE"},
               {"prompt": "a person walks", "seconds": 2, "path_object": "Road", "path_speed": "CONSTANT",
                "path_facing": "ALONG", "seed": 4},
               {"prompt": "a person jumps", "extend": 1.0},
               {"prompt": "a person waves", "keep_parts": ["lower_body"]},
               {"timeline": [["a person walks forward", 3], ["a person sits down", 2]]},
               {"timeline": [["a person jumps", 1.5], ["a person waves", 2]], "timeline_strips": True}]
    prompts = tmp_path / "directed.json"
    prompts.write_text(json.dumps(entries))
    lines = batch.read_prompts(str(prompts))
    assert lines[2].settings == {"start_from": "ACTION", "result_target": "ACTIVE"} and lines[2].seconds == 1.0
    assert lines[3].settings == {"keep_parts": {"lower_body"}}
    columns = tmp_path / "columns.json"  # every setting is a column: only keyed bones, one strip per row
    columns.write_text(json.dumps([
        {"prompt": "a person dances", "fill_keys": True, "fill_keyed_only": True},
        {"timeline": [["a person walks", 2], ["a person jumps", 2]], "timeline_strips": True}]))
    assert [line.settings for line in batch.read_prompts(str(columns))] == [
        {"fill_keys": True, "fill_keyed_only": True},
        {"timeline": (("a person walks", 2.0), ("a person jumps", 2.0)), "timeline_strips": True, "use_timeline": True}]
    written = batch.main(["--prompts", str(prompts), "--armature", "Hero", "--out", str(tmp_path / "out"),
                          "--quality", "DRAFT", "--model", tiny_checkpoint, "--no-save"])
    bvh = [p for p in written if p.endswith(".bvh")]
    assert len(bvh) == 6
    actions = {a.name: a for a in bpy.data.actions}
    assert actions["001_a_person_walks_forward"].use_cyclic
    # The extend went into the path take (the active action then), the kept take covers its frames.
    path_take = actions["002_a_person_walks"]
    assert path_take.frame_range[1] == 1 + round(39 * SCENE_FPS / 20) + 24
    assert tuple(actions["004_a_person_waves"].frame_range) == tuple(path_take.frame_range)
    timeline = next(a for name, a in actions.items() if name.startswith("005_a_person_walks_forward_a_person_sits"))
    assert timeline.frame_range[1] == 1 + round(99 * SCENE_FPS / 20)
    # One strip per row: the BVH holds the whole timeline, played through its strips.
    strips = bpy.data.objects["Hero"].animation_data.nla_tracks[-1].strips
    assert [s.action.name for s in strips] == ["a person jumps [seed 5]", "a person waves [seed 5]"]
    with open(bvh[-1]) as handle:
        frame_count = next(int(line.split()[1]) for line in handle if line.startswith("Frames:"))
    assert frame_count == 1 + round(69 * SCENE_FPS / 20)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps([{"prompt": "a person walks", "loops": "CYCLE"}]))
    with pytest.raises(ValueError, match=r"bad.json: entry 1: unknown key 'loops'"):
        batch.read_prompts(str(bad))


def test_the_longest_motion_is_the_generators(addon):
    import flowmotion

    from flowmotion_blender import properties

    assert properties.MAX_SECONDS == flowmotion.generate.MAX_SECONDS


def test_the_source_rate_is_the_generators(addon, tiny_checkpoint):
    import flowmotion

    from flowmotion_blender import directing, retarget

    rate = flowmotion.Generator.load(tiny_checkpoint).fps
    assert directing.source_fps() == rate == flowmotion.skeletons.get("humanml3d").fps
    assert retarget.SOURCE_FPS == rate  # restated for the settings' defaults, read before the engine is
