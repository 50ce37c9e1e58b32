"""The add-on's Python API, for scripts and batch runs: put a motion on an armature, get its action;
read an armature's pose back as the source's joints; generate onto an armature, directed by what the
rig already does (generate and its shorthands extend, fill_between_keys, follow_curve, generate_loop,
regenerate_parts, generate_timeline: every Generate operator argument is a keyword of generate)."""

from __future__ import annotations

import dataclasses
import types

import numpy as np

from . import bone_mapping, keyframes, package, retarget, rig_pose


def scene_fps(scene) -> float:
    return scene.render.fps / scene.render.fps_base


def armature_orientation(armature) -> np.ndarray:
    """Source axes (HumanML3D, Y up) -> the armature's own axes [3, 3]: whatever way the armature
    object is turned (an FBX import's 90 degrees about X, say), the motion stands upright in the world."""
    world = np.array(armature.matrix_world.to_quaternion().to_matrix(), dtype=np.float64)
    return world.T @ retarget.Y_UP_TO_Z_UP


def retarget_onto(armature, joints, contacts=None, *, preset="AUTO", overrides=None, foot_lock=False,
                  in_place=False, fps=None, source_fps=retarget.SOURCE_FPS, skeleton=None, scale=None,
                  offset=None, times=None, pinned=None) -> retarget.RetargetResult:
    """joints [F, 22, 3] (metres, Y up, at source_fps) -> the retargeted result for armature at fps
    (default: the source rate); nothing is written. scale, offset: where the motion lands (see
    retarget.retarget; default: starting over the armature's rest hips). times [N]: the source frame
    (fractional) of each output frame, in place of resampling at fps. pinned: output frames foot lock
    leaves as they are."""
    source = bone_mapping.SourceSkeleton.of(skeleton or package.source_skeleton())
    rig = keyframes.rig_of(armature)
    _, mapping = bone_mapping.detect_mapping(rig.bone_names, source, preset, overrides)
    fps = fps if fps is not None else source_fps
    if times is not None:
        joints, contacts = retarget.resample_at(np.asarray(joints, dtype=np.float64), contacts, times)
        source_fps = fps
    return retarget.retarget(
        joints, source, rig, mapping, fps=fps, source_fps=source_fps,
        contacts=contacts, foot_lock=foot_lock, in_place=in_place,
        orientation=armature_orientation(armature), scale=scale, offset=offset, pinned=pinned)


def apply_motion(armature, joints, contacts=None, *, preset="AUTO", overrides=None, foot_lock=False,
                 in_place=False, start_frame=None, target="NEW", name="FlowMotion", scene=None,
                 source_fps=retarget.SOURCE_FPS, skeleton=None, scale=None, offset=None, times=None,
                 pinned=None):
    """Retargets joints [F, 22, 3] (metres, Y up, at source_fps; contacts [F, 4] for foot_lock) onto
    armature at the scene's frame rate from start_frame (default: the scene's start); -> the action.

    preset: AUTO, SMPL, RIGIFY, MIXAMO or CUSTOM; overrides: {joint: bone or None}; target: NEW,
    REPLACE, NLA or ACTIVE (into the active action over the frames the motion covers). scale, offset
    (armature space): how the motion sits on the armature, as armature_joints reads it back (default:
    the motion starts over the armature's rest hips); times, pinned: as in retarget_onto. Raises
    bone_mapping.MappingError naming unmapped required joints."""
    import bpy

    scene = scene or bpy.context.scene
    if armature is None or armature.type != "ARMATURE":
        raise ValueError("apply_motion needs an armature object; got "
                         + ("nothing" if armature is None else f"{armature.name} ({armature.type})"))
    result = retarget_onto(armature, joints, contacts, preset=preset, overrides=overrides,
                           foot_lock=foot_lock, in_place=in_place, fps=scene_fps(scene), source_fps=source_fps,
                           skeleton=skeleton, scale=scale, offset=offset, times=times, pinned=pinned)
    start = scene.frame_start if start_frame is None else start_frame
    return keyframes.write_action(armature, result, start_frame=start, target=target, name=name)


def _stored_placement(armature):
    """(scale, offset) that apply_motion stored on the armature's action (the active one, else the
    first of its NLA strips' that has them), or (None, None)."""
    animation = armature.animation_data
    if animation is None:
        return None, None
    actions = [animation.action] + [s.action for t in animation.nla_tracks for s in t.strips]
    for action in actions:
        if action is not None and "flowmotion_scale" in action and "flowmotion_offset" in action:
            return float(action["flowmotion_scale"]), np.array(action["flowmotion_offset"], dtype=np.float64)
    return None, None


def reading_placement(armature, *, preset="AUTO", overrides=None, skeleton=None):
    """(scale, offset [3]) that armature_joints reads the armature's pose with when given neither: what
    apply_motion stored on its action, else the rig-to-body leg-length ratio and no offset. A motion
    put on with the same values (apply_motion's scale and offset) lands where joints read so stood."""
    scale, offset = _stored_placement(armature)
    if scale is None:
        source = bone_mapping.SourceSkeleton.of(skeleton or package.source_skeleton())
        rig = keyframes.rig_of(armature)
        _, mapping = bone_mapping.detect_mapping(rig.bone_names, source, preset, overrides)
        scale = rig_pose.default_scale(rig, mapping, source)
    return float(scale), (np.zeros(3) if offset is None else offset)


def _posed_heads_tails(armature, bone_names, depsgraph):
    """The evaluated pose's bone heads and tails (armature space) in bone_names' order -> 2 x [B, 3]."""
    bones = armature.evaluated_get(depsgraph).pose.bones
    count = len(bones)
    heads = np.empty(count * 3, dtype=np.float32)
    tails = np.empty(count * 3, dtype=np.float32)
    bones.foreach_get("head", heads)
    bones.foreach_get("tail", tails)
    index = {b.name: i for i, b in enumerate(bones)}
    order = [index[n] for n in bone_names]
    return heads.reshape(count, 3)[order], tails.reshape(count, 3)[order]


def armature_joints(armature, frames=None, *, rest=False, preset="AUTO", overrides=None, body=None,
                    scale=None, offset=None, scene=None, skeleton=None) -> np.ndarray:
    """The armature's pose as the source's joints -> [F, 22, 3] (metres, Y up: what apply_motion
    takes), read back through the same bone mapping (preset, overrides: as in apply_motion).

    frames: scene frames to read (subframes allowed; the scene returns to its current frame after),
    default the current pose (one frame); rest: the rest pose instead. body [22, 3]: the source body
    the joints take their bone lengths and pelvis and chest shapes from (default rig_pose.STANDARD_BODY,
    HumanML3D's). scale, offset: how the motion sits on the armature (see retarget.RetargetResult),
    default what apply_motion stored on the armature's action, else the rig-to-body leg-length ratio
    and no offset. A motion put on with apply_motion (without foot lock) comes back as it went on.
    """
    import bpy

    if armature is None or armature.type != "ARMATURE":
        raise ValueError("armature_joints needs an armature object; got "
                         + ("nothing" if armature is None else f"{armature.name} ({armature.type})"))
    scene = scene or bpy.context.scene
    source = bone_mapping.SourceSkeleton.of(skeleton or package.source_skeleton())
    rig = keyframes.rig_of(armature)
    _, mapping = bone_mapping.detect_mapping(rig.bone_names, source, preset, overrides)
    stored_scale, stored_offset = _stored_placement(armature)
    scale = stored_scale if scale is None else scale
    offset = stored_offset if offset is None else offset
    if rest:
        heads, tails = rig.heads[None], rig.tails[None]
    else:
        depsgraph = bpy.context.evaluated_depsgraph_get()
        if frames is None:
            posed = [_posed_heads_tails(armature, rig.bone_names, depsgraph)]
        else:
            current, subframe = scene.frame_current, scene.frame_subframe
            posed = []
            try:
                for frame in frames:
                    whole = int(np.floor(frame))
                    scene.frame_set(whole, subframe=float(frame) - whole)
                    depsgraph = bpy.context.evaluated_depsgraph_get()
                    posed.append(_posed_heads_tails(armature, rig.bone_names, depsgraph))
            finally:
                scene.frame_set(current, subframe=subframe)
            if not posed:
                raise ValueError("armature_joints needs at least one frame; got none")
        heads, tails = (np.stack(parts) for parts in zip(*posed))
    return rig_pose.rig_joints(rig, mapping, source, heads, tails, orientation=armature_orientation(armature),
                               scale=scale, offset=offset, body=body)


# ----------------------------------------------------------------------------------------------------
# Generating onto an armature

@dataclasses.dataclass
class Take:
    """What generate_take made: the action on the armature (the first variation's), every variation's
    motion, the directing plan (None for a plain motion) and notes on what was adjusted."""

    action: object
    motions: list
    plan: object
    notes: list
    warnings: list


def default_generator():
    """The configured generator when the add-on is enabled (its preferences' model and threads), else
    the bundled default model."""
    import bpy

    from . import preferences

    if bpy.context.preferences.addons.get(preferences.ADDON_ID) is not None:
        return preferences.load_generator(preferences.get())
    return package.load_generator(package.model_file())


def generation_settings(armature, prompt="", *, preset=None, overrides=None, **settings) -> types.SimpleNamespace:
    """The settings generate() runs with: the panel's defaults (properties.setting_defaults), then the
    keywords given (the Generate operator's arguments; data-blocks as objects or names; seconds given
    without auto_duration: that duration), armature and its bone mapping (preset, overrides: as
    apply_motion takes them, default the armature's own mapping)."""
    import bpy

    from . import properties

    values = properties.setting_defaults()
    unknown = sorted(set(settings) - set(values))
    if unknown:
        raise TypeError(f"unknown setting {', '.join(unknown)}; the settings are {', '.join(sorted(values))}")
    if "seconds" in settings and "auto_duration" not in settings:
        settings["auto_duration"] = settings["seconds"] is None
    values.update(settings)
    if values["seconds"] is None:
        values["seconds"], values["auto_duration"] = 0.0, True
    for name, collection in properties.POINTER_SETTINGS.items():
        if isinstance(values.get(name), str):
            found = getattr(bpy.data, collection).get(values[name])
            if found is None:
                raise ValueError(f"no {collection[:-1]} named {values[name]!r}")
            values[name] = found
    if prompt:
        values["prompt"] = prompt
    elif values["prompt_text"] is not None:
        values["prompt"] = values["prompt_text"].as_string()
    values["prompt"] = values["prompt"].strip()
    if armature is None or getattr(armature, "type", None) != "ARMATURE":
        raise ValueError("generate needs an armature object; got "
                         + ("nothing" if armature is None else f"{armature.name} ({armature.type})"))
    rig = armature.flowmotion if hasattr(armature, "flowmotion") else None
    if preset is None:
        preset = rig.mapping_preset if rig is not None else "AUTO"
        overrides = rig.overrides() if rig is not None and overrides is None else overrides
    values.update(armature=armature, mapping_preset=preset, overrides=overrides)
    if values["start_frame"] == properties.setting_defaults()["start_frame"] and "start_frame" not in settings:
        values["start_frame"] = bpy.context.scene.frame_start
    return types.SimpleNamespace(**values)


def generate_take(armature, prompt="", *, generator=None, scene=None, name=None, progress=None, **settings) -> Take:
    """Generates onto armature as the Generate operator does with these arguments, synchronously (one
    undo step is the caller's to push) -> Take. generator: an object with flowmotion.Generator's
    generate and generate_timeline (default: default_generator()). name: the action's (default: the
    take's name, prompt and seed)."""
    import bpy

    from . import directing, jobs, operators

    scene = scene or bpy.context.scene
    values = generation_settings(armature, prompt, **settings)
    skeleton = package.source_skeleton()
    generator = generator or default_generator()
    request, plan, notes = directing.request_for(values, generator, scene=scene, skeleton=skeleton)
    job = jobs.GenerationJob(generator, request)
    if progress is not None:
        job._progress = progress
    motions = job.run().result()
    motion = motions[0]
    action = directing.write_take(values, motion, plan, name=name or operators.take_name(motion.prompt, motion.seed),
                                  scene=scene, skeleton=skeleton)
    return Take(action=action, motions=motions, plan=plan, notes=notes, warnings=list(job.warnings))


def generate(armature, prompt="", **settings):
    """generate_take(...).action: the action the generated motion went into. Every Generate operator
    argument is a keyword (prompt, seconds, seed, quality, start_from, end_pose, fill_keys,
    path_object, loop, keep_parts, layer_prompt, layer_parts, timeline, ...)."""
    return generate_take(armature, prompt, **settings).action


def extend(armature, prompt, seconds=2.0, **settings):
    """Appends `seconds` of the prompt's motion to the armature's active action, carrying on its last
    0.2 s (pose and speed) from its last frame -> the action (the same one)."""
    settings.update(start_from="ACTION", result_target="ACTIVE", seconds=seconds)
    return generate(armature, prompt, **settings)


def fill_between_keys(armature, prompt, frame_start=0, frame_end=0, keyed_only=False, **settings):
    """The active action's keyed poses from frame_start to frame_end (both 0: its keyed frames) become
    keys the motion passes through, the prompt's motion between them -> the action (default: a new one;
    result_target="ACTIVE" writes into the active action over the range). keyed_only: each key holds
    only the joints of the bones keyed on its frame (bone_mapping.joints_held_by), not the whole pose."""
    settings.update(fill_keys=True, fill_start=int(frame_start), fill_end=int(frame_end), fill_keyed_only=keyed_only)
    return generate(armature, prompt, **settings)


def follow_curve(armature, prompt, curve, speed="PROMPT", facing="PROMPT", **settings):
    """The pelvis follows the curve object over the motion: speed PROMPT (the prompt's) or CONSTANT;
    facing PROMPT, ALONG (the curve) or KEEP (the rig's present facing, sidestepping) -> the action."""
    settings.update(path_object=curve, path_speed=speed, path_facing=facing)
    return generate(armature, prompt, **settings)


def generate_loop(armature, prompt, loop="CYCLE", cycles_modifier=True, **settings):
    """A cyclic action: loop CYCLE (travels on, the root's location repeating with offset) or IN_PLACE
    (the pelvis comes back); cycles_modifier puts Cycles modifiers on its F-curves -> the action."""
    settings.update(loop=loop, cycles_modifier=cycles_modifier)
    return generate(armature, prompt, **settings)


def regenerate_parts(armature, prompt, keep=("lower_body",), layer_prompt="", layer_parts=(), **settings):
    """Keeps the body parts `keep` of the active action exactly and generates the rest from the prompt
    over its frames (optionally with a layer: layer_parts following layer_prompt) -> the action."""
    settings.update(keep_parts=set(keep), layer_prompt=layer_prompt, layer_parts=set(layer_parts))
    return generate(armature, prompt, **settings)


def generate_timeline(armature, rows, strip_per_row=False, **settings):
    """One motion of (prompt, seconds) rows in a row, up to 60 s, as one action -> the action; with
    strip_per_row, cut where the rows meet into an action and NLA strip a row on one new track, end to
    end -> the first row's action."""
    settings.update(use_timeline=True, timeline=tuple((str(p), float(s)) for p, s in rows),
                    timeline_strips=strip_per_row)
    return generate(armature, "", **settings)
