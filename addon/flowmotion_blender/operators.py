"""Operators (thin: read settings, call the engine and the retargeting, report in plain words)."""

from __future__ import annotations

import random
import re
import time
import types

import bpy

from . import bone_mapping, directing, jobs, keyframes, package, preferences, properties, timings

# How often the modal operator looks at the running job (seconds).
POLL_SECONDS = 0.1
MAX_SEED = 2 ** 31 - 1
# Job states shown in the panel; the Cancel button sets CANCELLING, which the modal operator acts on.
CANCELLING = "Cancelling..."
CANCELLED = "Cancelled: nothing was changed"
# An error shown to the user (status bar, popup) is one line of at most this many characters; the
# whole message goes to the Info editor (and the console).
MESSAGE_LIMIT = 120
# Blender's ID names hold 63 bytes; a take's name leaves room for the ".001" Blender appends to a
# second take of the same prompt and seed, so that its seed suffix stays whole.
ID_NAME_BYTES = 63
TAKE_NAME_BYTES = ID_NAME_BYTES - len(".001")
ELLIPSIS = "\u2026"
# A file path of a folder or more (Unix or Windows), which one_line gives by its last part.
_PATH = re.compile(r"(?<![\w.])(?:[A-Za-z]:)?(?:[\\/][^\s\\/:'\",()]+){2,}")


def _settings(context):
    return context.scene.flowmotion


def _engine_folder(context) -> str:
    return preferences.engine_folder(preferences.get(context))


def one_line(message, limit: int = MESSAGE_LIMIT) -> str:
    """message as one readable line of at most limit characters: white space collapsed, then as far
    as needed file paths given by their file names, a long list after the last colon shortened to its
    first items ('..., left_knee and 11 more'), the rest cut at a word."""
    text = " ".join(str(message).split())
    if len(text) <= limit:
        return text
    text = _PATH.sub(lambda match: re.split(r"[\\/]", match.group(0))[-1], text)
    if len(text) <= limit:
        return text
    head, colon, tail = text.rpartition(": ")
    items = tail.split(", ")
    if colon and len(items) > 2 and max(len(item) for item in items[:-1]) <= 60:  # a list, not prose
        for keep in range(len(items) - 1, 0, -1):
            line = f"{head}: {', '.join(items[:keep])} and {len(items) - keep} more"
            if len(line) <= limit:
                return line
    cut = text[:limit - len(ELLIPSIS)]
    cut = cut.rsplit(" ", 1)[0] if " " in cut else cut
    return cut.rstrip(" ,;:") + ELLIPSIS


def report_line(operator, kind: str, message) -> str:
    """Reports message to the user as one line of kind (ERROR, WARNING, INFO) -> that line; a longer
    message goes whole to the Info editor and the console first, where its details can be read."""
    full = str(message).strip()
    line = one_line(full)
    if line != full:
        operator.report({"INFO"}, f"FlowMotion, in full: {full}")
        if not bpy.app.background:  # headless Blender prints every report itself
            print(f"FlowMotion: {full}")
    operator.report({kind}, line)
    return line


def report_error(operator, error) -> str:
    return report_line(operator, "ERROR", error)


def take_name(prompt: str, seed: int) -> str:
    """The action name of a take: the prompt cut at a word boundary and its seed suffix whole,
    e.g. 'a person walks forward, turns around and\u2026 [seed 3]', within TAKE_NAME_BYTES (UTF-8)."""
    suffix = f" [seed {seed}]"
    words = " ".join(prompt.split())
    room = TAKE_NAME_BYTES - len(suffix.encode())

    def size(text):
        return len(text.encode())

    if size(words) > room:
        kept = ""
        for word in words.split(" "):
            longer = f"{kept} {word}" if kept else word
            if size(longer.rstrip(",;:.") + ELLIPSIS) > room:
                break
            kept = longer
        if not kept:  # one word longer than the room: cut it on a character boundary
            kept = words.encode()[:room - size(ELLIPSIS)].decode("utf-8", "ignore")
        words = kept.rstrip(",;:.") + ELLIPSIS
    return words + suffix


def _armature_named(name: str):
    armature = bpy.data.objects.get(name)
    if armature is None or armature.type != "ARMATURE":
        armatures = ", ".join(o.name for o in bpy.data.objects if o.type == "ARMATURE") or "none"
        raise ValueError(f"no armature named {name!r} (armatures: {armatures})")
    return armature


def _data_named(setting: str, name: str):
    """The data-block a pointer setting names (None for no name); ValueError naming what there is."""
    if not name:
        return None
    collection = getattr(bpy.data, properties.POINTER_SETTINGS[setting])
    found = collection.get(name)
    if setting == "path_object" and (found is None or found.type != "CURVE"):
        curves = ", ".join(o.name for o in bpy.data.objects if o.type == "CURVE") or "none"
        raise ValueError(f"no curve object named {name!r} (curves: {curves})")
    if found is None:
        raise ValueError(f"no {properties.POINTER_SETTINGS[setting][:-1]} named {name!r}")
    return found


def generation_values(operator, context) -> types.SimpleNamespace:
    """The Generate operator's settings: each argument given to the operator, else the panel's value.
    The armature and the prompt's text block are given by name; seconds given without auto_duration
    means that duration; a mapping_preset given is used as it is (CUSTOM: the armature's mapping
    list), else the armature's own preset and mapping list."""
    settings = _settings(context)

    def given(name):
        return operator.properties.is_property_set(name)

    values = {name: getattr(operator if given(name) else settings, name) for name in properties.GENERATE_SETTINGS}
    values["target"] = _armature_named(operator.target) if given("target") and operator.target else settings.target
    for name in ("path_object", "end_pose_action"):
        if given(name):
            values[name] = _data_named(name, getattr(operator, name))
    if given("prompt") and operator.prompt.strip():
        prompt = operator.prompt.strip()
    elif given("prompt_text") and operator.prompt_text:
        text = bpy.data.texts.get(operator.prompt_text)
        if text is None:
            raise ValueError(f"no text block named {operator.prompt_text!r}")
        prompt = text.as_string().strip()
    else:
        prompt = settings.prompt_string()
    values["prompt"] = prompt
    if given("seconds") and not given("auto_duration"):
        values["auto_duration"] = False
    armature = values["target"] or settings.armature(context)
    values["armature"] = armature
    rig = armature.flowmotion if armature is not None else None
    if given("mapping_preset"):
        values["mapping_preset"] = operator.mapping_preset
        values["overrides"] = rig.overrides() if rig is not None and operator.mapping_preset == "CUSTOM" else None
    else:
        values["mapping_preset"] = rig.mapping_preset if rig is not None else "AUTO"
        values["overrides"] = rig.overrides() if rig is not None else None
    return types.SimpleNamespace(**values)


def panel_values(context) -> types.SimpleNamespace:
    """The panel's settings, as generation_values gives them (for putting a variation on the armature)."""
    settings = _settings(context)
    values = {name: getattr(settings, name) for name in properties.GENERATE_SETTINGS}
    armature = settings.armature(context)
    rig = armature.flowmotion if armature is not None else None
    values.update(prompt=settings.prompt_string(), armature=armature,
                  mapping_preset=rig.mapping_preset if rig is not None else "AUTO",
                  overrides=rig.overrides() if rig is not None else None)
    return types.SimpleNamespace(**values)


def check_target(context, values) -> list:
    """Raises with a plain message when the motion cannot go on the armature: none, or a bone mapping
    that does not fit it. A mapping list naming none of the armature's bones (copied from another
    rig) is replaced by detection from the preset. -> notes for the report."""
    armature = values.armature
    if armature is None:
        raise ValueError("no armature selected: select one, or pick it as the target in the FlowMotion panel")
    source = bone_mapping.SourceSkeleton.of(package.source_skeleton(_engine_folder(context)))
    rig = keyframes.rig_of(armature)
    notes = []
    listed = {bone for bone in (values.overrides or {}).values() if bone}
    if listed and not listed & set(rig.bone_names):
        notes.append(f"the mapping list of {armature.name} names none of its bones: mapped by name instead "
                     "(Detect mapping fills the list again)")
        values.overrides = None
        if values.mapping_preset == "CUSTOM":
            values.mapping_preset = "AUTO"
    try:
        _, mapping = bone_mapping.detect_mapping(rig.bone_names, source, values.mapping_preset, values.overrides)
        bone_mapping.validate_mapping(mapping, source, rig)
    except bone_mapping.MappingError as error:
        raise bone_mapping.MappingError(f"{armature.name}: {error}") from error
    return notes


def fit_frame_range(scene, action) -> None:
    """Sets the scene's frame range to the action's frames."""
    start, end = action.frame_range
    scene.frame_start, scene.frame_end = int(round(start)), max(int(round(end)), int(round(start)))


def apply_variation(context, motion, values, plan=None) -> bpy.types.Action:
    """Puts one generated motion on values.armature with the retargeting settings in values (a take:
    an action named after its prompt and seed, kept in the saved file though no longer shown); a
    directed motion lands as its plan (directing.Plan) says."""
    skeleton = package.source_skeleton(_engine_folder(context))
    return directing.write_take(values, motion, plan, name=take_name(motion.prompt, motion.seed),
                                scene=context.scene, skeleton=skeleton)


def directed_request(context, values, generator):
    """(jobs.GenerationRequest, directing.Plan or None, notes) for values, the scene read on the
    interface thread for what the directing settings ask."""
    return directing.request_for(values, generator, scene=context.scene,
                                 skeleton=package.source_skeleton(_engine_folder(context)))


def generation_job(context, generator, request, activity: str = "generating") -> jobs.GenerationJob:
    """A job (not started) generating request on a worker thread with the configured thread count."""
    folder = _engine_folder(context)
    runtime, threads = package.import_flowmotion(folder).runtime, preferences.thread_count(preferences.get(context))
    return jobs.GenerationJob(generator, request, package.cancel_token(folder),
                              set_threads=lambda: runtime.set_threads(threads), activity=activity)


def _plural(count: int, word: str) -> str:
    return f"{count} {word}" + ("" if count == 1 else "s")


class _Generating:
    """What Generate and Extend share: settings read, a job run (modal with a window), the result put on
    the armature."""

    _job = None
    _load = None
    _timer = None
    _plan = None

    def _values(self, context):
        return generation_values(self, context)

    def _check(self, context):
        """The settings, checked before anything is loaded or generated -> (values, notes)."""
        from . import live_preview  # imports this module

        live_preview.before_generate(context)
        context.window_manager.flowmotion_job.warnings = ""
        values = self._values(context)
        if not values.prompt and not (values.use_timeline and len(values.timeline)):
            raise ValueError("the prompt is empty: describe the motion, e.g. 'a person jumps forward'")
        return values, check_target(context, values)

    def _generation(self, context, values, generator):
        """The generation job for values (not started) -> (job, notes of the directing plan)."""
        request, self._plan, notes = directed_request(context, values, generator)
        return generation_job(context, generator, request), notes

    def _finish(self, context, job, values, notes):
        motions = job.result()
        settings = _settings(context)
        request = job.request
        jobs.LAST_MOTIONS[context.scene.name] = motions
        jobs.LAST_PLANS[context.scene.name] = self._plan
        settings.variation_list.clear()
        for motion in motions:
            item = settings.variation_list.add()
            item.seed, item.source_frames, item.source_fps = motion.seed, motion.joints.shape[0], motion.fps
            item.seconds = item.source_frames / motion.fps
        settings.variation_index = 0
        seconds = settings.generated_seconds = settings.variation_list[0].seconds  # what was made, not asked
        preferences.record_run(timings.Run(
            seconds=job.finished - job.started, steps=request.steps * request.passes,
            motions=1 if request.timeline else request.variations, frames=motions[0].joints.shape[0],
            clauses=len(motions[0].clauses)))
        action = apply_variation(context, motions[0], values, self._plan)
        lines = jobs.warning_lines(job.warnings) + notes
        context.window_manager.flowmotion_job.warnings = "\n".join(lines)
        for warning in job.warnings:  # the generator's own words, for the Info editor
            self.report({"INFO"}, f"FlowMotion: {warning}")
        clauses = motions[0].clauses
        composed = f", {len(clauses)} actions: " + " | ".join(clauses) if len(clauses) > 1 else ""
        self.report({"INFO"}, f"FlowMotion: '{action.name}' on {values.armature.name}, {seconds:.1f} s "
                              f"({_plural(len(motions), 'variation')}{composed})")
        for line in lines:  # last, so that the status bar shows it
            self.report({"WARNING"}, f"FlowMotion: {line}")

    def _failed(self, context, error):
        line = report_error(self, error)
        context.window_manager.flowmotion_job.status = f"Failed: {line}"
        return {"CANCELLED"}

    def execute(self, context):
        try:
            values, notes = self._check(context)
            generator = preferences.load_generator(preferences.get(context))
            job, directing_notes = self._generation(context, values, generator)
            self._finish(context, job.run(), values, notes + directing_notes)
        except (ValueError, RuntimeError) as error:
            return self._failed(context, error)
        context.window_manager.flowmotion_job.status = f"Done in {job.finished - job.started:.1f} s"
        return {"FINISHED"}

    def invoke(self, context, _event):
        if context.window is None:  # headless (blender -b): no event loop to run a modal operator in
            return self.execute(context)
        state = context.window_manager.flowmotion_job
        try:
            self._checked = self._check(context)
            prefs = preferences.get(context)
            generator = preferences.loaded_generator(prefs)
            if generator is None:  # the first generation: the model loads while the interface stays live
                self._load = jobs.ModelLoad(preferences.generator_loader(prefs)).start()
                state.status = "Loading the model... (first generation only; Esc to cancel)"
            else:
                self._start(context, generator)
        except (ValueError, RuntimeError) as error:
            return self._failed(context, error)
        state.running, state.progress = True, 0.0
        self._timer = context.window_manager.event_timer_add(POLL_SECONDS, window=context.window)
        context.window_manager.progress_begin(0, 100)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _start(self, context, generator):
        """Starts generating; the settings are read again (the scene may have changed during a load)."""
        values, notes = self._check(context)
        self._job, directing_notes = self._generation(context, values, generator)
        self._checked = (values, notes + directing_notes)
        self._job.start()
        context.window_manager.flowmotion_job.status = "Generating... (Esc to cancel)"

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
            if job is not None:
                job.cancel()
                job.wait()
            self._end(context, CANCELLED)
            self.report({"INFO"}, "FlowMotion: generation cancelled")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        if job is None:
            return self._loading(context)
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
            self._finish(context, job, *self._checked)
        except (ValueError, RuntimeError) as error:
            self._end(context, "")
            return self._failed(context, error)
        self._end(context, f"Done in {time.perf_counter() - job.started:.1f} s")
        return {"FINISHED"}

    def _loading(self, context):
        """A timer tick while the model loads: its own status text, then generation once it is there."""
        if context.workspace is not None:
            context.workspace.status_text_set(self._load.status_line())
        if not self._load.done:
            return {"RUNNING_MODAL"}
        try:
            self._start(context, self._load.result())
        except (ValueError, RuntimeError) as error:
            self._end(context, "")
            return self._failed(context, error)
        return {"RUNNING_MODAL"}


class FLOWMOTION_OT_generate(_Generating, bpy.types.Operator):
    """Generate a motion from the prompt and put it on the armature"""
    bl_idname = "flowmotion.generate"
    bl_label = "Generate"
    # UNDO without REGISTER: one undo step removes the result, and there is no "Adjust Last Operation"
    # panel, whose redo would generate again synchronously (no progress, no Esc) with fields of its own.
    bl_options = {"UNDO"}

    # Every panel setting is an argument (properties.operator_arguments); one left out takes the panel's.
    __annotations__ = properties.operator_arguments()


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
    """Fill the target armature's mapping list from its bone names (each armature keeps its own)"""
    bl_idname = "flowmotion.detect_mapping"
    bl_label = "Detect mapping"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        armature = _settings(context).armature(context)
        if armature is None:
            self.report({"ERROR"}, "no armature selected")
            return {"CANCELLED"}
        rig = armature.flowmotion
        try:
            properties.fill_mapping_list(rig, armature, package.source_skeleton(_engine_folder(context)))
        except (ValueError, RuntimeError) as error:
            report_error(self, error)
            return {"CANCELLED"}
        unmapped = [i.joint for i in rig.mapping if not i.bone and i.joint in bone_mapping.REQUIRED_JOINTS]
        if unmapped:
            report_line(self, "WARNING", f"{armature.name}: required joints left unmapped: " + ", ".join(unmapped))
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
        values = panel_values(context)
        try:
            for note in check_target(context, values):
                report_line(self, "WARNING", f"FlowMotion: {note}")
            action = apply_variation(context, motions[self.index], values,
                                     jobs.LAST_PLANS.get(context.scene.name))
        except (ValueError, RuntimeError) as error:
            report_error(self, error)
            return {"CANCELLED"}
        settings.variation_index = self.index
        self.report({"INFO"}, f"FlowMotion: '{action.name}' on {values.armature.name}")
        return {"FINISHED"}


class FLOWMOTION_OT_fit_frame_range(bpy.types.Operator):
    """Set the scene's start and end frames to the target armature's action (or its NLA strips)"""
    bl_idname = "flowmotion.fit_frame_range"
    bl_label = "Fit frame range"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        armature = _settings(context).armature(context)
        animation = armature.animation_data if armature is not None else None
        scene = context.scene
        if animation is not None and animation.action is not None:
            fit_frame_range(scene, animation.action)
        else:
            strips = [s for track in (animation.nla_tracks if animation else ()) for s in track.strips]
            if not strips:
                self.report({"ERROR"}, "no action to fit: the target armature has none")
                return {"CANCELLED"}
            scene.frame_start = int(round(min(s.frame_start for s in strips)))
            scene.frame_end = int(round(max(s.frame_end for s in strips)))
        self.report({"INFO"}, f"FlowMotion: frames {scene.frame_start} to {scene.frame_end}")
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
            report_error(self, error)
            return {"CANCELLED"}
        if context.mode != "OBJECT":
            bpy.ops.object.mode_set(mode="OBJECT")
        # With a generated motion at hand, the skeleton takes that body's shape (its first frame).
        motions = jobs.LAST_MOTIONS.get(context.scene.name)
        rest_pose = motions[0].joints[0] if motions else None
        armature = keyframes.create_preview_skeleton(context, skeleton, rest_pose=rest_pose)
        _settings(context).target = armature
        return {"FINISHED"}


class FLOWMOTION_OT_extend(_Generating, bpy.types.Operator):
    """Append the prompt's motion to the end of the active action, carrying on its pose and speed"""
    bl_idname = "flowmotion.extend"
    bl_label = "Extend"
    bl_options = {"UNDO"}

    __annotations__ = dict(properties.operator_arguments(), extend_seconds=properties.extend_argument())

    def _values(self, context):
        values = generation_values(self, context)
        values.start_from, values.result_target, values.auto_duration = "ACTION", "ACTIVE", False
        values.seconds = (self.extend_seconds if self.properties.is_property_set("extend_seconds")
                          else _settings(context).extend_seconds)
        values.fill_keys, values.keep_parts, values.loop, values.use_timeline = False, set(), "NONE", False
        return values


class FLOWMOTION_OT_timeline_add(bpy.types.Operator):
    """Add a row to the timeline (after the selected one)"""
    bl_idname = "flowmotion.timeline_add"
    bl_label = "Add timeline row"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        settings = _settings(context)
        rows = settings.timeline
        row = rows.add()
        if len(rows) > 1:
            row.prompt = "a person stands still"
        at = min(settings.timeline_index + 1, len(rows) - 1) if len(rows) > 1 else 0
        rows.move(len(rows) - 1, at)
        settings.timeline_index = at
        return {"FINISHED"}


class FLOWMOTION_OT_timeline_remove(bpy.types.Operator):
    """Remove the selected timeline row"""
    bl_idname = "flowmotion.timeline_remove"
    bl_label = "Remove timeline row"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return len(_settings(context).timeline) > 0

    def execute(self, context):
        settings = _settings(context)
        settings.timeline.remove(settings.timeline_index)
        settings.timeline_index = max(0, min(settings.timeline_index, len(settings.timeline) - 1))
        return {"FINISHED"}


CLASSES = (FLOWMOTION_OT_generate, FLOWMOTION_OT_extend, FLOWMOTION_OT_timeline_add, FLOWMOTION_OT_timeline_remove,
           FLOWMOTION_OT_cancel, FLOWMOTION_OT_random_seed,
           FLOWMOTION_OT_detect_mapping, FLOWMOTION_OT_apply_variation, FLOWMOTION_OT_fit_frame_range,
           FLOWMOTION_OT_create_preview_skeleton)

# Each module registers its own classes (in order) and unregisters them in reverse.
register, unregister = bpy.utils.register_classes_factory(CLASSES)
