"""Headless batch generation: a file of prompts -> actions in the .blend, BVH (and FBX / glTF) files,
optional preview renders (a still of each motion's middle frame through the scene's camera; a rig
without a mesh is shown as a box around each deforming bone, only while rendering).

    blender -b scene.blend --python-expr "import flowmotion_blender.batch as b; b.main()" -- \\
        --prompts prompts.txt --armature Armature --out results [--fbx] [--gltf] [--render WORKBENCH]
        [--model file.pt] [--quality DRAFT] [--no-save] [--no-compose]

Each line of the prompts file is `prompt | seconds | seed` (seconds and seed optional: without seconds,
the duration the prompt's words imply; empty lines and lines starting with # are skipped). The add-on
must be installed (it is imported as flowmotion_blender; it need not be enabled). The model: --model,
else the one set in the add-on preferences when the add-on is enabled, else the bundled default model.

A prompts file ending in .json directs the motions: a list of objects, each with "prompt" and any of
"seconds", "seed" and the Generate operator's arguments (the panel's settings), data-blocks by name,
sets of body parts as lists, and two shorthands: "extend": seconds appended to the armature's active
action (start_from ACTION into the active action), "timeline": [[prompt, seconds], ...] (one motion
of those rows; use_timeline). For example:

    [{"prompt": "a person walks forward", "seconds": 3, "loop": "CYCLE"},
     {"prompt": "a person walks", "path_object": "Path", "path_speed": "CONSTANT", "path_facing": "ALONG"},
     {"prompt": "a person jumps", "extend": 1.5},
     {"prompt": "a person waves", "keep_parts": ["lower_body"], "result_target": "NEW"},
     {"timeline": [["a person walks forward", 4], ["a person sits down", 3]]}]

Entries run in order on the one armature, so that an entry can continue or fill what the one before made.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import sys
from typing import Optional

import bpy

from . import api, package, preferences, properties, stand_in

RENDER_ENGINES = {"WORKBENCH": "BLENDER_WORKBENCH", "CYCLES": "CYCLES"}
RENDER_SIZE = (480, 270)
CYCLES_SAMPLES = 8


@dataclasses.dataclass(frozen=True)
class PromptLine:
    prompt: str
    seconds: Optional[float]  # None: the duration the prompt's words imply
    seed: int
    # The Generate operator's other arguments (a JSON prompts file's directing), by name.
    settings: dict = dataclasses.field(default_factory=dict)


# A JSON entry's keys besides the Generate operator's arguments.
JSON_SHORTHANDS = ("extend",)
_BATCH_OWN = ("quality", "guidance", "foot_lock", "compose", "mapping_preset")  # set by the command line


def _is_number(value) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float))


def read_json_prompts(path: str, default_seed: int = 0) -> list:
    """Parses a JSON prompts file (see the module's docstring); errors name the file and entry."""
    from . import properties

    try:
        with open(path, encoding="utf-8") as handle:
            entries = json.load(handle)
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not JSON: {error}") from None
    if not isinstance(entries, list):
        raise ValueError(f"{path}: expected a list of objects, got {type(entries).__name__}")
    known = set(properties.GENERATE_SETTINGS) | set(JSON_SHORTHANDS) | {"prompt", "seconds", "seed"}
    lines = []
    for number, entry in enumerate(entries, 1):
        where = f"{path}: entry {number}"
        if not isinstance(entry, dict):
            raise ValueError(f"{where}: expected an object, got {entry!r}")
        unknown = sorted(set(entry) - known)
        if unknown:
            raise ValueError(f"{where}: unknown key {', '.join(map(repr, unknown))}; the keys are "
                             f"{', '.join(sorted(known))}")
        settings = {k: v for k, v in entry.items() if k not in ("prompt", "seconds", "seed")}
        seconds, seed = entry.get("seconds"), entry.get("seed", default_seed + len(lines))
        if seconds is not None and not _is_number(seconds):
            raise ValueError(f"{where}: seconds must be a number, got {seconds!r}")
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise ValueError(f"{where}: seed must be a whole number, got {seed!r}")
        if "extend" in settings:
            extend = settings.pop("extend")
            if not _is_number(extend):
                raise ValueError(f"{where}: extend is the seconds to append, got {extend!r}")
            settings.update(start_from="ACTION", result_target="ACTIVE")
            seconds = float(extend)
        if "timeline" in settings:
            rows = settings["timeline"]
            if not (isinstance(rows, list) and all(isinstance(r, list) and len(r) == 2 and isinstance(r[0], str)
                                                   and _is_number(r[1]) for r in rows)):
                raise ValueError(f"{where}: timeline must be [[prompt, seconds], ...], got {rows!r}")
            settings["timeline"] = tuple((p, float(t)) for p, t in rows)
            settings.setdefault("use_timeline", True)
        for name in ("keep_parts", "layer_parts"):
            if name in settings:
                parts = settings[name]
                if not (isinstance(parts, str) or isinstance(parts, list) and all(isinstance(p, str) for p in parts)):
                    raise ValueError(f"{where}: {name} must be a body part or a list of them, got {parts!r}")
                settings[name] = {parts} if isinstance(parts, str) else set(parts)
        prompt = entry.get("prompt", "")
        if not isinstance(prompt, str) or not (prompt.strip() or settings.get("use_timeline")):
            raise ValueError(f"{where}: needs a prompt (or a timeline)")
        lines.append(PromptLine(prompt.strip(), None if seconds is None else float(seconds), seed, settings))
    return lines


def read_prompts(path: str, default_seed: int = 0) -> list:
    """Parses a prompts file (a .json one: read_json_prompts); errors name the file and line."""
    if path.lower().endswith(".json"):
        return read_json_prompts(path, default_seed)
    lines = []
    with open(path, encoding="utf-8") as handle:
        for number, raw in enumerate(handle, 1):
            text = raw.strip()
            if not text or text.startswith("#"):
                continue
            fields = [f.strip() for f in text.split("|")]
            if len(fields) > 3 or not fields[0]:
                raise ValueError(f"{path}:{number}: expected 'prompt | seconds | seed', got {text!r}")
            try:
                seconds = float(fields[1]) if len(fields) > 1 and fields[1] else None
                seed = int(fields[2]) if len(fields) > 2 and fields[2] else default_seed + len(lines)
            except ValueError:
                raise ValueError(f"{path}:{number}: seconds must be a number and seed a whole number, "
                                 f"got {text!r}") from None
            lines.append(PromptLine(fields[0], seconds, seed))
    return lines


def _slug(index: int, prompt: str) -> str:
    return f"{index:03d}_" + (re.sub(r"[^a-z0-9]+", "_", prompt.lower()).strip("_")[:40] or "motion")


def _export(armature, frames, base: str, formats) -> list:
    """Exports the armature over frames (start, end) as BVH (always) and the formats asked for -> paths."""
    scene = bpy.context.scene
    start, end = (int(v) for v in frames)
    scene.frame_start, scene.frame_end = start, end
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == armature)
    bpy.context.view_layer.objects.active = armature
    written = [base + ".bvh"]
    bpy.ops.export_anim.bvh(filepath=written[-1], frame_start=start, frame_end=end, rotate_mode="NATIVE")
    if "fbx" in formats:
        written.append(base + ".fbx")
        bpy.ops.export_scene.fbx(filepath=written[-1], use_selection=True, object_types={"ARMATURE"},
                                 bake_anim=True, bake_anim_use_nla_strips=False)
    if "gltf" in formats:
        written.append(base + ".glb")
        bpy.ops.export_scene.gltf(filepath=written[-1], use_selection=True, export_animations=True)
    return written


def _render(frames, path: str, engine: str, size) -> str:
    """A still of the motion's middle frame (the gpu module is never touched: headless safe)."""
    scene = bpy.context.scene
    scene.render.engine = RENDER_ENGINES[engine]
    if engine == "CYCLES":
        scene.cycles.device = "CPU"
        scene.cycles.samples = CYCLES_SAMPLES
        scene.cycles.use_denoising = False  # this Blender's Cycles fails with denoising on
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    start, end = frames
    scene.frame_set(int((start + end) / 2))
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    return path


def _configured_model() -> str:
    """The model file of the add-on preferences when the add-on is enabled, else the default one."""
    addon = bpy.context.preferences.addons.get(preferences.ADDON_ID)
    return preferences.model_path(addon.preferences) if addon is not None else package.model_file()


def run(prompts, armature_name: str, out: str, *, generator=None, formats=(), render=None,
        quality="STANDARD", guidance=2.5, foot_lock=True, preset="AUTO", save=True,
        render_size=RENDER_SIZE, compose=True) -> list:
    """Generates each PromptLine onto the armature named armature_name. generator: an object with
    generate(...) as flowmotion.Generator has (default: the configured model). -> written paths."""
    armature = bpy.data.objects.get(armature_name)
    if armature is None or armature.type != "ARMATURE":
        raise ValueError(f"no armature named {armature_name!r} in {bpy.data.filepath or 'the scene'}; "
                         f"armatures: {', '.join(o.name for o in bpy.data.objects if o.type == 'ARMATURE') or 'none'}")
    if generator is None:
        generator = package.load_generator(_configured_model())
    os.makedirs(out, exist_ok=True)
    if quality not in properties.QUALITY_PRESETS:
        raise ValueError(f"unknown quality {quality!r}; expected one of {', '.join(properties.QUALITY_PRESETS)}")
    scene = bpy.context.scene
    if render and scene.camera is None:
        raise ValueError(f"--render needs a camera in the scene ({bpy.data.filepath or 'the scene'} has none)")
    body = None
    if render and not stand_in.has_body(armature, scene):
        print(f"flowmotion batch: {armature.name} has no mesh and an armature does not render: the stills show "
              "a box around each deforming bone (not saved in the .blend)")
        body = stand_in.add_stand_in_body(armature, scene)
    try:
        written = _generate_each(prompts, armature, out, generator, formats, render, render_size,
                                 dict(quality=quality, guidance=guidance, foot_lock=foot_lock, compose=compose,
                                      preset=preset))
    finally:
        if body is not None:
            stand_in.remove_stand_in_body(body)
    if save and bpy.data.filepath:
        bpy.ops.wm.save_mainfile()
        written.append(bpy.data.filepath)
    return written


def _generate_each(prompts, armature, out, generator, formats, render, render_size, options) -> list:
    """run's loop: each line generated, exported and rendered -> written paths."""
    written = []
    for index, line in enumerate(prompts, 1):
        settings = dict(getattr(line, "settings", None) or {})
        timeline = settings.get("timeline") if settings.get("use_timeline") else None
        name = _slug(index, line.prompt or " ".join(p for p, _ in timeline or ()))
        # The action kept in the saved .blend though only the last one is assigned (a fake user).
        take = api.generate_take(armature, line.prompt, generator=generator, name=name, seconds=line.seconds,
                                 seed=line.seed, **options, **settings)
        action, frames = take.action, take.action.frame_range
        if take.plan is not None and take.plan.timeline_strips:  # the new track's strips play, end to end
            armature.animation_data.action = None
            strips = armature.animation_data.nla_tracks[-1].strips
            frames = (strips[0].frame_start, strips[-1].frame_end)
        base = os.path.join(out, name)
        written += _export(armature, frames, base, formats)
        if render:
            written.append(_render(frames, base + ".png", render, render_size))
        print(f"flowmotion batch: {line.prompt or 'timeline'!r} -> {action.name}")
    return written


def main(argv=None) -> list:
    argv = sys.argv[sys.argv.index("--") + 1:] if argv is None and "--" in sys.argv else (argv or [])
    parser = argparse.ArgumentParser(prog="flowmotion_blender.batch", description=__doc__.splitlines()[0])
    parser.add_argument("--prompts", required=True,
                        help="file of 'prompt | seconds | seed' lines, or a .json list of directed entries")
    parser.add_argument("--armature", required=True, help="name of the armature object to animate")
    parser.add_argument("--out", required=True, help="folder for BVH, FBX, glTF and renders")
    parser.add_argument("--fbx", action="store_true")
    parser.add_argument("--gltf", action="store_true")
    parser.add_argument("--render", choices=sorted(RENDER_ENGINES), help="render a still per prompt")
    parser.add_argument("--quality", choices=sorted(properties.QUALITY_PRESETS), default="STANDARD")
    parser.add_argument("--render-size", default="x".join(map(str, RENDER_SIZE)), metavar="WxH",
                        help="size of the preview renders in pixels")
    parser.add_argument("--model", help="generator checkpoint (default: the add-on's model)")
    parser.add_argument("--no-save", action="store_true", help="do not save the .blend")
    parser.add_argument("--no-compose", action="store_true",
                        help="generate prompts of several actions as one sentence, not clause by clause")
    args = parser.parse_args(argv)
    formats = [f for f in ("fbx", "gltf") if getattr(args, f)]
    try:
        size = tuple(int(v) for v in args.render_size.lower().split("x"))
    except ValueError:
        size = ()
    if len(size) != 2 or min(size) < 1:
        parser.error(f"--render-size must be WIDTHxHEIGHT in pixels, e.g. 480x270; got {args.render_size!r}")
    generator = package.load_generator(package.model_file(args.model)) if args.model else None
    return run(read_prompts(args.prompts), args.armature, args.out, generator=generator, formats=formats,
               render=args.render, quality=args.quality, save=not args.no_save, render_size=size,
               compose=not args.no_compose)
