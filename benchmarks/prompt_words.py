"""Benchmark: prompts in words outside the corpus's, as the tokenizer reads them and as the model moves.

Run: PYTHONPATH=python /usr/bin/python3 benchmarks/prompt_words.py [--model models/flowmotion-default.pt]
         [--draws 3] [--steps 10] [--seconds S]
Each prompt is generated `draws` times (seeds 0, 1, ...; the sampler's defaults otherwise, at the
length the model estimates from the words it reads unless --seconds is given). Prints a Markdown
table: the tokenizer's warnings (how each unknown word was read), the length, how far the pelvis got
from where it started (horizontally, metres: the median and the largest over the draws) and, for a
circle, how many draws turned the way the prompt says (the corpus's label check on the walked path's
signed area).
"""

from __future__ import annotations

import argparse
import statistics
import warnings

import numpy as np

import flowmotion
from flowmotion.evaluation import metrics

# (prompt, the way a circle should turn or None); the prompts, then their neighbours.
PROMPTS = [
    ("a person dances", None),
    ("a person climbs a ladder", None),
    ("a person crawls on the floor", None),
    ("a zombie shambles forward", None),
    ("a person drinks from a cup", None),
    ("a person dashes ahead quickly", None),
    ("a person runs ahead quickly", None),
    ("a person ambles forward", None),
    ("a person tiptoes forward", None),
    ("a person walks forward", None),
    ("a person jogs in place", None),
    ("a person runs in place", None),
    ("a person marches in place", None),
    ("a person jumps on the spot", None),
    ("a person does not move", None),
    ("someone stands in place without moving", None),
    ("a person stands motionless", None),
    ("a person stays still", None),
    ("a person stands idly and shifts from foot to foot", None),
    ("a person jumps in place", None),
    ("a person walks a circle counter clockwise", "counterclockwise"),
    ("a person walks a circle counter-clockwise", "counterclockwise"),
    ("a person walks in a circle anti clockwise", "counterclockwise"),
    ("a person walks a circle clockwise", "clockwise"),
]


def farthest_from_start(joints: np.ndarray) -> float:
    """The pelvis's largest horizontal distance from its first position, metres; joints [F, J, 3], Y up."""
    offsets = joints[:, 0, [0, 2]] - joints[0, 0, [0, 2]]
    return float(np.linalg.norm(offsets, axis=1).max())


def circle_direction(joints: np.ndarray, fps: float) -> str:
    """The way a walked circle turns, as the corpus's label check of a circle measures it."""
    labels = {"id": "circle", "frames": joints.shape[0], "fps": fps,
              "actions": [{"family": "walk_circle", "side": "none", "direction": "clockwise", "speed": "none",
                           "count": 0, "turn_degrees": 0.0, "start_seconds": 0.0,
                           "end_seconds": joints.shape[0] / fps, "order": 0}]}
    checks = metrics.label_accuracy([joints], [labels])["checks"]
    return next(c["measured"] for c in checks if c["attribute"] == "circle")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="models/flowmotion-default.pt")
    parser.add_argument("--draws", type=int, default=3)
    parser.add_argument("--steps", type=int, default=10, help="Euler steps")
    parser.add_argument("--seconds", type=float, default=None, help="length (default: the model's estimate)")
    args = parser.parse_args()
    generator = flowmotion.Generator.load(args.model)
    length = f"{args.seconds:g} s" if args.seconds else "the model's estimated length"
    print(f"{args.draws} draws a prompt, {args.steps} Euler steps, {length}\n")
    print("| prompt | read as | seconds | farthest from start, m (median, max) | circle turns as asked |")
    print("|---|---|---|---|---|")
    for prompt, direction in PROMPTS:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            motions = generator.generate(prompt, seconds=args.seconds, n=args.draws, seed=0, steps=args.steps)
        said = "; ".join(dict.fromkeys(str(w.message) for w in caught
                                       if issubclass(w.category, flowmotion.PromptWarning)))
        travel = [farthest_from_start(m.joints) for m in motions]
        turns = (f"{sum(circle_direction(m.joints, m.fps) == direction for m in motions)}/{len(motions)}"
                 if direction else "")
        print(f"| {prompt} | {said or '(all known)'} | {motions[0].seconds:.1f} | "
              f"{statistics.median(travel):.2f}, {max(travel):.2f} | {turns} |")


if __name__ == "__main__":
    main()
