"""Foot lock (numpy only; no bpy): a planted foot stays where it was set down while the motion's foot
contacts say so.

The lock only swings each leg about its hip and bends its knee a few degrees at most: the hips keep
the motion's path and height and the knees its flexion, so planted feet never cost the body its
posture. Where a planted foot is farther from (or nearer to) the hip than that allows, the foot gives
way along the leg instead.
"""

from __future__ import annotations

import numpy as np

from .bone_mapping import LEGS
from .rotations import normalise

# Seconds over which a locked foot eases back to the motion's own path before and after a contact,
# so that the lock does not pop.
BLEND_SECONDS = 0.15
# How far the lock may bend or straighten a knee beyond the motion's own flexion (degrees): more
# reads as a crouch or a lunge, not as a planted foot.
KNEE_BUDGET_DEGREES = 4.0


def free_weights(frames: int, pinned, blend: int) -> np.ndarray:
    """[frames] 0..1: how far foot lock may move each frame; 0 within a frame of a pinned frame
    (fractional indices), easing to 1 over blend frames beyond."""
    free = np.ones(frames)
    if pinned is None or len(pinned) == 0:
        return free
    index = np.arange(frames, dtype=np.float64)
    distance = np.min(np.abs(index[:, None] - np.asarray(pinned, dtype=np.float64)[None, :]), axis=1)
    u = np.clip((distance - 1.0 + 1e-9) / max(blend, 1), 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def contact_runs(flags: np.ndarray) -> list:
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
                lock = locks[other][j] + foot * normalise(lock - locks[other][j])
        locks[kind][i] = lock
    return locks


def held(runs: list, locks: list, points: np.ndarray, blend: int):
    """-> (goal positions [F, 3], weights [F]): inside a run the weight is 1 and the goal its lock;
    after a run the goal eases back to points [F, 3] over blend frames, and before the next one
    towards its lock, the two shares crossing over in a gap too short for both (no jump between
    locks)."""
    frames = points.shape[0]
    goals, weights = points.copy(), np.zeros(frames)
    for (start, end), lock in zip(runs, locks):
        goals[start:end], weights[start:end] = lock, 1.0
    locks = list(locks)
    starts, ends = [0] + [end for _, end in runs], [start for start, _ in runs] + [frames]
    for gap_start, gap_end, previous, following in zip(starts, ends, [None] + locks, locks + [None]):
        t = np.arange(gap_start, gap_end)
        if t.size == 0:
            continue
        p = points[t]
        after = t - gap_start + 1.0  # frames since the previous run's last frame
        before = (gap_end - t).astype(float)  # frames to the next run's first frame
        share = np.zeros(t.size)
        if previous is not None and following is not None:
            share = after / (after + before)
        elif following is not None:
            share = np.ones(t.size)
        goal, weight = p.copy(), np.zeros(t.size)
        if previous is not None:
            w = (1.0 - share) * np.clip(1.0 - after / (blend + 1.0), 0.0, 1.0)
            goal += w[:, None] * (previous - p)
            weight += w
        if following is not None:
            w = share * np.clip(1.0 - before / (blend + 1.0), 0.0, 1.0)
            goal += w[:, None] * (following - p)
            weight += w
        goals[t], weights[t] = goal, weight
    return goals, weights


def _two_bone_knee(hip, ankle, thigh, shin, pole):
    """Knee positions [F, 3] for a hip-knee-ankle chain of the given lengths reaching for ankle [F, 3],
    bending towards pole [F, 3]. Out of reach, the leg straightens towards the ankle."""
    reach = ankle - hip
    distance = np.clip(np.linalg.norm(reach, axis=-1), abs(thigh - shin) + 1e-6, thigh + shin - 1e-6)
    u = normalise(reach)
    v = normalise(pole - np.sum(pole * u, axis=-1, keepdims=True) * u)
    along = (thigh ** 2 - shin ** 2 + distance ** 2) / (2.0 * distance)
    across = np.sqrt(np.maximum(thigh ** 2 - along ** 2, 0.0))
    return hip + along[:, None] * u + across[:, None] * v


def _knee_flexion(distance, thigh, shin):
    """Knee flexion (radians, 0 straight) of a leg whose hip and ankle are distance [F] apart."""
    interior = np.arccos(np.clip((thigh ** 2 + shin ** 2 - distance ** 2) / (2.0 * thigh * shin), -1.0, 1.0))
    return np.pi - interior


def _hip_to_ankle(flexion, thigh, shin):
    """The hip-ankle distance [F] of a leg with the given knee flexion [F] (radians)."""
    return np.sqrt(np.maximum(thigh ** 2 + shin ** 2 + 2.0 * thigh * shin * np.cos(flexion), 0.0))


def within_knee_budget(hip, goal, own_ankle, thigh, shin, up):
    """goal [F, 3] moved so that reaching it from hip [F, 3] bends the knee at most KNEE_BUDGET_DEGREES
    more or less than reaching own_ankle [F, 3] (the motion's own) does: along up where a point above
    or below it is at such a distance (a planted foot keeps its place on the ground), else along the
    line from the hip."""
    flexion = _knee_flexion(np.linalg.norm(own_ankle - hip, axis=-1), thigh, shin)
    budget = np.radians(KNEE_BUDGET_DEGREES)
    longest = _hip_to_ankle(np.maximum(flexion - budget, 0.0), thigh, shin)
    shortest = _hip_to_ankle(np.minimum(flexion + budget, np.pi), thigh, shin)
    reach = goal - hip
    distance = np.clip(np.linalg.norm(reach, axis=-1), shortest, longest)
    height = reach @ up
    across = np.sum(reach * reach, axis=-1) - height ** 2
    room = distance ** 2 - across
    # Of the two heights at that distance, the one on the goal's side of the hip (below it, standing).
    moved = goal + ((np.where(height < 0.0, -1.0, 1.0) * np.sqrt(np.maximum(room, 0.0))) - height)[:, None] * up
    along_leg = hip + normalise(reach) * distance[:, None]
    return np.where((room > 0.0)[:, None], moved, along_leg)


def lock_feet(plan, source: np.ndarray, posed: np.ndarray, contacts: np.ndarray, fps: float, up: np.ndarray,
              pinned=None) -> np.ndarray:
    """Moves the leg joints of source [F, J, 3] so that the posed feet (posed [F, J, 3], armature space)
    stay where they were planted while contacts [F, C] says so, each knee within KNEE_BUDGET_DEGREES of
    its own flexion -> source [F, J, 3] (only its directions matter). up [3]: the armature's up. plan:
    retarget.Plan (skeleton, mapping, rest). pinned: frames (fractional allowed) that keep the motion's
    own feet, easing in and out around them."""
    index = plan.skeleton.index
    blend = int(round(BLEND_SECONDS * fps))
    free = free_weights(source.shape[0], pinned, blend)[:, None]
    channel = plan.skeleton.contact_joints.index
    # The body's forward: across (left minus right) crossed with up (pelvis to head).
    forward = np.cross(posed[:, index("left_hip")] - posed[:, index("right_hip")],
                       posed[:, index("head")] - posed[:, index("pelvis")])
    locked = source.copy()
    for hip, knee, ankle, toe in LEGS:
        ankle_at, hip_at = posed[:, index(ankle)], posed[:, index(hip)]
        own_foot = source[:, index(toe)] - source[:, index(ankle)]
        ankle_runs = contact_runs(contacts[:, channel(ankle)])
        thigh = np.linalg.norm(plan.rest[knee] - plan.rest[hip])
        shin = np.linalg.norm(plan.rest[ankle] - plan.rest[knee])
        toe_goal = None
        if toe not in plan.mapping:
            ankle_goal, _ = held(ankle_runs, [ankle_at[s:e].mean(axis=0) for s, e in ankle_runs], ankle_at, blend)
        else:
            toe_at = posed[:, index(toe)]
            foot = np.linalg.norm(plan.rest[toe] - plan.rest[ankle])
            toe_runs = contact_runs(contacts[:, channel(toe)])
            ankle_locks, toe_locks = _run_locks((ankle_runs, toe_runs), (ankle_at, toe_at), foot)
            ankle_goal, ankle_weight = held(ankle_runs, ankle_locks, ankle_at, blend)
            toe_goal, toe_weight = held(toe_runs, toe_locks, toe_at, blend)
            # A planted toe with a free heel: the ankle swings about the toe at the foot's length.
            pivot = (toe_weight > 0.0) & (ankle_weight < 1.0)
            ankle_goal[pivot] = toe_goal[pivot] + foot * normalise(ankle_goal[pivot] - toe_goal[pivot])
        ankle_goal = within_knee_budget(hip_at, ankle_at + free * (ankle_goal - ankle_at), ankle_at, thigh, shin, up)
        foot_direction = own_foot.copy()
        if toe_goal is not None:
            toward_toe = toe_weight > 0.0
            foot_direction[toward_toe] = toe_goal[toward_toe] - ankle_goal[toward_toe]
        foot_direction = own_foot + free * (foot_direction - own_foot)  # pinned frames keep their own foot
        # Bend the knee the way the motion bends it; a straight leg bends forward.
        pole = (posed[:, index(knee)] - 0.5 * (hip_at + ankle_goal)) + 1e-3 * normalise(forward)
        knee_goal = _two_bone_knee(hip_at, ankle_goal, thigh, shin, pole)
        locked[:, index(knee)] = locked[:, index(hip)] + (knee_goal - hip_at)
        locked[:, index(ankle)] = locked[:, index(knee)] + (ankle_goal - knee_goal)
        locked[:, index(toe)] = locked[:, index(ankle)] + foot_direction
    return locked
