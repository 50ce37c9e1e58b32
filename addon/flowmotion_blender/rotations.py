"""Rotation helpers for retargeting (numpy only; no bpy), vectorised over leading axes: frames from two
directions, shortest-arc rotations, and quaternions (w x y z) to and from matrices."""

from __future__ import annotations

import numpy as np

# Vectors shorter than this are treated as degenerate directions.
EPSILON = 1e-9


def normalise(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), EPSILON)


def frame(primary: np.ndarray, secondary: np.ndarray) -> np.ndarray:
    """Orthonormal frame [..., 3, 3] with columns (primary, secondary made perpendicular, their cross)."""
    e1 = normalise(primary)
    e2 = normalise(secondary - np.sum(secondary * e1, axis=-1, keepdims=True) * e1)
    return np.stack([e1, e2, np.cross(e1, e2)], axis=-1)


def between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation matrices [..., 3, 3] taking direction a to direction b along the shortest arc."""
    a, b = normalise(a), normalise(b)
    axis = np.cross(a, b)
    cos = np.sum(a * b, axis=-1)
    # Opposite directions: turn half a revolution about any axis perpendicular to a.
    opposite = cos < -1.0 + 1e-9
    if np.any(opposite):
        helper = np.where(np.abs(a[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        axis = np.where(opposite[..., None], normalise(np.cross(a, helper)) * 2.0, axis)
    q = np.concatenate([(1.0 + np.where(opposite, -1.0, cos))[..., None], axis], axis=-1)
    return quaternions_to_matrices(normalise(q))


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


def continuous(q: np.ndarray) -> np.ndarray:
    """Flips signs along time [F, ...] so that each quaternion is on its predecessor's hemisphere
    (the same rotation, but F-curves then interpolate the short way)."""
    q = q.copy()
    for f in range(1, q.shape[0]):
        flip = np.sum(q[f] * q[f - 1], axis=-1) < 0.0
        q[f][flip] *= -1.0
    return q
