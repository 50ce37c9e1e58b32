"""The add-on's live preview against Draft, as the add-on runs them: a 6-second motion generated at
the preview's solver steps with the preview's model (the bundled one-pass model, or --model's when
given, as with a configured model file) and at Draft's and Standard's with the default model, all in
the add-on's arithmetic (bfloat16 where the CPU has it natively), interleaved in one run, timed (median
of prompts x repeats) and compared (the mean distance between the joints of two motions of the same
prompt and seed).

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
from flowmotion_blender import package, preview_schedule, properties  # noqa: E402
from benchmark_support import machine_line, mean_joint_distance_cm  # noqa: E402

SECONDS = 6.0
PROMPTS = ("a person walks forward", "a person jumps in place", "a person waves with the right hand",
           "a person squats down", "a person walks in a circle")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--model", default="", help="a model file, as configured in the add-on's preferences "
                                                    "(default: the bundled models)")
    parser.add_argument("--threads", type=int, default=0, help="0: every core")
    args = parser.parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
    flowmotion.runtime.set_threads(args.threads)
    models = {path: flowmotion.Generator.load(path)
              for path in {package.model_file(args.model), package.preview_model_file(args.model)}}
    precision = properties.network_precision()
    preview_steps = preview_schedule.OWN_MODEL_PREVIEW_STEPS if args.model else preview_schedule.PREVIEW_STEPS
    presets = {"preview": (preview_steps, package.preview_model_file(args.model)),
               "draft": (properties.QUALITY_PRESETS["DRAFT"][0], package.model_file(args.model)),
               "standard": (properties.QUALITY_PRESETS["STANDARD"][0], package.model_file(args.model))}
    warnings.simplefilter("ignore")  # the prompts' words are the model's; nothing to report
    for generator in models.values():  # the first call's set-up, and the bfloat16 copy
        generator.generate([PROMPTS[0]], seconds=SECONDS, steps=1, seed=0, precision=precision)
    times = {name: [] for name in presets}
    joints = {name: [] for name in presets}
    for repeat in range(args.repeats):
        for seed, prompt in enumerate(PROMPTS):
            for name, (steps, path) in presets.items():
                started = time.perf_counter()
                motion = models[path].generate([prompt], seconds=SECONDS, steps=steps, seed=seed,
                                               precision=precision)[0]
                times[name].append(time.perf_counter() - started)
                if repeat == 0:
                    joints[name].append(motion.joints)

    threads = flowmotion.runtime.threads()
    print(f"{SECONDS:g} s motion, {len(PROMPTS)} prompts x {args.repeats}, network in {precision}, "
          + machine_line(threads))
    print("| preset | model | steps | median | vs Draft | mean joint distance to Draft's motion |")
    print("|---|---|---|---|---|---|")
    draft = statistics.median(times["draft"])
    for name, (steps, path) in presets.items():
        median = statistics.median(times[name])
        near = mean_joint_distance_cm(joints[name], joints["draft"])
        print(f"| {name} | {os.path.basename(path)} | {steps} | {1000 * median:.0f} ms | {median / draft:.2f} "
              f"| {near:.1f} cm |")


main()
