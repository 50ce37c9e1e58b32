"""Shared by the real-window scripts (blender_tests/window/check_addon.py, benchmarks/ui_gaps.py):
install the add-on zip into Blender's (throwaway) user configuration, drive steps from a timer in
the running interface, press keys through the X server, take screenshots, and quit with a status.

Run them through scripts/try_addon_window.sh, which starts Xvfb and a Blender window on it."""

import glob
import os
import subprocess
import sys
import time
import traceback

import addon_utils
import bpy
import numpy as np

REPOSITORY = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
OUT = os.environ.get("FLOWMOTION_WINDOW_OUT", os.path.join(REPOSITORY, "build", "window"))


def install_addon():
    """Installs and enables the newest dist/flowmotion_blender-*.zip (make addon) -> the add-on module."""
    zips = sorted(glob.glob(os.path.join(REPOSITORY, "dist", "flowmotion_blender-*.zip")), key=os.path.getmtime)
    if not zips:
        raise SystemExit("no add-on zip in dist/: run `make addon` first")
    bpy.ops.preferences.addon_install(filepath=zips[-1], overwrite=True)
    addon_utils.enable("flowmotion_blender", default_set=True, handle_error=_raise)
    return sys.modules["flowmotion_blender"]


def _raise(error):
    raise error


def view3d_override():
    """The context a click in the 3D Viewport's sidebar has (window, its 3D Viewport area and region)."""
    window = bpy.context.window_manager.windows[0]
    area = next(a for a in window.screen.areas if a.type == "VIEW_3D")
    region = next(r for r in area.regions if r.type == "WINDOW")
    return bpy.context.temp_override(window=window, screen=window.screen, area=area, region=region)


def press(keys: str) -> None:
    """Presses keys (xdotool's names, e.g. Escape, ctrl+z) in the Blender window, as a user would."""
    # Without a window manager the keyboard follows the pointer: it goes over the 3D Viewport first.
    subprocess.run(["xdotool", "mousemove", "600", "500", "key", keys], check=False, capture_output=True, timeout=10)


def screenshot(name: str) -> str:
    os.makedirs(OUT, exist_ok=True)
    path = os.path.join(OUT, name)
    subprocess.run(["import", "-window", "root", path], check=False, capture_output=True, timeout=30)
    return path


STATUS_BAR_ROWS = 26  # the status bar's height at the default interface scale, pixels


def status_bar(name: str) -> np.ndarray:
    """The left half of the window's status bar in the screenshot name -> pixels [rows, width / 2, 4]."""
    image = bpy.data.images.load(os.path.join(OUT, name))
    width, height = image.size
    pixels = np.empty(width * height * 4, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return pixels.reshape(height, width, 4)[:STATUS_BAR_ROWS, :width // 2]  # an image's rows start at the bottom


def run_steps(steps) -> None:
    """Runs the generator steps (each yield: seconds to wait, the interface running meanwhile) from a
    timer, then quits Blender: exit status 0 when it finished, 1 when it raised (the error printed)."""
    started = time.perf_counter()
    press("Escape")  # closes the splash screen of a fresh user configuration

    def tick():
        try:
            wait = next(steps)
        except StopIteration:
            print(f"window session done in {time.perf_counter() - started:.1f} s", flush=True)
            os._exit(0)  # Blender's quit operator asks to save in a window; nothing here is to be kept
        except BaseException:
            traceback.print_exc()
            sys.stdout.flush()
            os._exit(1)
        return max(float(wait), 0.0)

    bpy.app.timers.register(tick, first_interval=1.0, persistent=True)
