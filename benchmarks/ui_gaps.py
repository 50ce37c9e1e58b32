"""Main-loop gaps of a real Blender window, idle and while the add-on generates (run it with
`scripts/try_addon_window.sh benchmarks/ui_gaps.py`). A timer asks to run every 10 ms and records
when it does; the gaps between runs are how long the interface could not respond. Generations use
every core (the earlier automatic count) and every core but one (today's automatic count with a
window). Prints a table."""

import os
import sys
import time

import bpy
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "blender_tests", "window"))
import session  # noqa: E402

TICK = 0.01
IDLE_SECONDS = 3.0
RUNS = 3  # generations a thread count
ticks = []


def record():
    ticks.append(time.perf_counter())
    return TICK


def gaps_between(start, end):
    inside = [t for t in ticks if start <= t <= end]
    return np.diff(inside) if len(inside) > 1 else np.zeros(1)


def steps():
    addon = session.install_addon()
    prefs = addon.preferences.get()
    settings = bpy.context.scene.flowmotion
    settings.quality, settings.auto_duration, settings.seconds, settings.variations = "STANDARD", False, 6.0, 2
    with session.view3d_override():
        bpy.ops.flowmotion.create_preview_skeleton()
    bpy.app.timers.register(record, first_interval=TICK, persistent=True)
    state = bpy.context.window_manager.flowmotion_job
    rows = []
    start = time.perf_counter()
    yield IDLE_SECONDS
    rows.append(("idle", gaps_between(start, time.perf_counter()), None))
    cores = len(os.sched_getaffinity(0))
    for label, threads in (("first generation (model loads)", max(cores - 1, 1)),
                           (f"generating, {cores} threads (every core)", cores),
                           (f"generating, {max(cores - 1, 1)} threads (one core left)", max(cores - 1, 1))):
        prefs.threads = threads
        gaps, seconds = [], []
        for _ in range(1 if label.startswith("first") else RUNS):
            began = time.perf_counter()
            with session.view3d_override():
                bpy.ops.flowmotion.generate("INVOKE_DEFAULT")
            while state.running:
                yield 0.05
            gaps.append(gaps_between(began, time.perf_counter()))
            seconds.append(time.perf_counter() - began)
        rows.append((label, np.concatenate(gaps), float(np.mean(seconds))))
    print(f"\nmain-loop gaps (ms; timer asked for every {TICK * 1000:.0f} ms), {cores} cores, "
          f"OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY', '')}")
    print(f"{'condition':44s} {'median':>7s} {'p95':>7s} {'max':>7s} {'> 100 ms':>9s} {'run s':>6s}")
    for label, gaps, seconds in rows:
        ms = gaps * 1000.0
        run = f"{seconds:6.1f}" if seconds is not None else "     -"
        print(f"{label:44s} {np.median(ms):7.1f} {np.percentile(ms, 95):7.1f} {ms.max():7.1f} "
              f"{int(np.sum(ms > 100)):9d} {run}")


session.run_steps(steps())
