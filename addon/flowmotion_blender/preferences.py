"""Add-on preferences: model file, threads, engine folder, and a "Test installation" report."""

from __future__ import annotations

import os
import time
import warnings

import bpy

from . import package, properties, timings

ADDON_ID = __package__
# "Test installation" times a generation this long, with this many steps (after a one-step warm-up
# that pays the first call's set-up), for the panel's estimates.
PROBE_SECONDS, PROBE_STEPS = 2.0, 4
PROBE_PROMPT = "a person walks forward"


def get(context=None) -> "FlowMotionPreferences":
    context = context or bpy.context
    return context.preferences.addons[ADDON_ID].preferences


def engine_folder(prefs) -> str:
    return bpy.path.abspath(prefs.engine_folder) if prefs.engine_folder else ""


def _configured_model(prefs) -> str:
    return bpy.path.abspath(prefs.model_path) if prefs.model_path else ""


def model_path(prefs) -> str:
    """The model to use (the configured file, else the bundled one); package.ModelUnavailable if none."""
    return package.model_file(_configured_model(prefs))


def preview_model_path(prefs) -> str:
    """The model the live preview uses (package.preview_model_file: the bundled one-pass model while no
    file is configured, else model_path's)."""
    return package.preview_model_file(_configured_model(prefs))


# The loaded generators, kept while their files are unchanged: Generate's and the preview's (the same
# one when the preview uses Generate's model), so that neither click nor preview waits for a load again.
_LOADED = {}


def thread_count(prefs) -> int:
    """The configured thread count for generation (0: every core), 'automatic' resolved for this Blender."""
    return prefs.threads or package.automatic_threads(interactive=not bpy.app.background)


def _file_key(path: str) -> tuple:
    stat = os.stat(path)
    return (os.path.abspath(path), stat.st_mtime_ns, stat.st_size)


def model_key(prefs, preview: bool = False) -> tuple:
    """What identifies the content of the model file in use (the preview's with preview): (its path,
    its time and size)."""
    return _file_key(preview_model_path(prefs) if preview else model_path(prefs))


def loaded_generator(prefs, preview: bool = False):
    """The configured generator (the preview's with preview) when it is already loaded (nothing to wait
    for), else None."""
    return _LOADED.get(model_key(prefs, preview))


def generator_loader(prefs, preview: bool = False):
    """A function that loads the configured generator (the preview's with preview) and keeps it, with
    the other one in use (callable from a worker thread: it reads no Blender data)."""
    folder = engine_folder(prefs)
    in_use = (model_key(prefs), model_key(prefs, preview=True))
    key = in_use[preview]

    def load():
        generator = _LOADED.get(key)
        if generator is None:
            generator = package.load_generator(key[0], folder)
            for stale in set(_LOADED) - set(in_use):
                _LOADED.pop(stale, None)  # another thread's load may drop it too
            _LOADED[key] = generator
        return generator

    return load


def load_generator(prefs):
    """The configured generator with the configured thread count on this thread (loaded once per model file)."""
    package.import_flowmotion(engine_folder(prefs)).runtime.set_threads(thread_count(prefs))
    return generator_loader(prefs)()


# This machine's measured runs, in Blender's user configuration (kept across sessions and add-on updates).
TIMINGS_FILE = "flowmotion_timings.json"
_TIMINGS = {}


def timings_path() -> str:
    return os.path.join(bpy.utils.user_resource("CONFIG"), TIMINGS_FILE)


def measured_runs() -> timings.Timings:
    """The record of runs measured on this machine (read once per file)."""
    path = timings_path()
    if _TIMINGS.get("path") != path:
        _TIMINGS.update(path=path, record=timings.Timings.load(path))
    return _TIMINGS["record"]


def record_run(run: timings.Run) -> None:
    """Adds a measured run to the record and keeps it on disk (an unwritable file only loses the record)."""
    record = measured_runs()
    record.add(run)
    try:
        record.save(_TIMINGS["path"])
    except OSError as error:
        print(f"FlowMotion: run times not kept ({error})")


def installation_report(prefs) -> list:
    """Lines saying what is loaded: the engine and its compiled module, BLAS, threads, the model and its
    size, and what a generation costs on this machine (which also seeds the panel's time estimates)."""
    flowmotion = package.import_flowmotion(engine_folder(prefs))
    lines = [f"flowmotion {flowmotion.__version__} from {os.path.dirname(flowmotion.__file__)}",
             f"native module: {flowmotion.runtime._native.__file__} (LibTorch {flowmotion.runtime.torch_version()})"]
    blas = flowmotion.runtime.loaded_blas()
    lines.append(f"BLAS: {blas['kind']} ({blas['library']})")
    generator = load_generator(prefs)
    lines.append(f"threads: {flowmotion.runtime.threads()}")
    lines.append(f"model: {generator.path} ({package.parameter_count(generator.path):,} parameters, "
                 f"{generator.skeleton} skeleton, {generator.fps:g} frames a second)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the probe's words need not be in the model's vocabulary
        generator.generate([PROBE_PROMPT], seconds=PROBE_SECONDS, steps=1)
        started = time.perf_counter()
        generator.generate([PROBE_PROMPT], seconds=PROBE_SECONDS, steps=PROBE_STEPS)
    frames = round(PROBE_SECONDS * generator.fps)
    record_run(timings.Run(seconds=time.perf_counter() - started, steps=PROBE_STEPS, motions=1, frames=frames,
                           clauses=1))
    frames = round(properties.ESTIMATE_SECONDS * generator.fps)
    runs = measured_runs()
    estimates = ", ".join(f"{name.title()} {runs.estimate(steps=steps, motions=1, frames=frames, clauses=1):.1f} s"
                          for name, (steps, _) in properties.QUALITY_PRESETS.items())
    lines.append(f"expected time of a {properties.ESTIMATE_SECONDS:g}-second motion: {estimates} (from "
                 f"{len(measured_runs().runs)} runs measured here)")
    return lines


class FLOWMOTION_OT_test_installation(bpy.types.Operator):
    bl_idname = "flowmotion.test_installation"
    bl_label = "Test installation"
    bl_description = "Load the engine and the model, and report what is in use and how fast it generates"

    def execute(self, context):
        from . import operators  # imports this module

        try:
            lines = installation_report(get(context))
        except Exception as error:  # any failure is the user's answer here, in plain words
            operators.report_error(self, error)
            return {"CANCELLED"}
        for line in lines:
            self.report({"INFO"}, line)
        return {"FINISHED"}


class FlowMotionPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_ID

    model_path: bpy.props.StringProperty(
        name="Model file", subtype="FILE_PATH",
        description="Generator checkpoint; empty uses the model bundled with the add-on")
    threads: bpy.props.IntProperty(name="Threads", default=0, min=0, max=256,
                                   description="CPU threads for generation; 0: automatic (when Blender was started "
                                               "with OMP_WAIT_POLICY=PASSIVE, every core but one, which "
                                               "keeps the interface responsive; else 1)")
    engine_folder: bpy.props.StringProperty(
        name="Engine folder", subtype="DIR_PATH",
        description="A folder holding the flowmotion package with its compiled module; empty uses the "
                    "copy bundled with the add-on")

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "model_path")
        if not self.model_path:
            layout.label(text=f"Using: {package.default_model() or 'no bundled model (choose a file)'}")
            if package.preview_model():
                layout.label(text=f"Live preview: {package.preview_model()} (one network pass a step)")
        layout.prop(self, "threads")
        layout.prop(self, "engine_folder")
        layout.operator(FLOWMOTION_OT_test_installation.bl_idname, icon="CHECKMARK")


CLASSES = (FLOWMOTION_OT_test_installation, FlowMotionPreferences)

# Each module registers its own classes (in order) and unregisters them in reverse.
register, unregister = bpy.utils.register_classes_factory(CLASSES)
