"""What a user meets in a working session, with a real (tiny) model: takes kept in the saved file, each
armature's own bone mapping, the generator's warnings where they can be seen, Generate called from a
script with arguments, no redo panel but one undo step, take names, durations, frame counts and the
scene's frame range."""

import bpy
import pytest

import addon_support
from addon_support import addon, addon_zip, installed, skeleton, tiny_checkpoint  # noqa: F401  (fixtures)
from test_addon_generate import SCENE_FPS, generated_frames, settings  # noqa: F401  (fixture)
from test_addon_retarget import add_rig


def stdout_of(capfd) -> str:
    """What Blender printed (headless Blender prints each operator report as 'Kind: message')."""
    return capfd.readouterr().out


# ----------------------------------------------------------------------------------------------------
# 1. Takes survive saving


def test_every_take_is_in_the_saved_file_and_can_still_be_deleted(addon, settings, skeleton, tmp_path):
    armature, _ = add_rig("preview", skeleton)
    settings.variations = 2
    for seed in (0, 10, 20):  # three takes with "New action": each replaces the one before on the armature
        settings.seed = seed
        assert bpy.ops.flowmotion.generate(prompt="a person walks forward") == {"FINISHED"}
    assert bpy.ops.flowmotion.apply_variation(index=1) == {"FINISHED"}  # a fourth: seed 21
    settings.result_target = "NLA"
    assert bpy.ops.flowmotion.generate(prompt="a person jumps") == {"FINISHED"}
    names = sorted(a.name for a in bpy.data.actions)
    assert len(names) == 5
    path = str(tmp_path / "takes.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    assert sorted(a.name for a in bpy.data.actions) == names
    assert all(a.use_fake_user for a in bpy.data.actions)
    # Deleting one deliberately still works: without its fake user, an unused take is not saved.
    dropped = next(a for a in bpy.data.actions if a.name.endswith(" [seed 0]"))
    dropped.use_fake_user = False
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    assert sorted(a.name for a in bpy.data.actions) == [n for n in names if not n.endswith(" [seed 0]")]


# ----------------------------------------------------------------------------------------------------
# 2. Each armature keeps its own bone mapping; errors are one line


def test_each_armature_keeps_its_own_bone_mapping(addon, settings, skeleton):
    mixamo, _ = add_rig("mixamo", skeleton)
    bpy.context.view_layer.objects.active = mixamo
    assert bpy.ops.flowmotion.detect_mapping() == {"FINISHED"}
    metarig, _ = add_rig("basic_human", skeleton)  # now the active object
    # The Mixamo rig's list is its own: the metarig is mapped by its own names.
    assert bpy.ops.flowmotion.generate(prompt="a person walks forward") == {"FINISHED"}
    assert metarig.animation_data.action is not None
    assert len(metarig.flowmotion.mapping) == 0 and mixamo.flowmotion.mapping[0].bone == "mixamorig:Hips"
    assert bpy.ops.flowmotion.detect_mapping() == {"FINISHED"}
    rows = {i.joint: i.bone for i in metarig.flowmotion.mapping}
    assert rows["pelvis"] == "spine" and rows["left_elbow"] == "forearm.L"
    assert {i.joint: i.bone for i in mixamo.flowmotion.mapping}["left_elbow"] == "mixamorig:LeftForeArm"
    settings.target = mixamo
    assert bpy.ops.flowmotion.generate(prompt="a person walks forward") == {"FINISHED"}
    assert mixamo.animation_data.action is not None


def test_a_mapping_list_from_another_rig_is_mapped_afresh_with_a_note(addon, settings, skeleton):
    mixamo, _ = add_rig("mixamo", skeleton)
    bpy.context.view_layer.objects.active = mixamo
    bpy.ops.flowmotion.detect_mapping()
    metarig, _ = add_rig("basic_human", skeleton)
    for row in mixamo.flowmotion.mapping:  # a list that fits none of the metarig's bones
        item = metarig.flowmotion.mapping.add()
        item.joint, item.bone = row.joint, row.bone
    assert bpy.ops.flowmotion.generate(prompt="a person walks forward") == {"FINISHED"}
    assert metarig.animation_data.action is not None
    assert "names none of its bones: mapped by name instead" in bpy.context.window_manager.flowmotion_job.warnings


def test_a_mapping_that_does_not_fit_is_reported_in_one_line_with_the_details_in_the_info_log(
        addon, settings, skeleton, capfd):
    from flowmotion_blender import operators

    metarig, _ = add_rig("basic_human", skeleton)
    bpy.ops.flowmotion.detect_mapping()
    for item in metarig.flowmotion.mapping:
        if item.bone and item.joint != "pelvis":
            item.bone = f"renamed_{item.bone}"  # every bone but one renamed since the list was made
    stdout_of(capfd)
    with pytest.raises(RuntimeError) as raised:
        bpy.ops.flowmotion.generate(prompt="a person walks forward")
    message = str(raised.value).strip()
    assert "\n" not in message and len(message) <= len("Error: ") + operators.MESSAGE_LIMIT, message
    assert message.startswith(f"Error: {metarig.name}: the bone mapping names bones the armature does not have: ")
    assert message.endswith(" more"), message
    printed = stdout_of(capfd)
    assert "FlowMotion, in full: " in printed and "renamed_forearm.L (for left_elbow)" in printed
    assert bpy.context.window_manager.flowmotion_job.status == f"Failed: {message[len('Error: '):]}"
    assert len(bpy.data.actions) == 0


def test_one_line_messages(addon):
    from flowmotion_blender import operators

    assert operators.one_line("short\n  and plain") == "short and plain"
    listed = "the mapping leaves these unmapped: " + ", ".join(f"joint_number_{i}" for i in range(30))
    line = operators.one_line(listed)
    assert len(line) <= operators.MESSAGE_LIMIT
    assert line.startswith("the mapping leaves these unmapped: joint_number_0, ")
    assert line.endswith(" more")
    prose = "word " * 60
    line = operators.one_line(prose)
    assert len(line) <= operators.MESSAGE_LIMIT and line.endswith("word\u2026")


# ----------------------------------------------------------------------------------------------------
# 3. The generator's warnings are shown


def test_prompt_warnings_are_shown_in_the_panel_and_the_report(addon, settings, skeleton, capfd):
    import test_addon_panel

    add_rig("preview", skeleton)
    stdout_of(capfd)
    assert bpy.ops.flowmotion.generate(prompt="una persn camina") == {"FINISHED"}
    lines = bpy.context.window_manager.flowmotion_job.warnings.splitlines()
    assert lines[0] == "ignored: una, camina"
    assert "read as: persn as person" in lines
    printed = stdout_of(capfd)
    assert "Warning: FlowMotion: ignored: una, camina" in printed
    assert "'una' unknown: not in the repertoire" in printed  # the generator's own words, in the Info log
    labels = [leaf.text for leaf in test_addon_panel.draw_panels(addon) if leaf.kind == "label"]
    assert "ignored: una, camina" in labels
    # A prompt without unknown words clears them (the tiny model knows few words).
    assert bpy.ops.flowmotion.generate(prompt="a person") == {"FINISHED"}
    assert bpy.context.window_manager.flowmotion_job.warnings == ""


def test_warning_lines_summarise_the_generators_warnings(addon):
    from flowmotion_blender import jobs

    lines = jobs.warning_lines([
        "'una' unknown: not in the repertoire", "'persona' read as 'person' (spelling)",
        "'camina' unknown: not in the repertoire", "'una' unknown: not in the repertoire",
        "text of 20 words truncated to the encoder's 16: 'a person walks and walks ...'",
        "'a person walks, then jumps, then waves' names 3 actions in a row, too many for 2 s (each needs 1 s): "
        "generated as one",
        "something else"])
    assert lines == ["ignored: una, camina", "read as: persona as person", "prompt cut to its first 16 words (of 20)",
                     "3 actions too many for 2 s: generated as one", "something else"]


# ----------------------------------------------------------------------------------------------------
# 4. Every panel setting is an argument of Generate


def test_every_panel_setting_is_an_argument_of_generate(addon):
    from flowmotion_blender import properties

    arguments = bpy.ops.flowmotion.generate.get_rna_type().properties
    for name in properties.GENERATE_SETTINGS + properties.RIG_SETTINGS:
        assert name in arguments, name
    assert arguments["seconds"].default == properties.FlowMotionSettings.bl_rna.properties["seconds"].default
    # Panel settings that are not arguments would be a setting a script cannot give.
    panel = {p.identifier for p in properties.FlowMotionSettings.bl_rna.properties} - {"rna_type", "name"}
    kept = {"variation_list", "variation_index", "generated_seconds"}  # what a generation made, not a setting
    kept.add("timeline_index")  # the timeline list's selected row, not a setting
    # Extend's own: the seconds it appends, an argument of flowmotion.extend (with every Generate argument).
    extend = bpy.ops.flowmotion.extend.get_rna_type().properties
    assert "extend_seconds" in extend and all(name in extend for name in properties.GENERATE_SETTINGS)
    kept.add("extend_seconds")
    assert panel - kept == set(properties.GENERATE_SETTINGS)


def test_a_script_gives_generate_its_settings_and_the_rest_come_from_the_panel(addon, settings, skeleton):
    first, _ = add_rig("preview", skeleton)
    second, _ = add_rig("preview", skeleton)
    settings.target = None  # the active armature, then
    bpy.context.view_layer.objects.active = first
    settings.auto_duration, settings.seconds, settings.seed = True, 1.0, 3
    # Seconds given without auto_duration: that duration, although the panel takes it from the prompt.
    result = bpy.ops.flowmotion.generate(prompt="a person jumps", seconds=2.0, seed=7, variations=2,
                                         target=second.name, start_frame=5, result_target="NLA",
                                         foot_lock=False, quality="DRAFT")
    assert result == {"FINISHED"}
    motions = addon.jobs.LAST_MOTIONS[bpy.context.scene.name]
    assert [m.seed for m in motions] == [7, 8] and motions[0].seconds == pytest.approx(2.0)
    track = second.animation_data.nla_tracks[-1]
    assert track.strips[0].frame_start == 5.0 and first.animation_data is None
    # The panel is untouched, and the arguments are not kept for the next call.
    assert (settings.auto_duration, settings.seconds, settings.seed, settings.variations) == (True, 1.0, 3, 1)
    assert bpy.ops.flowmotion.generate(prompt="a person jumps") == {"FINISHED"}
    motions = addon.jobs.LAST_MOTIONS[bpy.context.scene.name]
    assert [m.seed for m in motions] == [3] and first.animation_data.action is not None
    with pytest.raises(RuntimeError, match="no armature named 'Nobody'"):
        bpy.ops.flowmotion.generate(prompt="a person jumps", target="Nobody")


def test_a_prompt_from_a_text_block_by_name(addon, settings, skeleton):
    add_rig("preview", skeleton)
    text = bpy.data.texts.new("long prompt")
    text.write("a person walks forward\nthen jumps")
    assert bpy.ops.flowmotion.generate(prompt_text="long prompt", compose=False) == {"FINISHED"}
    assert "then jumps" in addon.jobs.LAST_MOTIONS[bpy.context.scene.name][0].prompt


# ----------------------------------------------------------------------------------------------------
# 5. No redo panel for the modal Generate; undo still removes the result in one step


def test_generate_has_no_redo_panel_and_is_one_undo_step(addon, settings, skeleton):
    options = bpy.types.FLOWMOTION_OT_generate.bl_options
    assert "REGISTER" not in options and "UNDO" in options
    armature, _ = add_rig("preview", skeleton)
    name = armature.name
    bpy.ops.ed.undo_push(message="before generating")
    assert bpy.ops.flowmotion.generate(prompt="a person waves", seed=5) == {"FINISHED"}
    bpy.ops.ed.undo_push(message="Generate")  # what the interface does for an operator with UNDO
    assert len(bpy.data.actions) == 1
    bpy.ops.ed.undo()
    armature = bpy.data.objects[name]
    assert armature.animation_data is None or armature.animation_data.action is None
    assert len(bpy.data.actions) == 0 and len(bpy.context.scene.flowmotion.variation_list) == 0


# ----------------------------------------------------------------------------------------------------
# 6. Names and numbers


def test_take_names_end_at_a_word_and_keep_their_seed(addon):
    from flowmotion_blender import operators

    prompt = "a person walks forward slowly, turns around with their arms raised and then sits down on the floor"
    for seed in (0, 3, 2 ** 31 - 1):
        name = operators.take_name(prompt, seed)
        assert name.endswith(f"\u2026 [seed {seed}]") and len(name.encode()) <= operators.TAKE_NAME_BYTES
        kept = name[:-len(f"\u2026 [seed {seed}]")]
        assert prompt.startswith(kept) and prompt[len(kept)] in " ,", kept  # whole words only
    assert operators.take_name("a person  waves", 4) == "a person waves [seed 4]"
    spanish = "una niña camina hacia adelante, gira a la izquierda y se sienta en el suelo"
    name = operators.take_name(spanish, 12)
    assert len(name.encode()) <= operators.TAKE_NAME_BYTES and name.endswith("\u2026 [seed 12]")
    assert operators.take_name("x" * 80, 1).endswith("\u2026 [seed 1]")


def test_a_long_prompts_actions_keep_whole_words_and_seeds_in_blender(addon, settings, skeleton, capfd):
    add_rig("preview", skeleton)
    prompt = "a person walks forward slowly and then turns around with both arms raised high"
    stdout_of(capfd)
    for _ in range(2):  # the second take of the same prompt and seed gets Blender's .001
        assert bpy.ops.flowmotion.generate(prompt=prompt) == {"FINISHED"}
    names = sorted(a.name for a in bpy.data.actions)
    assert names[0].endswith("\u2026 [seed 3]") and names[1].endswith("\u2026 [seed 3].001"), names
    assert all(len(n.encode()) <= 63 for n in names)
    printed = stdout_of(capfd)
    assert f"Info: FlowMotion: '{names[0]}' on " in printed and "FlowMotion: FlowMotion" not in printed


def test_the_panel_shows_the_generated_duration_and_frames_at_the_scenes_rate(addon, settings, skeleton,
                                                                              tiny_checkpoint):
    import flowmotion
    from flowmotion_blender import panel

    add_rig("preview", skeleton)
    settings.auto_duration, settings.variations = True, 2
    assert panel.duration_label(settings) == "Duration: from prompt"
    prompt = "a person jumps in place three times"
    assert bpy.ops.flowmotion.generate(prompt=prompt) == {"FINISHED"}
    estimated = flowmotion.Generator.load(tiny_checkpoint).estimate_seconds(prompt)[0]
    assert settings.generated_seconds == pytest.approx(estimated, abs=0.05) and estimated != settings.seconds
    assert panel.duration_label(settings) == f"Last take: {settings.generated_seconds:.1f} s"
    source_frames = addon.jobs.LAST_MOTIONS[bpy.context.scene.name][0].joints.shape[0]
    action = bpy.context.active_object.animation_data.action
    action_frames = int(action.frame_range[1] - action.frame_range[0]) + 1
    assert [v.frames for v in settings.variation_list] == [action_frames] * 2
    assert action_frames == addon_support.expected_frames(source_frames, SCENE_FPS) != source_frames
    bpy.context.scene.render.fps = 30  # the list follows the scene's rate
    assert settings.variation_list[0].frames == addon_support.expected_frames(source_frames, 30)


def test_the_scenes_frame_range_fits_the_action(addon, settings, skeleton):
    armature, _ = add_rig("preview", skeleton)
    scene = bpy.context.scene
    settings.start_frame = 10
    assert bpy.ops.flowmotion.generate(prompt="a person waves") == {"FINISHED"}
    assert (scene.frame_start, scene.frame_end) == (1, 250)  # off by default
    assert bpy.ops.flowmotion.generate(prompt="a person waves", fit_frame_range=True) == {"FINISHED"}
    assert (scene.frame_start, scene.frame_end) == (10, 10 + generated_frames() - 1)
    scene.frame_start, scene.frame_end = 1, 250
    assert bpy.ops.flowmotion.fit_frame_range() == {"FINISHED"}  # the button, on the active action
    assert (scene.frame_start, scene.frame_end) == (10, 10 + generated_frames() - 1)
    armature.animation_data.action = None
    with pytest.raises(RuntimeError, match="no action to fit"):
        bpy.ops.flowmotion.fit_frame_range()
