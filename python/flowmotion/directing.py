"""Directed generation: what a motion must do besides what its prompt says, from Python values to
the core's Constraints (native/include/flowmotion/model/constraints.hpp has the contract and the maths).

World coordinates throughout: metres, Y up, frames at the model's fps; a yaw is radians about +Y,
0 facing +Z and pi/2 facing +X.
"""

from __future__ import annotations

from typing import Mapping, Optional, Sequence, Union

import numpy as np

from ._native_loader import load_native

_native = load_native()

BODY_PARTS = tuple(_native.model.body_part_names())
# Frames of a Motion that a continuation starts from by default (0.2 s at 20 fps): enough for the
# velocity to carry on, not only the pose.
DEFAULT_START_FRAMES = 4

Placement = _native.model.Placement


def body_part_joints(part: str, skeleton: str = "humanml3d") -> list[int]:
    """The joints of a body part (BODY_PARTS), ascending; ValueError naming the parts otherwise."""
    return _native.model.body_part_joints(part, skeleton)


def parts_list(parts: Union[str, Sequence[str]], what: str) -> list[str]:
    """One part or several as a list of known body part names; ValueError naming the unknown one."""
    listed = [parts] if isinstance(parts, str) else list(parts)
    if not listed:
        raise ValueError(f"{what} names no body part; the parts are {', '.join(BODY_PARTS)}")
    for part in listed:
        if part not in BODY_PARTS:
            raise ValueError(f"{what}: unknown body part {part!r}; the parts are {', '.join(BODY_PARTS)}")
    return listed


def _finite_array(value, what: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must be an array of numbers") from None
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{what} holds a NaN or infinite value")
    return array


def _joint_index(joint, joint_names: Sequence[str], what: str) -> int:
    if isinstance(joint, str):
        if joint not in joint_names:
            raise ValueError(f"{what}: unknown joint {joint!r}; the joints are {', '.join(joint_names)}")
        return list(joint_names).index(joint)
    if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)) or not 0 <= joint < len(joint_names):
        raise ValueError(f"{what}: joint {joint!r} is not a name or an index 0..{len(joint_names) - 1}")
    return int(joint)


def keyframe_list(keyframes: Mapping, joint_names: Sequence[str]) -> list:
    """{frame: joints [J, 3] | {joint name or index: (x, y, z)}} -> the core's JointKeys."""
    if not isinstance(keyframes, Mapping):
        raise TypeError(f"keyframes must map frames to poses, got {type(keyframes).__name__}")
    for frame in keyframes:  # before sorting: a str among ints would fail there without naming it
        if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)):
            raise TypeError(f"keyframe frames must be ints, got {frame!r}")
    keys = []
    for frame, pose in sorted(keyframes.items(), key=lambda item: item[0]):
        what = f"the keyframe at frame {frame}"
        if isinstance(pose, Mapping):
            joints = [_joint_index(j, joint_names, what) for j in pose]
            positions = _finite_array([pose[j] for j in pose], what)
            if positions.shape != (len(joints), 3):
                raise ValueError(f"{what}: each joint needs (x, y, z), got shape {positions.shape}")
            keys.append(_native.model.JointKey(int(frame), positions.astype(np.float32), joints))
        else:
            positions = _finite_array(pose, what)
            if positions.shape != (len(joint_names), 3):
                raise ValueError(f"{what}: a whole pose has shape ({len(joint_names)}, 3), got {positions.shape}")
            keys.append(_native.model.JointKey(int(frame), positions.astype(np.float32)))
    return keys


def path_points(path, fps: float) -> list:
    """Rows (x, z) untimed, (t, x, z) timed in seconds, or (t, x, z, heading) with a yaw in radians ->
    the core's PathPoints."""
    rows = _finite_array(path, "the path")
    if rows.ndim != 2 or rows.shape[1] not in (2, 3, 4):
        raise ValueError(f"the path must be rows of (x, z), (t, x, z) or (t, x, z, heading), got shape {rows.shape}")
    if rows.shape[0] < 2:
        raise ValueError(f"a path needs at least 2 points, got {rows.shape[0]}")
    if rows.shape[1] == 2:
        return [_native.model.PathPoint(float(x), float(z)) for x, z in rows]
    return [_native.model.PathPoint(float(r[1]), float(r[2]), float(r[0]) * fps, float(r[3]) if len(r) == 4 else None)
            for r in rows]


def build_constraints(generator, *, start=None, start_frames: Optional[int] = None, keyframes=None, path=None,
                      loop: Union[bool, str] = False, keep=None):
    """The core's Constraints from generate()'s keywords (see Generator.generate)."""
    from .generate import Motion

    names = generator.joint_names
    c = _native.model.Constraints()
    if start is None and start_frames is not None:
        raise ValueError(f"start_frames ({start_frames!r}) needs a start")
    if start is not None:
        if isinstance(start, Motion):
            count = DEFAULT_START_FRAMES if start_frames is None else start_frames
            if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= start.features.shape[0]:
                raise ValueError(f"start_frames must be 1..{start.features.shape[0]} (the start motion's frames), "
                                 f"got {count!r}")
            first = start.features.shape[0] - count
            c.start_features = start.features[first:]
            c.start_placement = _native.model.placement_at(start.features, first, start.placement, start.skeleton)
        else:
            joints = _finite_array(start, "start")
            if joints.ndim == 2 and joints.shape == (len(names), 3):
                joints = joints[None]
            if joints.ndim != 3 or joints.shape[1:] != (len(names), 3):
                raise ValueError(f"start must be a Motion, a pose ({len(names)}, 3) or joints (frames, "
                                 f"{len(names)}, 3), got shape {joints.shape}")
            if start_frames is not None:
                if (isinstance(start_frames, bool) or not isinstance(start_frames, (int, np.integer))
                        or not 1 <= start_frames <= joints.shape[0]):
                    raise ValueError(f"start_frames must be 1..{joints.shape[0]} (the start's frames), "
                                     f"got {start_frames!r}")
                joints = joints[-int(start_frames):]
            c.start_joints = joints.astype(np.float32)
    if keyframes is not None:
        c.keyframes = keyframe_list(keyframes, names)
    if path is not None:
        c.path = path_points(path, generator.fps)
    if loop not in (False, True, "in_place"):
        raise ValueError(f"loop must be False, True or 'in_place', got {loop!r}")
    c.loop = bool(loop)
    c.loop_in_place = loop == "in_place"
    if keep is not None:
        if not (isinstance(keep, tuple) and len(keep) == 2 and isinstance(keep[0], Motion)):
            raise TypeError("keep must be (Motion, parts), e.g. (walk, 'lower_body')")
        c.keep_features = keep[0].features
        c.keep_parts = parts_list(keep[1], "keep")
    return c


def layer_list(layers) -> list:
    """[(prompt, parts), ...] -> the core's Layers."""
    out = []
    for i, layer in enumerate(layers):
        if not (isinstance(layer, (tuple, list)) and len(layer) == 2 and isinstance(layer[0], str)):
            raise TypeError(f"layer {i} must be (prompt, parts), e.g. ('a person waves', 'right_arm')")
        out.append(_native.model.Layer(layer[0], parts_list(layer[1], f"layer {i}")))
    return out
