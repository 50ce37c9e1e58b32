"""The live preview: edits preview on the preview skeleton once they rest, a newer edit supersedes the
preview under way, the preview reuses one action and pushes no undo step, turning it off takes it away,
and Generate works while it is on. The timer's work is driven here on a clock of the test's own
(headless Blender runs no timers), and each preview job is waited for on its worker thread."""

import bpy
import pytest

from addon_support import addon, addon_zip, installed, skeleton, tiny_checkpoint  # noqa: F401  (fixtures)
from test_addon_retarget import add_rig


@pytest.fixture
def preview(addon):
    """The live preview switched on (the bundled model is the tiny one), switched off afterwards."""
    settings = bpy.context.scene.flowmotion
    settings.seconds, settings.auto_duration, settings.seed = 1.0, False, 3
    addon.preferences.get().model_path = ""
    state = bpy.context.window_manager.flowmotion_preview
    state.live = True
    yield addon.live_preview
    state.live = False


class Clock:
    """The preview's timer, ticking on a clock of its own."""

    def __init__(self, live):
        self.live, self.now = live, 0.0

    def tick(self, seconds=None):
        self.now += self.live.POLL_SECONDS if seconds is None else seconds
        self.live.update(bpy.context, self.now)
        return self.live.session().schedule.job

    def rest(self):
        """A tick that sees the edits, one past the debounce, then one once the preview started then has
        finished (which shows it) -> that job."""
        from flowmotion_blender import preview_schedule

        self.tick()
        job = self.tick(preview_schedule.DEBOUNCE_SECONDS + self.live.POLL_SECONDS)
        load = self.live.session().load
        if job is None and load is not None:  # the first preview loads the model first
            load.wait(120.0)
            job = self.tick()
        assert job is not None, bpy.context.window_manager.flowmotion_preview.status
        job.wait(120.0)
        assert self.tick() is None
        return job


def shown(live):
    """(the prompt the preview action shows, the object it is on) or None."""
    action = bpy.data.actions.get(live.ACTION_NAME)
    if action is None:
        return None
    users = [o for o in bpy.data.objects if o.animation_data is not None and o.animation_data.action == action]
    return action.get(live.SHOWN_PROMPT), [o.name for o in users]


def test_an_edit_previews_on_the_preview_skeleton_once_it_rests(preview):
    clock = Clock(preview)
    clock.tick()
    bpy.context.scene.flowmotion.prompt = "a person jumps"
    assert clock.tick() is None  # within the debounce: nothing yet
    job = clock.rest()
    assert job.request.prompt == "a person jumps" and job.request.steps == preview.PREVIEW_STEPS
    assert job.status_line().startswith("FlowMotion: preview, step ")
    assert shown(preview) == ("a person jumps", [preview.OBJECT_NAME])
    skeleton = bpy.data.objects[preview.OBJECT_NAME]
    assert skeleton.hide_render and [c.name for c in skeleton.users_collection] == [preview.COLLECTION_NAME]
    assert len(bpy.data.actions[preview.ACTION_NAME].fcurves) > 0
    status = bpy.context.window_manager.flowmotion_preview.status
    assert status.startswith("Preview: ") and f"({preview.PREVIEW_STEPS} steps, one-pass model)" in status
    # What the preview wrote is no edit: ticking on starts nothing.
    for _ in range(5):
        assert clock.tick(1.0) is None


def test_a_newer_edit_supersedes_the_preview_under_way(preview, monkeypatch):
    clock = Clock(preview)
    settings = bpy.context.scene.flowmotion
    settings.prompt = "a person walks forward"
    monkeypatch.setattr(preview, "PREVIEW_STEPS", 100000)  # the first preview runs until superseded
    clock.tick()
    first = clock.tick(1.0)
    assert first is not None and not first.done
    monkeypatch.undo()
    settings.prompt = "a person waves"
    clock.tick()  # the edit is seen: the running preview is cancelled
    first.wait(60.0)
    assert first.cancelled
    assert clock.tick() is None  # and the newer edit waits for the debounce
    second = clock.rest()
    assert second.request.prompt == "a person waves" and not second.cancelled
    assert shown(preview) == ("a person waves", [preview.OBJECT_NAME])


def test_previews_reuse_one_action_and_push_no_undo_step(preview):
    clock = Clock(preview)
    settings = bpy.context.scene.flowmotion
    settings.seed = 1
    bpy.ops.ed.undo_push(message="seed 1")
    settings.seed = 2
    bpy.ops.ed.undo_push(message="seed 2")
    for prompt in ("a person jumps", "a person kicks", "a person sits down"):
        settings.prompt = prompt
        clock.rest()
        assert len(bpy.data.actions) == 1 and shown(preview)[0] == prompt
    settings.seconds = 2.0
    clock.rest()
    assert len(bpy.data.actions) == 1
    # The previews pushed nothing: one step back is the step before the last one pushed here.
    bpy.ops.ed.undo()
    assert bpy.context.scene.flowmotion.seed == 1


def test_turning_the_preview_off_takes_it_away(preview):
    clock = Clock(preview)
    bpy.context.scene.flowmotion.prompt = "a person jumps"
    clock.rest()
    assert shown(preview) is not None
    bpy.context.window_manager.flowmotion_preview.live = False
    assert preview.OBJECT_NAME not in bpy.data.objects and preview.ACTION_NAME not in bpy.data.actions
    assert preview.COLLECTION_NAME not in bpy.data.collections and len(bpy.data.armatures) == 0
    assert not bpy.app.timers.is_registered(preview.tick)


def test_a_bad_prompt_is_said_once_in_the_status(preview):
    clock = Clock(preview)
    bpy.context.scene.flowmotion.prompt = "   "
    clock.tick()
    assert clock.tick(1.0) is None
    status = bpy.context.window_manager.flowmotion_preview.status
    assert status.startswith("Preview: the prompt is empty")
    assert clock.tick(1.0) is None and shown(preview) is None  # not tried again until the next edit


def test_generate_works_while_the_preview_is_on_and_the_rig_gets_its_own_action_back(preview, skeleton):
    rig, _ = add_rig("mixamo", skeleton)
    clock = Clock(preview)
    state = bpy.context.window_manager.flowmotion_preview
    state.on_rig = True
    bpy.context.scene.flowmotion.prompt = "a person jumps"
    clock.rest()
    assert shown(preview) == ("a person jumps", [rig.name])
    assert bpy.ops.flowmotion.generate() == {"FINISHED"}
    take = rig.animation_data.action
    assert take.name.startswith("a person jumps [seed 3]") and len(bpy.data.actions) == 2
    assert clock.tick(1.0) is None  # the take is no edit: the preview waits for the next one
    bpy.context.scene.flowmotion.seed = 4
    clock.rest()
    assert shown(preview) == ("a person jumps", [rig.name])
    state.live = False  # the rig gets its take back
    assert rig.animation_data.action == take and preview.ACTION_NAME not in bpy.data.actions


def test_moving_a_point_of_the_path_previews_the_directed_motion_again(preview, skeleton):
    rig, _ = add_rig("mixamo", skeleton)
    bpy.ops.curve.primitive_bezier_curve_add(location=(0.0, 0.0, 0.0))
    curve = bpy.context.active_object
    bpy.context.view_layer.objects.active = rig
    settings = bpy.context.scene.flowmotion
    settings.target, settings.path_object, settings.prompt = rig, curve, "a person walks"
    clock = Clock(preview)
    first = clock.rest()
    assert "path" in first.request.options and shown(preview) == ("a person walks", [preview.OBJECT_NAME])
    assert clock.tick(1.0) is None
    curve.data.splines[0].bezier_points[1].co.x += 0.5
    second = clock.rest()
    assert second is not first and not second.cancelled
    assert not (first.request.options["path"] == second.request.options["path"]).all()


def test_without_a_model_file_the_preview_uses_the_bundled_one_pass_model_and_generate_the_default(
        preview, skeleton, addon):
    rig, _ = add_rig("mixamo", skeleton)
    clock = Clock(preview)
    bpy.context.scene.flowmotion.prompt = "a person jumps"
    first = clock.rest()
    here = addon.package.HERE
    assert first.generator.guides_in_one_pass
    assert first.generator.path == addon.package.preview_model() == f"{here}/models/flowmotion-one-pass.pt"
    assert addon.preferences.measured_runs().runs == []  # another model's time is no estimate of Generate's
    assert bpy.ops.flowmotion.generate() == {"FINISHED"}
    prefs = addon.preferences.get()
    generate = addon.preferences.loaded_generator(prefs)
    assert generate.path == f"{here}/models/flowmotion-default.pt" and not generate.guides_in_one_pass
    assert len(addon.preferences.measured_runs().runs) == 1
    # Both stay loaded: the next preview loads nothing and reuses its model.
    assert addon.preferences.loaded_generator(prefs, preview=True) is first.generator
    bpy.context.scene.flowmotion.seed = 4
    second = clock.rest()
    assert preview.session().load is None and second.generator is first.generator


def test_with_a_model_file_the_preview_uses_that_file(preview, addon, tiny_checkpoint):
    prefs = addon.preferences.get()
    prefs.model_path = tiny_checkpoint
    try:
        bpy.context.scene.flowmotion.prompt = "a person jumps"
        job = Clock(preview).rest()
        assert job.generator.path == tiny_checkpoint and not job.generator.guides_in_one_pass
        assert addon.preferences.loaded_generator(prefs) is job.generator
        status = bpy.context.window_manager.flowmotion_preview.status
        assert job.request.steps == preview.OWN_MODEL_PREVIEW_STEPS != preview.PREVIEW_STEPS
        assert f"({preview.OWN_MODEL_PREVIEW_STEPS} steps)" in status and "one-pass" not in status
        assert len(addon.preferences.measured_runs().runs) == 1
    finally:
        prefs.model_path = ""
