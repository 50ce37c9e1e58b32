"""The add-on's live preview against Draft: a 6-second motion generated at the preview's solver steps
and at Draft's, interleaved in one run on the default model, timed (median of prompts x repeats) and
compared (the mean distance between the joints of the two motions of the same prompt and seed, and
Draft's to Standard's for scale).

    blender -b --factory-startup --python benchmarks/preview_speed.py [-- --repeats 3 --model m.pt --threads 0]

Start Blender with OMP_WAIT_POLICY=PASSIVE (the add-on's README says why). Figures depend on what else
runs on the machine: say so when it is shared.
"""

import argparse
import os
import statistics
import sys
import time
import warnings

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(REPOSITORY, folder) for folder in ("addon", "python", "benchmarks")]

import flowmotion  # noqa: E402
from flowmotion_blender import preview_schedule, properties  # noqa: E402
from benchmark_support import machine_line, mean_joint_distance_cm  # noqa: E402

SECONDS = 6.0
PROMPTS = ("a person walks forward", "a person jumps in place", "a person waves with the right hand",
           "a person squats down", "a person walks in a circle")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--model", default=os.path.join(REPOSITORY, "models", "flowmotion-default.pt"))
    parser.add_argument("--threads", type=int, default=0, help="0: every core")
    args = parser.parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
    flowmotion.runtime.set_threads(args.threads)
    generator = flowmotion.Generator.load(args.model)
    presets = {"preview": preview_schedule.PREVIEW_STEPS, "draft": properties.QUALITY_PRESETS["DRAFT"][0],
               "standard": properties.QUALITY_PRESETS["STANDARD"][0]}
    warnings.simplefilter("ignore")  # the prompts' words are the model's; nothing to report
    generator.generate([PROMPTS[0]], seconds=SECONDS, steps=1, seed=0)  # the first call's set-up
    times = {name: [] for name in presets}
    joints = {name: [] for name in presets}
    for repeat in range(args.repeats):
        for seed, prompt in enumerate(PROMPTS):
            for name, steps in presets.items():
                started = time.perf_counter()
                motion = generator.generate([prompt], seconds=SECONDS, steps=steps, seed=seed)[0]
                times[name].append(time.perf_counter() - started)
                if repeat == 0:
                    joints[name].append(motion.joints)

    threads = flowmotion.runtime.threads()
    print(f"{SECONDS:g} s motion, {len(PROMPTS)} prompts x {args.repeats}, " + machine_line(threads))
    print("| preset | steps | median | vs Draft | mean joint distance to Draft's motion |")
    print("|---|---|---|---|---|")
    draft = statistics.median(times["draft"])
    for name, steps in presets.items():
        median = statistics.median(times[name])
        near = mean_joint_distance_cm(joints[name], joints["draft"])
        print(f"| {name} | {steps} | {1000 * median:.0f} ms | {median / draft:.2f} | {near:.1f} cm |")


main()
