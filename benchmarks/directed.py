"""Benchmark: directed generation (keyframes, in-betweening, paths, continuation, timelines, loops,
layers, kept parts) against the same texts generated unconstrained.

Run: PYTHONPATH=python /usr/bin/python3 benchmarks/directed.py --data CORPUS
         [--model models/flowmotion-default.pt] [--evaluator models/evaluator.pt] [--clips 100]
         [--steps 10] [--json OUT]
CORPUS: `flowmotion synth --clips 12000 --seed 0 --out CORPUS` (the default model's corpus). Takes the
first CLIPS labelled test clips of 3 to 6 s in a seeded shuffle; each row generates one motion per clip
from one of its captions, at the sampler's defaults, with the row's constraints taken from the clip's
own (real) motion, and prints one table: constraint errors, Jitter near the constrained frames against
the motion's own Jitter elsewhere, foot skating, the corpus's label checks (metrics.label_accuracy)
and FID (against the same clips' real motions) next to the unconstrained row's, and generation time
against unconstrained generation of the same texts at the same steps.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import time
import warnings

import numpy as np

import flowmotion
from flowmotion.evaluation import metrics
from flowmotion.directing import DEFAULT_START_FRAMES, body_part_joints
from flowmotion.evaluation import Evaluator
from flowmotion.generate import Motion

SHUFFLE_SEED = 1
CAPTION_CHOICES = 5  # captions per clip in the procedural corpus
SHORTEST, LONGEST = 60, 120  # frames of the clips taken: 3 to 6 s at 20 fps
NEAR = 5  # frames either side of a constrained frame whose Jitter is compared (0.5 s in all)
FAR_OFF = 0.5  # metres: a controlled frame with a joint farther off than this counts as missed
JITTER_BAR = 1.3  # Jitter near constrained frames over elsewhere: the share of motions above this is printed
CHAIN = 6  # prompts in a chained timeline
CHAIN_SECONDS = 7.0  # each, so that the chain lasts 42 s
ARM_FAMILIES = {"wave", "clap", "punch", "throw", "raise_arms"}
FID_ROWS = ("unconstrained", "keyframes", "inbetween", "path", "untimed path", "continuation", "loop")
ROOT_HEIGHT, RIC = 3, slice(4, 67)  # the HumanML3D features' root height and rotation-invariant positions
WALK_FAMILIES = {"walk_forward", "walk_backward", "walk_sideways", "run", "jog", "walk_circle", "zigzag"}


def _clips(data: str, count: int, keep) -> list:
    with open(os.path.join(data, "test.txt"), encoding="utf-8") as file:
        ids = file.read().split()
    random.Random(SHUFFLE_SEED).shuffle(ids)
    chosen = []
    for clip_id in ids:
        path = os.path.join(data, "labels", clip_id + ".json")
        if not os.path.isfile(path):
            continue
        labels = metrics.read_labels(path)
        if keep(labels):
            chosen.append(clip_id)
        if len(chosen) == count:
            break
    return chosen


def walk_and_arm_clips(data: str, count: int) -> tuple[list, list]:
    """The test clips of one walk (WALK_FAMILIES) and of one arm action (ARM_FAMILIES), count of each."""
    def one_of(families):
        return lambda labels: len(labels["actions"]) == 1 and labels["actions"][0]["family"] in families

    return _clips(data, count, one_of(WALK_FAMILIES)), _clips(data, count, one_of(ARM_FAMILIES))


class Corpus:
    def __init__(self, data: str):
        self.data = data

    def caption(self, clip_id: str) -> str:
        with open(os.path.join(self.data, "texts", clip_id + ".txt"), encoding="utf-8") as file:
            lines = file.read().splitlines()
        return lines[int(clip_id) % CAPTION_CHOICES % len(lines)].split("#")[0]

    def labels(self, clip_id: str) -> dict:
        return metrics.read_labels(os.path.join(self.data, "labels", clip_id + ".json"))

    def features(self, clip_id: str) -> np.ndarray:
        return np.load(os.path.join(self.data, "new_joint_vecs", clip_id + ".npy"))

    def joints(self, clip_id: str) -> np.ndarray:
        return flowmotion.features.recover_joints(self.features(clip_id))


def _jitter_series(joints: np.ndarray, fps: float) -> np.ndarray:
    """Per frame f: the joints' mean third-difference magnitude over frames f..f+3, times fps^3."""
    third = joints[3:] - 3 * joints[2:-1] + 3 * joints[1:-2] - joints[:-3]
    return np.linalg.norm(third, axis=2).mean(axis=1) * fps ** 3


def _near_over_elsewhere(joints: np.ndarray, frames, fps: float) -> float:
    """Jitter within NEAR frames of the given frames over the motion's Jitter elsewhere."""
    series = _jitter_series(joints, fps)
    near = np.zeros(len(series), dtype=bool)
    for f in frames:
        near[max(0, f - NEAR - 2):min(len(series), f + NEAR)] = True  # a third difference spans 4 frames
    if near.all() or not near.any():
        return float("nan")
    return float(series[near].mean() / series[~near].mean())


def _distance_to_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.clip(((points[:, None] - a[None]) * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12)[None], 0, 1)
    nearest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None] - nearest, axis=2).min(axis=1)


def _on_own_body(features: np.ndarray) -> np.ndarray:
    """The joints [F, 22, 3] on the body's own root frame: the pelvis's ground track and heading taken
    out (the features' rotation-invariant positions). An arm action's checks (which hand reaches
    fastest, how often) then read the arms, not the walk or the turn they are layered on."""
    F = features.shape[0]
    out = np.zeros((F, 22, 3), dtype=np.float32)
    out[:, 0, 1] = features[:, ROOT_HEIGHT]
    out[:, 1:] = features[:, RIC].reshape(F, 21, 3)
    return out


def _label_share(joints: list, labels: list) -> float:
    checks = metrics.label_accuracy(joints, labels)["checks"]
    return float(np.mean([c["passed"] for c in checks])) if checks else float("nan")


class Row:
    def __init__(self, name: str):
        self.name, self.motions, self.seconds, self.errors, self.far, self.ratios = name, [], 0.0, [], [], []
        self.joints_for_labels, self.labels, self.skating, self.motion_seconds = [], [], [], 0.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="the corpus (flowmotion synth), with labels/")
    parser.add_argument("--model", default="models/flowmotion-default.pt")
    parser.add_argument("--evaluator", default="models/evaluator.pt")
    parser.add_argument("--clips", type=int, default=100)
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--json", help="also write the rows here")
    args = parser.parse_args()
    warnings.simplefilter("ignore", flowmotion.PromptWarning)
    generator = flowmotion.Generator.load(args.model)
    evaluator = Evaluator.load(args.evaluator)
    corpus = Corpus(args.data)
    fps = generator.fps
    clips = _clips(args.data, args.clips, lambda labels: SHORTEST <= labels["frames"] <= LONGEST)
    steps = args.steps
    rows = {}

    def timed(row: Row, **kwargs):
        start = time.perf_counter()
        motion = generator.generate(kwargs.pop("prompt"), steps=steps, **kwargs)[0]
        row.seconds += time.perf_counter() - start
        row.motions.append(motion)
        row.motion_seconds += motion.seconds
        return motion

    def labelled(row: Row, motion_joints, labels):
        row.joints_for_labels.append(motion_joints)
        row.labels.append(labels)

    plain = rows["unconstrained"] = Row("unconstrained")
    keys = rows["keyframes"] = Row("keyframes: whole body at 3 frames")
    between = rows["inbetween"] = Row("in-betweening: real start and end poses")
    path = rows["path"] = Row("path: the real pelvis track, timed")
    untimed = rows["untimed path"] = Row("path: the real pelvis track, the prompt's speed")
    cont = rows["continuation"] = Row("continuation of another motion")
    loop = rows["loop"] = Row("loop")
    for n, clip_id in enumerate(clips):
        caption, labels, real = corpus.caption(clip_id), corpus.labels(clip_id), corpus.joints(clip_id)
        F = real.shape[0]
        seconds = F / fps
        m = timed(plain, prompt=caption, seconds=seconds, seed=n)
        labelled(plain, m.joints, labels)
        plain.skating.append(metrics.foot_skating_ratio(m.joints))

        frames = [F // 4, F // 2, 3 * F // 4]
        m = timed(keys, prompt=caption, seconds=seconds, seed=n, keyframes={f: real[f] for f in frames})
        err = np.linalg.norm(m.joints[frames] - real[frames], axis=2)  # [3, 22]
        keys.errors.append(err.mean())
        keys.far += list((err > FAR_OFF).any(axis=1))
        keys.ratios.append(_near_over_elsewhere(m.joints, frames, fps))
        labelled(keys, m.joints, labels)

        m = timed(between, prompt=caption, seconds=seconds, seed=n, start=real[0], keyframes={F - 1: real[F - 1]})
        err = np.linalg.norm(m.joints[[0, F - 1]] - real[[0, F - 1]], axis=2)
        between.errors.append(err.mean())
        between.far += list((err > FAR_OFF).any(axis=1))
        between.ratios.append(_near_over_elsewhere(m.joints, [0, F - 1], fps))
        labelled(between, m.joints, labels)

        track = [(f / fps, real[f, 0, 0], real[f, 0, 2]) for f in list(range(0, F - 1, 10)) + [F - 1]]
        m = timed(path, prompt=caption, seconds=seconds, seed=n, path=track)
        line = np.array([(x, z) for _, x, z in track])
        path.errors.append(_distance_to_polyline(m.joints[:, 0][:, [0, 2]], line).mean())
        path.skating.append(metrics.foot_skating_ratio(m.joints))
        labelled(path, m.joints, labels)
        m = timed(untimed, prompt=caption, seconds=seconds, seed=n, path=line)
        untimed.errors.append(_distance_to_polyline(m.joints[:, 0][:, [0, 2]], line).mean())
        untimed.skating.append(metrics.foot_skating_ratio(m.joints))
        labelled(untimed, m.joints, labels)

        previous = plain.motions[n - 1] if n > 0 else plain.motions[0]
        K = DEFAULT_START_FRAMES
        frames_total = F + K - 1
        if frames_total <= 196:
            m = timed(cont, prompt=caption, seed=n, start=previous, seconds=frames_total / fps)
            before = previous.joints
            join = np.linalg.norm(m.joints[:K] - before[-K:], axis=2)
            cont.errors.append(join.mean())
            cont.far += list((join > FAR_OFF).any(axis=1))
            whole = np.concatenate([before[:-K], m.joints])
            cont.ratios.append(_near_over_elsewhere(whole, [before.shape[0] - 1], fps))
            labelled(cont, flowmotion.features.recover_joints(m.features[K - 1:]), labels)

        m = timed(loop, prompt=caption, seconds=seconds, seed=n, loop=True)
        loop.errors.append(float(np.abs(m.features[-1, RIC] - m.features[0, RIC]).reshape(-1, 3).max()))
        cycles = flowmotion.features.recover_joints(np.concatenate([m.features[:-1], m.features]))
        loop.ratios.append(_near_over_elsewhere(cycles, [F - 1], fps))
        labelled(loop, m.joints, labels)

    # Layers: a walk with an arm action on the arms, against each generated alone.
    walks, arms = walk_and_arm_clips(args.data, args.clips)
    layer_rows = {"walk alone": Row("walk alone"), "arm action alone": Row("arm action alone"),
                  "layered: walk": Row("layered, walk's checks"), "layered: arms": Row("layered, arm action's checks"),
                  "kept": Row("kept lower body, arm action")}
    for n, (walk_id, arm_id) in enumerate(zip(walks, arms)):
        walk_labels, arm_labels = corpus.labels(walk_id), corpus.labels(arm_id)
        frames = walk_labels["frames"]
        arm_labels_here = dict(arm_labels, frames=frames)
        for action in arm_labels_here["actions"]:
            action["end_seconds"] = frames / fps
        alone_walk = timed(layer_rows["walk alone"], prompt=corpus.caption(walk_id), seconds=frames / fps, seed=n)
        labelled(layer_rows["walk alone"], alone_walk.joints, walk_labels)
        alone_arm = timed(layer_rows["arm action alone"], prompt=corpus.caption(arm_id), seconds=frames / fps, seed=n)
        labelled(layer_rows["arm action alone"], _on_own_body(alone_arm.features), arm_labels_here)
        layered = timed(layer_rows["layered: walk"], prompt=corpus.caption(walk_id), seconds=frames / fps, seed=n,
                        layers=[(corpus.caption(arm_id), "arms")])
        labelled(layer_rows["layered: walk"], layered.joints, walk_labels)
        layer_rows["layered: arms"].motions.append(layered)
        labelled(layer_rows["layered: arms"], _on_own_body(layered.features), arm_labels_here)
        real_walk = corpus.features(walk_id)
        kept = timed(layer_rows["kept"], prompt=corpus.caption(arm_id), seed=n,
                     keep=(Motion(real_walk, fps, "humanml3d", "", 0), "lower_body"))
        legs = body_part_joints("lower_body")
        layer_rows["kept"].errors.append(np.abs(kept.joints[:, legs] - corpus.joints(walk_id)[:, legs]).max())
        labelled(layer_rows["kept"], _on_own_body(kept.features), arm_labels_here)
    rows.update(layer_rows)

    # A chain of CHAIN prompts as one timeline, CHAIN_SECONDS each.
    chain = Row(f"timeline of {CHAIN} prompts, {CHAIN * CHAIN_SECONDS:g} s")
    # The control: the same Jitter ratio at each segment's middle, where no join is, so that a join is
    # compared with any other frame of the same motions (a segment's own action can be jittery).
    middles = Row("the same timelines, at each segment's middle (no join)")
    for c in range(0, len(clips) - CHAIN + 1, CHAIN):
        members = clips[c:c + CHAIN]
        start = time.perf_counter()
        motion = generator.generate_timeline([(corpus.caption(i), CHAIN_SECONDS) for i in members], seed=c, steps=steps)
        chain.seconds += time.perf_counter() - start
        chain.motions.append(motion)
        chain.motion_seconds += motion.seconds
        joins = [round(k * CHAIN_SECONDS * fps) for k in range(1, CHAIN)]
        chain.ratios += [_near_over_elsewhere(motion.joints, [join], fps) for join in joins]
        middles.motions.append(motion)
        middles.ratios += [_near_over_elsewhere(motion.joints, [(begin + end) // 2], fps)
                           for begin, end in zip([0] + joins, joins + [motion.features.shape[0]])]
        # Each segment's own label checks, on its frames recovered from its own start.
        for begin, end, clip_id in zip([0] + joins, joins + [motion.features.shape[0]], members):
            labels = corpus.labels(clip_id)
            stretch = (end - begin) / labels["frames"]  # the segment's actions take its time, in their order
            labels["frames"] = end - begin
            for action in labels["actions"]:
                action["start_seconds"] *= stretch
                action["end_seconds"] *= stretch
            labelled(chain, flowmotion.features.recover_joints(motion.features[begin:end]), labels)
    rows["timeline"] = chain
    rows["timeline middles"] = middles

    real_embeddings = evaluator.embed_motions([corpus.features(i) for i in clips])
    table = []
    for key, row in rows.items():
        entry = {"row": row.name, "motions": len(row.motions)}
        if row.errors:
            entry["error_cm"] = 100 * float(np.mean(row.errors))
        if row.far:
            entry["missed_share"] = float(np.mean(row.far))
        if row.ratios:
            entry["jitter_near_over_elsewhere"] = float(np.nanmean(row.ratios))
            entry["jitter_near_over_elsewhere_worst"] = float(np.nanmax(row.ratios))
            ratios = np.array(row.ratios)
            entry["jitter_near_over_1_3_share"] = float(np.mean(ratios[~np.isnan(ratios)] > JITTER_BAR))
        if row.skating:
            entry["foot_skating"] = float(np.mean(row.skating))
        if row.labels:
            entry["label_accuracy"] = _label_share(row.joints_for_labels, row.labels)
        if row.motions and key in FID_ROWS:
            generated = evaluator.embed_motions([m.features for m in row.motions])
            entry["fid"] = metrics.frechet_distance(generated, real_embeddings)
        if row.motions and row.seconds:
            entry["seconds_per_motion"] = row.seconds / len(row.motions)
            entry["seconds_per_second"] = row.seconds / row.motion_seconds
        table.append(entry)
    base = table[0]["seconds_per_second"]
    print(f"{args.model}: {len(clips)} test clips of {SHORTEST / fps:g}-{LONGEST / fps:g} s, {steps} Euler steps, "
          f"the sampler's defaults; layers on {len(walks)} walk / arm pairs")
    columns = ["error_cm", "missed_share", "jitter_near_over_elsewhere", "jitter_near_over_elsewhere_worst",
               "jitter_near_over_1_3_share", "foot_skating", "label_accuracy", "fid", "seconds_per_motion"]
    print("| row | motions | " + " | ".join(columns) + " | time per second of motion, against unconstrained |")
    print("|---" * (len(columns) + 3) + "|")
    for entry in table:
        cells = [f"{entry[c]:.3f}" if c in entry else "–" for c in columns]
        ratio = f"{entry['seconds_per_second'] / base:.2f}" if "seconds_per_second" in entry else "–"
        print(f"| {entry['row']} | {entry['motions']} | " + " | ".join(cells) + f" | {ratio} |")
    by_join = np.array(chain.ratios).reshape(-1, CHAIN - 1)  # [chains, joins]
    print("timeline, Jitter near each join over elsewhere, the mean over the chains, first to last join: " +
          ", ".join(f"{ratio:.2f}" for ratio in np.nanmean(by_join, axis=0)))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as file:
            json.dump(table, file, indent=1)


if __name__ == "__main__":
    main()
