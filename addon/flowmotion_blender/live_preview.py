"""Live preview, the Blender side (preview_schedule.py decides when): while the panel's Live preview is
on, a timer (bpy.app.timers) takes a snapshot of what a preview depends on (the settings, the target
rig's place, the path curve's points and, where the directing reads them, the rig's keys or pose), and
once the snapshot rests a preview of it generates on a worker thread (jobs.GenerationJob) at
PREVIEW_STEPS (OWN_MODEL_PREVIEW_STEPS with a model file of the user's own). The motion goes into one
action, ACTION_NAME, on the preview skeleton (OBJECT_NAME, in a collection of its own, not rendered) or
on the target rig when asked. What the preview writes is not in
the snapshot, so it never asks for another preview; nothing here pushes an undo step. Turning the
preview off removes the skeleton, its collection and the action, and gives the rig its own action back.
"""

# No `from __future__ import annotations`: Blender reads the property group's annotations as objects.
import contextlib
import dataclasses
import time
import types

import bpy
import numpy as np
from mathutils import Matrix

from . import api, directing, jobs, keyframes, operators, package, preferences, properties, timings
from .preview_schedule import OWN_MODEL_PREVIEW_STEPS, POLL_SECONDS, PREVIEW_STEPS, PreviewSchedule

COLLECTION_NAME = "FlowMotion preview"
OBJECT_NAME = "FlowMotion preview skeleton"
ACTION_NAME = "FlowMotion preview"
# Custom properties of the preview action while it is on the target rig: the rig, and the action the
# rig had (referenced from here, so that it is kept until it is given back).
ON_RIG, RIG_OWN_ACTION = "flowmotion_preview_rig", "flowmotion_preview_rig_action"
SHOWN_PROMPT = "flowmotion_preview_prompt"  # the preview action's custom property: the prompt it shows
# Settings a preview leaves out: it makes one motion, at its own steps, into its own action.
_UNUSED_SETTINGS = {"variations", "quality", "fit_frame_range", "timeline_strips"}


class _Session:
    """The preview's schedule, the model's first load for it and what the running job was made from."""

    def __init__(self):
        self.schedule = PreviewSchedule()
        self.load = None     # jobs.ModelLoad while the model loads for the first preview
        self.pending = None  # (settings namespace, directing plan or None) of the running job

    def stop_job(self) -> None:
        job = self.schedule.job
        if job is not None:
            job.cancel()
            job.wait()
            self.schedule.take_finished()


_SESSION = _Session()


def session() -> _Session:
    return _SESSION


def reads_rig(values) -> bool:
    """Whether the directing settings read the target rig's own pose or keys (a preview on the rig would
    then read itself back): a start pose or action, an end frame's pose, keys to fill, parts to keep, or
    the rig's facing along a curve."""
    return (values.start_from != "NONE" or values.end_pose == "FRAME" or values.fill_keys or bool(values.keep_parts)
            or (values.path_object is not None and values.path_facing == "KEEP"))


def _comparable(value):
    if isinstance(value, bpy.types.ID):
        return ("ID", value.name)
    if isinstance(value, (set, frozenset)):
        return tuple(sorted(value))
    if isinstance(value, dict):
        return tuple(sorted(value.items()))
    if isinstance(value, bpy.types.bpy_prop_collection):  # the timeline's rows
        return tuple((row.prompt, row.seconds) for row in value)
    return value


def _floats(collection, attribute: str, width: int) -> bytes:
    data = np.empty(len(collection) * width, dtype=np.float32)
    collection.foreach_get(attribute, data)
    return data.tobytes()


def _matrix(matrix) -> tuple:
    return tuple(tuple(row) for row in matrix)


def _curve_snapshot(curve) -> tuple:
    if curve is None:
        return ()
    parts = [_matrix(curve.matrix_world)]
    for spline in curve.data.splines:
        parts += [spline.type, spline.use_cyclic_u, _floats(spline.points, "co", 4)]
        parts += [_floats(spline.bezier_points, name, 3) for name in ("co", "handle_left", "handle_right")]
    return tuple(parts)


def own_action(armature):
    """The armature's own active action: the one set aside while the preview is on it."""
    animation = armature.animation_data
    action = animation.action if animation is not None else None
    if action is not None and action.name == ACTION_NAME:
        return action.get(RIG_OWN_ACTION)
    return action


def _rig_snapshot(armature, read: bool) -> tuple:
    if armature is None:
        return ()
    parts = [armature.name, _matrix(armature.matrix_world)]
    if read:
        action = own_action(armature)
        if action is not None:
            parts.append(action.name)
            for curve in action.fcurves:
                parts += [curve.data_path, curve.array_index, _floats(curve.keyframe_points, "co", 2)]
        else:  # a rig without an action: its pose as posed
            parts.append(_floats(armature.pose.bones, "matrix_basis", 16))
    return tuple(parts)


def preview_settings(context) -> types.SimpleNamespace:
    """The panel's settings as a preview uses them (operators.panel_values; one motion, the preview
    skeleton never the target)."""
    values = operators.panel_values(context)
    if values.armature is not None and values.armature.name == OBJECT_NAME:
        values.armature = None
    values.variations, values.fit_frame_range = 1, False
    return values


def snapshot(context, values) -> tuple:
    """Everything a preview of values depends on, as values compared with ==."""
    scene = context.scene
    settings = tuple((name, _comparable(getattr(values, name))) for name in properties.GENERATE_SETTINGS
                     if name not in _UNUSED_SETTINGS)
    rig = values.armature
    place = tuple(scene.cursor.location) if rig is None else ()
    return (values.prompt, settings, values.mapping_preset, _comparable(values.overrides or {}),
            scene.render.fps, scene.render.fps_base, _curve_snapshot(values.path_object),
            _rig_snapshot(rig, reads_rig(values)), on_rig(context, values), place)


def on_rig(context, values) -> bool:
    """Whether the preview goes on the target rig: asked for, and the directing does not read the rig."""
    return (context.window_manager.flowmotion_preview.on_rig and values.armature is not None
            and not reads_rig(values))


def _window_context(context):
    """A context with a window (a timer's has none; operators such as mode_set need one)."""
    if context.window is not None or not context.window_manager.windows:
        return contextlib.nullcontext()
    window = context.window_manager.windows[0]
    return context.temp_override(window=window, screen=window.screen)


def preview_collection(scene) -> bpy.types.Collection:
    collection = bpy.data.collections.get(COLLECTION_NAME)
    if collection is None:
        collection = bpy.data.collections.new(COLLECTION_NAME)
        collection.hide_render = True
    if collection.name not in scene.collection.children:
        scene.collection.children.link(collection)
    return collection


def preview_skeleton(context) -> bpy.types.Object:
    """The preview skeleton (the generator's own 22 joints), made once: in its own collection, not
    rendered, not selectable; the selection and the active object stay as they were."""
    obj = bpy.data.objects.get(OBJECT_NAME)
    if obj is not None and obj.type == "ARMATURE":
        return obj
    if context.mode != "OBJECT":
        raise RuntimeError("the preview skeleton is added in Object Mode: switch to it once, or preview "
                           "on the target rig")
    collection = preview_collection(context.scene)
    skeleton = package.source_skeleton(preferences.engine_folder(preferences.get(context)))
    with _window_context(context):
        layer = bpy.context.view_layer
        active, selected = layer.objects.active, list(bpy.context.selected_objects)
        obj = keyframes.create_preview_skeleton(bpy.context, skeleton, name=OBJECT_NAME)
        for owner in list(obj.users_collection):
            owner.objects.unlink(obj)
        collection.objects.link(obj)
        obj.select_set(False)
        for other in selected:
            other.select_set(True)
        layer.objects.active = active
    obj.hide_render, obj.hide_select, obj.show_in_front = True, True, True
    return obj


def preview_action() -> bpy.types.Action:
    action = bpy.data.actions.get(ACTION_NAME)
    if action is None:
        action = bpy.data.actions.new(ACTION_NAME)
        action.id_root = "OBJECT"
    return action


def give_rig_back() -> None:
    """The rig the preview is on gets its own action back (none when it had none)."""
    action = bpy.data.actions.get(ACTION_NAME)
    if action is None or ON_RIG not in action:
        return
    rig, own = action[ON_RIG], action.get(RIG_OWN_ACTION)
    if rig is not None and rig.animation_data is not None and rig.animation_data.action == action:
        rig.animation_data.action = own
    del action[ON_RIG]
    if RIG_OWN_ACTION in action:
        del action[RIG_OWN_ACTION]


def _put_action_on(obj, action, rig: bool) -> None:
    animation = obj.animation_data or obj.animation_data_create()
    if rig and animation.action != action:
        give_rig_back()
        action[ON_RIG] = obj
        if animation.action is not None:
            action[RIG_OWN_ACTION] = animation.action
    animation.action = action


def show(context, motion, values, plan) -> bpy.types.Object:
    """Writes a preview motion into the preview action, on the target rig or on the preview skeleton
    (placed on the rig, at its size, else at the 3D cursor) -> the object it is on."""
    skeleton = package.source_skeleton(preferences.engine_folder(preferences.get(context)))
    rig = values.armature
    written = dict(vars(values), result_target="REPLACE", fit_frame_range=False)
    if on_rig(context, values):
        obj = rig
        hidden = bpy.data.objects.get(OBJECT_NAME)
        if hidden is not None:
            hidden.hide_viewport = True
    else:
        give_rig_back()
        obj = preview_skeleton(context)
        obj.hide_viewport = False
        # The skeleton stands where the rig's motion would, at the rig's size: its object is the rig's
        # scaled by the rig-to-body ratio, so that it takes the motion at the body's own scale.
        scale = api.reading_placement(rig, preset=values.mapping_preset, overrides=values.overrides,
                                      skeleton=skeleton)[0] if rig is not None else 1.0
        base = rig.matrix_world if rig is not None else Matrix.Translation(context.scene.cursor.location)
        obj.matrix_world = base @ Matrix.Scale(scale, 4)
        if plan is not None and plan.scale is not None:
            plan = dataclasses.replace(plan, scale=plan.scale / scale, offset=np.asarray(plan.offset) / scale)
        if plan is not None:
            plan = dataclasses.replace(plan, keep_curves=())  # the rig's own curves name the rig's bones
        written.update(mapping_preset="AUTO", overrides=None)
    written["armature"] = obj
    if plan is not None:
        plan = dataclasses.replace(plan, timeline_strips=False, target="REPLACE")
    action = preview_action()
    _put_action_on(obj, action, rig=obj is rig)
    directing.write_take(types.SimpleNamespace(**written), motion, plan, name=ACTION_NAME, scene=context.scene,
                         skeleton=skeleton)
    action.use_fake_user = False  # the preview is not a take to keep
    action[SHOWN_PROMPT] = motion.prompt
    return obj


def remove_preview() -> None:
    """Takes the preview away: the rig's own action back, the skeleton, its collection, the action."""
    give_rig_back()
    obj = bpy.data.objects.get(OBJECT_NAME)
    if obj is not None:
        data = obj.data
        bpy.data.objects.remove(obj)
        if data is not None and data.users == 0:
            bpy.data.armatures.remove(data)
    action = bpy.data.actions.get(ACTION_NAME)
    if action is not None:
        bpy.data.actions.remove(action)
    collection = bpy.data.collections.get(COLLECTION_NAME)
    if collection is not None and not collection.all_objects:
        bpy.data.collections.remove(collection)


def _redraw(context) -> None:
    for window in context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


def _say(context, text: str) -> None:
    state = context.window_manager.flowmotion_preview
    if state.status != text:
        state.status = text
        _redraw(context)


def _start(context, values) -> None:
    """Starts the preview job of values (or, the first time, the preview model's load, and waits for it)."""
    prefs = preferences.get(context)
    generator = preferences.loaded_generator(prefs, preview=True)
    if generator is None:
        if _SESSION.load is None:
            _SESSION.load = jobs.ModelLoad(preferences.generator_loader(prefs, preview=True)).start()
        if not _SESSION.load.done:
            _say(context, "Preview: loading the model (first time only)")
            return
        load, _SESSION.load = _SESSION.load, None
        generator = load.result()
    if values.armature is not None:
        operators.check_target(context, values)
        if not on_rig(context, values):
            give_rig_back()  # the plan reads the rig as it is, without the preview on it
    request, plan, _ = operators.directed_request(context, values, generator)
    steps = OWN_MODEL_PREVIEW_STEPS if _previews_with_own_model(prefs) else PREVIEW_STEPS
    request = dataclasses.replace(request, steps=steps, variations=1)
    job = operators.generation_job(context, generator, request, activity="preview").start()
    _SESSION.pending = (values, plan)
    _SESSION.schedule.started(job)
    _say(context, job.status_line())


def _previews_with_own_model(prefs) -> bool:
    """Whether the preview generates with Generate's model (a model file set in the preferences)."""
    return preferences.model_key(prefs, preview=True) == preferences.model_key(prefs)


def _finish(context, job) -> None:
    motion = job.result()[0]
    values, plan = _SESSION.pending
    obj = show(context, motion, values, plan)
    seconds = job.finished - job.started
    own_model = _previews_with_own_model(preferences.get(context))
    if own_model:  # the run times estimate Generate's, which another model's say nothing of
        preferences.record_run(timings.Run(seconds=seconds, steps=job.request.steps * job.request.passes, motions=1,
                                           frames=motion.joints.shape[0], clauses=len(motion.clauses)))
    model = "" if own_model else ", one-pass model"
    _say(context, f"Preview: {motion.joints.shape[0] / motion.fps:.1f} s of motion in {seconds:.2f} s "
                  f"({job.request.steps} steps{model}) on {obj.name}; Generate for full quality")


def update(context, now: float) -> None:
    """One look at the edits and the preview job (the timer's; a test calls it with its own clock)."""
    schedule = _SESSION.schedule
    try:
        values = preview_settings(context)
        schedule.observe(snapshot(context, values), now)
        job, current = schedule.take_finished()
        if current:
            _finish(context, job)
        if schedule.job is not None:
            _say(context, schedule.job.status_line())
        if context.window_manager.flowmotion_job.running:
            return  # a full generation has the model: previews wait for it
        if schedule.due(now):
            _start(context, values)
    except Exception as error:  # any failure is the preview's status, once, and the timer runs on
        schedule.settle()
        _say(context, f"Preview: {operators.one_line(error)}")


def tick():
    context = bpy.context
    if context.window_manager is None or not context.window_manager.flowmotion_preview.live:
        return None
    update(context, time.perf_counter())
    return POLL_SECONDS


def before_generate(context) -> None:
    """A full generation is about to run: the preview job stops (the model generates one motion at a
    time), the rig gets its own action back, and the scene as it is counts as previewed."""
    _SESSION.stop_job()
    give_rig_back()
    if context.window_manager.flowmotion_preview.live:
        _SESSION.schedule.settle(snapshot(context, preview_settings(context)))


def start(context) -> None:
    global _SESSION
    _SESSION.stop_job()
    _SESSION = _Session()
    context.window_manager.flowmotion_preview.status = "Preview: on (each edit previews once it rests)"
    if not bpy.app.timers.is_registered(tick):
        bpy.app.timers.register(tick, first_interval=POLL_SECONDS)


def stop(context) -> None:
    global _SESSION
    _SESSION.stop_job()
    _SESSION = _Session()
    if bpy.app.timers.is_registered(tick):
        bpy.app.timers.unregister(tick)
    remove_preview()
    context.window_manager.flowmotion_preview.status = ""
    _redraw(context)


def _toggled(state, context):
    (start if state.live else stop)(context)


class FlowMotionPreviewState(bpy.types.PropertyGroup):
    """The live preview's switch and status, on the window manager (not saved, not undone)."""
    live: bpy.props.BoolProperty(
        name="Live preview", default=False, update=_toggled,
        description="Generate a quick preview (a few solver steps) whenever the prompt, duration, seed, path "
                    "or directing settings change and then rest; Generate still makes the full-quality take")
    on_rig: bpy.props.BoolProperty(
        name="On target rig", default=False,
        description="Show the preview on the target rig (in a preview action, its own action given back when "
                    "the preview stops or Generate runs) instead of the preview skeleton; while the directing "
                    "reads the rig's own pose or keys, the preview stays on the skeleton")
    status: bpy.props.StringProperty()


@bpy.app.handlers.persistent
def _file_loaded(_file):
    """Another file: the running preview job is dropped; the preview goes on in it if still on."""
    global _SESSION
    _SESSION.stop_job()
    _SESSION = _Session()


CLASSES = (FlowMotionPreviewState,)
_register_classes, _unregister_classes = bpy.utils.register_classes_factory(CLASSES)


def register():
    _register_classes()
    bpy.types.WindowManager.flowmotion_preview = bpy.props.PointerProperty(type=FlowMotionPreviewState)
    bpy.app.handlers.load_post.append(_file_loaded)


def unregister():
    _SESSION.stop_job()
    if bpy.app.timers.is_registered(tick):
        bpy.app.timers.unregister(tick)
    bpy.app.handlers.load_post.remove(_file_loaded)
    del bpy.types.WindowManager.flowmotion_preview
    _unregister_classes()
