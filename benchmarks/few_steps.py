"""Few steps: a reflowed checkpoint (`flowmotion train --reflow-teacher ONE_PASS`) at 1-4 solver steps
against its one-pass teacher at 5 and 10 and the default model's two passes at 10. A 6-second motion
end to end (text to joints), in float32 and bfloat16, interleaved in one run (median of prompts x
repeats), and how far each motion lies from the default model's 10-step one of the same prompt and seed
and from the teacher's (mean joint distance).

    PYTHONPATH=python /usr/bin/python3 benchmarks/few_steps.py --reflowed REFLOWED.pt
        [--one-pass models/flowmotion-one-pass.pt --model models/flowmotion-default.pt --repeats 3 --threads 0]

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
PRECISIONS = ("float32", "bfloat16")
STEPS = {"default": (10,), "one pass": (10, 5), "reflowed": (4, 3, 2, 1)}
PROMPTS = ("a person walks forward", "a person jumps in place", "a person waves with the right hand",
           "a person squats down", "a person walks in a circle")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--reflowed", required=True, help="a checkpoint trained with --reflow-teacher ONE_PASS")
    parser.add_argument("--one-pass", default=os.path.join(REPOSITORY, "models", "flowmotion-one-pass.pt"),
                        help="the reflow's teacher")
    parser.add_argument("--model", default=os.path.join(REPOSITORY, "models", "flowmotion-default.pt"))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=0, help="0: every core")
    args = parser.parse_args()
    flowmotion.runtime.set_threads(args.threads)
    models = {"default": flowmotion.Generator.load(args.model), "one pass": flowmotion.Generator.load(args.one_pass),
              "reflowed": flowmotion.Generator.load(args.reflowed)}
    warnings.simplefilter("ignore")  # the prompts' words are the models'; nothing to report
    runs = [(name, steps, precision) for name, counts in STEPS.items() for steps in counts for precision in PRECISIONS]
    times, joints = time_generations(models, runs, PROMPTS, SECONDS, args.repeats)

    print(f"{SECONDS:g} s motion, text to joints, {len(PROMPTS)} prompts x {args.repeats}, "
          + machine_line(flowmotion.runtime.threads()))
    print("| model | steps | float32 | bfloat16 | joints from the default model's 10 steps "
          "| from the one-pass 10 steps |")
    print("|---|---|---|---|---|---|")
    for name, counts in STEPS.items():
        for steps in counts:
            f32, bf16 = (1000 * statistics.median(times[name, steps, precision]) for precision in PRECISIONS)
            motions = joints[name, steps, "float32"]
            from_default = mean_joint_distance_cm(motions, joints["default", 10, "float32"])
            from_teacher = mean_joint_distance_cm(motions, joints["one pass", 10, "float32"])
            print(f"| {name} | {steps} | {f32:.0f} ms | {bf16:.0f} ms | {from_default:.1f} cm "
                  f"| {from_teacher:.1f} cm |")


if __name__ == "__main__":
    main()
