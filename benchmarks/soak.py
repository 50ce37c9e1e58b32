"""Soak: many generations in one process, with resident memory, threads and Blender data-blocks
sampled along the way, so that a leak shows as growth from the first sample to the last.

    OMP_WAIT_POLICY=PASSIVE PYTHONPATH=python nice /usr/bin/python3 benchmarks/soak.py python [--generations 1000]
    OMP_WAIT_POLICY=PASSIVE nice blender -b --factory-startup --python benchmarks/soak.py -- blender [--generations 200]

python:  flowmotion.Generator.generate, prompts and seeds varying, the model loaded once.
blender: the add-on (built and installed from this checkout as the Blender tests do, the same model
         bundled) generating onto a preview skeleton with bpy.ops.flowmotion.generate; after each
         generation the previous action is removed, as a user discarding a take would, so that every
         action, image or thread left beyond the first sample's is one the add-on leaked.

Both: --steps (Euler steps, default 4) and --seconds (default 1) keep each generation short; the
model defaults to the bundled one. RSS is VmRSS of /proc/self/status, threads its Threads (every OS
thread, OpenMP's included) and Python's threading.active_count(). Prints one row per sample and a
summary of first, last and largest RSS.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_MODEL = os.path.join(REPOSITORY, "models", "flowmotion-default.pt")
PROMPTS = ("a person walks forward", "a person jumps twice", "someone waves with the right hand",
           "a person sits down", "a person kicks with the left leg")


def process_status() -> dict:
    """VmRSS (MB) and Threads of this process."""
    values = {}
    with open("/proc/self/status") as status:
        for line in status:
            key, _, value = line.partition(":")
            if key == "VmRSS":
                values["rss_mb"] = int(value.split()[0]) / 1024
            elif key == "Threads":
                values["threads"] = int(value)
    values["python_threads"] = threading.active_count()
    return values


def python_soak(args, sample):
    sys.path.insert(0, os.path.join(REPOSITORY, "python"))
    import flowmotion

    generator = flowmotion.Generator.load(args.model)
    for i in range(args.generations):
        generator.generate(PROMPTS[i % len(PROMPTS)], seconds=args.seconds, seed=i, steps=args.steps)
        sample(i + 1)


def blender_soak(args, sample):
    import bpy

    sys.path.insert(0, os.path.join(REPOSITORY, "blender_tests"))
    import addon_support

    work = tempfile.mkdtemp(prefix="flowmotion-soak-")
    addon = addon_support.install(addon_support.build_zip(os.path.join(work, "dist"), model=args.model),
                                  os.path.join(work, "scripts"))
    addon.preferences.timings_path = lambda: os.path.join(work, "timings.json")  # not the user's record
    settings = bpy.context.scene.flowmotion
    settings.auto_duration = False
    settings.variations = 1
    assert bpy.ops.flowmotion.create_preview_skeleton() == {"FINISHED"}
    armature = bpy.context.active_object
    steps_by_quality = {name: steps for name, (steps, _solver) in addon.properties.QUALITY_PRESETS.items()}
    settings.quality = min(steps_by_quality, key=lambda name: abs(steps_by_quality[name] - args.steps))
    args.steps = steps_by_quality[settings.quality]  # the add-on's steps come from its quality presets
    previous = None
    for i in range(args.generations):
        settings.seconds, settings.seed = args.seconds, i
        result = bpy.ops.flowmotion.generate(prompt=PROMPTS[i % len(PROMPTS)])
        assert result == {"FINISHED"}, result
        action = armature.animation_data.action
        if previous is not None:
            bpy.data.actions.remove(previous)
        previous = action
        sample(i + 1, actions=len(bpy.data.actions), images=len(bpy.data.images))


def main(argv) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("where", choices=("python", "blender"))
    parser.add_argument("--generations", type=int)
    parser.add_argument("--steps", type=int, default=4)
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--every", type=int, help="generations between samples (default: a tenth of them)")
    parser.add_argument("--model", default=DEFAULT_MODEL)
    args = parser.parse_args(argv)
    if args.generations is None:
        args.generations = 1000 if args.where == "python" else 200
    every = args.every or max(1, args.generations // 10)

    samples = []
    started = time.monotonic()

    def sample(done, **counts):
        if done == 1 or done % every == 0 or done == args.generations:
            row = dict(done=done, seconds=time.monotonic() - started, **process_status(), **counts)
            samples.append(row)
            extra = "".join(f"{row[k]:>9}" for k in counts)
            print(f"{done:>8}{row['seconds']:>10.1f}{row['rss_mb']:>10.1f}{row['threads']:>9}"
                  f"{row['python_threads']:>9}{extra}", flush=True)

    print(f"{args.where}: {args.generations} generations of {args.seconds:g} s, "
          f"model {os.path.relpath(args.model, REPOSITORY)}")
    extra_names = "  actions   images" if args.where == "blender" else ""
    print(f"{'done':>8}{'seconds':>10}{'RSS MB':>10}{'threads':>9}{'py thr':>9}{extra_names}", flush=True)
    (python_soak if args.where == "python" else blender_soak)(args, sample)
    rss = [s["rss_mb"] for s in samples]
    first, last = samples[0], samples[-1]
    print(f"\nRSS MB: first {rss[0]:.1f}, last {rss[-1]:.1f}, max {max(rss):.1f}; "
          f"growth after the first tenth {rss[-1] - samples[min(1, len(samples) - 1)]['rss_mb']:+.1f}; "
          f"threads first {first['threads']}, last {last['threads']}; {args.steps} steps, "
          f"{(last['seconds'] - first['seconds']) / max(1, last['done'] - first['done']):.3f} s a generation")
    return 0


if __name__ == "__main__":
    arguments = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    code = main(arguments)
    if "bpy" in sys.modules:
        sys.stdout.flush()
        os._exit(code)
    sys.exit(code)
