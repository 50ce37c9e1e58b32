"""Retargeting and writing a 6-second motion onto Rigify's human metarig, timed stage by stage; and the
whole click on Generate to the finished action (Standard preset, default model), timed.

    blender -b --factory-startup --python benchmarks/retarget_speed.py [-- --repeats 5 --fps 24 --model m.pt
        --clicks 3]

Uses the HumanML3D reference clip (its first 6 seconds) from $FLOWMOTION_REFERENCE_DATA or
../shared/data/humanml3d-ref; the target for the whole (read rig + retarget + write) is under 0.5 s.
Click to action runs bpy.ops.flowmotion.generate (the operator's own path: checks, generation,
retargeting, keyframes) for a 6-second motion with the model given, else the default model
(models/flowmotion-default.pt), else an untrained checkpoint of the `cpu` preset made here (generation
speed does not depend on the weights); the target is under 3 s. Figures depend on what else runs on
the machine: say so when it is shared.
"""

import argparse
import os
import statistics
import sys
import tempfile
import time

import addon_utils
import bpy
import numpy as np

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(REPOSITORY, "addon"), os.path.join(REPOSITORY, "python")]

import flowmotion  # noqa: E402
from flowmotion import skeletons  # noqa: E402
from flowmotion_blender import api, bone_mapping, keyframes, package, properties, retarget  # noqa: E402

SECONDS = 6.0
TARGET_SECONDS = 0.5
CLICK_TARGET_SECONDS = 3.0


def reference_clip(skeleton):
    folder = (os.environ.get("FLOWMOTION_REFERENCE_DATA")
              or os.path.join(REPOSITORY, "..", "shared", "data", "humanml3d-ref"))
    joints_path = os.path.join(folder, "new_joints", "012314.npy")
    if not os.path.exists(joints_path):
        raise SystemExit(f"reference clip not found at {joints_path} (set FLOWMOTION_REFERENCE_DATA)")
    frames = int(SECONDS * retarget.SOURCE_FPS)
    joints = np.load(joints_path)[:frames]
    contacts = np.load(os.path.join(folder, "new_joint_vecs", "012314.npy"))[:frames, skeleton.layout["contacts"]]
    return joints, contacts


def untrained_checkpoint(folder: str) -> str:
    """A `cpu`-preset checkpoint after one training step on a tiny procedural corpus."""
    flowmotion.corpus.synthesize(os.path.join(folder, "corpus"), clips=8, seed=0, threads=1)
    path = os.path.join(folder, "cpu.pt")
    flowmotion.train(os.path.join(folder, "corpus"), path, preset="cpu", steps=1, batch_size=4, text_steps=1)
    return path


def time_retargeting(armature, joints, contacts, fps, repeats):
    """-> ({(foot_lock, stage): [seconds]}, the last result)."""
    skeleton = bone_mapping.SourceSkeleton.of(skeletons.get("humanml3d"))
    rows = {}
    for foot_lock in (False, True):
        for _ in range(repeats):
            times = {}
            start = time.perf_counter()
            rig = keyframes.rig_of(armature)
            _, mapping = bone_mapping.detect_mapping(rig.bone_names, skeleton)
            times["read rig + detect mapping"] = time.perf_counter() - start
            mark = time.perf_counter()
            result = retarget.retarget(joints, skeleton, rig, mapping, fps=fps, contacts=contacts,
                                       foot_lock=foot_lock, orientation=api.armature_orientation(armature))
            times["retarget"] = time.perf_counter() - mark
            mark = time.perf_counter()
            action = keyframes.write_action(armature, result, start_frame=1)
            times["write action"] = time.perf_counter() - mark
            times["total"] = time.perf_counter() - start
            bpy.data.actions.remove(action)
            for stage, seconds in times.items():
                rows.setdefault((foot_lock, stage), []).append(seconds)
    return rows, result


def _raise(error):
    raise error


def time_click_to_action(armature, model, repeats):
    """Seconds of bpy.ops.flowmotion.generate, Standard preset, 6 s, foot lock on: [first, *rest]."""
    addon_utils.enable("flowmotion_blender", default_set=True, handle_error=_raise)
    bpy.context.preferences.addons["flowmotion_blender"].preferences.model_path = model
    settings = bpy.context.scene.flowmotion
    settings.seconds, settings.quality, settings.foot_lock, settings.target = SECONDS, "STANDARD", True, armature
    seconds = []
    for _ in range(repeats):
        start = time.perf_counter()
        assert bpy.ops.flowmotion.generate(prompt="a person walks forward and waves") == {"FINISHED"}
        seconds.append(time.perf_counter() - start)
    return seconds


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--fps", type=int, default=24)
    parser.add_argument("--model", help="checkpoint for click to action (default: the default model)")
    parser.add_argument("--clicks", type=int, default=3, help="clicks on Generate to time (the first loads the model)")
    args = parser.parse_args(argv)
    joints, contacts = reference_clip(skeletons.get("humanml3d"))
    addon_utils.enable("rigify", default_set=True)
    bpy.ops.object.armature_human_metarig_add()
    armature = bpy.context.active_object
    bpy.context.scene.render.fps = args.fps
    rows, result = time_retargeting(armature, joints, contacts, args.fps, args.repeats)
    curves = 4 * len(result.bone_names) + 3
    print(f"\nRetarget + write, {SECONDS:.0f} s motion ({result.frame_count} frames at {args.fps} fps, "
          f"{len(result.bone_names)} bones, {curves} F-curves) onto Rigify's human metarig "
          f"({len(armature.data.bones)} bones); median of {args.repeats}")
    print(f"| {'stage':<28} | {'no foot lock (ms)':>17} | {'foot lock (ms)':>14} |")
    print(f"|{'-' * 30}|{'-' * 19}|{'-' * 16}|")
    for stage in ("read rig + detect mapping", "retarget", "write action", "total"):
        cells = [statistics.median(rows[(lock, stage)]) * 1000 for lock in (False, True)]
        print(f"| {stage:<28} | {cells[0]:>17.1f} | {cells[1]:>14.1f} |")
    worst = max(statistics.median(rows[(lock, 'total')]) for lock in (False, True))
    print(f"target: under {TARGET_SECONDS * 1000:.0f} ms -> {'met' if worst < TARGET_SECONDS else 'NOT met'}")

    with tempfile.TemporaryDirectory() as scratch:
        model, kind = args.model, "given"
        if not model:
            model, kind = package.default_model(), "default"
        if not model:
            model, kind = untrained_checkpoint(scratch), "untrained cpu preset"
        parameters = package.parameter_count(model)
        seconds = time_click_to_action(armature, model, args.clicks)
    print(f"\nClick to action: Generate, Standard preset ({properties.QUALITY_PRESETS['STANDARD'][0]} steps), "
          f"{SECONDS:.0f} s motion, foot lock, "
          f"onto the same metarig; model {model} ({kind}, {parameters:,} parameters), "
          f"{flowmotion.runtime.threads()} threads")
    print(f"first click (loads the model) {seconds[0]:.2f} s; later clicks median "
          f"{statistics.median(seconds[1:] or seconds):.2f} s (of {max(len(seconds) - 1, 1)})")
    print(f"target: under {CLICK_TARGET_SECONDS:.0f} s -> "
          f"{'met' if statistics.median(seconds[1:] or seconds) < CLICK_TARGET_SECONDS else 'NOT met'}")


main()
