"""Benchmark: two actions at once written in a prompt ("WALK and ARM ACTION at the same time", "WALK
while ...": the sampler generates the walk for the body and layers the arm action on the arms) on the
walk / arm-action pairs of benchmarks/directed.py: each action's label checks, and the share of
motions whose checks of both actions all pass at once, against the same words joined by a bare "and"
(read as a sequence, as the corpus's captions mean it) and against each prompt generated alone; and,
since a whole motion's checks pass as well when each action fills half of it, the share whose checks
of both actions pass in the first half and in the second alike.

    PYTHONPATH=python /usr/bin/python3 benchmarks/actions_at_once.py --data CORPUS
        [--model models/flowmotion-default.pt] [--clips 100] [--steps 10]

The arm action's checks are read on the body's own frame (directed.py's _on_own_body), the walk's on
the world joints, each over the whole motion as its clip labels it.
"""

from __future__ import annotations

import argparse
import re
import warnings

import numpy as np

import flowmotion
from directed import Corpus, _on_own_body, walk_and_arm_clips
from flowmotion.evaluation import metrics

# The corpus captions' subjects, which the arm action's words are written without after "and".
SUBJECT = re.compile(r"^(?:(?:a|an|the|this|one)\s+)?(?:person|man|woman|figure|human|someone|somebody)\s+", re.I)


def passes(joints: np.ndarray, labels: dict) -> tuple[int, int]:
    """(checks passed, checks) of one motion."""
    checks = metrics.label_accuracy([joints], [labels])["checks"]
    return sum(c["passed"] for c in checks), len(checks)


def in_each_half(joints: np.ndarray, labels: dict, fps: float) -> bool:
    """Whether the action's checks all pass in the first half of the motion and in the second, each
    half labelled as a clip of its own: an action done in one half only (a sequence) fails."""
    half = joints.shape[0] // 2
    labelled = dict(labels, frames=half, actions=[dict(a, start_seconds=0.0, end_seconds=half / fps)
                                                  for a in labels["actions"]])
    halves = (joints[:half], joints[half:2 * half])
    return all(passed == total for passed, total in (passes(part, labelled) for part in halves))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", required=True, help="the corpus (flowmotion synth), with labels/")
    parser.add_argument("--model", default="models/flowmotion-default.pt")
    parser.add_argument("--clips", type=int, default=100)
    parser.add_argument("--steps", type=int, default=10)
    args = parser.parse_args()
    warnings.simplefilter("ignore")  # the corpus's own words
    generator = flowmotion.Generator.load(args.model)
    corpus = Corpus(args.data)
    fps = generator.fps

    walks, arms = walk_and_arm_clips(args.data, args.clips)
    ways = {"alone (each prompt its own motion)": [], "'... and ... at the same time' (at once)": [],
            "'... and ...' (a sequence)": []}
    read_at_once = 0
    for n, (walk_id, arm_id) in enumerate(zip(walks, arms)):
        walk_labels, arm_labels = corpus.labels(walk_id), corpus.labels(arm_id)
        seconds = walk_labels["frames"] / fps
        arm_labels_here = dict(arm_labels, frames=walk_labels["frames"])
        for action in arm_labels_here["actions"]:
            action["end_seconds"] = seconds
        walk_caption, arm_caption = corpus.caption(walk_id).rstrip(". "), corpus.caption(arm_id).rstrip(". ")
        arm_words = SUBJECT.sub("", arm_caption)

        def generated(prompt):
            return generator.generate(prompt, seconds=seconds, seed=n, steps=args.steps)[0]

        together = f"{walk_caption} and {arm_words} at the same time"
        read_at_once += flowmotion.split_simultaneous(together) is not None
        walk_alone, arm_alone = generated(walk_caption), generated(arm_caption)
        at_once = generated(together)
        in_a_row = generated(f"{walk_caption} and {arm_words}")
        for way, (walked, armed) in zip(ways, ((walk_alone, arm_alone), (at_once, at_once), (in_a_row, in_a_row))):
            arm_joints = _on_own_body(armed.features)
            halves = in_each_half(walked.joints, walk_labels, fps) and in_each_half(arm_joints, arm_labels_here, fps)
            ways[way].append((passes(walked.joints, walk_labels), passes(arm_joints, arm_labels_here), halves))

    print(f"{len(walks)} walk / arm-action pairs, {args.steps} steps, the sampler's defaults; {read_at_once} of the "
          "prompts 'at the same time' read as two actions at once")
    print("| prompt | walk's checks | arm action's checks | both actions' checks all pass | ... in each half |")
    print("|---|---|---|---|---|")
    for way, results in ways.items():
        walk = sum(w[0] for w, _, _ in results) / max(1, sum(w[1] for w, _, _ in results))
        arm = sum(a[0] for _, a, _ in results) / max(1, sum(a[1] for _, a, _ in results))
        both = np.mean([w[0] == w[1] and a[0] == a[1] for w, a, _ in results])
        halves = np.mean([h for _, _, h in results])
        print(f"| {way} | {walk:.3f} | {arm:.3f} | {both:.2f} | {halves:.2f} |")


if __name__ == "__main__":
    main()
