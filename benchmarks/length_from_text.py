"""Benchmark: the length estimator (flowmotion fit-lengths) against the corpus's true lengths and windows.

Run: PYTHONPATH=python /usr/bin/python3 benchmarks/length_from_text.py --data CORPUS
         [--model models/flowmotion-default.pt]
A model without a length estimator gets one fitted to a temporary copy first. On the test split, one
caption per clip (caption number id mod their count):
- clips of one action: R^2 of log frames and the median error in frames of Generator.estimate_seconds,
  then, for the counted actions, the mean true and estimated lengths per count (the generator counts
  from the length it is given, so this is what makes "claps twice" come out as two claps);
- sequences: the median error of the composed estimate (the clauses' sum), and how far the cuts between
  the clauses' parts (Motion.clause_frames, at the clip's true length) lie from the labelled boundaries
  between its actions, with the estimator's shares and with equal ones.
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import os
import shutil
import tempfile
import warnings

import numpy as np

import flowmotion

COUNTED = ("clap", "punch", "hop", "squat", "jump_in_place", "bow")


def _test_clips(data: str):
    """(caption, labels) of the test split's labelled clips."""
    with open(os.path.join(data, "test.txt"), encoding="utf-8") as file:
        ids = file.read().split()
    clips = []
    for clip_id in ids:
        path = os.path.join(data, "labels", clip_id + ".json")
        if not os.path.isfile(path):
            continue
        with open(path, encoding="utf-8") as file:
            labels = json.load(file)
        with open(os.path.join(data, "texts", clip_id + ".txt"), encoding="utf-8") as file:
            lines = file.read().splitlines()
        clips.append((lines[int(clip_id) % len(lines)].split("#")[0], labels))
    return clips


def _cut_errors(generator, clips) -> tuple[list, list]:
    """Per boundary between two actions of a sequence: |cut - labelled boundary| in frames, with the
    estimator's shares and with equal ones, which cut at round(j * frames / clauses) (sampler.hpp),
    where the prompt splits into as many clauses as the clip has actions."""
    estimated, equal = [], []
    for caption, labels in clips:
        frames, actions = labels["frames"], labels["actions"]
        parts = generator.generate(caption, seconds=frames / generator.fps, steps=1)[0].clause_frames
        if len(parts) != len(actions):
            continue
        for j in range(1, len(actions)):
            boundary = actions[j]["start_seconds"] * generator.fps
            estimated.append(abs(parts[j][0] - boundary))
            equal.append(abs(math.floor(j * frames / len(actions) + 0.5) - boundary))
    return estimated, equal


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="a corpus with labels/ (flowmotion synth)")
    parser.add_argument("--model", default="models/flowmotion-default.pt")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        generator = flowmotion.Generator.load(args.model)
        if not generator.has_length_estimator:
            fitted = os.path.join(scratch, "fitted.pt")
            shutil.copy(args.model, fitted)
            flowmotion.fit_lengths(fitted, args.data)
            generator = flowmotion.Generator.load(fitted)
        clips = _test_clips(args.data)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", flowmotion.PromptWarning)
            report(generator, [c for c in clips if len(c[1]["actions"]) == 1],
                   [c for c in clips if len(c[1]["actions"]) > 1], args.model)


def report(generator, one, sequences, name) -> None:
    truth = np.array([l["frames"] for _, l in one], dtype=float)
    estimate = generator.estimate_seconds([c for c, _ in one]) * generator.fps
    log_t, log_e = np.log(truth), np.log(estimate)
    r2 = 1.0 - float(((log_e - log_t) ** 2).sum() / ((log_t - log_t.mean()) ** 2).sum())
    print(f"{name}: {len(one)} test clips of one action: R^2 of log frames {r2:.3f}, "
          f"median error {np.median(np.abs(estimate - truth)):.1f} frames")
    groups = collections.defaultdict(list)
    for (_, labels), true, guess in zip(one, truth, estimate):
        action = labels["actions"][0]
        if action["family"] in COUNTED:
            groups[(action["family"], int(action["count"]))].append((true, guess))
    print("| action | count | clips | true frames | estimated |\n|---|---|---|---|---|")
    for (family, count), pairs in sorted(groups.items()):
        true, guess = np.mean(pairs, axis=0)
        print(f"| {family} | {count} | {len(pairs)} | {true:.0f} | {guess:.0f} |")
    seq_truth = np.array([l["frames"] for _, l in sequences], dtype=float)
    seq_estimate = generator.estimate_seconds([c for c, _ in sequences]) * generator.fps
    print(f"\n{len(sequences)} test sequences: the composed estimate's median error "
          f"{np.median(np.abs(seq_estimate - seq_truth)):.1f} frames (true length {np.median(seq_truth):.0f} median)")
    estimated, equal = _cut_errors(generator, sequences)
    print(f"cuts between clauses, {len(estimated)} boundaries, at the true length: median distance from the "
          f"labelled boundary {np.median(estimated):.1f} frames with estimated shares, "
          f"{np.median(equal):.1f} with equal shares (means {np.mean(estimated):.1f} and {np.mean(equal):.1f})")


if __name__ == "__main__":
    main()
