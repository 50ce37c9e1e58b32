"""Benchmark: Jitter and label checks of generated motion over the output smoothing's sigma.

Run: PYTHONPATH=python /usr/bin/python3 benchmarks/output_smoothing.py --model models/flowmotion-default.pt \\
         --data CORPUS [--split val] [--clips 96] [--steps 10] [--sigmas 0 0.5 0.6 0.7 0.8]
Generates a motion for each of the first --clips clips of the split (shuffled with seed 1), at the
clip's length, from its first caption, once per sigma (the same noise each time), and prints the mean
Jitter of the generated and of the real motion and the share of label checks passed. The sampler's
default sigma (kDefaultSmoothing, 0.7 frames) was chosen with this on the validation split: of sigmas
in steps of 0.05, the one whose Jitter came nearest real motion's.
"""

from __future__ import annotations

import argparse
import os
import random

import numpy as np

import flowmotion
from flowmotion import features
from flowmotion.evaluation import metrics


def _split_clips(data: str, split: str, count: int) -> list:
    with open(os.path.join(data, split + ".txt"), encoding="utf-8") as file:
        ids = file.read().split()
    random.Random(1).shuffle(ids)
    return ids[:count]


def _first_caption(data: str, clip: str) -> str:
    with open(os.path.join(data, "texts", clip + ".txt"), encoding="utf-8") as file:
        return file.readline().split("#")[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", required=True)
    parser.add_argument("--data", required=True, help="a corpus written by `flowmotion synth` (labels/ needed)")
    parser.add_argument("--split", default="val")
    parser.add_argument("--clips", type=int, default=96)
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--sigmas", type=float, nargs="+", default=[0.0, 0.5, 0.6, 0.65, 0.7, 0.75, 0.8])
    args = parser.parse_args()
    generator = flowmotion.Generator.load(args.model)
    clips = _split_clips(args.data, args.split, args.clips)
    labels = [metrics.read_labels(os.path.join(args.data, "labels", c + ".json")) for c in clips]
    real = [features.jitter(np.load(os.path.join(args.data, "new_joints", c + ".npy")), generator.fps) for c in clips]
    print(f"{args.split} split, {len(clips)} clips, {args.steps} Euler steps; real motion's Jitter {np.mean(real):.1f}")
    print(f"{'sigma (frames)':>14}  {'Jitter':>7}  {'label acc.':>10}")
    for sigma in args.sigmas:
        jitters, passed = [], []
        for clip, label in zip(clips, labels):
            motion = generator.generate(_first_caption(args.data, clip), seconds=label["frames"] / generator.fps,
                                        seed=7, steps=args.steps, smoothing=sigma)[0]
            joints = motion.joints
            jitters.append(features.jitter(joints, generator.fps))
            passed += [c["passed"] for c in metrics.label_accuracy([joints], [label])["checks"]]
        print(f"{sigma:>14g}  {np.mean(jitters):>7.1f}  {np.mean(passed):>10.3f}")


if __name__ == "__main__":
    main()
