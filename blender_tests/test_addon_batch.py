"""The headless batch entry point with a real (tiny) model: a prompts file -> actions saved in the
.blend, BVH / FBX / glTF files and preview renders, in process and from Blender's command line."""

import os
import subprocess

import bpy
import pytest

import addon_support
from addon_support import addon, addon_zip, installed, tiny_checkpoint  # noqa: F401  (fixtures)

STEMS = ("001_a_person_walks_forward", "002_a_person_turns_around")


@pytest.fixture
def batch(addon):
    import flowmotion_blender.batch

    return flowmotion_blender.batch


def hero_scene(tmp_path):
    """A saved .blend holding a Rigify metarig named Hero, and a prompts file for it."""
    addon_support.enable_rigify()
    bpy.ops.object.armature_basic_human_metarig_add()
    bpy.context.active_object.name = "Hero"
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    prompts = tmp_path / "prompts.txt"
    prompts.write_text("# two prompts\na person walks forward | 2 | 5\n\na person turns around | 1.5\n")
    return blend, prompts


def check_outputs(out, blend, extensions, fps):
    assert sorted(os.listdir(out)) == sorted(f"{stem}.{ext}" for stem in STEMS for ext in extensions)
    for name in os.listdir(out):
        assert os.path.getsize(os.path.join(out, name)) > 0, name
    bvh = (out / f"{STEMS[0]}.bvh").read_text()
    assert bvh.startswith("HIERARCHY") and "ROOT spine" in bvh
    assert f"Frames: {addon_support.expected_frames(40, fps)}" in bvh  # 2 s at 20 fps, resampled
    bpy.ops.wm.open_mainfile(filepath=str(blend))  # the saved file keeps every action
    assert sorted(a.name for a in bpy.data.actions) == list(STEMS)
    frames = [a.frame_range[1] - a.frame_range[0] + 1 for a in sorted(bpy.data.actions, key=lambda a: a.name)]
    assert frames == [addon_support.expected_frames(40, fps), addon_support.expected_frames(30, fps)]


def test_prompts_file_parsing(batch, tmp_path):
    path = tmp_path / "prompts.txt"
    path.write_text("# a comment\n\na person walks | 3 | 7\n  a person jumps  \na person waves | | 11\n")
    lines = batch.read_prompts(str(path))
    assert [(l.prompt, l.seconds, l.seed) for l in lines] == [
        ("a person walks", 3.0, 7), ("a person jumps", None, 1), ("a person waves", None, 11)]
    path.write_text("a person walks | three\n")
    with pytest.raises(ValueError, match=r"prompts.txt:1: seconds must be a number"):
        batch.read_prompts(str(path))


def test_batch_main_writes_actions_exports_and_workbench_renders(batch, tiny_checkpoint, tmp_path):
    blend, prompts = hero_scene(tmp_path)
    out = tmp_path / "out"
    written = batch.main(["--prompts", str(prompts), "--armature", "Hero", "--out", str(out), "--fbx", "--gltf",
                          "--render", "WORKBENCH", "--render-size", "48x27", "--quality", "DRAFT",
                          "--model", tiny_checkpoint])
    assert str(blend) in written
    check_outputs(out, blend, ("bvh", "fbx", "glb", "png"), bpy.context.scene.render.fps)


def test_batch_from_blenders_command_line_with_cycles(installed, tiny_checkpoint, tmp_path):
    blend, prompts = hero_scene(tmp_path)
    fps = bpy.context.scene.render.fps
    out = tmp_path / "out"
    # The documented command, in a fresh Blender that finds the installed add-on in the scripts folder.
    scripts = os.path.dirname(os.path.dirname(os.path.dirname(installed.__file__)))
    command = ["blender", "-b", str(blend), "--python-exit-code", "1", "--python-expr",
               "import flowmotion_blender.batch as b; b.main()", "--", "--prompts", str(prompts), "--armature",
               "Hero", "--out", str(out), "--render", "CYCLES", "--render-size", "32x18", "--quality", "DRAFT",
               "--model", tiny_checkpoint]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, BLENDER_USER_SCRIPTS=scripts))
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "flowmotion batch: 'a person turns around'" in done.stdout
    check_outputs(out, blend, ("bvh", "png"), fps)


def test_batch_names_a_missing_armature(batch, tmp_path):
    with pytest.raises(ValueError, match="no armature named 'Nobody'"):
        batch.run([], "Nobody", str(tmp_path), generator=object())
