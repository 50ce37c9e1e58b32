"""Training a FlowMotion generator: ``flowmotion.train(data_dir, out, ...)``."""

from __future__ import annotations

import os
from typing import Callable, Optional

from . import _checks
from ._native_loader import load_native

_native = load_native()

PRESETS = ("paper", "big", "cpu")
OBJECTIVES = ("target", "velocity", "diffusion")
PRECISIONS = ("float32", "bfloat16")

CancelToken = _native.model.CancelToken

# Keyword options passed through to the core as they are (see native/include/flowmotion/model/trainer.hpp).
_INT_OPTIONS = ("width", "layers", "heads", "feedforward", "text_width", "text_layers", "text_heads",
                "text_feedforward", "text_embedding", "text_max_tokens", "text_steps", "text_batch_size",
                "decay_steps", "checkpoint_every", "log_every", "seed", "threads")
_FLOAT_OPTIONS = ("sigma_min", "dropout", "learning_rate", "weight_decay", "clip_norm", "ema_decay",
                  "condition_dropout", "still_padding")


def train(
    data_dir: str | os.PathLike,
    out: str | os.PathLike,
    preset: str = "cpu",
    objective: str = "target",
    steps: int = 10000,
    batch_size: int = 64,
    precision: str = "float32",
    resume: str | os.PathLike | None = None,
    log: str | os.PathLike | None = None,
    text_encoder_from: str | os.PathLike | None = None,
    init_from: str | os.PathLike | None = None,
    word_tokens: bool = False,
    progress: Optional[Callable[[dict], None]] = None,
    cancel: Optional[CancelToken] = None,
    **options,
) -> dict:
    """Trains a generator on a dataset in HumanML3D's layout and writes the checkpoint `out`.

    Defaults follow the paper: AdamW, learning rate 1e-4, 10% condition dropout, target-predictive
    objective; "velocity" is its MFM baseline, "diffusion" the MDM-style DDPM baseline (cosine schedule,
    1000 steps, the network predicting the clean motion) on the same network. `precision="bfloat16"`
    runs the network's passes in bfloat16 on float32 master weights (faster on CPUs with AVX-512-BF16;
    docs/training.md). `progress` receives a dict (phase, step, steps, loss, samples_per_second,
    eta_seconds) after every step (from the training thread); `cancel.cancel()` from any thread stops
    after the current step, leaving a valid checkpoint. `text_encoder_from` reuses the frozen text
    encoder of another checkpoint instead of pre-training one (models to be compared should share
    it). `word_tokens=True` conditions the network on the text encoder's per-word features as well as
    its sentence embedding. `init_from` warm-starts from another checkpoint of the same objective and
    data: its text encoder, and every generator parameter of the same name and shape (the others, such
    as the word projection it lacks, start fresh); optimiser and step count start anew. `still_padding=P`
    lengthens each sample with probability P by holding its first and last poses still (a held frame: the
    pose, velocities 0, feet in contact), so that a clip's length stops telling how many times its action
    repeats; bfloat16 batches are then masked rather than cut to their shortest sample. Further keyword
    options: the names in _INT_OPTIONS and _FLOAT_OPTIONS (network and text-encoder sizes, optimiser,
    EMA, still padding, checkpoint interval, seed, threads).
    Returns a dict with step, cancelled, last_loss and checkpoint.
    """
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {', '.join(PRESETS)}; got {preset!r}")
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}; got {objective!r}")
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}; got {precision!r}")
    for name, value in (("steps", steps), ("batch_size", batch_size)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be a positive int, got {value!r}")
    if not os.path.isdir(data_dir):
        raise FileNotFoundError(f"data directory not found: {data_dir}")
    given = {"data_dir": os.fspath(data_dir), "out": os.fspath(out), "preset": preset, "objective": objective,
             "steps": steps, "batch_size": batch_size, "precision": precision}
    if resume is not None:
        given["resume"] = os.fspath(resume)
    if log is not None:
        given["log"] = os.fspath(log)
    if text_encoder_from is not None:
        if not os.path.isfile(text_encoder_from):
            raise FileNotFoundError(f"text encoder checkpoint not found: {text_encoder_from}")
        given["text_encoder_from"] = os.fspath(text_encoder_from)
    if init_from is not None:
        if not os.path.isfile(init_from):
            raise FileNotFoundError(f"checkpoint to start from not found: {init_from}")
        given["init_from"] = os.fspath(init_from)
    if not isinstance(word_tokens, bool):
        raise TypeError(f"word_tokens must be a bool, got {type(word_tokens).__name__}")
    given["word_tokens"] = word_tokens
    given.update(_checks.typed_options(options, _INT_OPTIONS, _FLOAT_OPTIONS, "train"))
    return dict(_native.model.train(given, progress, cancel))



def fit_lengths(checkpoint: str | os.PathLike, data_dir: str | os.PathLike, out: str | os.PathLike | None = None,
                ridge: float = _native.model.default_length_ridge) -> dict:
    """Adds a length estimator to a generator checkpoint, so that it can give a prompt without a set
    duration the one its words imply and size the clauses of a composed prompt (Generator.estimate_seconds):
    a ridge regression (penalty `ridge` on the weights) of log frames on the checkpoint's frozen sentence
    embeddings, fitted to the captions of one action of `data_dir`'s train split (the dataset the model
    was trained on). Writes a generation-only copy with it to `out` (default: over `checkpoint`).
    Returns {'train': score, 'validation': score}, each {'captions', 'r_squared' (of log frames),
    'median_error_frames'}; validation's captions are 0 without a val split."""
    if not os.path.isfile(checkpoint):
        raise FileNotFoundError(f"checkpoint not found: {checkpoint}")
    if not os.path.isdir(data_dir):
        raise FileNotFoundError(f"dataset directory not found: {data_dir}")
    if isinstance(ridge, bool) or not isinstance(ridge, (int, float)) or not ridge >= 0:
        raise ValueError(f"ridge must be a number >= 0, got {ridge!r}")
    out = checkpoint if out is None else out
    return _native.model.fit_lengths(os.fspath(checkpoint), os.fspath(data_dir), os.fspath(out), float(ridge))


def export_checkpoint(source: str | os.PathLike, out: str | os.PathLike) -> None:
    """Writes a generation-only copy of checkpoint `source` to `out`: the weights to generate with and
    the whole configuration, without the optimiser state (about a third of the size)."""
    if not os.path.isfile(source):
        raise FileNotFoundError(f"checkpoint not found: {source}")
    _native.model.export_checkpoint(os.fspath(source), os.fspath(out))
