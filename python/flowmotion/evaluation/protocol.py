"""The evaluation protocol of text-to-motion generation (Guo et al. 2022, as MDM's and T2M-GPT's
evaluation code runs it), for any set of generator checkpoints on one dataset split.

Per replication (20 by default): a shuffled draw of the split's items, each with a random caption and
window (the loader's crop, lengths a multiple of 4); one motion generated per caption at the real
clip's length; texts, real and generated motions embedded with the evaluator; then FID against the
real motions of the whole split (drawn with another seed), Diversity, R-precision top 1-3 and
MM-Dist, Jitter, foot skating, floor penetration, label accuracy (all clips, one-action clips,
sequences) and seconds per sample.
MultiModality once per row (100 prompts x 30 generations). Every replicated metric is reported as
mean and 95% interval; the real motion itself is the reference row; FID-J compares the rows' (FID,
Jitter) points. The heavy work (generation, embedding, metrics, joint recovery) runs in the C++ core.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass, replace
from typing import Callable, Dict, List, Optional, Sequence

import numpy as np

from .. import features as motion_features
from .._native_loader import load_native
from ..generate import DEFAULT_SMOOTHING, DEFAULT_TIME_EXPONENT, Generator
from . import metrics
from .evaluator import Evaluator

_native = load_native().evaluation

REAL_ROW = "Real motion"
GATHER_CHUNK = 64        # items drawn from the split at a time
GENERATION_CHUNK = 32    # prompts generated in one batch
REFERENCE_SEED = 2**40   # draws the whole split that generated and real motions are compared with
MM_SEED_BASE = 10**9     # noise seeds of the MultiModality generations

# Progress: (done, total, what), done and total in generated motions (the real row counts as free).
Progress = Callable[[float, int, str], None]


@dataclass(frozen=True)
class Protocol:
    """How much the evaluation runs. The defaults are the literature's."""

    replications: int = 20
    samples: int = 1000           # texts per replication (MDM's limit); the whole split when smaller
    mm_prompts: int = 100
    mm_generations: int = 30
    mm_pairs: int = metrics.MULTIMODALITY_PAIRS
    diversity_pairs: int = metrics.DIVERSITY_PAIRS  # at most the samples drawn
    steps: int = 100              # solver steps of the generator
    guidance: float = 2.5
    solver: Optional[str] = None  # None: each checkpoint's default (euler for flow, ddim for diffusion)
    seed: int = 0
    quick: bool = False
    compose: bool = True          # prompts of several actions generated clause by clause (sampler.hpp)
    smoothing: float = DEFAULT_SMOOTHING  # sigma in frames of the output's Gaussian over time (0: none)
    # Flow checkpoints' solver time grid (i / steps)^time_exponent; diffusion ones step through their schedule.
    time_exponent: float = DEFAULT_TIME_EXPONENT
    precision: str = "float32"    # the network's arithmetic (the solver's stays float32)

    def validate(self) -> None:
        for name in ("replications", "samples", "mm_prompts", "mm_generations", "mm_pairs", "diversity_pairs",
                     "steps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"protocol {name} must be a positive int, got {value!r}")
        if self.mm_pairs > self.mm_generations:
            raise ValueError(f"protocol mm_pairs ({self.mm_pairs}) must not exceed mm_generations "
                             f"({self.mm_generations})")
        if not self.guidance >= 0:
            raise ValueError(f"protocol guidance must not be negative, got {self.guidance}")
        if not self.smoothing >= 0:
            raise ValueError(f"protocol smoothing must not be negative, got {self.smoothing}")
        if self.precision not in ("float32", "bfloat16"):
            raise ValueError(f"protocol precision must be float32 or bfloat16, got {self.precision!r}")
        if not (math.isfinite(self.time_exponent) and self.time_exponent > 0):
            raise ValueError(f"protocol time_exponent must be a finite number > 0, got {self.time_exponent}")


# A run that finishes in minutes on a CPU: fewer replications, texts, MultiModality prompts and
# solver steps. Every output of such a run says QUICK.
QUICK = Protocol(replications=3, samples=32, mm_prompts=4, mm_generations=5, mm_pairs=3, diversity_pairs=32,
                 steps=10, quick=True)


@dataclass(frozen=True)
class Variant:
    """One compared row: a checkpoint sampled with given settings."""

    label: str
    checkpoint: str
    steps: int
    guidance: float


def variants_for(checkpoints: Sequence[str], protocol: Protocol) -> List[Variant]:
    """One row per checkpoint, at the protocol's steps and guidance; labels are the file names
    (with their folder where two names are the same)."""
    names = [os.path.splitext(os.path.basename(c))[0] for c in checkpoints]
    labels = [os.path.relpath(c) if names.count(n) > 1 else n for c, n in zip(checkpoints, names)]
    return [Variant(label, os.fspath(c), protocol.steps, protocol.guidance) for label, c in zip(labels, checkpoints)]


class _Tracker:
    """Progress in generated motions over the whole evaluation."""

    def __init__(self, total: int, progress: Optional[Progress]):
        self.total, self.done, self.progress = max(total, 1), 0.0, progress

    def report(self, what: str, partial: float = 0.0) -> None:
        if self.progress:
            self.progress(min(self.done + partial, self.total), self.total, what)

    def advance(self, count: int, what: str) -> None:
        self.done += count
        self.report(what)


def _check_inputs(evaluator: Evaluator, dataset, data_dir: str, split: str, protocol: Protocol) -> None:
    if dataset.features != evaluator.features:
        raise ValueError(f"evaluator {evaluator.path} embeds motions of {evaluator.features} features, the data in "
                         f"{data_dir} has {dataset.features} (train an evaluator on this dataset)")
    if dataset.size < metrics.MATCHING_BATCH_SIZE:
        raise ValueError(f"split '{split}' of {data_dir} holds {dataset.size} usable items; the protocol needs at "
                         f"least {metrics.MATCHING_BATCH_SIZE} (one R-precision batch)")
    if protocol.mm_prompts > dataset.size:
        raise ValueError(f"MultiModality wants {protocol.mm_prompts} prompts, split '{split}' holds {dataset.size}")


class _Split:
    """The evaluated split: draws of its items, and their labels where the corpus has them."""

    def __init__(self, data_dir: str, split: str):
        if not os.path.isdir(data_dir):
            raise FileNotFoundError(f"data directory not found: {data_dir}")
        if not os.path.isfile(os.path.join(data_dir, split + ".txt")):
            raise FileNotFoundError(f"split list not found: {os.path.join(data_dir, split + '.txt')}")
        self.data_dir, self.split = data_dir, split
        self.dataset = _native.Dataset.load(data_dir, split)
        self.labels_dir = os.path.join(data_dir, "labels")
        self.has_labels = os.path.isdir(self.labels_dir)
        self._labels: Dict[str, dict] = {}

    def draw(self, items: Sequence[int], seed: int) -> dict:
        """The items with a caption and window drawn from (seed, item), merged over chunks."""
        merged: Dict[str, list] = {}
        for first in range(0, len(items), GATHER_CHUNK):
            part = self.dataset.gather(list(items[first:first + GATHER_CHUNK]), seed)
            for key, value in part.items():
                merged.setdefault(key, []).extend(value)
        return merged

    def labels(self, clip_id: str) -> Optional[dict]:
        if not self.has_labels:
            return None
        if clip_id not in self._labels:
            path = os.path.join(self.labels_dir, clip_id + ".json")
            self._labels[clip_id] = metrics.read_labels(path) if os.path.isfile(path) else None
        return self._labels[clip_id]


def _motion_measures(motions: Sequence[np.ndarray], skeleton: str, fps: float) -> dict:
    """Mean Jitter, foot skating ratio and floor penetration of motions given as features."""
    jitter, skating, penetration, joints = [], [], [], []
    millimetres = skeleton == "kit"  # KIT-ML positions are in millimetres
    for m in motions:
        j = motion_features.recover_joints(m, skeleton)
        joints.append(j / 1000.0 if millimetres else j)
        value = motion_features.jitter(j, fps)
        jitter.append(metrics.scale_kit_jitter(value) if millimetres else value)
        skating.append(metrics.foot_skating_ratio(joints[-1], skeleton))
        penetration.append(metrics.floor_penetration(joints[-1], skeleton)["mean_depth"])
    return {"jitter": float(np.mean(jitter)), "foot_skating": float(np.mean(skating)),
            "penetration": float(np.mean(penetration)), "joints": joints}


def _label_accuracy(split: _Split, ids: Sequence[str], joints: Sequence[np.ndarray]) -> Dict[str, Optional[float]]:
    """The share of label checks passed: over all clips, over the clips of one action, and over the
    sequences of two or three (whose actions are each checked on their labelled window, so the
    sequence's timing counts as well as its order). None where there is nothing to check."""
    pairs = [(j, split.labels(i)) for i, j in zip(ids, joints)]
    pairs = [(j, labels) for j, labels in pairs if labels is not None]
    checks = metrics.label_accuracy([j for j, _ in pairs], [labels for _, labels in pairs])["checks"] if pairs else []
    actions = [len(labels["actions"]) for _, labels in pairs]

    def share(keep) -> Optional[float]:
        kept = [c["passed"] for c in checks if keep(actions[c["motion"]])]
        return float(np.mean(kept)) if kept else None

    return {"label_accuracy": share(lambda n: True), "label_accuracy_single": share(lambda n: n == 1),
            "label_accuracy_sequence": share(lambda n: n > 1)}


def _scores(texts: np.ndarray, motions: np.ndarray, reference: np.ndarray, seed: int, protocol: Protocol) -> dict:
    matching = metrics.matching_scores(texts, motions, seed=seed)
    pairs = min(protocol.diversity_pairs, len(motions))
    return {"fid": metrics.frechet_distance(motions, reference),
            "diversity": metrics.diversity(motions, seed=seed, pairs=pairs),
            "r_precision_top1": matching["r_precision"][0], "r_precision_top2": matching["r_precision"][1],
            "r_precision_top3": matching["r_precision"][2], "mm_dist": matching["mm_dist"]}


def _generate(generator: Generator, prompts: Sequence[str], lengths: Sequence[int], seed: int, n: int,
              variant: Variant, solver: str, protocol: Protocol, tracker: _Tracker,
              what: str) -> List[np.ndarray]:
    """n motions per prompt at each prompt's length, prompt-major, generated in batches of one length.
    Noise seeds count up from `seed` in generation order, so every motion of a run has its own."""
    out: List[Optional[np.ndarray]] = [None] * (len(prompts) * n)
    by_length: Dict[int, List[int]] = {}
    for i, length in enumerate(lengths):
        by_length.setdefault(int(length), []).append(i)
    per_call = max(1, GENERATION_CHUNK // n)
    next_seed = seed
    for length, indices in sorted(by_length.items()):
        for first in range(0, len(indices), per_call):
            chunk = indices[first:first + per_call]
            count = len(chunk) * n

            def step(done: int, total: int, count=count) -> None:
                tracker.report(what, count * done / max(total, 1))

            # The sampler itself: the split's lengths (up to 196 frames) may exceed what the
            # Generator's seconds range allows at KIT-ML's 12.5 fps.
            request = load_native().model.GenerationRequest()
            request.prompts = [prompts[i] for i in chunk]
            request.frames = [length] * len(chunk)
            request.seed = next_seed
            request.guidance = variant.guidance
            request.steps = variant.steps
            request.solver = solver
            request.per_prompt = n
            request.compose = protocol.compose
            request.smoothing = protocol.smoothing
            request.precision = protocol.precision
            request.time_exponent = None if generator.objective == "diffusion" else protocol.time_exponent
            result = generator._sampler.generate(request, step)
            next_seed += count
            for position, i in enumerate(chunk):
                for k in range(n):
                    out[n * i + k] = result["features"][n * position + k]
            tracker.advance(count, what)
    return out  # type: ignore[return-value]


def _summary(replications: List[dict]) -> Dict[str, Optional[dict]]:
    """Per metric: mean, 95% half-width and the replications' values (None where a metric is
    missing from any replication)."""
    out: Dict[str, Optional[dict]] = {}
    for name in replications[0]:
        values = [r[name] for r in replications]
        if any(v is None for v in values):
            out[name] = None
            continue
        mean, half_width = metrics.mean_and_interval(values)
        out[name] = {"mean": mean, "interval": half_width, "values": values}
    return out


def _measure_row(split: _Split, ids: Sequence[str], motions: Sequence[np.ndarray], texts: np.ndarray,
                 evaluator: Evaluator, reference: np.ndarray, seed: int, protocol: Protocol) -> dict:
    row = _scores(texts, evaluator.embed_motions(motions), reference, seed, protocol)
    measured = _motion_measures(motions, split.dataset.name, split.dataset.fps)
    row.update(jitter=measured["jitter"], foot_skating=measured["foot_skating"], penetration=measured["penetration"],
               **_label_accuracy(split, ids, measured["joints"]))
    return row


def _add_fid_j(rows: List[dict], notes: List[str]) -> Optional[str]:
    """FID-J of every row from the real row's (FID, Jitter) point; None (with a note) when the rows
    cannot give a covariance (fewer than 3 inliers, or all on a line)."""
    points = [(row["metrics"]["fid"]["mean"], row["metrics"]["jitter"]["mean"]) for row in rows]
    try:
        scores = metrics.fid_j(points, points[0])
    except ValueError as error:
        for row in rows:
            row["fid_j"] = None
        notes.append(f"FID-J not computed: {error}")
        return None
    for row, value, outlier in zip(rows, scores["fid_j"], scores["outlier"]):
        row["fid_j"], row["fid_j_outlier"] = value, outlier
    return scores["rule"]


def evaluate(variants: Sequence[Variant], evaluator: str | os.PathLike, data_dir: str | os.PathLike,
             split: str = "test", protocol: Protocol = Protocol(), progress: Optional[Progress] = None) -> dict:
    """Runs the protocol for the variants (see variants_for) and returns the result: the real row
    first, then one row per variant, each with per-metric mean / interval / values, MultiModality,
    FID-J and #params; plus the protocol, notes and the wall time. Raises FileNotFoundError for a
    missing evaluator, data directory or split list, flowmotion.FormatError for a file that is not
    what it should be, ValueError for an evaluator or generator made for other data, or a split
    too small for the protocol."""
    protocol.validate()
    if not variants:
        raise ValueError("no checkpoint to evaluate")
    started = time.monotonic()
    model = Evaluator.load(evaluator)
    data_dir = os.fspath(data_dir)
    data = _Split(data_dir, split)
    _check_inputs(model, data.dataset, data_dir, split, protocol)
    generators: Dict[str, Generator] = {}
    for variant in variants:
        if variant.checkpoint not in generators:
            generator = Generator.load(variant.checkpoint)
            if generator.skeleton != data.dataset.name:
                raise ValueError(f"generator {variant.checkpoint} is for {generator.skeleton} motion, the data in "
                                 f"{data_dir} is {data.dataset.name}")
            generators[variant.checkpoint] = generator
    solvers = {path: protocol.solver or ("ddim" if generator.objective == "diffusion" else "euler")
               for path, generator in generators.items()}

    notes: List[str] = []
    if not data.has_labels:
        notes.append(f"no labels/ in {data_dir}: label accuracy skipped")
    items = data.dataset.size
    samples = min(protocol.samples, items)
    if samples < protocol.samples:
        notes.append(f"split '{split}' holds {items} items: {samples} texts per replication")
    generations = protocol.replications * samples + protocol.mm_prompts * protocol.mm_generations
    tracker = _Tracker(len(variants) * generations, progress)
    tracker.report("embedding the real motion")
    reference = model.embed_motions(data.draw(list(range(items)), REFERENCE_SEED + protocol.seed)["features"])

    replications: Dict[str, List[dict]] = {REAL_ROW: []}
    replications.update({variant.label: [] for variant in variants})
    for r in range(protocol.replications):
        order = np.random.default_rng([protocol.seed, r]).permutation(items)[:samples].tolist()
        draw = data.draw(order, protocol.seed * 1000 + r)
        texts = model.embed_texts(draw["words"], draw["tags"])
        replications[REAL_ROW].append(
            _measure_row(data, draw["ids"], draw["features"], texts, model, reference, r, protocol))
        for variant in variants:
            began = time.monotonic()
            motions = _generate(generators[variant.checkpoint], draw["texts"], draw["lengths"], (r + 1) * 10**6, 1,
                                variant, solvers[variant.checkpoint], protocol, tracker,
                                f"{variant.label}: replication {r + 1}/{protocol.replications}")
            seconds = (time.monotonic() - began) / len(motions)
            row = _measure_row(data, draw["ids"], motions, texts, model, reference, r, protocol)
            row["seconds_per_sample"] = seconds
            replications[variant.label].append(row)

    mm_items = np.random.default_rng([protocol.seed, protocol.replications]).permutation(items)
    mm_draw = data.draw(mm_items[:protocol.mm_prompts].tolist(), MM_SEED_BASE + protocol.seed)
    multimodality: Dict[str, Optional[float]] = {REAL_ROW: None}
    for variant in variants:
        motions = _generate(generators[variant.checkpoint], mm_draw["texts"], mm_draw["lengths"], MM_SEED_BASE,
                            protocol.mm_generations, variant, solvers[variant.checkpoint], protocol, tracker,
                            f"{variant.label}: MultiModality")
        embedded = model.embed_motions(motions).reshape(protocol.mm_prompts, protocol.mm_generations, -1)
        multimodality[variant.label] = metrics.multimodality(embedded, seed=protocol.seed, pairs=protocol.mm_pairs)

    rows = [{"label": REAL_ROW, "checkpoint": None, "steps": None, "guidance": None, "solver": None, "parameters": None,
             "multimodality": None, "metrics": _summary(replications[REAL_ROW])}]
    for variant in variants:
        rows.append({"label": variant.label, "checkpoint": variant.checkpoint, "steps": variant.steps,
                     "guidance": variant.guidance, "solver": solvers[variant.checkpoint],
                     "parameters": int(_native.generator_parameters(generators[variant.checkpoint]._sampler)),
                     "length_estimator": generators[variant.checkpoint].has_length_estimator,
                     "multimodality": multimodality[variant.label],
                     "metrics": _summary(replications[variant.label])})
    rule = _add_fid_j(rows, notes)
    return {"mode": "QUICK" if protocol.quick else "full", "quick": protocol.quick, "data": data_dir, "split": split,
            "evaluator": os.fspath(evaluator), "evaluator_parameters": model.parameters, "protocol": asdict(protocol),
            "texts_per_replication": samples, "split_items": items, "fid_j_rule": rule, "notes": notes, "rows": rows,
            "seconds": time.monotonic() - started}


def save_json(result: dict, path: str | os.PathLike) -> None:
    with open(path, "w", encoding="utf-8") as file:
        json.dump(result, file, indent=2)
        file.write("\n")


def with_overrides(protocol: Protocol, **changes) -> Protocol:
    """The protocol with the given fields changed (None leaves a field as it is)."""
    return replace(protocol, **{k: v for k, v in changes.items() if v is not None})
