"""Shared helpers of the add-on's Blender tests: the built zip, installing it, reference motions."""

import importlib.util
import os
import sys
import types

import addon_utils
import bpy
import numpy as np
import pytest

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ADDON_NAME = "flowmotion_blender"
SOURCE_FPS = 20.0


# A network small enough to train in seconds (the sizes python/tests/test_model.py uses).
TINY_NETWORK = dict(width=16, layers=1, heads=2, feedforward=32, text_width=16, text_layers=1, text_heads=2,
                    text_feedforward=32, text_embedding=8, text_max_tokens=8, text_steps=3, text_batch_size=4,
                    threads=1)
TINY_CLIPS, TINY_STEPS = 6, 3


@pytest.fixture(scope="session")
def tiny_checkpoint(tmp_path_factory):
    """A real generator checkpoint, trained once a session for a few steps on a tiny procedural corpus:
    its motions are not good ones, but every part of generation runs for real. Beside it, its guidance
    distilled into one pass (tiny_one_pass), as the bundled preview model is the default model's."""
    import flowmotion

    root = tmp_path_factory.mktemp("tiny_model")
    flowmotion.corpus.synthesize(root / "corpus", clips=TINY_CLIPS, seed=0, threads=1)
    result = flowmotion.train(root / "corpus", root / "tiny.pt", steps=TINY_STEPS, batch_size=4, **TINY_NETWORK)
    assert result["step"] == TINY_STEPS and not result["cancelled"]
    flowmotion.fit_lengths(root / "tiny.pt", root / "corpus")  # as the bundled model has one
    one_pass = tiny_one_pass(str(root / "tiny.pt"))
    result = flowmotion.train(root / "corpus", one_pass, steps=TINY_STEPS, batch_size=4, threads=1,
                              guidance_teacher=root / "tiny.pt")  # it keeps the teacher's length estimator
    assert result["step"] == TINY_STEPS and not result["cancelled"]
    return str(root / "tiny.pt")


def tiny_one_pass(tiny_checkpoint) -> str:
    """The one-pass checkpoint distilled from tiny_checkpoint (the zip's preview model)."""
    return os.path.join(os.path.dirname(tiny_checkpoint), "tiny-one-pass.pt")


@pytest.fixture(scope="session")
def model():
    """The bundled default model, where a measurement needs motion like a person's (the tiny model's
    jumps about from frame to frame)."""
    import flowmotion

    path = os.path.join(REPOSITORY, "models", "flowmotion-default.pt")
    if not os.path.isfile(path):
        pytest.skip(f"the default model is not at {path}")
    return flowmotion.Generator.load(path)


@pytest.fixture(scope="session")
def addon_zip(tmp_path_factory, tiny_checkpoint):
    """The add-on zip, built by the repository's packaging script with the tiny model as its default
    and its one-pass copy as the preview's."""
    return build_zip(tmp_path_factory.mktemp("dist"), model=tiny_checkpoint,
                     preview_model=tiny_one_pass(tiny_checkpoint))


@pytest.fixture(scope="session")
def installed(addon_zip, tmp_path_factory):
    return install(addon_zip, tmp_path_factory.mktemp("scripts"))


@pytest.fixture
def addon(installed, tmp_path, monkeypatch):
    """The enabled add-on module (enabled again should a scene reset have turned it off), keeping the
    run times it measures in the test's own folder (a fresh record each test), not the user's."""
    module = enable()
    monkeypatch.setattr(module.preferences, "timings_path", lambda: str(tmp_path / "timings.json"))
    return module


@pytest.fixture
def skeleton(addon):
    """The generator's skeleton (flowmotion.skeletons.get("humanml3d"))."""
    from flowmotion import skeletons

    return skeletons.get("humanml3d")


def zip_builder():
    """addon/build_zip.py as a module."""
    spec = importlib.util.spec_from_file_location("flowmotion_build_zip",
                                                  os.path.join(REPOSITORY, "addon", "build_zip.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def build_zip(folder, model, preview_model=None):
    """Builds the add-on zip with the repository's packaging script -> its path. preview_model: the
    one-pass model bundled with model (None: the script's own, the repository's)."""
    builder = zip_builder()
    return builder.build(str(folder), model=str(model), preview_model=str(preview_model or builder.PREVIEW_MODEL))


def install(zip_path, scripts_folder):
    """Installs the zip into a private scripts folder (not the user's) and enables it -> the module."""
    prefs = bpy.context.preferences
    prefs.filepaths.script_directory = str(scripts_folder)
    os.makedirs(os.path.join(str(scripts_folder), "addons"), exist_ok=True)
    bpy.utils.refresh_script_paths()
    result = bpy.ops.preferences.addon_install(filepath=str(zip_path), target="PREFS", overwrite=True)
    assert result == {"FINISHED"}, result
    return enable()


def enable():
    addon_utils.enable(ADDON_NAME, default_set=True, handle_error=_raise)
    return sys.modules[ADDON_NAME]


def _raise(error):
    raise error


def enable_rigify():
    addon_utils.enable("rigify", default_set=True, handle_error=_raise)


def reference_motion(reference_data):
    """The reference clip as a generated motion would come: joints [170, 22, 3] and features."""
    joints = np.load(os.path.join(reference_data, "new_joints", "012314.npy")).astype(np.float64)
    features = np.load(os.path.join(reference_data, "new_joint_vecs", "012314.npy"))
    return types.SimpleNamespace(joints=joints, features=features, rotations=None, fps=SOURCE_FPS,
                                 prompt="reference clip 012314", seed=0)


def expected_frames(source_frames, fps):
    return int(np.floor((source_frames - 1) * fps / SOURCE_FPS + 1e-9)) + 1
