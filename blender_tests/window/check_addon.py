"""The add-on in a real Blender window (not part of make test: run it with
`scripts/try_addon_window.sh blender_tests/window/check_addon.py`): the modal Generate with the
model loading in the background, Esc mid-run, the status bar back to its own once a run ends, Ctrl+Z,
save and reopen. Each check prints a line;
screenshots go to build/window/ (FLOWMOTION_WINDOW_OUT)."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import session  # noqa: E402


def check(condition, what):
    print(("PASS " if condition else "FAIL ") + what, flush=True)
    if not condition:
        raise AssertionError(what)


def wait_while_running(state, limit=120.0):
    waited = 0.0
    while state.running and waited < limit:
        yield 0.1
        waited += 0.1


def status_bar_is_idle(idle, name):
    """After a run ends: a timer such as this one runs before the main loop draws, so a screenshot taken
    on the tick that sees the end shows the frame before it; one tick later the status bar is redrawn."""
    session.screenshot(name)
    return np.array_equal(session.status_bar(name), idle)


def steps():
    session.install_addon()
    state = bpy.context.window_manager.flowmotion_job
    settings = bpy.context.scene.flowmotion
    settings.prompt, settings.quality, settings.auto_duration, settings.seconds = \
        "a person walks forward", "PAPER", False, 6.0
    with session.view3d_override():
        bpy.ops.flowmotion.create_preview_skeleton()
        bpy.ops.ed.undo_push(message="set-up")  # a script's operators push no undo step; a click would
    rig_name = bpy.context.view_layer.objects.active.name

    def rig():  # looked up each time: undo and reopening rebuild the data
        return bpy.data.objects[rig_name]
    yield 1.0
    session.screenshot("0_idle.png")
    idle = session.status_bar("0_idle.png")

    # First Generate: the model loads on a worker thread, with its own status; Esc cancels.
    with session.view3d_override():
        check(bpy.ops.flowmotion.generate("INVOKE_DEFAULT") == {"RUNNING_MODAL"}, "Generate runs modal")
    yield 0.05
    loading = state.status
    session.screenshot("1_first_generate.png")
    check(state.running, f"the first Generate is running ({loading!r})")
    waited = 0.0
    while state.running and not state.status.startswith("Generating") and waited < 60.0:
        yield 0.05
        waited += 0.05
    yield 0.3
    session.screenshot("2_generating.png")
    session.press("Escape")
    yield from wait_while_running(state, 30.0)
    check(state.status.startswith("Cancelled"), f"Esc cancels mid-run ({state.status!r})")
    check(rig().animation_data is None or rig().animation_data.action is None, "nothing was changed")
    yield 0.2
    check(status_bar_is_idle(idle, "3_cancelled.png"), "the status bar no longer shows the run once cancelled")

    # Generate to the end, then Ctrl+Z removes the take.
    with session.view3d_override():
        bpy.ops.flowmotion.generate("INVOKE_DEFAULT", quality="DRAFT")
    yield from wait_while_running(state)
    check(state.status.startswith("Done"), f"Generate finishes ({state.status!r})")
    check(rig().animation_data is not None and rig().animation_data.action is not None, "the take is on the rig")
    yield 0.2
    check(status_bar_is_idle(idle, "4_done.png"), "the status bar no longer shows the run once done")
    session.press("ctrl+z")
    yield 1.0
    check(rig().animation_data is None or rig().animation_data.action is None, "Ctrl+Z removes the take")
    session.screenshot("5_undone.png")

    # Two takes, save, reopen: both kept.
    for seed in (1, 2):
        with session.view3d_override():
            bpy.ops.flowmotion.generate("INVOKE_DEFAULT", quality="DRAFT", seed=seed)
        yield from wait_while_running(state)
    takes = sorted(a.name for a in bpy.data.actions)
    path = os.path.join(session.OUT, "takes.blend")
    os.makedirs(session.OUT, exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    yield 1.0
    check(sorted(a.name for a in bpy.data.actions) == takes, f"save and reopen keep the takes {takes}")
    session.screenshot("6_reopened.png")


session.run_steps(steps())
