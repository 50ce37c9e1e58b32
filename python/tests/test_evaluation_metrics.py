import math

import numpy as np
import pytest

from flowmotion.evaluation import metrics


def test_frechet_distance_of_diagonal_gaussians_is_the_closed_form():
    a, b = np.array([1.0, 4.0, 9.0]), np.array([4.0, 1.0, 9.0])
    expected = 2.0**2 + np.sum((np.sqrt(a) - np.sqrt(b)) ** 2)
    got = metrics.frechet_distance_from_statistics([0, 0, 0], np.diag(a), [2, 0, 0], np.diag(b))
    assert got == pytest.approx(expected, abs=1e-10)


def test_frechet_distance_of_identical_sets_is_zero():
    x = np.random.default_rng(0).normal(size=(50, 8)).astype(np.float32)
    assert metrics.frechet_distance(x, x) == pytest.approx(0.0, abs=1e-9)


def test_perfectly_matched_embeddings_have_r_precision_one():
    texts = np.random.default_rng(1).normal(size=(64, 16))
    scores = metrics.matching_scores(texts, texts, seed=3)
    assert scores["r_precision"] == (1.0, 1.0, 1.0)
    assert scores["mm_dist"] == 0.0
    assert scores["pairs"] == 64


def test_diversity_and_multimodality_of_constant_embeddings_are_zero():
    assert metrics.diversity(np.ones((300, 4))) == 0.0
    assert metrics.multimodality(np.ones((3, 10, 4))) == 0.0


def test_mean_and_interval():
    mean, half = metrics.mean_and_interval([1, 2, 3, 4])
    assert mean == 2.5
    assert half == pytest.approx(1.96 * math.sqrt(1.25) / 2)


def test_fid_j_of_the_reference_row_is_zero():
    scores = metrics.fid_j([(0, 0), (2, 0), (0, 2), (2, 2)], reference=(0, 0))
    assert scores["rule"] == "robust_z"
    assert scores["outlier"] == [False] * 4
    assert scores["fid_j"][0] == 0.0
    assert scores["fid_j"][3] == pytest.approx(math.sqrt(6.0))  # covariance (4/3) I


def test_bad_arguments_raise_with_the_argument_named():
    with pytest.raises(ValueError, match="texts"):
        metrics.matching_scores(np.zeros(5), np.zeros((5, 2)))
    with pytest.raises(ValueError, match="at least 32"):
        metrics.matching_scores(np.zeros((31, 2)), np.zeros((31, 2)))
    with pytest.raises(TypeError, match="seed"):
        metrics.diversity(np.zeros((300, 2)), seed=1.5)
    with pytest.raises(TypeError, match="real numbers"):
        metrics.frechet_distance(np.array([["a", "b"]] * 3), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="covariance"):
        metrics.fid_j([(0, 0), (1, 1), (2, 2), (3, 3)], reference=(0, 0))  # on a line


def _standing_body(frames: int, slide_per_frame: float) -> np.ndarray:
    """Every joint 1 m up except ankles and toes (7, 10, 8, 11) at 2 cm, sliding along x."""
    joints = np.ones((frames, 22, 3))
    joints[:, [7, 8, 10, 11], 1] = 0.02
    joints[:, :, 0] = slide_per_frame * np.arange(frames)[:, None]
    return joints


def test_foot_skating_of_planted_and_sliding_feet():
    assert metrics.foot_skating_ratio(_standing_body(20, 0.0)) == 0.0
    assert metrics.foot_skating_ratio(_standing_body(20, 0.03)) == 1.0  # 0.6 m/s at 20 fps


def test_floor_penetration_of_a_body_half_a_centimetre_down():
    joints = _standing_body(10, 0.0)
    joints[:, 7, 1] = -0.005
    depth = metrics.floor_penetration(joints)
    assert depth["mean_depth"] == pytest.approx(0.005)
    assert depth["max_depth"] == pytest.approx(0.005)
    with pytest.raises(ValueError, match="22"):
        metrics.floor_penetration(np.zeros((10, 21, 3)))


def _walk(frames: int, metres: float) -> np.ndarray:
    """A standing body (hips and shoulders facing +Z) sliding `metres` along +Z."""
    joints = np.zeros((frames, 22, 3))
    joints[:, :, 1] = 1.0
    for joint, x in ((1, 0.1), (2, -0.1), (16, 0.18), (17, -0.18)):  # left/right hips, shoulders
        joints[:, joint, 0] = x
    joints[:, :, 2] = np.linspace(0.0, metres, frames)[:, None]
    return joints


def test_label_accuracy_of_a_walk_forward():
    labels = {"id": "1", "frames": 40, "fps": 20.0,
              "actions": [{"family": "walk_forward", "direction": "forward",
                           "start_seconds": 0.0, "end_seconds": 2.0}]}
    result = metrics.label_accuracy([_walk(40, 2.0)], [labels])
    assert result["checks"][0]["attribute"] == "direction"
    assert result["checks"][0]["passed"] is True
    assert result["per_attribute"] == {"direction": (1, 1)}
    wrong = metrics.label_accuracy([_walk(40, -2.0)], [labels])
    assert wrong["accuracy"] == 0.0
    assert wrong["checks"][0]["measured"] == "backward"
    with pytest.raises(ValueError, match="family"):
        metrics.label_accuracy([_walk(40, 2.0)], [{"frames": 40, "actions": [{}]}])
