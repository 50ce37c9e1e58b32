"""Generation through the add-on with a real (tiny, freshly trained) model: the operator end to end on
each kind of rig, variations, undo, cancel, the time estimate, "Test installation" and the reports of
what can go wrong."""

import os
import threading

import bpy
import numpy as np
import pytest

import addon_support
from addon_support import addon, addon_zip, installed, skeleton, tiny_checkpoint  # noqa: F401  (fixtures)
from test_addon_retarget import add_rig, expect_curves

SECONDS = 1.0
SCENE_FPS = 24


@pytest.fixture
def settings(addon):
    """Panel settings for a quick generation at 24 fps (the bundled model is the tiny one)."""
    settings = bpy.context.scene.flowmotion
    settings.seconds, settings.quality, settings.seed = SECONDS, "DRAFT", 3
    settings.auto_duration = False
    bpy.context.scene.render.fps, bpy.context.scene.render.fps_base = SCENE_FPS, 1.0
    addon.preferences.get().model_path = ""
    return settings


def generated_frames():
    return addon_support.expected_frames(int(SECONDS * addon_support.SOURCE_FPS), SCENE_FPS)


@pytest.mark.parametrize("kind", ["basic_human", "human", "mixamo", "preview"])
def test_generate_puts_a_new_action_on_each_kind_of_rig(addon, settings, skeleton, kind):
    armature, root = add_rig(kind, skeleton)
    settings.start_frame = 10
    assert bpy.ops.flowmotion.generate(prompt="a person walks forward") == {"FINISHED"}
    action = armature.animation_data.action
    assert action is not None and len(bpy.data.actions) == 1
    assert tuple(action.frame_range) == (10.0, 10.0 + generated_frames() - 1)
    mapping = addon.api.retarget_onto(armature, np.zeros((2, 22, 3)), skeleton=skeleton).mapping
    expect_curves(action, mapping, root, generated_frames())
    values = np.array([k.co[1] for c in action.fcurves for k in c.keyframe_points])
    assert np.all(np.isfinite(values))
    # The list counts the action's frames, at the scene's rate.
    assert [(v.seed, v.frames) for v in settings.variation_list] == [(3, generated_frames())]


def test_invoking_headless_runs_in_place(addon, settings, skeleton):
    add_rig("preview", skeleton)
    # blender -b has no window to run the modal operator in: invoking it generates there and then.
    assert bpy.ops.flowmotion.generate("INVOKE_DEFAULT", prompt="a person jumps") == {"FINISHED"}
    assert len(bpy.data.actions) == 1


def test_variations_are_listed_with_their_seeds_and_picking_one_applies_it(addon, settings, skeleton):
    armature, _ = add_rig("preview", skeleton)
    settings.variations, settings.seed = 3, 40
    assert bpy.ops.flowmotion.generate(prompt="a person waves") == {"FINISHED"}
    assert [v.seed for v in settings.variation_list] == [40, 41, 42]
    first = armature.animation_data.action
    assert first.name.endswith("[seed 40]")
    assert bpy.ops.flowmotion.apply_variation(index=2) == {"FINISHED"}
    third = armature.animation_data.action
    assert third != first and third.name.endswith("[seed 42]") and settings.variation_index == 2
    motions = addon.jobs.LAST_MOTIONS[bpy.context.scene.name]
    assert [m.seed for m in motions] == [40, 41, 42]
    assert not np.allclose(motions[0].joints, motions[2].joints)


def test_generation_is_one_undo_step(addon, settings, skeleton):
    armature, _ = add_rig("human", skeleton)
    name = armature.name
    bpy.ops.ed.undo_push(message="before generating")
    assert "UNDO" in bpy.types.FLOWMOTION_OT_generate.bl_options
    assert bpy.ops.flowmotion.generate(prompt="a person walks forward") == {"FINISHED"}
    # Headless Blender pushes no undo step after an operator (the interface does, once per operator
    # with UNDO in bl_options); the step is pushed here as the interface would.
    bpy.ops.ed.undo_push(message="Generate")
    assert len(bpy.data.actions) == 1 and len(bpy.context.scene.flowmotion.variation_list) == 1
    bpy.ops.ed.undo()  # one step back; the undo reloads the data, so earlier Python references are gone
    armature = bpy.data.objects[name]
    assert armature.animation_data is None or armature.animation_data.action is None
    assert len(bpy.data.actions) == 0 and len(bpy.context.scene.flowmotion.variation_list) == 0


def test_cancelling_a_running_generation_leaves_no_action(addon, settings, skeleton, tiny_checkpoint):
    import flowmotion

    armature, _ = add_rig("preview", skeleton)
    generator = flowmotion.Generator.load(tiny_checkpoint)
    request = addon.jobs.GenerationRequest(prompt="a person walks", seconds=9.0, seed=0, variations=8,
                                           guidance=2.5, steps=100000, solver="euler")
    seen = threading.Event()
    job = addon.jobs.GenerationJob(generator, request, flowmotion.CancelToken())
    reporting = job._progress  # the worker's progress callback, watched here to know it is under way

    def progress(done, total):
        reporting(done, total)
        seen.set()

    job._progress = progress
    job.start()
    assert seen.wait(60.0)
    assert 0.0 < job.progress() < 0.01 and not job.done
    assert job.status_line().startswith("FlowMotion: generating, step ") and "Esc to cancel" in job.status_line()
    job.cancel()  # what Esc and the Cancel button do
    job.wait(60.0)
    assert job.done and job.cancelled
    with pytest.raises(RuntimeError, match="cancelled"):
        job.result()
    assert len(bpy.data.actions) == 0 and armature.animation_data is None


def tiny_network_parameters():
    """The tiny network's weights by hand, from its layers (native/src/model/network.cpp): input, text
    and output projections, a two-layer time MLP, and per encoder layer PyTorch's TransformerEncoderLayer
    (attention in and out projections, two feed-forward linears, two layer norms)."""
    sizes = addon_support.TINY_NETWORK
    d, f, motion, text = sizes["width"], sizes["feedforward"], 263, sizes["text_embedding"]
    linear = lambda inputs, outputs: inputs * outputs + outputs  # noqa: E731
    layer = linear(d, 3 * d) + linear(d, d) + linear(d, f) + linear(f, d) + 2 * 2 * d
    return linear(motion, d) + linear(text, d) + 2 * linear(d, d) + sizes["layers"] * layer + linear(d, motion)


def test_test_installation_reports_engine_blas_model_and_expected_times(addon, settings, tiny_checkpoint):
    from flowmotion_blender import panel

    assert panel.expected_time_label(settings).endswith("(time: run Test installation)")  # none measured yet
    lines = addon.preferences.installation_report(addon.preferences.get())
    text = "\n".join(lines)
    assert lines[0].startswith("flowmotion ")
    assert "native module: " in text and "_native" in text
    assert "BLAS: openblas" in text
    bundled = os.path.join(os.path.dirname(addon.__file__), "models", "flowmotion-default.pt")
    assert f"model: {bundled} ({tiny_network_parameters():,} parameters" in text
    assert "expected time of a 4-second motion: Draft " in text
    label = panel.expected_time_label(settings)
    assert label.startswith("~") and label.endswith(" s (10 steps)")
    assert bpy.ops.flowmotion.test_installation() == {"FINISHED"}
    assert len(addon.preferences.measured_runs().runs) == 2
    saved = addon.timings.Timings.load(addon.preferences.timings_path())
    assert [run.seconds for run in saved.runs] == [run.seconds for run in addon.preferences.measured_runs().runs]


def test_the_expected_time_comes_from_the_runs_measured_here(addon, settings, skeleton):
    from flowmotion_blender import panel, timings

    settings.quality, settings.auto_duration, settings.seconds, settings.variations = "DRAFT", False, 4.0, 1
    # A run of this very shape (10 steps, 80 frames) that took 6 s: the estimate is its time.
    addon.preferences.record_run(timings.Run(seconds=6.0, steps=10, motions=1, frames=80, clauses=1))
    assert panel.expected_time_label(settings) == "~6.0 s (10 steps)"
    settings.seconds, settings.variations = 8.0, 2  # twice the frames, twice the motions
    assert panel.expected_time_label(settings) == "~24.0 s (10 steps)"
    # A generation through the operator is recorded too, with its own frames and clauses.
    add_rig("preview", skeleton)
    assert bpy.ops.flowmotion.generate(prompt="a person walks forward, then jumps", seconds=2.0) == {"FINISHED"}
    runs = addon.preferences.measured_runs().runs
    assert len(runs) == 2 and runs[-1].clauses == 2 and runs[-1].frames == 40 and runs[-1].motions == 2


def test_no_model_anywhere_is_a_plain_report(addon, settings, skeleton, monkeypatch, tmp_path):
    add_rig("preview", skeleton)
    monkeypatch.setattr(addon.package, "DEFAULT_MODEL_PLACES", (str(tmp_path / "flowmotion-default.pt"),))
    with pytest.raises(RuntimeError, match="no model is available: none is bundled with the add-on"):
        bpy.ops.flowmotion.generate(prompt="a person waves")
    with pytest.raises(RuntimeError, match="no model is available"):
        bpy.ops.flowmotion.test_installation()
    addon.preferences.get().model_path = str(tmp_path / "missing.pt")
    with pytest.raises(RuntimeError, match="missing.pt does not exist"):
        bpy.ops.flowmotion.generate(prompt="a person waves")
    assert len(bpy.data.actions) == 0


def test_a_model_that_fails_to_load_says_why(addon, settings, skeleton, tmp_path):
    add_rig("preview", skeleton)
    broken = tmp_path / "broken.pt"
    broken.write_bytes(b"not a checkpoint")
    addon.preferences.get().model_path = str(broken)
    with pytest.raises(RuntimeError, match=r"the model .*broken.pt failed to load: .*broken.pt"):
        bpy.ops.flowmotion.generate(prompt="a person waves")
    assert len(bpy.data.actions) == 0


def test_the_generators_warnings_are_kept_for_the_report(addon, tiny_checkpoint):
    import flowmotion

    request = addon.jobs.GenerationRequest(prompt="a person zorbles", seconds=1.0, seed=0, variations=1,
                                           guidance=2.5, steps=2, solver="euler")
    job = addon.jobs.GenerationJob(flowmotion.Generator.load(tiny_checkpoint), request).run()
    assert len(job.result()) == 1
    assert any("'zorbles' unknown" in w for w in job.warnings), job.warnings


def test_the_duration_comes_from_the_prompt_unless_set(addon, settings, skeleton, tiny_checkpoint):
    import flowmotion
    from flowmotion_blender import panel

    add_rig("preview", skeleton)
    prompt = "a person jumps in place three times"
    settings.auto_duration = True
    assert bpy.ops.flowmotion.generate(prompt=prompt) == {"FINISHED"}
    estimated = flowmotion.Generator.load(tiny_checkpoint).estimate_seconds(prompt)[0]
    motion = addon.jobs.LAST_MOTIONS[bpy.context.scene.name][0]
    assert motion.seconds == pytest.approx(estimated) and estimated != SECONDS
    assert panel.expected_time_label(settings).endswith(" steps, per 4 s of motion)")
    settings.auto_duration = False
    assert bpy.ops.flowmotion.generate(prompt=prompt) == {"FINISHED"}
    assert addon.jobs.LAST_MOTIONS[bpy.context.scene.name][0].seconds == SECONDS


def test_composition_and_smoothing_settings_reach_the_generator(addon, settings, skeleton):
    add_rig("preview", skeleton)
    settings.seconds = 2.0  # a second per clause
    prompt = "a person walks, then jumps"
    runs = {}
    for compose, smooth in ((True, True), (False, True), (True, False)):
        settings.compose, settings.smooth = compose, smooth
        assert bpy.ops.flowmotion.generate(prompt=prompt) == {"FINISHED"}
        runs[compose, smooth] = addon.jobs.LAST_MOTIONS[bpy.context.scene.name][0]
    assert runs[True, True].clauses == ("a person walks", "a person jumps")
    assert runs[False, True].clauses == (prompt,)
    assert not np.allclose(runs[True, True].features, runs[True, False].features)
