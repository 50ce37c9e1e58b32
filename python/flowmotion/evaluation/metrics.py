"""Evaluation statistics (computed in the C++ core, in double precision).

The text-to-motion protocol of Guo et al. 2022 as MDM's and T2M-GPT's evaluation code runs it:
FID (Frechet distance between embedding sets), R-precision and MM-Dist over shuffled batches of 32,
Diversity over 300 random pairs, MultiModality over pairs of each prompt's generations; the
FlowMotion paper's FID-J; the mean and 95% interval of replications; foot skating and floor penetration of joints.

Shapes: an embedding set is ``[N, D]``; matched texts and motions are two ``[N, D]`` arrays whose
row ``i`` belongs together; generations per prompt are ``[P, G, D]``.
"""

from __future__ import annotations

import json
from typing import Dict, List, Sequence, Tuple, TypedDict

import numpy as np

from .. import _checks
from .._native_loader import load_native

_native = load_native().metrics

MATCHING_BATCH_SIZE: int = _native.MATCHING_BATCH_SIZE
DIVERSITY_PAIRS: int = _native.DIVERSITY_PAIRS
MULTIMODALITY_PAIRS: int = _native.MULTIMODALITY_PAIRS
KIT_JITTER_SCALE: float = _native.KIT_JITTER_SCALE


class MatchingScores(TypedDict):
    r_precision: Tuple[float, float, float]  # top 1, 2, 3
    mm_dist: float
    pairs: int  # pairs scored (full batches only)


class FloorPenetration(TypedDict):
    mean_depth: float  # metres below the floor of the lowest joint, mean over frames
    max_depth: float  # metres, the deepest frame


class LabelCheck(TypedDict):
    motion: int  # index into the motions given
    action: int  # index of the action in its clip's labels
    attribute: str  # direction, turn, circle, side, count, jump, still
    expected: str
    measured: str
    passed: bool


class LabelAccuracy(TypedDict):
    checks: List[LabelCheck]
    per_attribute: Dict[str, Tuple[int, int]]  # attribute -> (passed, total)
    passed: int
    total: int
    accuracy: float


class FidJScores(TypedDict):
    fid_j: list  # one float per method
    outlier: list  # one bool per method: left out of the covariance
    rule: str  # "mahalanobis" (10 methods or more) or "robust_z"


def _count(value: int, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an int, got {type(value).__name__}")
    if value < minimum:
        raise ValueError(f"{name} must be at least {minimum}, got {value}")
    return int(value)


def _array(value, name: str, ndim: int) -> np.ndarray:
    array = _checks.float_array(value, name)
    if array.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimensions, got shape {array.shape}")
    return array


def frechet_distance(a, b) -> float:
    """FID between embedding sets ``a [N1, D]`` and ``b [N2, D]`` (N1, N2 >= 2)."""
    return _native.frechet_distance(_array(a, "a", 2), _array(b, "b", 2))


def frechet_distance_from_statistics(mean_a, cov_a, mean_b, cov_b) -> float:
    """Frechet distance between N(mean_a [D], cov_a [D, D]) and N(mean_b, cov_b)."""
    return _native.frechet_distance_from_statistics(
        _array(mean_a, "mean_a", 1), _array(cov_a, "cov_a", 2),
        _array(mean_b, "mean_b", 1), _array(cov_b, "cov_b", 2))


def matching_scores(texts, motions, seed: int = 0,
                    batch_size: int = MATCHING_BATCH_SIZE) -> MatchingScores:
    """R-precision (top 1, 2, 3) and MM-Dist of matched ``texts, motions [N, D]``, N >= batch_size."""
    return _native.matching_scores(_array(texts, "texts", 2), _array(motions, "motions", 2),
                                   _count(seed, "seed", 0), _count(batch_size, "batch_size", 1))


def diversity(embeddings, seed: int = 0, pairs: int = DIVERSITY_PAIRS) -> float:
    """Mean distance over ``pairs`` random pairs of ``embeddings [N, D]``, N >= pairs."""
    return _native.diversity(_array(embeddings, "embeddings", 2), _count(seed, "seed", 0),
                             _count(pairs, "pairs", 1))


def multimodality(generations, seed: int = 0, pairs: int = MULTIMODALITY_PAIRS) -> float:
    """Mean distance over ``pairs`` random pairs within each prompt of ``generations [P, G, D]``."""
    return _native.multimodality(_array(generations, "generations", 3), _count(seed, "seed", 0),
                                 _count(pairs, "pairs", 1))


def mean_and_interval(values: Sequence[float]) -> Tuple[float, float]:
    """(mean, 95% half-width 1.96 std / sqrt(n)) of replications (population std)."""
    return _native.mean_and_interval([float(v) for v in values])


def scale_kit_jitter(jitter_millimetres: float) -> float:
    """KIT-ML jitter (millimetres) on the FlowMotion paper's scale (alpha = 0.00073)."""
    return _native.scale_kit_jitter(float(jitter_millimetres))


def fid_j(methods: Sequence[Tuple[float, float]], reference: Tuple[float, float]) -> FidJScores:
    """FID-J of each method's (FID, Jitter) from the real motion's ``reference`` point: the Mahalanobis
    distance under the covariance of the methods left after outlier removal (Mahalanobis outliers from
    10 methods on, otherwise a robust z-score of Jitter, |z| > 3). ValueError when fewer than 4 remain:
    three points fix their own covariance, and each would score exactly 2."""
    points = [(float(fid), float(jitter)) for fid, jitter in methods]
    fid_ref, jitter_ref = reference
    return _native.fid_j(points, (float(fid_ref), float(jitter_ref)))


def foot_skating_ratio(joints, skeleton: str = "humanml3d") -> float:
    """Fraction of frame steps in which a foot joint near the floor slides: a step f -> f+1 skates when
    an ankle or toe is below kSkatingContactHeight in both frames and moves horizontally (x-z) by more
    than kSkatingSpeed / fps (the core's thresholds, evaluation/measures/ground_metrics.hpp; fps the
    skeleton's). ``joints [F, J, 3]`` in metres, Y up, floor at 0.
    """
    return _native.foot_skating_ratio(_array(joints, "joints", 3), _checks.skeleton_name(skeleton))


def floor_penetration(joints, skeleton: str = "humanml3d") -> FloorPenetration:
    """Depth below the floor (y = 0) of each frame's lowest joint: mean and max over frames."""
    return _native.floor_penetration(_array(joints, "joints", 3), _checks.skeleton_name(skeleton))


def read_labels(path) -> dict:
    """The ground-truth labels of a corpus clip (``labels/ID.json``) as a dict."""
    with open(_checks.file_path(path), encoding="utf-8") as file:
        return json.load(file)


def label_accuracy(motions: Sequence, labels: Sequence[dict]) -> LabelAccuracy:
    """Does each motion do what its clip's labels say? Measured on the joints, not by a network.

    ``motions``: joints ``[F, 22, 3]`` (metres, Y up, 20 fps), one per clip; ``labels``: the clips'
    label dicts (:func:`read_labels`). Each action is checked on its labelled time window, scaled by
    the motion's length over the clip's. See native/include/flowmotion/evaluation/label_accuracy.hpp for the
    attributes checked per family and their tolerances.
    """
    if len(motions) != len(labels):
        raise ValueError(f"label_accuracy: {len(motions)} motions but {len(labels)} labels")
    arrays = [_array(m, f"motions[{i}]", 3) for i, m in enumerate(motions)]
    return _native.label_accuracy(arrays, list(labels))
