"""Retargeting joint positions onto an arbitrary armature (pure Python and numpy; no bpy).

Generated motion is 22 joint positions a frame (HumanML3D, metres, Y up, 20 fps). Each mapped bone is
rotated so that it points where its source bone points, measured from the target's own rest pose (so
T-pose and A-pose rigs both work); twist comes from a secondary direction. The output is per-bone local
rotations (Blender's pose-bone quaternions, w x y z) and the root bone's location per frame.

Blender's pose maths, which the local rotations are defined against (rotation parts only):
    pose(b) = pose(parent) @ rest(parent)^T @ rest(b) @ basis(b)
With the armature-space "delta" D(b) = pose(b) @ rest(b)^T (the rotation the bone has turned through
since rest), that gives basis(b) = rest(b)^T @ D(parent)^T @ D(b) @ rest(b). Unmapped bones keep
basis = identity, so they carry their nearest driven ancestor's delta.
"""

from __future__ import annotations

import dataclasses
from typing import Mapping, Optional

import numpy as np

from . import bone_mapping, rotations
from .foot_lock import lock_feet

# The generator's frame rate (its skeleton's fps in the core), restated: the settings and the panel use it
# when the add-on registers and draws, before its engine can be imported; a test checks they agree.
SOURCE_FPS = 20.0

# HumanML3D is Y up and faces +Z with the character's left on +X; Blender is Z up and faces -Y with the
# left on +X: (x, y, z) -> (x, -z, y).
Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

# How each source joint's bone is oriented. "frame": a primary direction (to its chain child) with twist
# from a secondary direction; "swing": the smallest rotation from its driven parent's orientation onto
# the primary direction (limbs); "inherit": no own rotation (end joints with no child: toes, wrists).
_FRAME, _SWING, _INHERIT = "frame", "swing", "inherit"
_HIP_LINE, _SHOULDER_LINE, _TORSO_LINE = "hip line", "shoulder line", "hip and shoulder lines"
_ORIENTATION = {
    "pelvis": (_FRAME, _HIP_LINE),
    "spine1": (_FRAME, _TORSO_LINE),
    "spine2": (_FRAME, _SHOULDER_LINE),
    "spine3": (_FRAME, _SHOULDER_LINE),
    "neck": (_FRAME, _SHOULDER_LINE),
    # The head has no child joint: its primary is the neck line (from its driven ancestor joint) and its
    # twist the face direction, which is the shoulder line crossed with that neck line.
    "head": (_FRAME, _SHOULDER_LINE),
    "left_foot": (_INHERIT, None), "right_foot": (_INHERIT, None),
    "left_wrist": (_INHERIT, None), "right_wrist": (_INHERIT, None),
}


@dataclasses.dataclass
class RetargetResult:
    """What keyframes.py writes: rotations [F, len(bone_names), 4] (w x y z, local, hemisphere-continuous
    along time) and root_locations [F, 3] (the local location of root_bone). A source point p lands at
    scale * orientation @ p + offset in armature space (before foot locking)."""

    bone_names: list
    rotations: np.ndarray
    root_bone: str
    root_locations: np.ndarray
    fps: float
    scale: float
    offset: np.ndarray
    orientation: np.ndarray
    mapping: dict

    @property
    def frame_count(self) -> int:
        return int(self.rotations.shape[0])


# ----------------------------------------------------------------------------------------------------
# Resampling

def resample(joints: np.ndarray, contacts: Optional[np.ndarray], source_fps: float, fps: float):
    """joints [F, J, 3] at source_fps -> [N, J, 3] at fps over the same duration (linear); contacts
    [F, 4] -> [N, 4] from the nearest source frame. N = floor((F - 1) * fps / source_fps) + 1."""
    if fps <= 0 or source_fps <= 0:
        raise ValueError(f"frame rates must be positive; got source {source_fps}, target {fps}")
    count = joints.shape[0]
    n = int(np.floor((count - 1) * fps / source_fps + 1e-9)) + 1
    u = np.arange(n) * (source_fps / fps)
    lower = np.minimum(np.floor(u + 1e-9).astype(int), count - 1)
    upper = np.minimum(lower + 1, count - 1)
    w = (u - lower)[:, None, None]
    out = joints[lower] * (1.0 - w) + joints[upper] * w
    sampled_contacts = None
    if contacts is not None:
        sampled_contacts = contacts[np.minimum(np.rint(u).astype(int), count - 1)]
    return out, sampled_contacts


def resample_at(joints: np.ndarray, contacts: Optional[np.ndarray], times) -> tuple:
    """joints [F, J, 3] read at source frame times [N] (fractional, within 0..F-1; linear) -> [N, J, 3];
    contacts [F, C] -> [N, C] from the nearest source frame (None stays None)."""
    count = joints.shape[0]
    u = np.clip(np.asarray(times, dtype=np.float64), 0.0, count - 1)
    lower = np.minimum(np.floor(u + 1e-9).astype(int), count - 1)
    upper = np.minimum(lower + 1, count - 1)
    w = np.clip(u - lower, 0.0, 1.0)[:, None, None]
    out = joints[lower] * (1.0 - w) + joints[upper] * w
    sampled = None if contacts is None else np.asarray(contacts)[np.minimum(np.rint(u).astype(int), count - 1)]
    return out, sampled


class Plan:
    """The per-rig part of retargeting: which bone follows which joint, in hierarchy order, with the
    rest directions it is measured from."""

    def __init__(self, skeleton: bone_mapping.SourceSkeleton, rig: bone_mapping.TargetRig, mapping: Mapping[str, str]):
        bone_mapping.validate_mapping(mapping, skeleton, rig)
        self.skeleton, self.rig = skeleton, rig
        self.mapping = {j: b for j, b in mapping.items() if b}
        self.bone_of = {j: rig.index(b) for j, b in self.mapping.items()}
        self.joint_of = {b: j for j, b in self.bone_of.items()}
        # Driven bones, parents before children.
        self.order = sorted(self.joint_of, key=rig.depth)
        self.driven_ancestor = {}
        for bone in self.order:
            self.driven_ancestor[bone] = next((a for a in rig.ancestors(bone) if a in self.joint_of), None)
        self.rest = {j: rig.heads[b] for j, b in self.bone_of.items()}
        # rest_points [J, 3]: the same heads by joint index (zero for unmapped joints).
        self.rest_points = np.zeros((len(skeleton.joint_names), 3))
        for joint, head in self.rest.items():
            self.rest_points[skeleton.index(joint)] = head
        self.child_target = {j: self._child_target(j) for j in self.mapping}

    def _child_target(self, joint: str):
        """(source joint the bone points at, its rest position on the target), following the chain to
        the first mapped joint; when none is mapped, the chain child and the bone's own tail."""
        child = self.skeleton.primary_child(joint)
        first = child
        while child is not None and child not in self.mapping:
            child = self.skeleton.primary_child(child)
        if child is not None:
            return child, self.rest[child]
        return (first, self.rig.tails[self.bone_of[joint]]) if first is not None else None

    def _lines(self, positions, kind):
        """The secondary direction of a frame-oriented bone, from positions [..., J, 3] (source) or the
        rest positions (positions None)."""
        def point(name):
            return self.rest[name] if positions is None else positions[..., self.skeleton.index(name), :]
        hips = point("left_hip") - point("right_hip")
        # The collars are rigid with the chest, the shoulders swing with them: prefer the collars.
        if "left_collar" in self.mapping and "right_collar" in self.mapping:
            shoulders = point("left_collar") - point("right_collar")
        else:
            shoulders = point("left_shoulder") - point("right_shoulder")
        if kind == _HIP_LINE:
            return hips
        if kind == _SHOULDER_LINE:
            return shoulders
        return rotations.normalise(hips) + rotations.normalise(shoulders)

    def deltas(self, source: np.ndarray) -> dict:
        """source [F, J, 3] in armature orientation -> {bone index: D [F, 3, 3]}."""
        frames = source.shape[0]
        identity = np.broadcast_to(np.eye(3), (frames, 3, 3))
        at = {name: source[:, i] for i, name in enumerate(self.skeleton.joint_names)}
        deltas = {}
        for bone in self.order:
            joint = self.joint_of[bone]
            ancestor = self.driven_ancestor[bone]
            parent_delta = identity if ancestor is None else deltas[ancestor]
            kind, secondary = _ORIENTATION.get(joint, (_SWING, None))
            target = self.child_target[joint]
            if joint == "head" or target is None:
                # No child to point at: the line from the nearest mapped ancestor joint.
                start = bone_mapping.mapped_ancestor(joint, self.mapping, self.skeleton)
                rest_primary = self.rest[joint] - self.rest[start]
                primary = at[joint] - at[start]
            else:
                child, rest_child = target
                rest_primary = rest_child - self.rest[joint]
                primary = at[child] - at[joint]
            if kind == _INHERIT:
                deltas[bone] = parent_delta
            elif kind == _FRAME:
                rest_frame = rotations.frame(rest_primary, self._lines(None, secondary))
                deltas[bone] = rotations.frame(primary, self._lines(source, secondary)) @ rest_frame.T
            else:
                deltas[bone] = rotations.between(parent_delta @ rest_primary, primary) @ parent_delta
        return deltas

    def positions(self, deltas: dict, root_head: np.ndarray) -> np.ndarray:
        """Heads of the driven bones after posing -> [F, J, 3] (joints without a bone stay zero)."""
        frames = root_head.shape[0]
        heads = {}
        out = np.zeros((frames, len(self.skeleton.joint_names), 3))
        for bone in self.order:
            ancestor = self.driven_ancestor[bone]
            if ancestor is None:
                heads[bone] = root_head
            else:
                offset = self.rig.heads[bone] - self.rig.heads[ancestor]
                heads[bone] = heads[ancestor] + deltas[ancestor] @ offset
            out[:, self.skeleton.index(self.joint_of[bone])] = heads[bone]
        return out

    def leg_length(self, points: np.ndarray) -> float:
        """Mean of the two legs' hip-knee-ankle lengths over points [..., J, 3]."""
        total = 0.0
        for hip, knee, ankle, _ in bone_mapping.LEGS:
            p = [points[..., self.skeleton.index(n), :] for n in (hip, knee, ankle)]
            total += np.mean(np.linalg.norm(p[1] - p[0], axis=-1) + np.linalg.norm(p[2] - p[1], axis=-1))
        return total / 2.0

    def local_rotations(self, deltas: dict) -> np.ndarray:
        """-> [F, len(order), 4]: basis(b) = rest(b)^T D(parent)^T D(b) rest(b)."""
        columns = []
        for bone in self.order:
            rest = self.rig.rest_rotations[bone]
            ancestor = self.driven_ancestor[bone]
            relative = deltas[bone] if ancestor is None else np.swapaxes(deltas[ancestor], -1, -2) @ deltas[bone]
            columns.append(rotations.matrices_to_quaternions(rest.T @ relative @ rest))
        return rotations.continuous(np.stack(columns, axis=1))


def retarget(joints: np.ndarray, skeleton: bone_mapping.SourceSkeleton, rig: bone_mapping.TargetRig,
             mapping: Mapping[str, str], *,
             fps: float = SOURCE_FPS, source_fps: float = SOURCE_FPS, contacts: Optional[np.ndarray] = None,
             foot_lock: bool = False, in_place: bool = False,
             orientation: np.ndarray = Y_UP_TO_Z_UP, scale: Optional[float] = None, offset=None,
             pinned=None) -> RetargetResult:
    """Puts a motion on a rig.

    joints [F, J, 3]: source positions (metres, Y up for HumanML3D) at source_fps. orientation [3, 3]:
    source axes -> armature axes. contacts [F, C] (0/1, in skeleton.contact_joints order): needed for
    foot_lock.
    in_place drops the horizontal root path. Returns local rotations at fps and the root's location.
    scale, offset [3] (armature space): where source point p lands, scale * orientation @ p + offset;
    by default the rig-to-motion leg-length ratio and the offset that starts the motion over the
    armature's rest hips. Given, the motion lands where joints read off the rig with the same values
    (rig_pose.rig_joints) stood: what directed generation needs.
    pinned: output frames (indices at fps, fractional allowed) that foot lock leaves exactly as the
    motion has them, easing in and out around them (poses the motion is held to).
    """
    joints = np.asarray(joints, dtype=np.float64)
    if joints.ndim != 3 or joints.shape[1:] != (len(skeleton.joint_names), 3) or joints.shape[0] < 1:
        raise ValueError(f"joints must be [frames, {len(skeleton.joint_names)}, 3]; got {joints.shape}")
    if foot_lock and contacts is None:
        raise ValueError("foot lock needs the motion's foot contacts (the contact channels of its features)")
    if contacts is not None:
        contacts = np.asarray(contacts)
        expected = (joints.shape[0], len(skeleton.contact_joints))
        if contacts.shape != expected:
            raise ValueError(f"contacts must be [{expected[0]}, {expected[1]}] (one row a frame: "
                             f"{', '.join(skeleton.contact_joints)}); got {contacts.shape}")
    plan = Plan(skeleton, rig, mapping)
    orientation = np.asarray(orientation, dtype=np.float64)
    oriented = joints @ orientation.T
    source, sampled_contacts = resample(oriented, contacts, source_fps, fps)

    if scale is None:
        scale = plan.leg_length(plan.rest_points) / max(plan.leg_length(oriented), rotations.EPSILON)
    up = rotations.normalise(orientation @ np.array([0.0, 1.0, 0.0]))
    hip_names = ("left_hip", "right_hip")
    source_hips = np.mean([source[:, skeleton.index(n)] for n in hip_names], axis=0) * scale
    rest_hips = np.mean([plan.rest[n] for n in hip_names], axis=0)
    if offset is None:
        # The motion starts where the armature stands; heights stay measured from the armature's floor.
        offset = rest_hips - source_hips[0]
        offset -= np.dot(offset, up) * up
    else:
        offset = np.asarray(offset, dtype=np.float64).reshape(3)
    hips_path = source_hips + offset
    if in_place:
        hips_path = rest_hips + np.outer(np.dot(hips_path - rest_hips, up), up)

    deltas = plan.deltas(source)
    root_bone = plan.order[0]
    pelvis_offset = rig.heads[root_bone] - rest_hips
    if foot_lock:
        posed = plan.positions(deltas, hips_path + deltas[root_bone] @ pelvis_offset)
        deltas = plan.deltas(lock_feet(plan, source, posed, sampled_contacts, fps, up, pinned))
    head = hips_path + deltas[root_bone] @ pelvis_offset
    root_locations = (head - rig.heads[root_bone]) @ rig.rest_rotations[root_bone]
    return RetargetResult(
        bone_names=[rig.bone_names[b] for b in plan.order], rotations=plan.local_rotations(deltas),
        root_bone=rig.bone_names[root_bone], root_locations=root_locations, fps=float(fps),
        scale=float(scale), offset=offset, orientation=orientation, mapping=dict(plan.mapping))
