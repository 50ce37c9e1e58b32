"""Benchmark: does the generated motion repeat its action as many times as the prompt says?

Run: PYTHONPATH=python /usr/bin/python3 benchmarks/count_words.py [--model models/flowmotion-default.pt ...]
         [--draws 6] [--steps 10] [--seconds 4 | --data CORPUS | --estimated]
For each counted action of the corpus, every count its captions use is asked for at one fixed length
("a person claps twice", "... three times", ...; seeds 0, 1, ...; the sampler's defaults otherwise)
and the repetitions are measured by the corpus's label check (metrics.label_accuracy). In the corpus
a clip's length nearly fixes its count (two claps last 45-57 frames, six 67-100), so a network can
count from the length alone; at one length, a network that reads the count word changes its count
with the word, and one that does not makes the same count for every word. Prints, per model and
action, the counts measured for each count asked and the share of draws that match; then how far
apart the text encoder puts the prompts (cosine of their sentence embeddings) for different counts,
beside prompts that differ in a side or a direction. With --data, each count is asked instead at the
mean length of the corpus's one-action clips of that action and count (its natural duration); with
--estimated, at the duration the model's length estimator reads from the prompt (generate() without
seconds: what a user who sets no duration gets).
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import warnings

import flowmotion
from flowmotion.evaluation import metrics

COUNT_WORDS = {1: "once", 2: "twice", 3: "three times", 4: "four times", 5: "five times", 6: "six times"}

# (family, how the prompt says it, side the check expects, the counts the corpus draws for it)
COUNTED = [
    ("clap", "claps", "both", (2, 3, 4, 5, 6)),
    ("punch", "punches with the right hand", "right", (1, 2, 3, 4)),
    ("hop", "hops on the left foot", "left", (2, 3, 4)),
    ("squat", "squats", "none", (1, 2, 3)),
    ("jump_in_place", "jumps in place", "none", (1, 2, 3)),
    ("bow", "bows", "none", (1, 2)),
]


# Pairs that differ in one word other than a count, for scale.
CONTRASTS = [
    ("waves with the right / left hand", "a person waves with the right hand", "a person waves with the left hand"),
    ("walks forward / backward", "a person walks forward", "a person walks backward"),
]


def _labels(family: str, side: str, count: int, frames: int, fps: float) -> dict:
    action = {"order": 0, "family": family, "side": side, "direction": "none", "speed": "none", "count": count,
              "turn_degrees": 0.0, "start_seconds": 0.0, "end_seconds": frames / fps}
    return {"id": "count", "frames": frames, "fps": fps, "actions": [action]}


def natural_seconds(data: str, fps: float) -> dict:
    """(family, count) -> the mean length in seconds of the corpus's one-action clips of them (all splits)."""
    lengths = collections.defaultdict(list)
    for name in os.listdir(os.path.join(data, "labels")):
        with open(os.path.join(data, "labels", name), encoding="utf-8") as file:
            labels = json.load(file)
        if len(labels["actions"]) == 1:
            action = labels["actions"][0]
            lengths[(action["family"], action["count"])].append(labels["frames"] / fps)
    return {key: sum(values) / len(values) for key, values in lengths.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", nargs="+", default=["models/flowmotion-default.pt"])
    parser.add_argument("--draws", type=int, default=6)
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--seconds", type=float, default=4.0, help="the one length every prompt is asked at")
    lengths = parser.add_mutually_exclusive_group()
    lengths.add_argument("--data", help="a corpus (flowmotion synth): ask each count at its natural duration instead")
    lengths.add_argument("--estimated", action="store_true",
                         help="ask each count at the duration the model estimates from the prompt")
    args = parser.parse_args()
    for path in args.model:
        generator = flowmotion.Generator.load(path)
        natural = natural_seconds(args.data, generator.fps) if args.data else {}
        length = ("each count at its natural duration" if args.data else
                  "each count at its estimated duration" if args.estimated else f"{args.seconds:g} s")
        print(f"{path}: {args.draws} draws a prompt, {length}, {args.steps} Euler steps")
        print("| action | " + " | ".join(f"asked {k}" for k in range(1, 7)) + " | matched |")
        print("|---|" + "---|" * 7)
        for family, verb, side, counts in COUNTED:
            cells, matched, total = {}, 0, 0
            for count in counts:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", flowmotion.PromptWarning)
                    seconds = None if args.estimated else natural.get((family, count), args.seconds)
                    motions = generator.generate(f"a person {verb} {COUNT_WORDS[count]}", seconds=seconds,
                                                 n=args.draws, seed=0, steps=args.steps)
                labels = _labels(family, side, count, motions[0].features.shape[0], generator.fps)
                checks = metrics.label_accuracy([m.joints for m in motions], [labels] * len(motions))["checks"]
                measured = [c for c in checks if c["attribute"] == "count"]
                cells[count] = ",".join(c["measured"] for c in measured)
                matched += sum(c["passed"] for c in measured)
                total += len(measured)
            row = " | ".join(cells.get(k, "") for k in range(1, 7))
            print(f"| {family} | {row} | {matched}/{total} |")
        print("\nsentence-embedding cosine: | prompts | lowest | highest |\n|---|---|---|")
        for family, verb, _, counts in COUNTED:
            embeddings = generator.text_embeddings([f"a person {verb} {COUNT_WORDS[k]}" for k in counts])
            cosines = [float(embeddings[i] @ embeddings[j]) for i in range(len(counts)) for j in range(i)]
            print(f"| {family}, counts {counts[0]}-{counts[-1]} | {min(cosines):.2f} | {max(cosines):.2f} |")
        for name, first, second in CONTRASTS:
            a, b = generator.text_embeddings([first, second])
            print(f"| {name} | {float(a @ b):.2f} | |")
        print()


if __name__ == "__main__":
    main()
