"""`make demo`: three sentences become keyframed actions on Rigify's human metarig, in headless Blender.

Run as `blender -b --factory-startup --python scripts/demo_blender.py -- --out demo [--model M]`.
Generates each prompt with the default model, retargets it onto the metarig through the add-on's API,
lays the actions out on NLA strips one after another, writes BVH and EXR files of each motion, renders a
contact sheet per motion (Workbench: several frames side by side), saves demo/demo.blend and prints where
everything is and how long each step took.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import bpy
import numpy as np
from mathutils import Vector

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [os.path.join(REPOSITORY, "python"), os.path.join(REPOSITORY, "addon")]

from flowmotion_blender import api, jobs, package, properties, stand_in  # noqa: E402

# Each prompt with the length the corpus's clips of it have (a circle takes 5-9 s, two forward jumps
# alone 3 s): a model asked to fill a longer span adds actions the prompt never named.
PROMPTS = {
    "a person walks forward and waves with the right hand": 6.0,
    "a person jumps forward twice": 3.0,
    "a person walks in a clockwise circle": 7.0,
}
SEED = 0
QUALITY = "STANDARD"
GAP_FRAMES = 12  # between consecutive NLA strips
SHEET_FRAMES = 6  # frames side by side in a contact sheet
SHEET_TILE = (240, 320)  # width, height of one frame of a contact sheet, pixels
CAMERA_OFFSET = Vector((2.5, -4.0, 0.5))  # from the body's root: a three-quarter view from the front
BACKGROUND = (0.62, 0.68, 0.75)


class Timings:
    def __init__(self):
        self.rows = []

    def run(self, step, action):
        start = time.perf_counter()
        result = action()
        self.rows.append((step, time.perf_counter() - start))
        return result

    def format(self) -> str:
        width = max(len(step) for step, _ in self.rows)
        lines = [f"{'step':<{width}}  seconds", "-" * (width + 9)]
        lines += [f"{step:<{width}}  {seconds:7.2f}" for step, seconds in self.rows]
        lines.append(f"{'total':<{width}}  {sum(s for _, s in self.rows):7.2f}")
        return "\n".join(lines)


def new_scene_with_metarig():
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.preferences.addon_enable(module="rigify")  # --factory-startup leaves it off
    bpy.ops.object.armature_human_metarig_add()
    metarig = bpy.context.active_object
    bpy.ops.mesh.primitive_plane_add(size=40.0)
    bpy.context.active_object.name = "Floor"
    return metarig


def root_world_position(armature) -> Vector:
    root = next(bone for bone in armature.pose.bones if bone.parent is None)
    return armature.matrix_world @ root.head


def render_contact_sheet(scene, armature, action, path: str) -> str:
    """SHEET_FRAMES frames of the action spread over its range, side by side in one PNG (Workbench)."""
    armature.animation_data.action = action
    start, end = (int(v) for v in action.frame_range)
    camera = scene.camera
    tile_width, tile_height = SHEET_TILE
    sheet = np.zeros((tile_height, tile_width * SHEET_FRAMES, 4), dtype=np.float32)
    tile_path = os.path.join(bpy.app.tempdir, "flowmotion_tile.png")
    for index, frame in enumerate(np.linspace(start, end, SHEET_FRAMES).round().astype(int)):
        scene.frame_set(int(frame))
        target = root_world_position(armature)
        camera.location = target + CAMERA_OFFSET
        camera.rotation_euler = (target - camera.location).to_track_quat("-Z", "Y").to_euler()
        scene.render.filepath = tile_path
        bpy.ops.render.render(write_still=True)
        image = bpy.data.images.load(tile_path)
        pixels = np.empty(tile_width * tile_height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
        bpy.data.images.remove(image)
        sheet[:, index * tile_width:(index + 1) * tile_width] = pixels.reshape(tile_height, tile_width, 4)
    out = bpy.data.images.new("contact_sheet", tile_width * SHEET_FRAMES, tile_height, alpha=True)
    out.pixels.foreach_set(sheet.ravel())
    out.filepath_raw = path
    out.file_format = "PNG"
    out.save()
    bpy.data.images.remove(out)
    return path


def configure_render(scene) -> None:
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.light = "STUDIO"
    scene.display.shading.color_type = "OBJECT"
    scene.render.resolution_x, scene.render.resolution_y = SHEET_TILE
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.world = bpy.data.worlds.new("DemoWorld")
    scene.world.color = BACKGROUND
    camera_data = bpy.data.cameras.new("DemoCamera")
    camera = bpy.data.objects.new("DemoCamera", camera_data)
    scene.collection.objects.link(camera)
    scene.camera = camera


def slug(prompt: str) -> str:
    return "_".join(prompt.lower().split()[2:6])


def main(argv) -> int:
    parser = argparse.ArgumentParser(prog="demo_blender.py")
    parser.add_argument("--out", default="demo")
    parser.add_argument("--model", default="", help="generator checkpoint (default: the bundled model)")
    args = parser.parse_args(argv)
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    timings = Timings()

    model = package.model_file(args.model)
    generator = timings.run("load the model", lambda: package.load_generator(model))
    metarig = timings.run("scene: Rigify human metarig", new_scene_with_metarig)
    scene = bpy.context.scene
    configure_render(scene)
    stand_in.add_stand_in_body(metarig, scene)  # renders show no bones
    skeleton = package.source_skeleton()
    steps, solver = properties.QUALITY_PRESETS[QUALITY]

    written, actions = [], []
    for prompt, seconds in PROMPTS.items():
        name = slug(prompt)
        request = jobs.GenerationRequest(prompt=prompt, seconds=seconds, seed=SEED, variations=1, guidance=2.5,
                                         steps=steps, solver=solver)
        motion = timings.run(f"generate: {name}", lambda: jobs.GenerationJob(generator, request).run().result()[0])
        if len(motion.clauses) > 1:
            print(f"flowmotion demo: {prompt!r} composed of {len(motion.clauses)} clauses: "
                  f"{' | '.join(motion.clauses)}")
        contacts = jobs.contacts_of(motion, skeleton)
        action = timings.run(f"retarget + keys: {name}", lambda: api.apply_motion(
            metarig, motion.joints, contacts, foot_lock=True, name=name, source_fps=motion.fps, skeleton=skeleton))
        action.use_fake_user = True
        actions.append((name, action))
        for extension in ("bvh", "exr"):
            path = os.path.join(out, f"{name}.{extension}")
            timings.run(f"write {extension.upper()}: {name}", lambda: motion.save(path))
            written.append(path)
        sheet = os.path.join(out, f"{name}.png")
        written.append(timings.run(f"contact sheet: {name}",
                                   lambda: render_contact_sheet(scene, metarig, action, sheet)))

    # One NLA track per motion, the strips one after another.
    frame = scene.frame_start
    for name, action in actions:
        track = metarig.animation_data.nla_tracks.new()
        track.name = name
        track.strips.new(name, frame, action)
        frame += int(action.frame_range[1] - action.frame_range[0]) + GAP_FRAMES
    metarig.animation_data.action = None
    scene.frame_end = frame - GAP_FRAMES
    blend = os.path.join(out, "demo.blend")
    timings.run("save demo.blend", lambda: bpy.ops.wm.save_as_mainfile(filepath=blend))
    written.append(blend)

    print(f"\nFlowMotion demo: {len(PROMPTS)} prompts with {model} ({QUALITY.lower()} quality, {steps} steps)")
    print(timings.format())
    print("\nfiles:")
    for path in written:
        print(f"  {path}  ({os.path.getsize(path):,} bytes)")
    return 0


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    sys.exit(main(argv))
