"""The network's arithmetic the add-on generates in: bfloat16 where flowmotion.runtime says the CPU
computes it natively, float32 where it would be emulated, for Generate at every quality preset, the
live preview and batch runs alike, and the panel's note of it."""

import bpy
import pytest

from addon_support import addon, addon_zip, installed, skeleton, tiny_checkpoint  # noqa: F401  (fixtures)
from test_addon_preview import Clock, preview  # noqa: F401  (preview is a fixture)
from test_addon_retarget import add_rig

ARITHMETIC = {True: "bfloat16", False: "float32"}


@pytest.fixture(params=[True, False], ids=["native", "emulated"])
def native(request, addon, monkeypatch):
    """Whether the runtime says bfloat16 is native here (patched both ways), the add-on's cached answer
    dropped before and after."""
    import flowmotion

    monkeypatch.setattr(flowmotion.runtime, "native_bfloat16", lambda: request.param)
    addon.properties.network_precision.cache_clear()
    yield request.param
    addon.properties.network_precision.cache_clear()


@pytest.fixture
def precisions(monkeypatch):
    """The precision of every flowmotion.Generator.generate call (generate_timeline's included)."""
    import flowmotion

    seen, generate = [], flowmotion.Generator.generate

    def recorded(self, *arguments, **options):
        seen.append(options.get("precision"))
        return generate(self, *arguments, **options)

    monkeypatch.setattr(flowmotion.Generator, "generate", recorded)
    return seen


@pytest.mark.parametrize("quality", ["DRAFT", "STANDARD", "PAPER"])
def test_generate_uses_the_cpus_arithmetic_at_every_quality(addon, skeleton, native, precisions, quality):
    add_rig("preview", skeleton)
    addon.preferences.get().model_path = ""
    assert bpy.ops.flowmotion.generate(prompt="a person walks forward", seconds=1.0, auto_duration=False,
                                       quality=quality) == {"FINISHED"}
    assert precisions and set(precisions) == {ARITHMETIC[native]}


def test_a_timeline_uses_the_cpus_arithmetic(addon, skeleton, native, precisions):
    armature, _ = add_rig("preview", skeleton)
    addon.api.generate_timeline(armature, [("a person walks forward", 1.0), ("a person waves", 1.0)],
                                quality="DRAFT")
    assert precisions and set(precisions) == {ARITHMETIC[native]}


def test_the_live_preview_uses_the_cpus_arithmetic(preview, native, precisions):
    bpy.context.scene.flowmotion.prompt = "a person jumps"
    job = Clock(preview).rest()
    assert job.request.precision == ARITHMETIC[native]
    assert precisions == [ARITHMETIC[native]]


def test_batch_runs_use_the_cpus_arithmetic(addon, skeleton, native, precisions, tiny_checkpoint, tmp_path):
    import flowmotion
    from flowmotion_blender import batch

    armature, _ = add_rig("preview", skeleton)
    prompts = tmp_path / "prompts.txt"
    prompts.write_text("a person walks forward | 1 | 5\na person turns around | 1\n")
    batch.run(batch.read_prompts(str(prompts)), armature.name, str(tmp_path / "out"),
              generator=flowmotion.Generator.load(tiny_checkpoint), quality="DRAFT", save=False)
    assert precisions == [ARITHMETIC[native]] * 2


def test_the_panel_notes_the_arithmetic(addon, native):
    label = addon.panel.arithmetic_label()
    assert label.startswith(f"Arithmetic: {ARITHMETIC[native]}")
    assert ("native" in label) == native


def test_drawing_the_panel_never_loads_the_engine(addon, monkeypatch):
    # The first load must come from the preferences' engine folder, so the note waits for it.
    import sys

    monkeypatch.delitem(sys.modules, "flowmotion")
    assert addon.panel.arithmetic_label() == ""
    assert "flowmotion" not in sys.modules
