"""Which bone follows which source joint (pure Python; no bpy): the source skeleton and the target
rig's rest data, bone names read by naming convention (SMPL, Rigify, Mixamo), and the checks a
mapping must pass before retarget.py can drive an armature with it."""

from __future__ import annotations

import dataclasses
import re
from typing import Mapping, Optional, Sequence

import numpy as np

# The joints a mapping must drive; the others (spine segments, neck, collars, toes) are optional.
REQUIRED_JOINTS = (
    "pelvis", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle", "head",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
)

# How each source joint's bone is oriented. "frame": a primary direction (to its chain child) with twist
# from a secondary direction; "swing": the smallest rotation from its driven parent's orientation onto
# the primary direction (limbs); "inherit": no own rotation (end joints with no child: toes, wrists).
# The legs' joints, hip to toe.
LEGS = (("left_hip", "left_knee", "left_ankle", "left_foot"),
        ("right_hip", "right_knee", "right_ankle", "right_foot"))
# Joints with several children, and the child their bone points at.
_PRIMARY_CHILD = {"pelvis": "spine1", "spine3": "neck"}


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
        ancestor = mapped_ancestor(joint, mapping, skeleton)
        if ancestor is None:
            continue
        if rig.index(mapping[ancestor]) not in rig.ancestors(rig.index(bone)):
            raise MappingError(f"bone {bone} (for {joint}) is not below bone {mapping[ancestor]} (for "
                               f"{ancestor}) in the armature, so it cannot follow it")


def mapped_ancestor(joint: str, mapping: Mapping[str, str], skeleton: SourceSkeleton) -> Optional[str]:
    parent = skeleton.parent(joint)
    while parent is not None and not mapping.get(parent):
        parent = skeleton.parent(parent)
    return parent


def joints_held_by(bones, mapping: Mapping[str, str], skeleton: SourceSkeleton) -> tuple:
    """The source joints that keyed bones hold (Fill between keys, only keyed bones), in the skeleton's
    order: for each bone the mapping drives, its joint (the bone's head) and that joint's children, the
    joints the bone's pose carries even when it is keyed on rotation only (the next joint along its
    chain, which its tail points at; for the pelvis the hips and spine1, for spine3 the neck and
    collars). Bones the mapping leaves out hold nothing."""
    keyed = set(bones)
    heads = {joint for joint, bone in mapping.items() if bone in keyed}
    carried = {name for name, parent in zip(skeleton.joint_names, skeleton.parents)
               if parent >= 0 and skeleton.joint_names[parent] in heads}
    return tuple(name for name in skeleton.joint_names if name in heads | carried)
