"""`make demo`'s script (scripts/demo_blender.py) end to end, with the session's tiny model."""

import importlib.util
import os

import bpy
import numpy as np

import addon_support
from addon_support import tiny_checkpoint  # noqa: F401  (fixture)


def load_demo():
    path = os.path.join(addon_support.REPOSITORY, "scripts", "demo_blender.py")
    spec = importlib.util.spec_from_file_location("demo_blender", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_demo_writes_three_actions_on_nla_strips_files_and_contact_sheets(tiny_checkpoint, tmp_path):
    from flowmotion import io

    demo = load_demo()
    assert demo.main(["--out", str(tmp_path), "--model", tiny_checkpoint]) == 0
    names = [demo.slug(prompt) for prompt in demo.PROMPTS]
    assert len(set(names)) == 3
    source_frames = [round(seconds * 20) for seconds in demo.PROMPTS.values()]
    assert len(set(source_frames)) == 3
    for name, frames in zip(names, source_frames):
        bvh = io.read_bvh(str(tmp_path / f"{name}.bvh"))
        assert bvh.joints.shape == (frames, 22, 3)
        assert (tmp_path / f"{name}.exr").stat().st_size > 0
        sheet = bpy.data.images.load(str(tmp_path / f"{name}.png"))
        width, height = demo.SHEET_TILE
        assert tuple(sheet.size) == (width * demo.SHEET_FRAMES, height)
        pixels = np.empty(sheet.size[0] * sheet.size[1] * 4, dtype=np.float32)
        sheet.pixels.foreach_get(pixels)
        assert pixels.reshape(-1, 4)[:, :3].std() > 0.01  # a picture, not a blank
        bpy.data.images.remove(sheet)

    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "demo.blend"))
    metarig = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    tracks = metarig.animation_data.nla_tracks
    assert [t.name for t in tracks] == names
    strips = [t.strips[0] for t in tracks]
    assert [s.action.name for s in strips] == names
    # One after another, with the gap between them, none overlapping.
    for first, second in zip(strips, strips[1:]):
        assert second.frame_start == first.frame_end + demo.GAP_FRAMES
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    assert [int(s.action.frame_range[1] - s.action.frame_range[0]) + 1 for s in strips] == [
        addon_support.expected_frames(frames, fps) for frames in source_frames]
