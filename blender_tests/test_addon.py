"""The add-on installs from its zip, registers cleanly, and its operators report in plain words."""

import os
import subprocess
import sys
import zipfile

import addon_utils
import bpy
import pytest

import addon_support
from addon_support import addon, addon_zip, installed, tiny_checkpoint  # noqa: F401  (fixtures)


def test_zip_carries_the_addon_the_package_the_compiled_module_and_the_model(addon_zip, tiny_checkpoint):
    with open(os.path.join(addon_support.REPOSITORY, "VERSION"), encoding="utf-8") as handle:
        assert os.path.basename(addon_zip) == f"flowmotion_blender-{handle.read().strip()}.zip"
    archive = zipfile.ZipFile(addon_zip)
    names = archive.namelist()
    for name in ("flowmotion_blender/__init__.py", "flowmotion_blender/retarget.py",
                 "flowmotion_blender/vendor/flowmotion/__init__.py"):
        assert name in names
    assert any(n.startswith("flowmotion_blender/vendor/flowmotion/_native") and n.endswith(".so") for n in names)
    for name, source in (("flowmotion-default.pt", tiny_checkpoint),
                         ("flowmotion-one-pass.pt", addon_support.tiny_one_pass(tiny_checkpoint))):
        with open(source, "rb") as handle:
            assert archive.read(f"flowmotion_blender/models/{name}") == handle.read()
        assert archive.getinfo(f"flowmotion_blender/models/{name}").compress_type == zipfile.ZIP_STORED


def test_zip_bundles_the_repositorys_models_and_builds_without_them(tmp_path, capfd):
    builder = addon_support.zip_builder()
    assert builder.DEFAULT_MODEL == os.path.join(addon_support.REPOSITORY, "models", "flowmotion-default.pt")
    assert builder.PREVIEW_MODEL == os.path.join(addon_support.REPOSITORY, "models", "flowmotion-one-pass.pt")
    path = builder.build(str(tmp_path), model=str(tmp_path / "absent.pt"), preview_model=str(tmp_path / "absent.pt"))
    assert not any(n.startswith("flowmotion_blender/models/") for n in zipfile.ZipFile(path).namelist())
    assert "no default model at" in capfd.readouterr().err


def test_zip_refuses_a_default_model_without_a_one_pass_preview_model(tmp_path, tiny_checkpoint):
    import flowmotion

    builder = addon_support.zip_builder()
    with pytest.raises(SystemExit, match="no preview model at .*absent.pt.*--guidance-teacher"):
        builder.build(str(tmp_path), model=tiny_checkpoint, preview_model=str(tmp_path / "absent.pt"))
    with pytest.raises(SystemExit, match="cannot be the preview model: it guides in two passes"):
        builder.build(str(tmp_path), model=tiny_checkpoint, preview_model=tiny_checkpoint)
    # Distilled from a teacher without a length estimator, it has none either.
    corpus = os.path.join(os.path.dirname(tiny_checkpoint), "corpus")
    flowmotion.train(corpus, tmp_path / "teacher.pt", steps=1, batch_size=4, **addon_support.TINY_NETWORK)
    flowmotion.train(corpus, tmp_path / "no-lengths.pt", steps=1, batch_size=4, threads=1,
                     guidance_teacher=tmp_path / "teacher.pt")
    with pytest.raises(SystemExit, match="cannot be the preview model: it has no length estimator"):
        builder.build(str(tmp_path), model=tiny_checkpoint, preview_model=str(tmp_path / "no-lengths.pt"))
    with pytest.raises(SystemExit, match="the preview model is no checkpoint"):
        builder.build(str(tmp_path), model=tiny_checkpoint,
                      preview_model=os.path.join(addon_support.REPOSITORY, "VERSION"))


def test_installed_addon_is_the_zip_copy_and_its_bundled_engine_loads(installed, tmp_path):
    assert "scripts" in os.path.dirname(installed.__file__)
    here = os.path.dirname(installed.__file__)
    assert installed.package.default_model() == os.path.join(here, "models", "flowmotion-default.pt")
    assert installed.package.preview_model() == os.path.join(here, "models", "flowmotion-one-pass.pt")
    vendor = installed.package.BUNDLED
    assert vendor.startswith(os.path.dirname(installed.__file__))
    # The bundled copy alone (a fresh interpreter, nothing else on its path) loads the compiled module.
    check = ("import sys; sys.path.insert(0, sys.argv[1]); import flowmotion; "
             "assert flowmotion.__file__.startswith(sys.argv[1]), flowmotion.__file__; "
             "print(flowmotion.runtime.loaded_blas()['kind'])")
    done = subprocess.run(["/usr/bin/python3", "-E", "-s", "-c", check, vendor], capture_output=True, text=True,
                          timeout=120, cwd=str(tmp_path))
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "openblas"


def test_register_and_unregister_twice(addon):
    for _ in range(2):
        addon.unregister()
        assert not hasattr(bpy.types.Scene, "flowmotion")
        assert not hasattr(bpy.ops.flowmotion, "generate") or "generate" not in dir(bpy.ops.flowmotion)
        addon.register()
        assert hasattr(bpy.types.Scene, "flowmotion")
        assert bpy.context.scene.flowmotion.quality == "STANDARD"
    addon_utils.disable(addon_support.ADDON_NAME, default_set=True)
    assert not hasattr(bpy.types.Scene, "flowmotion")
    addon_support.enable()
    assert hasattr(bpy.types.WindowManager, "flowmotion_job")


def test_generate_reports_no_armature_and_empty_prompt(addon):
    settings = bpy.context.scene.flowmotion
    with pytest.raises(RuntimeError, match="no armature selected"):
        bpy.ops.flowmotion.generate(prompt="a person waves")
    bpy.ops.object.armature_add()
    settings.prompt = "   "
    with pytest.raises(RuntimeError, match="the prompt is empty"):
        bpy.ops.flowmotion.generate()


def test_generate_reports_an_unmappable_armature(addon):
    bpy.ops.object.armature_add()  # one bone named "Bone"
    with pytest.raises(RuntimeError, match="required joints unmapped: pelvis, left_hip"):
        bpy.ops.flowmotion.generate(prompt="a person waves")


def test_engine_missing_gives_a_clear_message(addon, tmp_path):
    package = addon.package
    saved = sys.modules.pop("flowmotion")
    saved_path = list(sys.path)
    try:
        sys.path[:] = [p for p in sys.path if not os.path.isdir(os.path.join(p, "flowmotion"))]
        original = package.BUNDLED
        package.BUNDLED = str(tmp_path)
        with pytest.raises(package.FlowMotionUnavailable, match="engine could not be loaded.*make addon"):
            package.import_flowmotion(str(tmp_path / "nowhere"))
        package.BUNDLED = original
    finally:
        sys.path[:] = saved_path
        sys.modules["flowmotion"] = saved


def test_preview_skeleton_has_the_generators_joints(addon):
    from flowmotion import skeletons

    assert bpy.ops.flowmotion.create_preview_skeleton() == {"FINISHED"}
    armature = bpy.context.active_object
    skeleton = skeletons.get("humanml3d")
    parents = {b.name: (b.parent.name if b.parent else None) for b in armature.data.bones}
    names = list(skeleton.joint_names)
    assert parents == {n: (names[p] if p >= 0 else None) for n, p in zip(names, skeleton.parents)}
    assert bpy.context.scene.flowmotion.target == armature
    lowest = min(min(b.head_local.z, b.tail_local.z) for b in armature.data.bones)
    assert lowest == pytest.approx(0.0, abs=1e-6)


def test_applying_a_variation_is_one_undo_step(addon, reference_data):
    bpy.ops.flowmotion.create_preview_skeleton()
    armature = bpy.context.active_object
    bpy.ops.ed.undo_push(message="before")
    addon.jobs.LAST_MOTIONS[bpy.context.scene.name] = [addon_support.reference_motion(reference_data)]
    assert "UNDO" in bpy.types.FLOWMOTION_OT_apply_variation.bl_options
    assert bpy.ops.flowmotion.apply_variation(index=0) == {"FINISHED"}
    # Headless Blender does not push operator undo steps itself; the interface pushes one per operator.
    bpy.ops.ed.undo_push(message="apply variation")
    assert armature.animation_data.action is not None
    actions = [a.name for a in bpy.data.actions]
    assert len(actions) == 1
    name = armature.name
    bpy.ops.ed.undo()  # the undo reloads the data: earlier Python references are gone
    armature = bpy.data.objects[name]
    assert armature.animation_data is None or armature.animation_data.action is None
    assert len(bpy.data.actions) == 0


def test_detect_mapping_fills_the_editable_list(addon):
    addon_support.enable_rigify()
    bpy.ops.object.armature_basic_human_metarig_add()
    rig = bpy.context.active_object.flowmotion  # the list lives on the armature it maps
    assert bpy.ops.flowmotion.detect_mapping() == {"FINISHED"}
    rows = {item.joint: item.bone for item in rig.mapping}
    assert len(rows) == 22
    assert rows["left_elbow"] == "forearm.L" and rows["head"] == "spine.006"
    # Editing a row overrides the preset: the list's bones are what the next retarget uses.
    rig.mapping[[i.joint for i in rig.mapping].index("left_foot")].bone = ""
    assert rig.overrides()["left_foot"] is None
    assert rig.overrides()["left_elbow"] == "forearm.L"
