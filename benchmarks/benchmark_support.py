"""What the benchmarks that compare generation settings share: timing them interleaved, how far
apart their motions lie, and the line that says what the machine was doing."""

import os
import time

import numpy as np


def mean_joint_distance_cm(firsts, seconds) -> float:
    """Centimetres between the joints of motions paired in order ([F, J, 3] metres each): the mean
    over frames and joints of each pair, averaged over the pairs."""
    return 100.0 * float(np.mean([np.linalg.norm(a - b, axis=-1).mean() for a, b in zip(firsts, seconds, strict=True)]))


def machine_line(threads: int) -> str:
    """'threads N, load average L on C cores': the figures depend on what else ran."""
    return f"threads {threads}, load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"


def time_generations(models: dict, runs: list, prompts, seconds: float, repeats: int):
    """Generates each prompt (seed = its index) at each run (model name, steps, precision) in turn,
    `repeats` times interleaved so that the machine's load falls on every run alike, after one
    untimed call per model and precision (the first call's set-up, bfloat16's weight copy).
    Returns ({run: [seconds of each call]}, {run: [joints of the first repeat's motions]})."""
    for name, _, precision in runs:
        models[name].generate(prompts[0], seconds=seconds, steps=1, precision=precision)
    times = {run: [] for run in runs}
    joints = {run: [] for run in runs}
    for repeat in range(repeats):
        for seed, prompt in enumerate(prompts):
            for run in runs:
                name, steps, precision = run
                started = time.perf_counter()
                motion = models[name].generate(prompt, seconds=seconds, steps=steps, seed=seed, precision=precision)[0]
                positions = motion.joints
                times[run].append(time.perf_counter() - started)
                if repeat == 0:
                    joints[run].append(positions)
    return times, joints
