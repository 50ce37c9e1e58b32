"""The procedural text-labelled motion corpus (HumanML3D layout) and its plausibility report.

``synthesize`` writes ``new_joints/``, ``new_joint_vecs/``, ``texts/``, ``labels/``, the split lists and
``Mean.npy``/``Std.npy`` into a directory; every clip depends only on (seed, clip index, repertoire), so the
same arguments give identical files whatever the thread count. A repertoire is a set of action families and
phrasings: 1 (the default) is the one the shipped model was trained on, and each later one adds families
(``families(repertoire)``) without changing what the earlier ones draw. ``family_clip`` builds a clip of
named families. ``write_clips`` adds clips of other motion
(``import_bvh``'s) to such a directory. ``corpus_stats`` measures floor penetration, stance foot slide,
NaN, joint angles beyond human limits and jitter of a directory; ``plausibility_failures`` says which
bars of a plausible corpus a report misses.
"""

from __future__ import annotations

import json
import os
from typing import Any, Iterable, Optional, Sequence

import numpy as np

from . import features, io
from ._native_loader import load_native

_native = load_native()

MAX_SEED = 2**64 - 1
DEFAULT_REPERTOIRE = _native.CORPUS_DEFAULT_REPERTOIRE
LATEST_REPERTOIRE = _native.CORPUS_LATEST_REPERTOIRE

# The bars of a plausible corpus (metres, the core's tolerances; jitter as a ratio to that of real motion
# capture converted the same way). Generated motion that sinks, slides or shakes more would teach the model to.
MAX_FLOOR_PENETRATION = _native.CORPUS_FLOOR_TOLERANCE  # the deepest joint below the floor
# Stance foot slide, mean over stance phases: a plausible corpus stays below one phase's tolerance.
MAX_SLIDE_MEAN = _native.CORPUS_SLIDE_TOLERANCE
JITTER_RATIO_RANGE = (0.5, 2.0)


def _check_int(value: Any, name: str, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}")
    if value < low or (high is not None and value > high):
        bound = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ValueError(f"{name} must be {bound}, got {value}")
    return value


def families(repertoire: int = DEFAULT_REPERTOIRE) -> list[str]:
    """Names of the action families of a repertoire, in a fixed order (a later repertoire's list begins
    with the earlier one's)."""
    _check_int(repertoire, "repertoire", 1, LATEST_REPERTOIRE)
    return list(_native.corpus_families(repertoire))


def synthesize(out: str | os.PathLike, clips: int = 1000, seed: int = 0, threads: int = 2,
               repertoire: int = DEFAULT_REPERTOIRE) -> dict:
    """Writes a corpus of `clips` clips drawn from `seed` with the families of `repertoire` into `out`
    (created if missing).

    Returns a summary: clips, frames, train/val/test counts, the seconds it took, and
    actions_by_family (how many actions of each family the clips hold).
    """
    _check_int(clips, "clips", 1)
    _check_int(seed, "seed", 0, MAX_SEED)
    _check_int(threads, "threads", 1)
    _check_int(repertoire, "repertoire", 1, LATEST_REPERTOIRE)
    return dict(_native.corpus_synthesize(os.fspath(out), clips, seed, threads, repertoire))


def clip(seed: int, index: int, repertoire: int = DEFAULT_REPERTOIRE) -> dict:
    """Clip `index` of the corpus drawn from `seed` with the families of `repertoire`, without writing it.

    Returns joints (F, 22, 3), features (F-1, 263), captions (HumanML3D text lines) and labels
    (the parsed labels/ID.json).
    """
    _check_int(seed, "seed", 0, MAX_SEED)
    _check_int(index, "index", 0, 2**31 - 1)
    _check_int(repertoire, "repertoire", 1, LATEST_REPERTOIRE)
    result = dict(_native.corpus_clip(seed, index, repertoire))
    result["labels"] = json.loads(result.pop("labels_json"))
    return result


def family_clip(names: Sequence[str], seed: int = 0) -> dict:
    """A clip performing the families `names` (of any repertoire) in order, its parameters and style drawn
    from `seed`: joints (F, 22, 3) and labels (as in labels/ID.json, without id and split). Raises
    ValueError for an unknown family or when the families do not fit in one clip."""
    _check_int(seed, "seed", 0, MAX_SEED)
    result = dict(_native.corpus_family_clip(list(names), seed))
    result["labels"] = json.loads(result.pop("labels_json"))
    return result


def mapping_presets() -> list[str]:
    """Names of the BVH joint-mapping presets (CMU, Mixamo and Biovision-style joint names)."""
    return list(_native.corpus_mapping_presets())


def import_bvh(path: str | os.PathLike, mapping: str | os.PathLike | None = None,
               fps: float = 20.0) -> tuple[np.ndarray, str]:
    """Real motion capture as 22 HumanML3D joints: (joints (F, 22, 3) in metres at `fps`, mapping).

    `mapping` is a preset name (see mapping_presets()), a mapping file (lines
    `TARGET = BVH_JOINT` or `TARGET = FROM TO SHARE`), or None to detect the preset from the joint
    names. The take is resampled to `fps`, scaled so that its legs match the HumanML3D skeleton,
    and its lowest joint put on the floor (y = 0).
    """
    if not (isinstance(fps, (int, float)) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    chosen = "" if mapping is None else os.fspath(mapping)
    result = _native.corpus_import_bvh(os.fspath(path), chosen, float(fps))
    return result["joints"], result["mapping"]


def corpus_stats(data_dir: str | os.PathLike, fps: float = 20.0) -> dict:
    """The plausibility report of a HumanML3D-layout directory (reads new_joints/*.npy).

    Distances are in metres, shares in [0, 1], jitter in m/s^3.
    """
    if not (isinstance(fps, (int, float)) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    return dict(_native.corpus_stats(os.fspath(data_dir), float(fps)))


def plausibility_failures(report: dict, reference: Optional[dict] = None) -> list[str]:
    """The bars of a plausible corpus that `report` (corpus_stats) misses, one sentence each; empty when
    it is plausible. The bars: no clip with NaN, no joint deeper than MAX_FLOOR_PENETRATION below the
    floor, a mean stance slide below MAX_SLIDE_MEAN and, given the report of a `reference` directory,
    jitter within JITTER_RATIO_RANGE times the reference's (jitter_ratio)."""
    failures = []
    if report["clips_with_nan"] > 0:
        failures.append(f"{report['clips_with_nan']} clips hold NaN")
    if report["max_floor_penetration"] > MAX_FLOOR_PENETRATION:
        failures.append(f"a joint goes {report['max_floor_penetration'] * 100:.2f} cm below the floor "
                        f"(at most {MAX_FLOOR_PENETRATION * 100:g} cm)")
    if report["slide_mean"] >= MAX_SLIDE_MEAN:
        failures.append(f"stance feet slide {report['slide_mean'] * 100:.2f} cm on average "
                        f"(under {MAX_SLIDE_MEAN * 100:g} cm)")
    if reference is not None:
        ratio, (low, high) = jitter_ratio(report, reference), JITTER_RATIO_RANGE
        if not low <= ratio <= high:
            failures.append(f"jitter is {ratio:.2f} times the reference's (between {low:g} and {high:g})")
    return failures


def jitter_ratio(report: dict, reference: dict) -> float:
    """The jitter of `report` over that of `reference` (both corpus_stats reports)."""
    return report["jitter"] / max(reference["jitter"], 1e-9)


def caption_line(caption: str) -> str:
    """A caption as a line of a HumanML3D text file, its words tagged X (unknown part of speech): a
    caption written by hand carries no grammar of ours."""
    words = [w.strip(".,;:!?\"'()").lower() for w in caption.split()]
    return caption + "#" + " ".join(f"{w}/X" for w in words if w) + "#0.0#0.0"


def write_clips(out: str | os.PathLike, clips: Iterable[tuple[str, np.ndarray, Sequence[str]]]) -> list[str]:
    """Adds clips (id, joints [F, 22, 3] in metres, captions) to the HumanML3D-layout directory `out`
    (created if missing): new_joints/ID.npy, new_joint_vecs/ID.npy (the joints' features),
    texts/ID.txt (a caption_line per caption), and the ids appended to all.txt. Returns the ids."""
    out = os.fspath(out)
    for sub in ("new_joints", "new_joint_vecs", "texts"):
        os.makedirs(os.path.join(out, sub), exist_ok=True)
    written = []
    for clip_id, joints, captions in clips:
        io.write_npy(os.path.join(out, "new_joints", clip_id + ".npy"), np.asarray(joints))
        io.write_npy(os.path.join(out, "new_joint_vecs", clip_id + ".npy"), features.extract(joints))
        with open(os.path.join(out, "texts", clip_id + ".txt"), "w", encoding="utf-8") as file:
            file.writelines(caption_line(c) + "\n" for c in captions)
        written.append(clip_id)
    with open(os.path.join(out, "all.txt"), "a", encoding="utf-8") as file:
        file.writelines(clip_id + "\n" for clip_id in written)
    return written
