"""The headless batch entry point with a real (tiny) model: a prompts file -> actions saved in the
.blend, BVH / FBX / glTF files and preview renders, in process and from Blender's command line."""

import json
import os
import subprocess

import bpy
import numpy as np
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
    assert [(line.prompt, line.seconds, line.seed) for line in lines] == [
        ("a person walks", 3.0, 7), ("a person jumps", None, 1), ("a person waves", None, 11)]
    path.write_text("a person walks | three\n")
    with pytest.raises(ValueError, match=r"prompts.txt:1: seconds must be a number"):
        batch.read_prompts(str(path))


@pytest.mark.parametrize("entry, message", [
    ({"timeline": [["a person walks", None]]}, r"entry 1: timeline must be \[\[prompt, seconds\], \.\.\.\]"),
    ({"timeline": [[3, 2]]}, r"entry 1: timeline must be"),
    ({"prompt": "a person waves", "keep_parts": 5}, r"entry 1: keep_parts must be a body part or a list of them"),
    ({"prompt": "a person waves", "layer_parts": [["arms"]]}, r"entry 1: layer_parts must be a body part or a list"),
])
def test_json_prompts_of_the_wrong_type_are_refused_naming_the_entry(batch, tmp_path, entry, message):
    path = tmp_path / "prompts.json"
    path.write_text(json.dumps([entry]))
    with pytest.raises(ValueError, match=message):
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


def still_pixels(path):
    image = bpy.data.images.load(str(path))
    pixels = np.empty(image.size[0] * image.size[1] * 4, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return pixels.reshape(-1, 4)[:, :3]


def test_stills_of_a_rig_without_a_mesh_show_a_stand_in_body(batch, tiny_checkpoint, tmp_path, capfd):
    from flowmotion_blender import stand_in

    bpy.data.objects.remove(bpy.data.objects["Cube"])  # the factory scene's camera stays, looking at the origin
    addon_support.enable_rigify()
    bpy.ops.object.armature_human_metarig_add()
    bpy.context.active_object.name = "Hero"
    prompts = tmp_path / "prompts.txt"
    prompts.write_text("a person walks forward | 2 | 5\na person jumps | 2 | 6\n")
    objects = len(bpy.data.objects)
    written = batch.main(["--prompts", str(prompts), "--armature", "Hero", "--out", str(tmp_path / "out"),
                          "--render", "WORKBENCH", "--render-size", "160x90", "--quality", "DRAFT",
                          "--model", tiny_checkpoint, "--no-save"])
    assert "Hero has no mesh and an armature does not render" in capfd.readouterr().out
    stills = [still_pixels(p) for p in written if p.endswith(".png")]
    assert len(stills) == 2
    background = stills[0][0]  # a corner: the world's colour
    for still in stills:
        body = np.abs(still - background).max(axis=1) > 0.05
        print(f"\na still: {body.mean() * 100:.1f}% of its pixels off the background")
        assert body.mean() > 0.005
    changed = (np.abs(stills[0] - stills[1]).max(axis=1) > 0.05).mean()
    print(f"the two prompts' stills differ in {changed * 100:.1f}% of their pixels")
    assert changed > 0.002
    # The stand-in is gone once rendered; a rig that has a mesh renders as it is.
    assert len(bpy.data.objects) == objects and stand_in.COLLECTION_NAME not in bpy.data.collections
    assert not stand_in.has_body(bpy.data.objects["Hero"], bpy.context.scene)
    bpy.ops.mesh.primitive_cube_add()
    bpy.context.active_object.modifiers.new("rig", "ARMATURE").object = bpy.data.objects["Hero"]
    assert stand_in.has_body(bpy.data.objects["Hero"], bpy.context.scene)


def test_a_stand_in_limb_follows_its_bone(addon):
    from flowmotion_blender import stand_in
    from test_addon_retarget import add_rig
    from flowmotion import skeletons

    armature, _ = add_rig("mixamo", skeletons.get("humanml3d"))  # centimetres under a 1/100 scale
    bone = armature.pose.bones["mixamorig:LeftForeArm"]
    bone.rotation_mode = "QUATERNION"
    bone.rotation_quaternion = (0.9, 0.3, 0.2, 0.1)  # posed when the body is made
    bpy.context.view_layer.update()
    body = stand_in.add_stand_in_body(armature, bpy.context.scene)
    limb = body.objects["limb mixamorig:LeftForeArm"]
    for rotation in ((0.9, 0.3, 0.2, 0.1), (0.7, -0.2, 0.5, 0.4)):
        bone.rotation_quaternion = rotation
        bpy.context.view_layer.update()
        head = armature.matrix_world @ bone.head
        tail = armature.matrix_world @ bone.tail
        corners = np.array([tuple(limb.matrix_world @ v.co) for v in limb.data.vertices])
        axis = (tail - head).normalized()
        along = (corners - np.array(head)) @ np.array(axis)
        across = np.linalg.norm(corners - np.array(head) - along[:, None] * np.array(axis), axis=1)
        np.testing.assert_allclose(sorted(set(np.round(along, 6))), [0.0, (tail - head).length], atol=1e-5)
        np.testing.assert_allclose(across, stand_in.LIMB_RADIUS * np.sqrt(2), rtol=1e-4)
