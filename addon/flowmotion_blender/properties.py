"""The add-on's settings: the scene's FlowMotion panel fields, each armature's bone mapping, the variations.

Every setting of the panel is also an argument of the Generate operator (operator_arguments): a script
can write bpy.ops.flowmotion.generate(prompt=..., seconds=..., seed=...), and what it leaves out comes
from the panel.
"""

# No `from __future__ import annotations` here: operator_arguments reads the settings' property
# definitions from the classes' annotations, which must stay objects rather than strings.
import functools

import bpy

from . import bone_mapping, directing, keyframes, package, retarget

QUALITY_PRESETS = {
    # name: (sampler steps, ODE solver). Draft is the sampler's evaluated setting: on its time grid 10
    # steps pass as many label checks as 50 (0.829) in an eighth of the time (README, Results).
    "DRAFT": (10, "euler"),
    "STANDARD": (50, "euler"),
    "PAPER": (100, "euler"),
}


@functools.lru_cache(maxsize=None)
def network_precision() -> str:
    """The network's arithmetic for every preset, the live preview and batch runs, asked of the engine
    once: bfloat16 where the CPU computes it natively (the same motion, faster), float32 elsewhere,
    where LibTorch emulates bfloat16 far slower than float32."""
    return "bfloat16" if package.import_flowmotion().runtime.native_bfloat16() else "float32"


QUALITY_ITEMS = (
    ("DRAFT", "Draft", f"{QUALITY_PRESETS['DRAFT'][0]} steps: fastest, for blocking"),
    ("STANDARD", "Standard", f"{QUALITY_PRESETS['STANDARD'][0]} steps"),
    ("PAPER", "Paper", f"{QUALITY_PRESETS['PAPER'][0]} steps, the published setting"),
)
MAPPING_PRESET_ITEMS = (
    ("AUTO", "Auto", "Detect the naming convention from the bone names"),
    ("SMPL", "SMPL", "SMPL-style names: pelvis, left_hip / L_Hip, spine1, ..."),
    ("RIGIFY", "Rigify", "Rigify metarig names (spine, thigh.L, upper_arm.L, ...), also ORG-/DEF- copies"),
    ("MIXAMO", "Mixamo", "Mixamo names: mixamorig:Hips, mixamorig:LeftUpLeg, ..."),
    ("CUSTOM", "Custom", "Only the bones chosen in the mapping list"),
)
ROOT_MOTION_ITEMS = (
    ("KEEP", "Keep", "The armature travels along the motion's path"),
    ("IN_PLACE", "In place", "The hips stay over the armature's rest position (heights are kept)"),
)
MAX_VARIATIONS = 8
# The generator's longest motion (flowmotion.generate.MAX_SECONDS), restated: the fields' limits are set
# when the add-on registers, before its engine (which the preferences may locate) can be imported; a
# test checks they agree.
MAX_SECONDS = 9.8
# The motion length the panel's expected time is given for when the duration comes from the prompt.
ESTIMATE_SECONDS = 4.0


def _is_armature(_settings, obj):
    return obj.type == "ARMATURE"


def _is_curve(_settings, obj):
    return obj.type == "CURVE"


def scene_fps(scene) -> float:
    return scene.render.fps / scene.render.fps_base


def frames_at(source_frames: int, source_fps: float, fps: float) -> int:
    """The frames a motion of source_frames at source_fps has once resampled to fps (retarget.resample)."""
    if source_frames < 1:
        return 0
    return int((source_frames - 1) * fps / source_fps + 1e-9) + 1


class FlowMotionMappingItem(bpy.types.PropertyGroup):
    joint: bpy.props.StringProperty(name="Joint", description="Source joint (HumanML3D)")
    bone: bpy.props.StringProperty(name="Bone", description="The target bone this joint drives; "
                                   "empty leaves the joint unmapped")


class FlowMotionRig(bpy.types.PropertyGroup):
    """An armature's own bone mapping (on the armature object: each rig in a scene keeps its own)."""
    mapping_preset: bpy.props.EnumProperty(name="Bone mapping", items=MAPPING_PRESET_ITEMS, default="AUTO",
                                           description="How source joints find this armature's bones")
    mapping: bpy.props.CollectionProperty(type=FlowMotionMappingItem)
    mapping_index: bpy.props.IntProperty()

    def overrides(self):
        """The mapping list as overrides, {joint: bone or None}; None while the list is empty."""
        return {item.joint: (item.bone or None) for item in self.mapping} if len(self.mapping) else None


def _variation_frames(variation) -> int:
    # The frames the variation's action has at the scene's frame rate (the scene owns the list).
    scene = variation.id_data
    fps = scene_fps(scene) if isinstance(scene, bpy.types.Scene) else variation.source_fps
    return frames_at(variation.source_frames, variation.source_fps, fps)


class FlowMotionVariation(bpy.types.PropertyGroup):
    seed: bpy.props.IntProperty(name="Seed")
    source_frames: bpy.props.IntProperty(name="Source frames", description="Frames at the generator's rate")
    source_fps: bpy.props.FloatProperty(name="Source rate", default=retarget.SOURCE_FPS)
    seconds: bpy.props.FloatProperty(name="Duration", unit="TIME_ABSOLUTE")
    frames: bpy.props.IntProperty(name="Frames", get=_variation_frames,
                                  description="Frames of the action at the scene's frame rate")


class FlowMotionTimelineRow(bpy.types.PropertyGroup):
    """One row of a timeline: what happens, for how long."""
    prompt: bpy.props.StringProperty(name="Prompt", description="What the character does in this row",
                                     default="a person walks forward")
    seconds: bpy.props.FloatProperty(name="Seconds", description="How long this row lasts", default=3.0,
                                     min=0.5, max=MAX_SECONDS, unit="TIME_ABSOLUTE")


class FlowMotionSettings(bpy.types.PropertyGroup):
    prompt: bpy.props.StringProperty(
        name="Prompt", description="What the character does, in plain words",
        default="a person walks forward and waves")
    prompt_text: bpy.props.PointerProperty(
        name="Prompt text", type=bpy.types.Text,
        description="A text block to read the prompt from instead (for long, multi-line prompts)")
    auto_duration: bpy.props.BoolProperty(
        name="Duration from prompt", default=True,
        description="Give the motion the duration its words imply (the model's estimate: 'claps twice' about "
                    "2.6 s, 'squats three times' about 7 s), which is what makes counted actions come out right; "
                    "off: the Duration below")
    seconds: bpy.props.FloatProperty(name="Duration", description="Length of the motion in seconds",
                                     default=4.0, min=1.0, max=MAX_SECONDS, unit="TIME_ABSOLUTE")
    seed: bpy.props.IntProperty(name="Seed", description="Same prompt and seed, same motion", min=0)
    variations: bpy.props.IntProperty(name="Variations", description="How many motions to generate "
                                      "(seeds seed, seed + 1, ...)", default=1, min=1, max=MAX_VARIATIONS)
    guidance: bpy.props.FloatProperty(name="Guidance", description="How strongly the motion follows the "
                                      "prompt (classifier-free guidance scale)", default=2.5, min=0.0, max=10.0)
    quality: bpy.props.EnumProperty(name="Quality", items=QUALITY_ITEMS, default="STANDARD")
    compose: bpy.props.BoolProperty(name="One action at a time", default=True,
                                    description="A prompt of several actions in a row ('walks forward, then "
                                    "jumps twice') is generated clause by clause, each on its share of the "
                                    "duration (in proportion to the time the model expects it to take); off: "
                                    "the whole sentence at once")
    smooth: bpy.props.BoolProperty(name="Smooth", default=True,
                                   description="Filter the generated motion over time (a Gaussian of 35 ms), "
                                   "which removes the network's frame-to-frame tremor; off: its output as is")
    target: bpy.props.PointerProperty(name="Armature", type=bpy.types.Object, poll=_is_armature,
                                      description="Armature to animate (the active one when empty)")
    root_motion: bpy.props.EnumProperty(name="Root motion", items=ROOT_MOTION_ITEMS, default="KEEP")
    foot_lock: bpy.props.BoolProperty(name="Foot lock", default=True,
                                      description="Keep planted feet from sliding (from the motion's contacts)")
    start_frame: bpy.props.IntProperty(name="Start frame", default=1,
                                       description="The frame the motion starts on")
    result_target: bpy.props.EnumProperty(name="Result", items=keyframes.RESULT_TARGETS, default="NEW",
                                          description="Where the motion goes on the armature")
    fit_frame_range: bpy.props.BoolProperty(
        name="Fit frame range", default=False,
        description="Set the scene's start and end frames to the generated action's frames")
    # Directing (directing.py): what the motion must do besides what the prompt says.
    start_from: bpy.props.EnumProperty(name="Start", items=directing.START_ITEMS, default="NONE",
                                       description="What the motion starts from")
    end_pose: bpy.props.EnumProperty(name="End", items=directing.END_ITEMS, default="NONE",
                                     description="The pose the motion ends on")
    end_frame: bpy.props.IntProperty(name="End pose frame", default=1,
                                     description="The frame whose pose the motion ends on (End: Pose at frame)")
    end_pose_action: bpy.props.PointerProperty(
        name="Pose asset", type=bpy.types.Action,
        description="The action (a Pose Library asset) whose first frame's pose the motion ends on")
    fill_keys: bpy.props.BoolProperty(
        name="Fill between keys", default=False,
        description="The active action's keyed poses in the frame range become keys the motion passes through "
                    "(whole body), the prompt filling between them")
    fill_keyed_only: bpy.props.BoolProperty(
        name="Only keyed bones", default=False,
        description="At each keyed frame only the joints of the bones keyed there are held: a keyed bone holds "
                    "the joint at its head and the joints its pose carries (its children: the next joint along "
                    "its chain; for the pelvis the hips and spine, for the chest the neck and collars), even "
                    "when it is keyed on rotation only; the other joints follow the prompt. The range's first frame "
                    "holds the whole pose, which places the motion. Off: the whole pose at every key")
    fill_start: bpy.props.IntProperty(name="From", default=0,
                                      description="First frame of the range (From 0 and To 0: the action's keys)")
    fill_end: bpy.props.IntProperty(name="To", default=0, description="Last frame of the range")
    path_object: bpy.props.PointerProperty(name="Path", type=bpy.types.Object, poll=_is_curve,
                                           description="A curve the pelvis follows over the motion (its first "
                                           "spline, on the ground)")
    path_speed: bpy.props.EnumProperty(name="Speed", items=directing.PATH_SPEED_ITEMS, default="PROMPT",
                                       description="How fast the pelvis covers the curve")
    path_facing: bpy.props.EnumProperty(name="Facing", items=directing.PATH_FACING_ITEMS, default="PROMPT",
                                        description="Where the body faces along the curve")
    loop: bpy.props.EnumProperty(name="Loop", items=directing.LOOP_ITEMS, default="NONE",
                                 description="Make the motion a cycle")
    cycles_modifier: bpy.props.BoolProperty(
        name="Cycles modifier", default=True,
        description="Repeat the loop in the timeline (a Cycles modifier on each F-curve; the root's location "
                    "repeats with offset when the loop travels)")
    keep_parts: bpy.props.EnumProperty(
        name="Keep", items=directing.BODY_PART_ITEMS, options={"ENUM_FLAG"}, default=set(),
        description="Body parts of the active action kept exactly as they are; the rest is generated from "
                    "the prompt over the action's frames")
    layer_prompt: bpy.props.StringProperty(
        name="Layer prompt", description="What the layer's body parts do at the same time ('waves with the "
        "right hand' while the prompt walks)")
    layer_parts: bpy.props.EnumProperty(
        name="Layer parts", items=directing.BODY_PART_ITEMS, options={"ENUM_FLAG"}, default=set(),
        description="The body parts that follow the layer's prompt")
    use_timeline: bpy.props.BoolProperty(
        name="Timeline", default=False,
        description="Generate the rows below as one motion (up to 60 s) instead of the prompt")
    timeline: bpy.props.CollectionProperty(type=FlowMotionTimelineRow, name="Timeline rows")
    timeline_strips: bpy.props.BoolProperty(
        name="One strip per row", default=False,
        description="Generate the rows as one motion, then cut it where the rows meet: each row becomes an "
                    "action of its own, named after its prompt, and a strip on one new NLA track, end to end "
                    "(whatever the Result); off: one action")
    timeline_index: bpy.props.IntProperty()
    extend_seconds: bpy.props.FloatProperty(
        name="Extend by", default=2.0, min=0.5, max=MAX_SECONDS - 0.2, unit="TIME_ABSOLUTE",
        description="Seconds Extend appends to the active action")
    # What the last generation made (shown in the panel; saved and undone with the scene).
    variation_list: bpy.props.CollectionProperty(type=FlowMotionVariation)
    variation_index: bpy.props.IntProperty()
    generated_seconds: bpy.props.FloatProperty(
        name="Generated duration", unit="TIME_ABSOLUTE",
        description="The duration of the last generated motion (0: none yet)")

    def armature(self, context):
        """The target armature: the chosen one, else the active object when it is an armature."""
        if self.target is not None:
            return self.target
        active = context.active_object
        return active if active is not None and active.type == "ARMATURE" else None

    def prompt_string(self) -> str:
        if self.prompt_text is not None:
            return self.prompt_text.as_string().strip()
        return self.prompt.strip()


def fill_mapping_list(rig, armature, skeleton) -> None:
    """Shows the preset's mapping for armature in its editable list (rig: armature.flowmotion; every
    source joint, unmapped ones with an empty bone)."""
    source = bone_mapping.SourceSkeleton.of(skeleton)
    bone_names = [b.name for b in armature.data.bones]
    preset = rig.mapping_preset if rig.mapping_preset != "CUSTOM" else "AUTO"
    _, mapping = bone_mapping.detect_mapping(bone_names, source, preset)
    rig.mapping.clear()
    for joint in source.joint_names:
        item = rig.mapping.add()
        item.joint, item.bone = joint, mapping.get(joint, "")


# The Generate operator's arguments: every panel setting (the rig's bone mapping preset included), by
# the setting's name. ID pointers (the armature, the prompt's text block) are given by name.
GENERATE_SETTINGS = ("prompt", "prompt_text", "auto_duration", "seconds", "seed", "variations", "guidance",
                     "quality", "compose", "smooth", "target", "root_motion", "foot_lock", "start_frame",
                     "result_target", "fit_frame_range")
DIRECTING_SETTINGS = ("start_from", "end_pose", "end_frame", "end_pose_action", "fill_keys", "fill_keyed_only",
                      "fill_start", "fill_end", "path_object", "path_speed", "path_facing", "loop", "cycles_modifier",
                      "keep_parts", "layer_prompt", "layer_parts", "use_timeline", "timeline",
                      "timeline_strips")
GENERATE_SETTINGS += DIRECTING_SETTINGS
# Settings that name a data-block (an operator takes its name): the bpy.data collection it is in.
POINTER_SETTINGS = {"target": "objects", "prompt_text": "texts", "path_object": "objects",
                    "end_pose_action": "actions"}
RIG_SETTINGS = ("mapping_preset",)


def setting_defaults() -> dict:
    """{setting: its default} for every Generate setting and extend_seconds (api.generate's defaults):
    None for a data-block, () for the timeline, a set for a set of body parts."""
    blanks = {bpy.props.BoolProperty: False, bpy.props.IntProperty: 0, bpy.props.FloatProperty: 0.0,
              bpy.props.StringProperty: ""}
    defaults = {}
    for name in GENERATE_SETTINGS + ("extend_seconds",):
        deferred = FlowMotionSettings.__annotations__[name]
        keywords = deferred.keywords
        if deferred.function is bpy.props.PointerProperty:
            defaults[name] = None
        elif deferred.function is bpy.props.CollectionProperty:
            defaults[name] = ()
        elif deferred.function is bpy.props.EnumProperty:
            if "ENUM_FLAG" in keywords.get("options", ()):
                defaults[name] = set(keywords.get("default", set()))
            else:
                defaults[name] = keywords.get("default", keywords["items"][0][0])
        else:
            defaults[name] = keywords.get("default", blanks[deferred.function])
    return defaults


def operator_arguments() -> dict:
    """{name: operator property} for every panel setting: each the setting's own definition, not kept
    between calls (an argument left out takes the panel's value, see operators.generation_values)."""
    arguments = {}
    for owner, names in ((FlowMotionSettings, GENERATE_SETTINGS), (FlowMotionRig, RIG_SETTINGS)):
        for name in names:
            deferred = owner.__annotations__[name]
            keywords = dict(deferred.keywords, options=set(deferred.keywords.get("options", ())) | {"SKIP_SAVE"})
            if deferred.function is bpy.props.PointerProperty:
                kind = keywords["type"].__name__.lower()
                arguments[name] = bpy.props.StringProperty(
                    name=keywords["name"], options={"SKIP_SAVE"},
                    description=f"{keywords.get('description', '')} (the {kind}'s name)".strip())
            else:
                arguments[name] = deferred.function(**keywords)
    return arguments


def extend_argument():
    """The Extend operator's own argument: the seconds it appends (the panel's Extend by when left out)."""
    keywords = dict(FlowMotionSettings.__annotations__["extend_seconds"].keywords, options={"SKIP_SAVE"})
    return bpy.props.FloatProperty(**keywords)


class FlowMotionJobState(bpy.types.PropertyGroup):
    """Progress of the running generation and what the last one said, on the window manager (not
    saved, not undone)."""
    running: bpy.props.BoolProperty()
    progress: bpy.props.FloatProperty(subtype="PERCENTAGE", min=0.0, max=100.0)
    status: bpy.props.StringProperty()
    # The generator's warnings about the last prompt, one summary line each ("ignored: una, camina").
    warnings: bpy.props.StringProperty()


CLASSES = (FlowMotionMappingItem, FlowMotionRig, FlowMotionVariation, FlowMotionTimelineRow, FlowMotionSettings,
           FlowMotionJobState)


_register_classes, _unregister_classes = bpy.utils.register_classes_factory(CLASSES)


def register():
    _register_classes()
    bpy.types.Scene.flowmotion = bpy.props.PointerProperty(type=FlowMotionSettings)
    bpy.types.Object.flowmotion = bpy.props.PointerProperty(type=FlowMotionRig)
    bpy.types.WindowManager.flowmotion_job = bpy.props.PointerProperty(type=FlowMotionJobState)


def unregister():
    del bpy.types.WindowManager.flowmotion_job
    del bpy.types.Object.flowmotion
    del bpy.types.Scene.flowmotion
    _unregister_classes()
