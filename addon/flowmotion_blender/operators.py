"""Operators (thin: read settings, call the engine and the retargeting, report in plain words)."""

from __future__ import annotations

import random
import time

import bpy

from . import api, jobs, keyframes, package, preferences, properties, retarget

# How often the modal operator looks at the running job (seconds).
POLL_SECONDS = 0.1
MAX_SEED = 2 ** 31 - 1
# Job states shown in the panel; the Cancel button sets CANCELLING, which the modal operator acts on.
CANCELLING = "Cancelling..."
CANCELLED = "Cancelled: nothing was changed"


def _settings(context):
    return context.scene.flowmotion


def _engine_folder(context) -> str:
    return preferences.engine_folder(preferences.get(context))


def apply_variation(context, motion, settings, armature) -> bpy.types.Action:
    """Puts one generated motion on armature with the panel's retargeting settings."""
    skeleton = package.source_skeleton(_engine_folder(context))
    contacts = jobs.contacts_of(motion, skeleton) if settings.foot_lock else None
    overrides = settings.mapping_overrides() if len(settings.mapping) else None
    return api.apply_motion(
        armature, motion.joints, contacts, preset=settings.mapping_preset, overrides=overrides,
        foot_lock=settings.foot_lock and contacts is not None, in_place=settings.root_motion == "IN_PLACE",
        start_frame=settings.start_frame, target=settings.result_target, source_fps=motion.fps,
        name=f"FlowMotion {motion.prompt[:40]} [seed {motion.seed}]", scene=context.scene, skeleton=skeleton)


def _check_target(settings, context, armature):
    """Raises with a plain message when generation cannot start: no armature, bad mapping."""
    if armature is None:
        raise ValueError("no armature selected: select one, or pick it as the target in the FlowMotion panel")
    overrides = settings.mapping_overrides() if len(settings.mapping) else None
    source = retarget.SourceSkeleton.of(package.source_skeleton(_engine_folder(context)))
    rig = keyframes.rig_of(armature)
    _, mapping = retarget.detect_mapping(rig.bone_names, source, settings.mapping_preset, overrides)
    retarget.validate_mapping(mapping, source, rig)


class FLOWMOTION_OT_generate(bpy.types.Operator):
    """Generate a motion from the prompt and put it on the armature"""
    bl_idname = "flowmotion.generate"
    bl_label = "Generate"
    bl_options = {"REGISTER", "UNDO"}

    prompt: bpy.props.StringProperty(name="Prompt", options={"SKIP_SAVE"})

    _job = None
    _timer = None

    def _request(self, context):
        settings = _settings(context)
        prompt = self.prompt.strip() or settings.prompt_string()
        if not prompt:
            raise ValueError("the prompt is empty: describe the motion, e.g. 'a person jumps forward'")
        steps, solver = properties.QUALITY_PRESETS[settings.quality]
        seconds = None if settings.auto_duration else settings.seconds
        return jobs.GenerationRequest(prompt=prompt, seconds=seconds, seed=settings.seed,
                                      variations=settings.variations, guidance=settings.guidance,
                                      steps=steps, solver=solver, compose=settings.compose,
                                      smooth=settings.smooth)

    def _prepare(self, context):
        settings = _settings(context)
        request = self._request(context)
        armature = settings.armature(context)
        _check_target(settings, context, armature)
        generator = preferences.load_generator(preferences.get(context))
        token = package.cancel_token(_engine_folder(context))
        return jobs.GenerationJob(generator, request, token), armature

    def _finish(self, context, job, armature):
        motions = job.result()
        settings = _settings(context)
        request = job.request
        jobs.LAST_MOTIONS[context.scene.name] = motions
        jobs.record_timing(job.finished - job.started, steps=request.steps, motions=request.variations,
                           seconds=motions[0].seconds)
        settings.variation_list.clear()
        for motion in motions:
            item = settings.variation_list.add()
            item.seed, item.frames = motion.seed, motion.joints.shape[0]
        settings.variation_index = 0
        action = apply_variation(context, motions[0], settings, armature)
        for warning in job.warnings:
            self.report({"WARNING"}, f"FlowMotion: {warning}")
        clauses = motions[0].clauses
        composed = f", {len(clauses)} actions: " + " | ".join(clauses) if len(clauses) > 1 else ""
        self.report({"INFO"}, f"FlowMotion: {action.name} ({len(motions)} variation(s){composed})")

    def execute(self, context):
        try:
            job, armature = self._prepare(context)
            self._finish(context, job.run(), armature)
        except (ValueError, RuntimeError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        return {"FINISHED"}

    def invoke(self, context, _event):
        if context.window is None:  # headless (blender -b): no event loop to run a modal operator in
            return self.execute(context)
        try:
            self._job, self._armature = self._prepare(context)
        except (ValueError, RuntimeError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self._job.start()
        state = context.window_manager.flowmotion_job
        state.running, state.progress, state.status = True, 0.0, "Generating... (Esc to cancel)"
        self._timer = context.window_manager.event_timer_add(POLL_SECONDS, window=context.window)
        context.window_manager.progress_begin(0, 100)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _end(self, context, status):
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        wm.flowmotion_job.running = False
        wm.flowmotion_job.status = status
        if context.workspace is not None:
            context.workspace.status_text_set(None)
        for area in context.screen.areas if context.screen else ():
            area.tag_redraw()

    def modal(self, context, event):
        job = self._job
        state = context.window_manager.flowmotion_job
        if event.type == "ESC" or state.status == CANCELLING:
            job.cancel()
            job.wait()
            self._end(context, CANCELLED)
            self.report({"INFO"}, "FlowMotion: generation cancelled")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        percent = 100.0 * job.progress()
        state.progress = percent
        context.window_manager.progress_update(int(percent))
        if context.workspace is not None:
            context.workspace.status_text_set(job.status_line())
        for area in context.screen.areas if context.screen else ():
            if area.type == "VIEW_3D":
                area.tag_redraw()
        if not job.done:
            return {"RUNNING_MODAL"}
        try:
            self._finish(context, job, self._armature)
        except (ValueError, RuntimeError) as error:
            self._end(context, f"Failed: {error}")
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self._end(context, f"Done in {time.perf_counter() - job.started:.1f} s")
        return {"FINISHED"}


class FLOWMOTION_OT_cancel(bpy.types.Operator):
    """Stop the running generation and leave the scene as it was"""
    bl_idname = "flowmotion.cancel"
    bl_label = "Cancel"

    def execute(self, context):
        state = context.window_manager.flowmotion_job
        if state.running:
            state.status = CANCELLING
        return {"FINISHED"}


class FLOWMOTION_OT_random_seed(bpy.types.Operator):
    """Pick a new random seed"""
    bl_idname = "flowmotion.random_seed"
    bl_label = "Random seed"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        _settings(context).seed = random.randint(0, MAX_SEED)
        return {"FINISHED"}


class FLOWMOTION_OT_detect_mapping(bpy.types.Operator):
    """Fill the mapping list from the bone names of the target armature"""
    bl_idname = "flowmotion.detect_mapping"
    bl_label = "Detect mapping"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        settings = _settings(context)
        armature = settings.armature(context)
        if armature is None:
            self.report({"ERROR"}, "no armature selected")
            return {"CANCELLED"}
        try:
            properties.fill_mapping_list(settings, armature, package.source_skeleton(_engine_folder(context)))
        except (ValueError, RuntimeError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        unmapped = [i.joint for i in settings.mapping if not i.bone and i.joint in retarget.REQUIRED_JOINTS]
        if unmapped:
            self.report({"WARNING"}, "required joints left unmapped: " + ", ".join(unmapped))
        return {"FINISHED"}


class FLOWMOTION_OT_apply_variation(bpy.types.Operator):
    """Put this variation on the armature"""
    bl_idname = "flowmotion.apply_variation"
    bl_label = "Apply variation"
    bl_options = {"REGISTER", "UNDO"}

    index: bpy.props.IntProperty()

    def execute(self, context):
        settings = _settings(context)
        motions = jobs.LAST_MOTIONS.get(context.scene.name, [])
        if not 0 <= self.index < len(motions):
            self.report({"ERROR"}, "that variation is no longer in memory: generate again")
            return {"CANCELLED"}
        try:
            action = apply_variation(context, motions[self.index], settings, settings.armature(context))
        except (ValueError, RuntimeError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        settings.variation_index = self.index
        self.report({"INFO"}, f"FlowMotion: {action.name}")
        return {"FINISHED"}


class FLOWMOTION_OT_create_preview_skeleton(bpy.types.Operator):
    """Add a 22-joint armature with the generator's own skeleton, to preview motions without a rig
    (shaped like the last generated motion's first frame when there is one, else a T-pose)"""
    bl_idname = "flowmotion.create_preview_skeleton"
    bl_label = "Create preview skeleton"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        try:
            skeleton = package.source_skeleton(_engine_folder(context))
        except RuntimeError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        if context.mode != "OBJECT":
            bpy.ops.object.mode_set(mode="OBJECT")
        # With a generated motion at hand, the skeleton takes that body's shape (its first frame).
        motions = jobs.LAST_MOTIONS.get(context.scene.name)
        rest_pose = motions[0].joints[0] if motions else None
        armature = keyframes.create_preview_skeleton(context, skeleton, rest_pose=rest_pose)
        _settings(context).target = armature
        return {"FINISHED"}


CLASSES = (FLOWMOTION_OT_generate, FLOWMOTION_OT_cancel, FLOWMOTION_OT_random_seed,
           FLOWMOTION_OT_detect_mapping, FLOWMOTION_OT_apply_variation, FLOWMOTION_OT_create_preview_skeleton)

# Each module registers its own classes (in order) and unregisters them in reverse.
register, unregister = bpy.utils.register_classes_factory(CLASSES)
