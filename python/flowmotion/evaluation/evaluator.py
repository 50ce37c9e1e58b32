"""The evaluator of the text-to-motion protocol: Guo et al. 2022's text and motion encoders,
trained from scratch on a dataset's training split (their published weights and GloVe vectors cannot
be had here). ``train_evaluator(data_dir, out)`` writes an evaluator checkpoint; ``Evaluator.load``
reads it back and embeds texts (tagged words) and motions (features in data units) into the shared
space whose distances the metrics use. See native/include/flowmotion/evaluation/evaluator.hpp.
"""

from __future__ import annotations

import os
from typing import Callable, List, Optional, Sequence

import numpy as np

from .. import _checks
from .._native_loader import load_native

_native = load_native().evaluation

_INT_OPTIONS = ("word_embedding", "text_hidden", "movement_width", "motion_hidden", "embedding", "max_words",
                "seed", "threads")
_FLOAT_OPTIONS = ("learning_rate", "temperature", "dropout")


def train_evaluator(
    data_dir: str | os.PathLike,
    out: str | os.PathLike,
    steps: int = 2000,
    batch_size: int = 64,
    progress: Optional[Callable[[dict], None]] = None,
    cancel=None,
    **options,
) -> dict:
    """Trains the evaluator's encoders contrastively (symmetric InfoNCE) on the train split of
    `data_dir` and writes the checkpoint `out`.

    `progress` receives a dict (phase "evaluator", step, steps, loss, samples_per_second,
    eta_seconds) after every step; `cancel.cancel()` (a flowmotion.CancelToken) stops after the
    current step and still writes the checkpoint. Further keyword options: the names in _INT_OPTIONS
    and _FLOAT_OPTIONS (encoder sizes, optimiser, seed, threads). Returns step, cancelled, last_loss,
    checkpoint and validation_r_precision (top 1, 2, 3 on the val split; None when it holds fewer
    than 32 items).
    """
    for name, value in (("steps", steps), ("batch_size", batch_size)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be a positive int, got {value!r}")
    if not os.path.isdir(data_dir):
        raise FileNotFoundError(f"data directory not found: {data_dir}")
    given = {"data_dir": os.fspath(data_dir), "out": _checks.file_path(out, "out"), "steps": steps,
             "batch_size": batch_size}
    given.update(_checks.typed_options(options, _INT_OPTIONS, _FLOAT_OPTIONS, "train_evaluator"))
    return dict(_native.train_evaluator(given, progress, cancel))


class Evaluator:
    """A trained evaluator, loaded from its checkpoint."""

    def __init__(self, native, path: str):
        self._native = native
        self.path = path

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Evaluator":
        """Raises FileNotFoundError for a missing file, flowmotion.FormatError for a file that is not
        an evaluator checkpoint (a generator checkpoint included) or does not match its own
        configuration."""
        path = _checks.file_path(path, "evaluator")
        if not os.path.isfile(path):
            raise FileNotFoundError(f"evaluator checkpoint not found: {path} (train one with "
                                    "`flowmotion train-evaluator DATA --out FILE`)")
        return cls(_native.Evaluator.load(path), path)

    @property
    def config(self) -> dict:
        return dict(self._native.config)

    @property
    def features(self) -> int:
        """D, the feature width of the motions it embeds."""
        return int(self._native.config["motion_features"])

    @property
    def parameters(self) -> int:
        return int(self._native.parameters)

    def embed_texts(self, words: Sequence[Sequence[str]], tags: Sequence[Sequence[str]]) -> np.ndarray:
        """Captions as tagged words (the dataset's `word/POS` tokens split) -> [N, E] unit rows."""
        if len(words) != len(tags):
            raise ValueError(f"embed_texts: {len(words)} word lists but {len(tags)} tag lists")
        return self._native.embed_texts([list(w) for w in words], [list(t) for t in tags])

    def embed_motions(self, motions: Sequence) -> np.ndarray:
        """Motions as [F_i, D] features in data units (not normalised) -> [N, E] unit rows."""
        arrays: List[np.ndarray] = [_checks.float_array(m, f"motions[{i}]") for i, m in enumerate(motions)]
        return self._native.embed_motions(arrays)
