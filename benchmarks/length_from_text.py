"""Benchmark: how much the text encoder's sentence embedding tells about a motion's length and count.

Run: PYTHONPATH=python /usr/bin/python3 benchmarks/length_from_text.py --data CORPUS
         [--model models/flowmotion-default.pt] [--ridge 0.01]
Fits a ridge regression of log(frames) on the frozen sentence embeddings (Generator.text_embeddings)
of the one-action clips of the training split, one caption each (caption number id mod their count),
and tests it on the test split's: prints R^2 and the median error in frames, then, for the counted
actions, the mean true and predicted lengths per count. If the predictions follow the counts, the
embedding carries the count linearly (a length estimator, as in Guo et al. 2022, could give each
clause its duration), even where the generator, which could count from the length, did not use it.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import warnings

import numpy as np

import flowmotion

COUNTED = ("clap", "punch", "hop", "squat", "jump_in_place", "bow")
BATCH = 256


def _one_action_clips(data: str, split: str):
    """(captions, log frames, family, count) of the split's clips of one action."""
    captions, log_frames, families, counts = [], [], [], []
    with open(os.path.join(data, split + ".txt"), encoding="utf-8") as file:
        ids = file.read().split()
    for clip_id in ids:
        path = os.path.join(data, "labels", clip_id + ".json")
        if not os.path.isfile(path):
            continue
        with open(path, encoding="utf-8") as file:
            labels = json.load(file)
        if len(labels["actions"]) != 1:
            continue
        with open(os.path.join(data, "texts", clip_id + ".txt"), encoding="utf-8") as file:
            lines = file.read().splitlines()
        captions.append(lines[int(clip_id) % len(lines)].split("#")[0])
        log_frames.append(np.log(labels["frames"]))
        families.append(labels["actions"][0]["family"])
        counts.append(labels["actions"][0]["count"])
    return captions, np.array(log_frames), families, np.array(counts)


def _design(generator, captions) -> np.ndarray:
    """[N, E + 1]: the embeddings and a constant."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", flowmotion.PromptWarning)
        embeddings = np.concatenate([generator.text_embeddings(captions[i:i + BATCH])
                                     for i in range(0, len(captions), BATCH)])
    return np.c_[embeddings, np.ones(len(embeddings))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="a corpus with labels/ (flowmotion synth)")
    parser.add_argument("--model", default="models/flowmotion-default.pt")
    parser.add_argument("--ridge", type=float, default=0.01)
    args = parser.parse_args()
    generator = flowmotion.Generator.load(args.model)
    train_captions, train_y, _, _ = _one_action_clips(args.data, "train")
    test_captions, test_y, families, counts = _one_action_clips(args.data, "test")
    a = _design(generator, train_captions)
    weights = np.linalg.solve(a.T @ a + args.ridge * np.eye(a.shape[1]), a.T @ train_y)
    predicted = _design(generator, test_captions) @ weights
    r2 = 1.0 - float(((predicted - test_y) ** 2).sum() / ((test_y - test_y.mean()) ** 2).sum())
    error = float(np.median(np.abs(np.exp(predicted) - np.exp(test_y))))
    print(f"{args.model}: {len(train_y)} training and {len(test_y)} test clips of one action; "
          f"R^2 of log frames {r2:.3f}, median error {error:.1f} frames")
    groups = collections.defaultdict(list)
    for family, count, true, guess in zip(families, counts, test_y, predicted):
        if family in COUNTED:
            groups[(family, int(count))].append((np.exp(true), np.exp(guess)))
    print("| action | count | clips | true frames | predicted |\n|---|---|---|---|---|")
    for (family, count), pairs in sorted(groups.items()):
        true, guess = np.mean(pairs, axis=0)
        print(f"| {family} | {count} | {len(pairs)} | {true:.0f} | {guess:.0f} |")


if __name__ == "__main__":
    main()
