"""Guidance in one pass: a checkpoint distilled from the default model (`flowmotion train
--guidance-teacher`) against the default model's two passes (the prompt's and the empty condition's)
a solver step. A 6-second motion end to end (text to joints) at the sampler's default 10 steps and at
the live preview's 5, in float32 and bfloat16, interleaved in one run (median of prompts x repeats);
and how far the one-pass motion lies from the two-pass one of the same prompt and seed (mean joint
distance), beside how far the default model's 10-step motion lies from its 50-step one, for scale.

    PYTHONPATH=python /usr/bin/python3 benchmarks/one_pass_guidance.py --one-pass ONE_PASS.pt
        [--model models/flowmotion-default.pt --repeats 3 --threads 0]

Start it with OMP_WAIT_POLICY=PASSIVE on a shared machine, and say what else ran.
"""

from __future__ import annotations

import argparse
import os
import statistics
import warnings

import flowmotion
from benchmark_support import machine_line, mean_joint_distance_cm, time_generations

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SECONDS = 6.0
STEPS = (10, 5)  # the sampler's default, the add-on's live preview (addon/flowmotion_blender/preview_schedule.py)
PROMPTS = ("a person walks forward", "a person jumps in place", "a person waves with the right hand",
           "a person squats down", "a person walks in a circle")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--one-pass", required=True, help="a checkpoint distilled with --guidance-teacher MODEL")
    parser.add_argument("--model", default=os.path.join(REPOSITORY, "models", "flowmotion-default.pt"))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=0, help="0: every core")
    args = parser.parse_args()
    flowmotion.runtime.set_threads(args.threads)
    models = {"two passes": flowmotion.Generator.load(args.model), "one pass": flowmotion.Generator.load(args.one_pass)}
    if not models["one pass"].guides_in_one_pass or models["two passes"].guides_in_one_pass:
        raise SystemExit("--one-pass must guide in one pass and --model in two")
    warnings.simplefilter("ignore")  # the prompts' words are the models'; nothing to report
    runs = [(name, steps, precision) for steps in STEPS for precision in ("float32", "bfloat16") for name in models]
    times, joints = time_generations(models, runs, PROMPTS, SECONDS, args.repeats)
    joints["two passes", 50, "float32"] = [
        models["two passes"].generate(prompt, seconds=SECONDS, steps=50, seed=seed)[0].joints
        for seed, prompt in enumerate(PROMPTS)]

    print(f"{SECONDS:g} s motion, text to joints, {len(PROMPTS)} prompts x {args.repeats}, "
          + machine_line(flowmotion.runtime.threads()))
    print("| steps | precision | two passes | one pass | speed-up | joints from the two-pass motion |")
    print("|---|---|---|---|---|---|")
    for steps in STEPS:
        for precision in ("float32", "bfloat16"):
            two, one = (statistics.median(times[name, steps, precision]) for name in models)
            near = mean_joint_distance_cm(joints["one pass", steps, precision], joints["two passes", steps, precision])
            print(f"| {steps} | {precision} | {1000 * two:.0f} ms | {1000 * one:.0f} ms | {two / one:.2f} "
                  f"| {near:.1f} cm |")
    scale = mean_joint_distance_cm(joints["two passes", 10, "float32"], joints["two passes", 50, "float32"])
    print(f"\nfor scale: the two-pass 10-step motion (float32) lies {scale:.1f} cm from its 50-step one")


if __name__ == "__main__":
    main()
