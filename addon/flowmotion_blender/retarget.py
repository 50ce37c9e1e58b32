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
import re
from typing import Mapping, Optional, Sequence

import numpy as np

SOURCE_FPS = 20.0

# HumanML3D is Y up and faces +Z with the character's left on +X; Blender is Z up and faces -Y with the
# left on +X: (x, y, z) -> (x, -z, y).
Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

# Vectors shorter than this are treated as degenerate directions.
_EPSILON = 1e-9
# Foot lock: a planted foot is reached with the leg at most this fraction of its full length (a fully
# straight knee has no bending direction); the hips come down where it is needed.
_REACH = 0.995
# Foot lock: seconds over which a locked foot eases back to the motion's own path before and after a
# contact, so that the lock does not pop.
FOOT_LOCK_BLEND_SECONDS = 0.15

# The joints a mapping must drive; the others (spine segments, neck, collars, toes) are optional.
REQUIRED_JOINTS = (
    "pelvis", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle", "head",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
)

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
# Joints with several children, and the child their bone points at.
_PRIMARY_CHILD = {"pelvis": "spine1", "spine3": "neck"}
_LEGS = (("left_hip", "left_knee", "left_ankle", "left_foot"),
         ("right_hip", "right_knee", "right_ankle", "right_foot"))


class MappingError(ValueError):
    """A bone mapping that cannot drive the armature (the message says which joints or bones)."""


@dataclasses.dataclass(frozen=True)
class SourceSkeleton:
    """The source motion's joints: names (HumanML3D's snake_case), parent indices (-1: root) and the
    joints of the foot contact channels, in the channels' order."""

    joint_names: tuple
    parents: tuple
    contact_joints: tuple

    @classmethod
    def of(cls, skeleton) -> "SourceSkeleton":
        """From flowmotion.skeletons.get("humanml3d") (joint_names, parents, contact_joints indices)."""
        names = tuple(skeleton.joint_names)
        return cls(names, tuple(int(p) for p in skeleton.parents),
                   tuple(names[int(j)] for j in skeleton.contact_joints))

    def index(self, name: str) -> int:
        return self.joint_names.index(name)

    def primary_child(self, joint: str) -> Optional[str]:
        if joint in _PRIMARY_CHILD:
            return _PRIMARY_CHILD[joint]
        me = self.index(joint)
        children = [n for n, p in zip(self.joint_names, self.parents) if p == me]
        return children[0] if len(children) == 1 else None

    def parent(self, joint: str) -> Optional[str]:
        p = self.parents[self.index(joint)]
        return self.joint_names[p] if p >= 0 else None


@dataclasses.dataclass(frozen=True)
class TargetRig:
    """An armature's rest pose in armature space.

    bone_names [B]; parents [B] (index, -1 for none); heads, tails [B, 3]; rest_rotations [B, 3, 3]
    (the rotation part of Blender's bone.matrix_local).
    """

    bone_names: tuple
    parents: tuple
    heads: np.ndarray
    tails: np.ndarray
    rest_rotations: np.ndarray

    @classmethod
    def create(cls, bone_names, parents, heads, tails, rest_matrices) -> "TargetRig":
        rest = np.asarray(rest_matrices, dtype=np.float64)[..., :3, :3]
        names = tuple(bone_names)
        heads = np.asarray(heads, dtype=np.float64).reshape(len(names), 3)
        tails = np.asarray(tails, dtype=np.float64).reshape(len(names), 3)
        if rest.shape != (len(names), 3, 3) or len(parents) != len(names):
            raise ValueError(f"rest data of {len(names)} bones needs parents [{len(names)}] and rest "
                             f"matrices [{len(names)}, 3, 3] or [{len(names)}, 4, 4]; got "
                             f"{len(parents)} parents and matrices {np.shape(rest_matrices)}")
        return cls(names, tuple(int(p) for p in parents), heads, tails, rest)

    def index(self, name: str) -> int:
        return self.bone_names.index(name)

    def ancestors(self, bone: int):
        p = self.parents[bone]
        while p >= 0:
            yield p
            p = self.parents[p]

    def depth(self, bone: int) -> int:
        return sum(1 for _ in self.ancestors(bone))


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
# Bone mapping by name

PRESETS = ("SMPL", "RIGIFY", "MIXAMO")
_SIDED = ("hip", "knee", "ankle", "foot", "collar", "shoulder", "elbow", "wrist")
# Base names (lower case, separators removed, side taken off) -> HumanML3D joint (sided joints by stem).
_PRESET_NAMES = {
    "SMPL": {"pelvis": "pelvis", "spine1": "spine1", "spine2": "spine2", "spine3": "spine3",
             "neck": "neck", "head": "head", "hip": "hip", "knee": "knee", "ankle": "ankle",
             "foot": "foot", "collar": "collar", "shoulder": "shoulder", "elbow": "elbow",
             "wrist": "wrist"},
    "RIGIFY": {"spine": "pelvis", "spine001": "spine1", "spine002": "spine2", "spine003": "spine3",
               "spine004": "neck", "spine006": "head", "thigh": "hip", "shin": "knee",
               "foot": "ankle", "toe": "foot", "shoulder": "collar", "upperarm": "shoulder",
               "forearm": "elbow", "hand": "wrist"},
    "MIXAMO": {"hips": "pelvis", "spine": "spine1", "spine1": "spine2", "spine2": "spine3",
               "neck": "neck", "head": "head", "upleg": "hip", "leg": "knee", "foot": "ankle",
               "toebase": "foot", "shoulder": "collar", "arm": "shoulder", "forearm": "elbow",
               "hand": "wrist"},
}
# A namespace ("mixamorig:", "mixamorig1:", "Armature|") or SMPL add-on prefix ("m_avg_", "f_avg_").
_NAMESPACE = re.compile(r"^(?:[^:|]*[:|])?(?:[mf]_avg_)?")
# Rigify's layers: the metarig names first, then ORG- and DEF- copies in a generated rig.
_RIGIFY_LAYERS = (("ORG-", 1), ("DEF-", 2))
_SEP = r"[_.\- ]"
_SIDE_PATTERNS = (
    re.compile(rf"^(?P<side>left|right){_SEP}?(?P<base>.+)$", re.I),
    re.compile(rf"^(?P<base>.+?){_SEP}(?P<side>left|right)$", re.I),
    re.compile(r"^(?P<base>.+?)(?P<side>Left|Right)$"),
    re.compile(rf"^(?P<side>[lr]){_SEP}(?P<base>.+)$", re.I),
    re.compile(rf"^(?P<base>.+?){_SEP}(?P<side>[lr])$", re.I),
)


def parse_bone_name(name: str):
    """-> (side 'left'/'right'/None, base name, rank): the rank orders duplicates (metarig 0, ORG- 1,
    DEF- 2). Rigify's numbered segments such as 'DEF-thigh.L.001' keep their number and match nothing."""
    stripped = _NAMESPACE.sub("", name, count=1)
    rank = 0
    for prefix, layer_rank in _RIGIFY_LAYERS:
        if stripped.startswith(prefix):
            stripped, rank = stripped[len(prefix):], layer_rank
            break
    side = None
    for pattern in _SIDE_PATTERNS:
        match = pattern.match(stripped)
        if match:
            side = "left" if match.group("side")[0] in "lL" else "right"
            stripped = match.group("base")
            break
    base = re.sub(r"[_.\- ]", "", stripped).lower()
    return side, base, rank


def _preset_mapping(bone_names: Sequence[str], preset: str, joint_names: Sequence[str]) -> dict:
    table = _PRESET_NAMES[preset]
    best = {}
    for name in bone_names:
        side, base, rank = parse_bone_name(name)
        stem = table.get(base)
        if stem is None or (side is None) == (stem in _SIDED):
            continue
        joint = f"{side}_{stem}" if side else stem
        if joint not in joint_names:
            continue
        key = (rank, len(name), name)
        if joint not in best or key < best[joint][0]:
            best[joint] = (key, name)
    return {joint: name for joint, (_, name) in best.items()}


def detect_mapping(bone_names: Sequence[str], skeleton: SourceSkeleton, preset: str = "AUTO",
                   overrides: Optional[Mapping[str, Optional[str]]] = None):
    """Maps source joints to bones by name. -> (preset used, {joint name: bone name}).

    preset: "AUTO" (the preset that maps the most required joints, then the most joints), one of
    PRESETS, or "CUSTOM" (overrides only). overrides: {joint: bone or None (unmapped)} applied last.
    """
    names = skeleton.joint_names
    if preset == "AUTO":
        candidates = [(p, _preset_mapping(bone_names, p, names)) for p in PRESETS]
        preset, mapping = max(candidates, key=lambda c: (sum(j in c[1] for j in REQUIRED_JOINTS),
                                                         len(c[1]), -PRESETS.index(c[0])))
    elif preset == "CUSTOM":
        mapping = {}
    elif preset in PRESETS:
        mapping = _preset_mapping(bone_names, preset, names)
    else:
        raise ValueError(f"unknown bone mapping preset {preset!r}; expected AUTO, CUSTOM or one of "
                         f"{', '.join(PRESETS)}")
    for joint, bone in (overrides or {}).items():
        if joint not in names:
            raise MappingError(f"the mapping names an unknown source joint {joint!r}; the joints are "
                               f"{', '.join(names)}")
        if bone:
            mapping[joint] = bone
        else:
            mapping.pop(joint, None)
    return preset, mapping


def validate_mapping(mapping: Mapping[str, str], skeleton: SourceSkeleton, rig: TargetRig) -> None:
    """Raises MappingError naming what is wrong: required joints unmapped, bones missing from the
    armature, one bone driven by two joints, or a bone not below the bone of its source parent."""
    mapping = {j: b for j, b in mapping.items() if b}
    missing = [j for j in REQUIRED_JOINTS if j not in mapping]
    if missing:
        raise MappingError("the bone mapping leaves required joints unmapped: " + ", ".join(missing)
                           + " (map them in the mapping list, or pick another preset)")
    absent = sorted(f"{b} (for {j})" for j, b in mapping.items() if b not in rig.bone_names)
    if absent:
        raise MappingError("the bone mapping names bones the armature does not have: " + ", ".join(absent))
    by_bone = {}
    for joint, bone in mapping.items():
        by_bone.setdefault(bone, []).append(joint)
    shared = [f"{b} ({' and '.join(js)})" for b, js in by_bone.items() if len(js) > 1]
    if shared:
        raise MappingError("one bone cannot follow two joints: " + ", ".join(shared))
    for joint, bone in mapping.items():
        ancestor = _mapped_ancestor(joint, mapping, skeleton)
        if ancestor is None:
            continue
        if rig.index(mapping[ancestor]) not in rig.ancestors(rig.index(bone)):
            raise MappingError(f"bone {bone} (for {joint}) is not below bone {mapping[ancestor]} (for "
                               f"{ancestor}) in the armature, so it cannot follow it")


def _mapped_ancestor(joint: str, mapping: Mapping[str, str], skeleton: SourceSkeleton) -> Optional[str]:
    parent = skeleton.parent(joint)
    while parent is not None and not mapping.get(parent):
        parent = skeleton.parent(parent)
    return parent


# ----------------------------------------------------------------------------------------------------
# Rotation helpers (vectorised over leading axes)

def _normalise(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), _EPSILON)


def _frame(primary: np.ndarray, secondary: np.ndarray) -> np.ndarray:
    """Orthonormal frame [..., 3, 3] with columns (primary, secondary made perpendicular, their cross)."""
    e1 = _normalise(primary)
    e2 = _normalise(secondary - np.sum(secondary * e1, axis=-1, keepdims=True) * e1)
    return np.stack([e1, e2, np.cross(e1, e2)], axis=-1)


def _between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation matrices [..., 3, 3] taking direction a to direction b along the shortest arc."""
    a, b = _normalise(a), _normalise(b)
    axis = np.cross(a, b)
    cos = np.sum(a * b, axis=-1)
    # Opposite directions: turn half a revolution about any axis perpendicular to a.
    opposite = cos < -1.0 + 1e-9
    if np.any(opposite):
        helper = np.where(np.abs(a[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        axis = np.where(opposite[..., None], _normalise(np.cross(a, helper)) * 2.0, axis)
    q = np.concatenate([(1.0 + np.where(opposite, -1.0, cos))[..., None], axis], axis=-1)
    return quaternions_to_matrices(_normalise(q))


def quaternions_to_matrices(q: np.ndarray) -> np.ndarray:
    """Unit quaternions [..., 4] (w x y z) -> rotation matrices [..., 3, 3]."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


def matrices_to_quaternions(m: np.ndarray) -> np.ndarray:
    """Rotation matrices [..., 3, 3] -> unit quaternions [..., 4] (w x y z, w >= 0)."""
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    # Each candidate is 4x one component squared; the largest one gives a well-conditioned division.
    candidates = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22,
                           1 - m00 - m11 + m22], axis=-1)
    pick = np.argmax(candidates, axis=-1)
    r = 0.5 * np.sqrt(np.maximum(np.take_along_axis(candidates, pick[..., None], -1)[..., 0], 1e-12))
    s = 0.25 / r
    d21, d02, d10 = m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]
    a01, a02, a12 = m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1]
    options = np.stack([
        np.stack([r, d21 * s, d02 * s, d10 * s], axis=-1),
        np.stack([d21 * s, r, a01 * s, a02 * s], axis=-1),
        np.stack([d02 * s, a01 * s, r, a12 * s], axis=-1),
        np.stack([d10 * s, a02 * s, a12 * s, r], axis=-1),
    ], axis=-2)
    q = np.take_along_axis(options, pick[..., None, None], axis=-2)[..., 0, :]
    return q * np.where(q[..., :1] < 0.0, -1.0, 1.0)


def _continuous(q: np.ndarray) -> np.ndarray:
    """Flips signs along time [F, ...] so that each quaternion is on its predecessor's hemisphere
    (the same rotation, but F-curves then interpolate the short way)."""
    q = q.copy()
    for f in range(1, q.shape[0]):
        flip = np.sum(q[f] * q[f - 1], axis=-1) < 0.0
        q[f][flip] *= -1.0
    return q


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


# ----------------------------------------------------------------------------------------------------
# Retargeting

class _Plan:
    """The per-rig part of retargeting: which bone follows which joint, in hierarchy order, with the
    rest directions it is measured from."""

    def __init__(self, skeleton: SourceSkeleton, rig: TargetRig, mapping: Mapping[str, str]):
        validate_mapping(mapping, skeleton, rig)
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
        return _normalise(hips) + _normalise(shoulders)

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
                start = _mapped_ancestor(joint, self.mapping, self.skeleton)
                rest_primary = self.rest[joint] - self.rest[start]
                primary = at[joint] - at[start]
            else:
                child, rest_child = target
                rest_primary = rest_child - self.rest[joint]
                primary = at[child] - at[joint]
            if kind == _INHERIT:
                deltas[bone] = parent_delta
            elif kind == _FRAME:
                rest_frame = _frame(rest_primary, self._lines(None, secondary))
                deltas[bone] = _frame(primary, self._lines(source, secondary)) @ rest_frame.T
            else:
                deltas[bone] = _between(parent_delta @ rest_primary, primary) @ parent_delta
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
        for hip, knee, ankle, _ in _LEGS:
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
            columns.append(matrices_to_quaternions(rest.T @ relative @ rest))
        return _continuous(np.stack(columns, axis=1))


def retarget(joints: np.ndarray, skeleton: SourceSkeleton, rig: TargetRig, mapping: Mapping[str, str], *,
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
    plan = _Plan(skeleton, rig, mapping)
    orientation = np.asarray(orientation, dtype=np.float64)
    oriented = joints @ orientation.T
    source, sampled_contacts = resample(oriented, contacts, source_fps, fps)

    if scale is None:
        scale = plan.leg_length(plan.rest_points) / max(plan.leg_length(oriented), _EPSILON)
    up = _normalise(orientation @ np.array([0.0, 1.0, 0.0]))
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

    def root_head(ds):
        return hips_path + ds[root_bone] @ pelvis_offset  # reads hips_path as it is when called

    if foot_lock:
        posed = plan.positions(deltas, root_head(deltas))
        free = _free_weights(source.shape[0], pinned, int(round(FOOT_LOCK_BLEND_SECONDS * fps)))
        source, drop = _lock_feet(plan, source, posed, sampled_contacts, fps, up, free)
        hips_path = hips_path - drop[:, None] * up
        deltas = plan.deltas(source)
    head = root_head(deltas)
    root_locations = (head - rig.heads[root_bone]) @ rig.rest_rotations[root_bone]
    return RetargetResult(
        bone_names=[rig.bone_names[b] for b in plan.order], rotations=plan.local_rotations(deltas),
        root_bone=rig.bone_names[root_bone], root_locations=root_locations, fps=float(fps),
        scale=float(scale), offset=offset, orientation=orientation, mapping=dict(plan.mapping))


# ----------------------------------------------------------------------------------------------------
# Foot locking

def _free_weights(frames: int, pinned, blend: int) -> np.ndarray:
    """[frames] 0..1: how far foot lock may move each frame; 0 within a frame of a pinned frame
    (fractional indices), easing to 1 over blend frames beyond."""
    free = np.ones(frames)
    if pinned is None or len(pinned) == 0:
        return free
    index = np.arange(frames, dtype=np.float64)
    distance = np.min(np.abs(index[:, None] - np.asarray(pinned, dtype=np.float64)[None, :]), axis=1)
    u = np.clip((distance - 1.0 + 1e-9) / max(blend, 1), 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def _runs(flags: np.ndarray) -> list:
    """flags [F] (0/1) -> [(start, end)] of the contact runs (end exclusive)."""
    on = np.concatenate([[0], (flags > 0.5).astype(int), [0]])
    return list(zip(np.flatnonzero(np.diff(on) == 1), np.flatnonzero(np.diff(on) == -1)))


def _run_locks(runs: tuple, points: tuple, foot: float) -> tuple:
    """Where each contact run of a foot's two joints is held: the run's mean position, except that a
    run starting while the foot's other joint is held goes at the foot's length from that joint's
    lock, so that the two locks agree. runs, points: (ankle, toe) runs and positions [F, 3]."""
    locks = ([None] * len(runs[0]), [None] * len(runs[1]))
    # In order of start; the ankle first when both start together.
    order = sorted((start, kind, i) for kind in (0, 1) for i, (start, _) in enumerate(runs[kind]))
    for start, kind, i in order:
        first, end = runs[kind][i]
        lock = points[kind][first:end].mean(axis=0)
        other = 1 - kind
        for j, (other_start, other_end) in enumerate(runs[other]):
            if other_start <= start < other_end and locks[other][j] is not None:
                lock = locks[other][j] + foot * _normalise(lock - locks[other][j])
        locks[kind][i] = lock
    return locks


def _held(runs: list, locks: list, points: np.ndarray, blend: int):
    """-> (goal positions [F, 3], weights [F]): inside a run the weight is 1 and the goal its lock;
    around it the goal eases back to points [F, 3] over blend frames."""
    frames = points.shape[0]
    goals, weights = points.copy(), np.zeros(frames)
    best_distance = np.full(frames, np.inf)
    index = np.arange(frames)
    for (start, end), lock in zip(runs, locks):
        distance = np.maximum(np.maximum(start - index, index - (end - 1)), 0)
        weight = np.clip(1.0 - distance / (blend + 1.0), 0.0, 1.0)
        nearer = (distance < best_distance) & (weight > 0.0)
        goals[nearer] = points[nearer] + weight[nearer, None] * (lock - points[nearer])
        weights[nearer], best_distance[nearer] = weight[nearer], distance[nearer]
    return goals, weights


def _two_bone_knee(hip, ankle, thigh, shin, pole):
    """Knee positions [F, 3] for a hip-knee-ankle chain of the given lengths reaching for ankle [F, 3],
    bending towards pole [F, 3]. Out of reach, the leg straightens towards the ankle."""
    reach = ankle - hip
    distance = np.clip(np.linalg.norm(reach, axis=-1), abs(thigh - shin) + 1e-6, thigh + shin - 1e-6)
    u = _normalise(reach)
    v = _normalise(pole - np.sum(pole * u, axis=-1, keepdims=True) * u)
    along = (thigh ** 2 - shin ** 2 + distance ** 2) / (2.0 * distance)
    across = np.sqrt(np.maximum(thigh ** 2 - along ** 2, 0.0))
    return hip + along[:, None] * u + across[:, None] * v


def _hip_drop(hips: np.ndarray, goals: np.ndarray, reach: float, up: np.ndarray, window: int) -> np.ndarray:
    """How far to lower the hips [F] so that a leg from hips [F, 3] reaches goals [F, 3] within reach,
    smoothed over time without ever falling below what a frame needs."""
    v = goals - hips
    along = v @ up
    # Solve |v + d up| = reach for the smallest d >= 0 (when reachable by going down at all).
    discriminant = along ** 2 - (np.sum(v * v, axis=-1) - reach ** 2)
    need = np.where(discriminant > 0.0, -along - np.sqrt(np.maximum(discriminant, 0.0)), -along)
    need = np.maximum(need, 0.0)
    frames = need.shape[0]
    padded = np.pad(need, window, mode="edge")
    # Running maximum over +-window, then a moving average over +-window of it: still >= need.
    peak = np.max(np.stack([padded[k:k + frames + window] for k in range(window + 1)]), axis=0)
    peak = np.max(np.stack([peak[k:k + frames] for k in range(window + 1)]), axis=0)
    padded = np.pad(peak, window, mode="edge")
    kernel = np.full(2 * window + 1, 1.0 / (2 * window + 1))
    return np.convolve(padded, kernel, mode="valid")


def _lock_feet(plan: _Plan, source: np.ndarray, posed: np.ndarray, contacts: np.ndarray, fps: float,
               up: np.ndarray, free: Optional[np.ndarray] = None):
    """Moves the leg joints of source [F, J, 3] so that the posed feet (posed [F, J, 3], armature space)
    stay where they were planted while contacts [F, C] says so; lowers the hips where a planted foot is
    out of reach. -> (source [F, J, 3], hip drop [F] along up). Only directions of source matter.
    free [F] (0..1): how much of the lock each frame takes (0: the motion's own feet and hips)."""
    index = plan.skeleton.index
    blend = int(round(FOOT_LOCK_BLEND_SECONDS * fps))
    channel = plan.skeleton.contact_joints.index
    # The body's forward: across (left minus right) crossed with up (pelvis to head).
    forward = np.cross(posed[:, index("left_hip")] - posed[:, index("right_hip")],
                       posed[:, index("head")] - posed[:, index("pelvis")])
    goals = []
    for hip, knee, ankle, toe in _LEGS:
        ankle_at = posed[:, index(ankle)]
        foot_direction = source[:, index(toe)] - source[:, index(ankle)]
        ankle_runs = _runs(contacts[:, channel(ankle)])
        if toe not in plan.mapping:
            ankle_goal, _ = _held(ankle_runs, [ankle_at[s:e].mean(axis=0) for s, e in ankle_runs], ankle_at, blend)
        else:
            toe_at = posed[:, index(toe)]
            foot = np.linalg.norm(plan.rest[toe] - plan.rest[ankle])
            toe_runs = _runs(contacts[:, channel(toe)])
            ankle_locks, toe_locks = _run_locks((ankle_runs, toe_runs), (ankle_at, toe_at), foot)
            ankle_goal, ankle_weight = _held(ankle_runs, ankle_locks, ankle_at, blend)
            toe_goal, toe_weight = _held(toe_runs, toe_locks, toe_at, blend)
            # A planted toe with a free heel: the ankle swings about the toe at the foot's length.
            pivot = (toe_weight > 0.0) & (ankle_weight < 1.0)
            ankle_goal[pivot] = toe_goal[pivot] + foot * _normalise(ankle_goal[pivot] - toe_goal[pivot])
            toward_toe = toe_weight > 0.0
            foot_direction[toward_toe] = toe_goal[toward_toe] - ankle_goal[toward_toe]
        thigh = np.linalg.norm(plan.rest[knee] - plan.rest[hip])
        shin = np.linalg.norm(plan.rest[ankle] - plan.rest[knee])
        if free is not None:  # pinned frames keep the motion's own foot
            ankle_goal = ankle_at + free[:, None] * (ankle_goal - ankle_at)
            own = source[:, index(toe)] - source[:, index(ankle)]
            foot_direction = own + free[:, None] * (foot_direction - own)
        goals.append((ankle_goal, foot_direction, thigh, shin))
    drop = np.max([_hip_drop(posed[:, index(leg[0])], goal, _REACH * (thigh + shin), up, blend)
                   for leg, (goal, _, thigh, shin) in zip(_LEGS, goals)], axis=0)
    if free is not None:
        drop = drop * free
    locked = source.copy()
    for (hip, knee, ankle, toe), (ankle_goal, foot_direction, thigh, shin) in zip(_LEGS, goals):
        hip_at = posed[:, index(hip)] - drop[:, None] * up
        # Bend the knee the way the motion bends it; a straight leg bends forward.
        pole = (posed[:, index(knee)] - 0.5 * (hip_at + ankle_goal)) + 1e-3 * _normalise(forward)
        knee_goal = _two_bone_knee(hip_at, ankle_goal, thigh, shin, pole)
        locked[:, index(knee)] = locked[:, index(hip)] + (knee_goal - hip_at)
        locked[:, index(ankle)] = locked[:, index(knee)] + (ankle_goal - knee_goal)
        locked[:, index(toe)] = locked[:, index(ankle)] + foot_direction
    return locked, drop
