"""Finding the flowmotion Python package with its compiled module, the default model and the preview's.

The add-on zip carries a copy of the package under vendor/ and the bundled models under models/: the
default model, and the one-pass model distilled from it (`flowmotion train --guidance-teacher`, then
`--reflow-teacher`) that the live preview uses: one network pass a solver step instead of two, and 2
steps instead of 10. A folder set in the add-on
preferences comes first, so a development build can be used in place of the bundled one. Run from the
repository's addon/ folder (development), the bundled models are the repository's models/.
"""

from __future__ import annotations

import importlib
import math
import os
import pickle
import sys
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
BUNDLED = os.path.join(HERE, "vendor")
SKELETON_NAME = "humanml3d"
DEFAULT_MODEL_NAME = "flowmotion-default.pt"
PREVIEW_MODEL_NAME = "flowmotion-one-pass.pt"  # the default model's guidance in one pass, reflowed for few steps
# Where the bundled models are looked for: inside the installed add-on (the zip puts them there), and
# when the add-on runs from the repository's addon/ folder, the repository's models/.
BUNDLED_MODEL_FOLDERS = (os.path.join(HERE, "models"),) + (
    (os.path.join(os.path.dirname(os.path.dirname(HERE)), "models"),)
    if os.path.basename(os.path.dirname(HERE)) == "addon" else ())
DEFAULT_MODEL_PLACES = tuple(os.path.join(folder, DEFAULT_MODEL_NAME) for folder in BUNDLED_MODEL_FOLDERS)
PREVIEW_MODEL_PLACES = tuple(os.path.join(folder, PREVIEW_MODEL_NAME) for folder in BUNDLED_MODEL_FOLDERS)


# Blender links libgomp itself, so OpenMP reads its wait policy when Blender starts, not when the
# flowmotion package sets it. With the default (busy-waiting) policy, two generation threads ran 15
# times slower than one whenever the cores were shared (10 steps: 15.2 s against 0.9 s); with
# OMP_WAIT_POLICY=PASSIVE in Blender's environment, every core is safe to use.
OPENMP_WAITS_PASSIVELY = os.environ.get("OMP_WAIT_POLICY", "").strip().upper() == "PASSIVE"


def automatic_threads(interactive: bool) -> int:
    """The thread count 'automatic' (0) means inside Blender: when OpenMP waits passively, every core
    headless (0) and every core but one with a window, whose interface keeps that one; else 1."""
    if not OPENMP_WAITS_PASSIVELY:
        return 1
    return max(len(os.sched_getaffinity(0)) - 1, 1) if interactive else 0


class FlowMotionUnavailable(RuntimeError):
    """The flowmotion package or its compiled module cannot be loaded (the message says why)."""


class ModelUnavailable(ValueError):
    """No model file is configured and none is bundled, or the model fails to load (the message says why)."""


def _first_file(places) -> str:
    return next((p for p in places if os.path.isfile(p)), "")


def default_model() -> str:
    """The bundled default model ('' when there is none)."""
    return _first_file(DEFAULT_MODEL_PLACES)


def preview_model() -> str:
    """The bundled one-pass model of the live preview ('' when there is none)."""
    return _first_file(PREVIEW_MODEL_PLACES)


def model_file(configured: str = "") -> str:
    """The model to generate with: the configured file, else the default one; ModelUnavailable when
    there is neither."""
    if configured:
        if not os.path.isfile(configured):
            raise ModelUnavailable(f"the model file {configured} does not exist: fix 'Model file' in the "
                                   "FlowMotion add-on preferences, or clear it to use the bundled model")
        return configured
    found = default_model()
    if not found:
        raise ModelUnavailable(
            "no model is available: none is bundled with the add-on (looked for "
            + " and ".join(DEFAULT_MODEL_PLACES) + ") and no 'Model file' is set in the FlowMotion add-on "
            "preferences. Install the add-on zip that carries the default model, or choose a model file.")
    return found


def preview_model_file(configured: str = "") -> str:
    """The model the live preview generates with: the bundled one-pass model while no model file is
    configured (the default model's guidance in one pass: half the network passes a step), else the
    one Generate uses (a model of the user's own previews with itself); ModelUnavailable as model_file."""
    return (not configured and preview_model()) or model_file(configured)


class _CheckpointSizes(pickle.Unpickler):
    """Reads a checkpoint's data.pkl (a LibTorch pickle archive: torch.load's format) with every tensor
    replaced by its element count, so the file's dictionary is seen without loading its weights."""

    def find_class(self, module, name):
        if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
            return lambda _storage, _offset, size, *_rest: math.prod(size)
        if (module, name) == ("torch.jit._pickle", "restore_type_tag"):
            return lambda value, _type_tag: value
        return _Opaque

    def persistent_load(self, _pid):
        return None  # the storages themselves are never read


class _Opaque:
    """Stands for any other class named in the pickle."""

    def __init__(self, *_args, **_kwargs):
        pass


def _read_checkpoint(path: str, read):
    """read(the checkpoint's dictionary, each tensor its element count), read from the file without its
    weights. Raises ModelUnavailable when the file is not a checkpoint of the expected entries."""
    try:
        with zipfile.ZipFile(path) as archive:
            name = next(n for n in archive.namelist() if n.endswith("/data.pkl"))
            with archive.open(name) as handle:
                return read(_CheckpointSizes(handle).load())
    except (OSError, zipfile.BadZipFile, StopIteration, pickle.UnpicklingError, KeyError, TypeError,
            AttributeError) as error:
        raise ModelUnavailable(f"cannot read the weights of {path}: {error or type(error).__name__}") from error


def parameter_count(path: str) -> int:
    """Number of weights in a checkpoint's generator network (its "network" entry; the text encoder
    not counted), read from the file. Raises ModelUnavailable when the file is not a checkpoint."""
    return _read_checkpoint(path, lambda root: int(sum(root["network"].values())))


def preview_model_problems(path: str) -> list:
    """What keeps a checkpoint from being the live preview's model, read from the file (empty: nothing):
    its network must take the guidance scale (one pass a step), and it must estimate durations from
    text, as the panel's "Duration from prompt" asks. ModelUnavailable when the file is not a checkpoint."""
    def problems(root) -> list:
        found = []
        if not root["config"]["network"].get("guidance_input", 0):
            found.append("it guides in two passes a step (distil it with `flowmotion train --guidance-teacher`)")
        if "length_estimator" not in root:
            found.append("it has no length estimator (add one with `flowmotion fit-lengths`)")
        return found

    return _read_checkpoint(path, problems)


def load_generator(path: str, configured_folder: str = ""):
    """flowmotion.Generator.load(path), with a load failure as ModelUnavailable saying why."""
    generator = generator_class(configured_folder)
    try:
        return generator.load(path)
    except (OSError, ValueError, RuntimeError) as error:
        raise ModelUnavailable(f"the model {path} failed to load: {error}") from error


def import_flowmotion(configured_folder: str = ""):
    """-> the flowmotion module. configured_folder: a folder holding flowmotion/ (with _native*.so)."""
    if "flowmotion" in sys.modules:
        return sys.modules["flowmotion"]
    searched = [f for f in (configured_folder, BUNDLED) if f]
    for folder in searched:
        if os.path.isdir(os.path.join(folder, "flowmotion")):
            if folder not in sys.path:
                sys.path.insert(0, folder)
            break
    try:
        return importlib.import_module("flowmotion")
    except ImportError as error:
        where = ", ".join(searched) if searched else "nowhere"
        raise FlowMotionUnavailable(
            f"FlowMotion's engine could not be loaded ({error}); looked in {where} and on Python's path. "
            "Install the add-on from the zip that `make addon` builds (it carries the engine), or set "
            "'Engine folder' in the add-on preferences to a folder holding flowmotion/ with its "
            "compiled _native module.") from error


def source_skeleton(configured_folder: str = ""):
    """The generator's skeleton (joint names, parents, target offsets), from the core's tables."""
    import_flowmotion(configured_folder)
    return importlib.import_module("flowmotion.skeletons").get(SKELETON_NAME)


def cancel_token(configured_folder: str = ""):
    """A fresh flowmotion.CancelToken, for stopping a generation from another thread."""
    return import_flowmotion(configured_folder).CancelToken()


def generator_class(configured_folder: str = ""):
    """flowmotion.Generator, or FlowMotionUnavailable saying that this build has none."""
    flowmotion = import_flowmotion(configured_folder)
    generator = getattr(flowmotion, "Generator", None)
    if generator is None:
        raise FlowMotionUnavailable(
            f"no generator is available: the flowmotion package loaded from "
            f"{os.path.dirname(flowmotion.__file__)} (version {flowmotion.__version__}) has no "
            "Generator. Retargeting and the preview skeleton work; generation needs a newer build.")
    return generator
