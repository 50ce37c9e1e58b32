"""Reading a motion back off an armature (pure Python and numpy; no bpy): the inverse of retarget.py.

An armature's pose (its bones' posed heads and tails, or pose matrices, per frame, in armature space)
becomes the source's joints [F, J, 3] (HumanML3D order, metres, Y up): the frame retarget.retarget()
takes as input, where armature point x stands for source point orientation^T @ (x - offset) / scale.

A rig only says where its bones point: its bone lengths are its own. retarget() makes every mapped
bone point where its source bone points and keeps the two rigid parts of the source (the pelvis with
the hips and spine1; spine3 with the neck and the collars) turning as the source's do, so the inverse
is retargeting once more, from the rig's posed joints back onto a source body: every bone takes the
body's length and the rigid parts the body's shape. With the body the motion had, that returns the
motion: rig_joints(retarget(joints)) == joints, to rounding, on any rig whose mapping drives every
joint. HumanML3D's clips all have one uniform body, STANDARD_BODY, the default; a motion of another
body (the generator's come close to the standard one, not exactly) comes back in that body's shape
only when that body is given.

Joints the mapping leaves without a bone are filled as retarget treats unmapped bones: they turn with
their nearest mapped ancestor, keeping the body's offset from it. A toe without a bone (its ankle bone
then points its tail at the toe) comes out exactly, from the ankle bone's tail; a joint inside a chain
(spine2 between mapped spine1 and spine3, say) lies where the body has it relative to the ancestor,
on the line the ancestor's bone points along; collars without bones stay put on the chest, and the
shoulders with them, since such a rig cannot show the collars move.
"""

from __future__ import annotations

from typing import Mapping, Optional

import numpy as np

from . import bone_mapping, retarget, rotations

_HUMANML3D_NAMES = (
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
    "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist")
# The HumanML3D body (metres): the dataset's uniform target skeleton, measured on new_joints/012314.npy
# (rigid to within 1e-7 m over all of its frames). Bone lengths of joints to their parents (the
# lengths native/src/motion/skeleton.cpp gives the core's skeleton, rounded to 10 micrometres):
_LENGTHS = {
    "left_hip": 0.10307, "right_hip": 0.10988, "spine1": 0.13157, "left_knee": 0.39362,
    "right_knee": 0.39019, "spine2": 0.14319, "left_ankle": 0.43243, "right_ankle": 0.42564,
    "spine3": 0.05736, "left_foot": 0.14338, "right_foot": 0.14942, "neck": 0.21936,
    "left_collar": 0.13749, "right_collar": 0.14338, "head": 0.10304, "left_shoulder": 0.13161,
    "right_shoulder": 0.12298, "left_elbow": 0.25684, "right_elbow": 0.26309, "left_wrist": 0.26601,
    "right_wrist": 0.26988,
}
# ... and the shapes of its rigid parts, in the frame retarget gives their bone (columns: the up line
# to the part's next spine joint; the across line, left minus right hip or collar, made perpendicular
# to it; their cross product, which points backwards). The core's target_offsets have the lengths but
# not these shapes (its hips sit 21 cm apart where the data's are 12 cm).
_PELVIS_SHAPE = {"spine1": (0.131568, 0.0, 0.0), "left_hip": (-0.082609, 0.056345, 0.025005),
                 "right_hip": (-0.085615, -0.064180, 0.025005)}
_CHEST_SHAPE = {"neck": (0.21936, 0.0, 0.0), "left_collar": (0.117515, 0.069741, 0.015134),
                "right_collar": (0.121884, -0.073986, 0.015134)}
# Directions (Y up, facing +Z, left +X) of the other bones when the body stands: spine and head up,
# legs and upper arms hanging down, toes forward, and the shoulders out sideways from the collars (the
# clip's mean direction in its chest frame is within 8 and 19 degrees of that). Only lengths and the
# rigid shapes matter for a fully mapped rig; these directions are where unmapped joints sit.
_UP, _DOWN, _FORWARD = (0.0, 1.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0)
_LEFT, _RIGHT = (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)
_DIRECTIONS = {"spine2": _UP, "spine3": _UP, "head": _UP, "left_foot": _FORWARD, "right_foot": _FORWARD,
               "left_shoulder": _LEFT, "right_shoulder": _RIGHT}
# The rigid parts' frame when the body stands: up +Y, across +X (left), their cross product -Z.
_STANDING = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]).T


def standard_body(joint_names=None) -> np.ndarray:
    """The HumanML3D body standing upright [22, 3] (metres, Y up, facing +Z, feet on y = 0, pelvis
    above the origin), in joint_names' order (default: HumanML3D's)."""
    names = tuple(joint_names) if joint_names is not None else _HUMANML3D_NAMES
    if sorted(names) != sorted(_HUMANML3D_NAMES):
        raise ValueError("the standard body is HumanML3D's 22 joints; this skeleton has "
                         f"{', '.join(names)}: pass its body explicitly")
    at = {"pelvis": np.zeros(3)}
    for joint, coordinates in _PELVIS_SHAPE.items():
        at[joint] = at["pelvis"] + _STANDING @ np.asarray(coordinates)
    for joint in ("spine2", "spine3"):
        parent = "spine1" if joint == "spine2" else "spine2"
        at[joint] = at[parent] + _LENGTHS[joint] * np.asarray(_UP)
    for joint, coordinates in _CHEST_SHAPE.items():
        at[joint] = at["spine3"] + _STANDING @ np.asarray(coordinates)
    at["head"] = at["neck"] + _LENGTHS["head"] * np.asarray(_UP)
    for side in ("left", "right"):
        for joint, parent in (("knee", "hip"), ("ankle", "knee"), ("foot", "ankle"),
                              ("shoulder", "collar"), ("elbow", "shoulder"), ("wrist", "elbow")):
            name = f"{side}_{joint}"
            direction = np.asarray(_DIRECTIONS.get(name, _DOWN))
            at[name] = at[f"{side}_{parent}"] + _LENGTHS[name] * direction
    body = np.array([at[n] for n in names])
    body[:, 1] -= body[:, 1].min()
    return body


STANDARD_BODY = standard_body()


def pose_heads_tails(rig: bone_mapping.TargetRig, matrices: np.ndarray):
    """Armature-space pose matrices [..., B, 4, 4] (Blender's PoseBone.matrix, in rig.bone_names'
    order) -> (heads [..., B, 3], tails [..., B, 3]): a posed tail is the head plus the bone's posed Y
    axis times its rest length, as Blender has it."""
    matrices = np.asarray(matrices, dtype=np.float64)
    lengths = np.linalg.norm(rig.tails - rig.heads, axis=-1)
    heads = matrices[..., :3, 3]
    return heads, heads + matrices[..., :3, 1] * lengths[:, None]


def _body_rig(skeleton: bone_mapping.SourceSkeleton, body: np.ndarray) -> bone_mapping.TargetRig:
    """The body as an armature with one bone a joint, named after it, pointing at its chain child."""
    names = skeleton.joint_names
    tails = body.copy()
    for j, joint in enumerate(names):
        child = skeleton.primary_child(joint)
        if child is not None:
            tails[j] = body[skeleton.index(child)]
        else:
            parent = skeleton.parents[j]
            along = body[j] - body[parent] if parent >= 0 else np.array([0.0, 1.0, 0.0])
            tails[j] = body[j] + 0.5 * along
    return bone_mapping.TargetRig.create(names, skeleton.parents, body, tails, np.tile(np.eye(3), (len(names), 1, 1)))


def default_scale(rig: bone_mapping.TargetRig, mapping: Mapping[str, str], skeleton: bone_mapping.SourceSkeleton,
                  body=None) -> float:
    """The scale rig_joints takes when given none: the rig's leg length (hip, knee, ankle, at rest)
    over the body's."""
    plan = retarget.Plan(skeleton, rig, mapping)
    body = standard_body(skeleton.joint_names) if body is None else np.asarray(body, dtype=np.float64)
    body_plan = retarget.Plan(skeleton, _body_rig(skeleton, body), {j: j for j in plan.mapping})
    return plan.leg_length(plan.rest_points) / max(body_plan.leg_length(body), rotations.EPSILON)


def rig_joints(rig: bone_mapping.TargetRig, mapping: Mapping[str, str], skeleton: bone_mapping.SourceSkeleton,
               pose, tails=None, *, orientation: np.ndarray = retarget.Y_UP_TO_Z_UP,
               scale: Optional[float] = None, offset=None, body=None) -> np.ndarray:
    """An armature's pose -> the source's joints [F, J, 3] (metres, Y up: what retarget() takes).

    rig: the armature's rest (keyframes.rig_of); mapping {joint: bone} as retarget() takes it (it is
    validated the same way). pose: the posed bone heads [F, B, 3] in armature space, in rig.bone_names'
    order, or pose matrices [F, B, 4, 4] (Blender's PoseBone.matrix), whose tails come with them; one
    frame may leave out the F axis. tails [F, B, 3]: the posed tails, needed with heads only when an
    unmapped end joint (a toe) is read off its parent bone's tail.
    orientation, scale, offset: as in retarget()'s RetargetResult (armature point x stands for source
    point orientation^T @ (x - offset) / scale); scale defaults to retarget's leg-length ratio of the
    rig to the body, offset to none.
    body [J, 3]: the source body to put the motion on (any pose of it: only its bone lengths, the
    shapes of its pelvis and chest, and, for unmapped joints, their offsets from a mapped ancestor are
    used); default STANDARD_BODY, HumanML3D's.
    """
    plan = retarget.Plan(skeleton, rig, mapping)
    names = skeleton.joint_names
    body = standard_body(names) if body is None else np.asarray(body, dtype=np.float64)
    if body.shape != (len(names), 3):
        raise ValueError(f"body must be [{len(names)}, 3] (a pose of the source body); got {body.shape}")

    pose = np.asarray(pose, dtype=np.float64)
    bones = len(rig.bone_names)
    if pose.shape[-2:] == (4, 4) and pose.shape[-3:-2] == (bones,):
        heads, derived_tails = pose_heads_tails(rig, pose)
        tails = derived_tails if tails is None else tails
    elif pose.shape[-2:] == (bones, 3):
        heads = pose
    else:
        raise ValueError(f"pose must be the heads [frames, {bones}, 3] or pose matrices [frames, {bones}, 4, 4] "
                         f"of the rig's bones; got {pose.shape}")
    heads = heads.reshape(-1, bones, 3)
    if tails is not None:
        tails = np.asarray(tails, dtype=np.float64).reshape(heads.shape)
    frames = heads.shape[0]

    body_plan = retarget.Plan(skeleton, _body_rig(skeleton, body), {j: j for j in plan.mapping})
    if scale is None:
        scale = plan.leg_length(plan.rest_points) / max(body_plan.leg_length(body), rotations.EPSILON)
    orientation = np.asarray(orientation, dtype=np.float64)
    offset = np.zeros(3) if offset is None else np.asarray(offset, dtype=np.float64).reshape(3)

    def to_source(points):
        return (points - offset) @ orientation / scale  # rows: orientation^T @ (x - offset) / scale

    # The rig's posed joints in the source's frame (zero for joints without a bone)...
    posed = np.zeros((frames, len(names), 3))
    for joint, bone in plan.bone_of.items():
        posed[:, skeleton.index(joint)] = to_source(heads[:, bone])
    # ... and the unmapped end joints a bone aims its tail at (retarget's _Plan._child_target).
    for joint, target in plan.child_target.items():
        if target is not None and target[0] not in plan.mapping:
            if tails is None:
                raise ValueError(f"{target[0]} has no bone: its position is read off the tail of bone "
                                 f"{plan.mapping[joint]}, so pass the posed tails (or pose matrices)")
            posed[:, skeleton.index(target[0])] = to_source(tails[:, plan.bone_of[joint]])

    # Retarget the rig's joints onto the body: the rotation each body bone turns through since rest.
    deltas = body_plan.deltas(posed)
    root = body_plan.order[0]
    hips = [skeleton.index(n) for n in ("left_hip", "right_hip")]
    # The hips' midpoint is where the source's is (retarget puts the rig's there, scaled).
    root_head = posed[:, hips].mean(axis=1) + deltas[root] @ (body[root] - body[hips].mean(axis=0))
    joints = body_plan.positions(deltas, root_head)
    # Unmapped joints turn with their nearest mapped ancestor (as unmapped bones do in retarget).
    for j, joint in enumerate(names):
        if joint not in plan.mapping:
            ancestor = skeleton.index(bone_mapping.mapped_ancestor(joint, plan.mapping, skeleton))
            joints[:, j] = joints[:, ancestor] + deltas[ancestor] @ (body[j] - body[ancestor])
    return joints
