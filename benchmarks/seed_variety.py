"""Benchmark: how much the motions of one prompt differ between seeds (what the add-on's variations give).

Run: PYTHONPATH=python /usr/bin/python3 benchmarks/seed_variety.py [--model models/flowmotion-default.pt]
         [--seeds 5] [--seconds 5]
For each prompt and (guidance, Euler steps), generates one motion per seed and prints the spread: the
mean distance of each joint, in every frame, from its mean over the seeds (metres; 0 when every seed
gives the same motion). Guidance 0 is the unconditional model, for scale.
"""

from __future__ import annotations

import argparse

import numpy as np

import flowmotion

PROMPTS = ("a person waves with the right hand", "a person claps three times", "a person jumps forward twice",
           "a person walks in a clockwise circle")
SETTINGS = ((2.5, 10), (2.5, 50), (1.0, 50), (0.0, 50))  # (guidance, Euler steps)


def spread(joints: np.ndarray) -> float:
    """joints [S, F, J, 3] of S seeds -> the mean distance from the seeds' mean (metres)."""
    return float(np.linalg.norm(joints - joints.mean(axis=0), axis=-1).mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="models/flowmotion-default.pt")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=5.0)
    args = parser.parse_args()
    generator = flowmotion.Generator.load(args.model)
    print(f"{args.model}: spread between {args.seeds} seeds (m), {args.seconds:g} s")
    print("| prompt | " + " | ".join(f"guidance {g:g}, {s} steps" for g, s in SETTINGS) + " |")
    print("|---|" + "---|" * len(SETTINGS))
    for prompt in PROMPTS:
        cells = []
        for guidance, steps in SETTINGS:
            motions = generator.generate(prompt, seconds=args.seconds, n=args.seeds, seed=0, steps=steps,
                                         guidance=guidance)
            cells.append(f"{spread(np.stack([m.joints for m in motions])):.3f}")
        print(f"| {prompt} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
