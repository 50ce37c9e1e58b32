"""Benchmark: which label checks a model fails, by attribute and action, one-action clips against sequences.

Run: PYTHONPATH=python /usr/bin/python3 benchmarks/label_failures.py --data CORPUS
         [--model models/flowmotion-default.pt] [--clips 400] [--steps 10] [--split test]
         [--time-exponent P]
Takes the first CLIPS labelled clips of the split (test, or val to choose a setting) in a seeded
shuffle, generates each from one of its captions (caption number id mod 5) at the clip's length with
the sampler's defaults, and runs the corpus's label checks (metrics.label_accuracy). Prints the share
passed per attribute (count, side, direction, turn, circle, jump, still) for one-action clips and for
sequences, then per action and attribute where 3 or more checks failed, then the commonest failures
(expected -> measured).
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import random
import warnings

import flowmotion
from flowmotion.evaluation import metrics

SHUFFLE_SEED = 1
CAPTION_CHOICES = 5  # captions per clip in the procedural corpus
MIN_FAILED = 3


def _labelled_clips(data: str, split: str, clips: int) -> list:
    with open(os.path.join(data, split + ".txt"), encoding="utf-8") as file:
        ids = file.read().split()
    random.Random(SHUFFLE_SEED).shuffle(ids)
    chosen = []
    for clip_id in ids:
        path = os.path.join(data, "labels", clip_id + ".json")
        if os.path.isfile(path):
            chosen.append((clip_id, metrics.read_labels(path)))
        if len(chosen) == clips:
            break
    return chosen


def _caption(data: str, clip_id: str) -> str:
    with open(os.path.join(data, "texts", clip_id + ".txt"), encoding="utf-8") as file:
        lines = file.read().splitlines()
    return lines[int(clip_id) % CAPTION_CHOICES % len(lines)].split("#")[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="a corpus with labels/ (flowmotion synth)")
    parser.add_argument("--model", default="models/flowmotion-default.pt")
    parser.add_argument("--clips", type=int, default=400)
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--split", default="test", choices=("test", "val"))
    parser.add_argument("--time-exponent", type=float, help="the solver's time grid (default: the sampler's)")
    args = parser.parse_args()
    generator = flowmotion.Generator.load(args.model)
    clips = _labelled_clips(args.data, args.split, args.clips)
    by_length = collections.defaultdict(list)
    for index, (clip_id, labels) in enumerate(clips):
        by_length[labels["frames"]].append(index)
    joints = [None] * len(clips)
    for frames, members in by_length.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", flowmotion.PromptWarning)
            motions = generator.generate([_caption(args.data, clips[i][0]) for i in members],
                                         seconds=frames / generator.fps, steps=args.steps,
                                         time_exponent=args.time_exponent)
        for i, motion in zip(members, motions):
            joints[i] = motion.joints
    checks = metrics.label_accuracy(joints, [labels for _, labels in clips])["checks"]

    tally = collections.defaultdict(lambda: [0, 0])
    failures = collections.Counter()
    for check in checks:
        actions = clips[check["motion"]][1]["actions"]
        kind = "one action" if len(actions) == 1 else "sequences"
        family = actions[check["action"]]["family"]
        for key in ((kind, check["attribute"]), (kind, "all"), (kind, family, check["attribute"])):
            tally[key][0] += check["passed"]
            tally[key][1] += 1
        if not check["passed"]:
            failures[(kind, family, check["attribute"], check["expected"], check["measured"])] += 1
    grid = "the sampler's time grid" if args.time_exponent is None else f"time grid (i / steps)^{args.time_exponent:g}"
    print(f"{args.model}: {len(clips)} {args.split} clips, {args.steps} Euler steps, {grid}, otherwise the sampler's "
          "defaults")
    print("| clips | attribute | passed |\n|---|---|---|")
    for key in sorted(k for k in tally if len(k) == 2):
        passed, total = tally[key]
        print(f"| {key[0]} | {key[1]} | {passed}/{total} = {passed / total:.2f} |")
    print(f"\n| clips | action | attribute | passed |  (where {MIN_FAILED} or more failed)\n|---|---|---|---|")
    for key in sorted(k for k in tally if len(k) == 3):
        passed, total = tally[key]
        if total - passed >= MIN_FAILED:
            print(f"| {key[0]} | {key[1]} | {key[2]} | {passed}/{total} = {passed / total:.2f} |")
    print("\ncommonest failures (clips, action, attribute, expected, measured):")
    for key, times in failures.most_common(15):
        print(f"  {times} x {json.dumps(key)}")


if __name__ == "__main__":
    main()
