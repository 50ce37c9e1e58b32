"""The FlowMotion tab in the 3D Viewport's sidebar.

Laid out for the sidebar's default width (220 pixels at UI scale 1, about 166 of them inside a panel):
fields that Blender labels with a third of their width (menus, pickers) get their label above them or
beside them in a split, check boxes and buttons sit one a row, and long texts (the status, the
generator's warnings, the expected time) are wrapped to the panel's width rather than cut.
"""

from __future__ import annotations

import sys

import blf
import bpy

from . import bone_mapping, package, preferences, properties, retarget

# Pixels at UI scale 1 between the sidebar region's width and a panel's content: the category tabs
# (a unit), the panel's borders and the layout's own margins.
SIDEBAR_MARGIN = 54
DEFAULT_SIDEBAR_WIDTH = 220
# Pixels a label adds around its text, and an icon's width.
TEXT_PADDING, ICON_WIDTH = 16, 20
# Share of a split row that its label takes.
LABEL_SPLIT = 0.4


def text_width(text: str) -> float:
    """text's width in pixels at UI scale 1 in the interface font (blf's default font at the widget
    style's size)."""
    styles = bpy.context.preferences.ui_styles
    blf.size(0, styles[0].widget.points if len(styles) else 11)
    return blf.dimensions(0, text)[0]


def content_width(context) -> float:
    """The width in pixels at UI scale 1 that a panel of the sidebar lays its content out in."""
    region = getattr(context, "region", None)
    width = region.width if region is not None and region.width > 1 else DEFAULT_SIDEBAR_WIDTH
    scale = bpy.context.preferences.system.ui_scale or 1.0  # 0 in headless Blender
    return width / scale - SIDEBAR_MARGIN


def wrap(text: str, width: float) -> list:
    """text in lines that fit width (pixels at UI scale 1, the label's padding taken off): at spaces,
    a word longer than a line cut where it must."""
    room = max(width - TEXT_PADDING, 20.0)
    lines = []
    for paragraph in str(text).splitlines() or [""]:
        line = ""
        for word in paragraph.split():
            longer = f"{line} {word}" if line else word
            if text_width(longer) <= room:
                line = longer
                continue
            if line:
                lines.append(line)
            while text_width(word) > room and len(word) > 1:
                cut = len(word) - 1
                while cut > 1 and text_width(word[:cut]) > room:
                    cut -= 1
                lines.append(word[:cut])
                word = word[cut:]
            line = word
        lines.append(line)
    return lines


def wrapped_label(layout, text: str, width: float, icon: str = "NONE") -> None:
    """text as labels wrapped to width; the first line carries icon, the others are indented as far."""
    column = layout.column(align=True)
    room = width - (ICON_WIDTH if icon != "NONE" else 0)
    for number, line in enumerate(wrap(text, room)):
        column.label(text=line, icon=icon if number == 0 else ("BLANK1" if icon != "NONE" else "NONE"))


def labelled(layout, data, name: str, text: str, **options) -> None:
    """A field under its own label (Blender gives a menu's or picker's label a third of the row)."""
    column = layout.column(align=True)
    column.label(text=text)
    column.prop(data, name, text="", **options)


def joint_label(joint: str) -> str:
    """A source joint's short name for the mapping list: 'left_shoulder' -> 'L shoulder', 'spine3' ->
    'Spine 3'."""
    side, _, rest = joint.partition("_")
    if side in ("left", "right") and rest:
        return f"{side[0].upper()} {rest.replace('_', ' ')}"
    stem = joint.rstrip("0123456789")
    number = joint[len(stem):]
    return stem.replace("_", " ").capitalize() + (f" {number}" if number else "")


class FLOWMOTION_UL_mapping(bpy.types.UIList):
    """Each source joint and the bone it drives on this armature; unmapped joints are marked."""

    def draw_item(self, _context, layout, data, item, _icon, _active_data, _active_property, _index):
        armature = data.id_data  # the mapping list lives on the armature object
        required = item.joint in bone_mapping.REQUIRED_JOINTS
        icon = "BONE_DATA" if item.bone else ("ERROR" if required else "RADIOBUT_OFF")
        split = layout.split(factor=0.5, align=True)
        split.label(text=joint_label(item.joint))
        if getattr(armature, "type", None) == "ARMATURE":
            split.prop_search(item, "bone", armature.data, "bones", text="", icon=icon)
        else:
            split.prop(item, "bone", text="", icon=icon)


class FLOWMOTION_UL_variations(bpy.types.UIList):
    def draw_item(self, _context, layout, _data, item, _icon, _active_data, _active_property, index):
        row = layout.row(align=True)
        row.label(text=f"Seed {item.seed}")
        row.operator("flowmotion.apply_variation", text="", icon="PLAY").index = index


def prompt_clauses(settings) -> int:
    """The clauses the prompt is generated as (one without 'One action at a time')."""
    if not settings.compose:
        return 1
    try:
        return max(len(package.import_flowmotion().split_into_clauses(settings.prompt_string())), 1)
    except (RuntimeError, ValueError):  # no engine to read it with, or an empty prompt
        return 1


def expected_time_label(settings) -> str:
    """What the chosen quality preset will cost: '~2.4 s (50 steps)', from the runs measured on this
    machine, the motion's frames and the prompt's clauses (with the duration from the prompt, for each
    4 s of motion: the duration is known once generated)."""
    steps = properties.QUALITY_PRESETS[settings.quality][0]
    seconds = properties.ESTIMATE_SECONDS if settings.auto_duration else settings.seconds
    expected = preferences.measured_runs().estimate(
        steps=steps, motions=settings.variations, frames=round(seconds * retarget.SOURCE_FPS),
        clauses=prompt_clauses(settings))
    if expected is None:
        return f"{steps} steps (time: run Test installation)"
    per = f", per {seconds:.0f} s of motion" if settings.auto_duration else ""
    return f"~{expected:.1f} s ({steps} steps{per})"


def arithmetic_label() -> str:
    """The network's arithmetic (properties.network_precision), shown under the expected time; "" until
    the engine is loaded: drawing never loads it, as the first load must come from the preferences'
    engine folder (and an engine that cannot be loaded would be tried again at every redraw)."""
    if "flowmotion" not in sys.modules:
        return ""
    precision = properties.network_precision()
    return f"Arithmetic: {precision}" + (" (native on this CPU)" if precision == "bfloat16" else "")


def duration_label(settings) -> str:
    """The duration shown while it comes from the prompt: the last take's own, once there is one."""
    if settings.generated_seconds > 0.0:
        return f"Last take: {settings.generated_seconds:.1f} s"
    return "Duration: from prompt"


class _Sidebar:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "FlowMotion"


class VIEW3D_PT_flowmotion(_Sidebar, bpy.types.Panel):
    bl_label = "FlowMotion"

    def draw(self, context):
        layout = self.layout
        width = content_width(context)
        settings = context.scene.flowmotion
        state = context.window_manager.flowmotion_job
        layout.prop(settings, "prompt", text="")
        layout.prop(settings, "prompt_text", text="Text")
        layout.prop(settings, "auto_duration")
        if settings.auto_duration:
            row = layout.row()
            row.active = False
            row.label(text=duration_label(settings), icon="TIME")
        else:
            layout.prop(settings, "seconds")
        row = layout.row(align=True)
        row.prop(settings, "seed")
        row.operator("flowmotion.random_seed", text="", icon="FILE_REFRESH")
        layout.prop(settings, "variations")
        layout.prop(settings, "guidance")
        layout.prop(settings, "compose")
        layout.prop(settings, "smooth")
        split = layout.split(factor=LABEL_SPLIT)
        split.label(text="Quality")
        split.prop(settings, "quality", text="")
        column = layout.column()
        column.active = False
        wrapped_label(column, expected_time_label(settings), width)
        arithmetic = arithmetic_label()
        if arithmetic:
            wrapped_label(column, arithmetic, width)
        preview = context.window_manager.flowmotion_preview
        row = layout.row(align=True)
        row.prop(preview, "live", icon="HIDE_OFF" if preview.live else "HIDE_ON")
        if preview.live:
            row.prop(preview, "on_rig", text="", icon="OUTLINER_OB_ARMATURE")
            if preview.status:
                column = layout.row()
                column.active = False
                wrapped_label(column, preview.status, width)
        if state.running:
            layout.prop(state, "progress", text="Progress", slider=True)
            layout.operator("flowmotion.cancel", icon="CANCEL")
        else:
            layout.operator("flowmotion.generate", icon="PLAY")
        if state.status:
            wrapped_label(layout, state.status, width)
        if state.warnings and not state.running:
            box = layout.box()
            for line in state.warnings.splitlines():
                wrapped_label(box, line, width - TEXT_PADDING, icon="ERROR")


class VIEW3D_PT_flowmotion_target(_Sidebar, bpy.types.Panel):
    bl_label = "Target"
    bl_parent_id = "VIEW3D_PT_flowmotion"

    def draw(self, context):
        layout = self.layout
        width = content_width(context)
        settings = context.scene.flowmotion
        armature = settings.armature(context)
        labelled(layout, settings, "target", "Armature")
        if armature is None:
            wrapped_label(layout, "No armature: select one or create the preview skeleton", width, icon="INFO")
        layout.operator("flowmotion.create_preview_skeleton", icon="ARMATURE_DATA")
        if armature is not None:
            rig = armature.flowmotion
            column = layout.column(align=True)
            column.label(text="Bone mapping")
            row = column.row(align=True)
            row.prop(rig, "mapping_preset", text="")
            row.operator("flowmotion.detect_mapping", text="", icon="VIEWZOOM")
            layout.template_list("FLOWMOTION_UL_mapping", "", rig, "mapping", rig, "mapping_index", rows=5)
        labelled(layout, settings, "root_motion", "Root motion", expand=True)
        layout.prop(settings, "foot_lock")
        layout.prop(settings, "start_frame")
        labelled(layout, settings, "result_target", "Result")
        row = layout.row(align=True)
        row.prop(settings, "fit_frame_range")
        row.operator("flowmotion.fit_frame_range", text="", icon="PREVIEW_RANGE")


def parts_grid(layout, data, name: str) -> None:
    """A set of body parts as toggles, two a row."""
    items = [item.identifier for item in data.bl_rna.properties[name].enum_items]
    split = layout.split(factor=0.5, align=True)
    columns = (split.column(align=True), split.column(align=True))
    for number, item in enumerate(items):
        columns[number % 2].prop_enum(data, name, item)


class FLOWMOTION_UL_timeline(bpy.types.UIList):
    """A timeline row: its prompt and seconds."""

    def draw_item(self, _context, layout, _data, item, _icon, _active_data, _active_property, _index):
        split = layout.split(factor=0.7, align=True)
        split.prop(item, "prompt", text="", emboss=False)
        split.prop(item, "seconds", text="", emboss=False)


class VIEW3D_PT_flowmotion_directing(_Sidebar, bpy.types.Panel):
    """What the motion must do besides what the prompt says: start, end, keys, a path, a loop, layers."""
    bl_label = "Directing"
    bl_parent_id = "VIEW3D_PT_flowmotion"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        settings = context.scene.flowmotion
        labelled(layout, settings, "start_from", "Start")
        labelled(layout, settings, "end_pose", "End")
        if settings.end_pose == "FRAME":
            layout.prop(settings, "end_frame", text="Frame")
        elif settings.end_pose == "ACTION":
            layout.prop(settings, "end_pose_action", text="")
        layout.prop(settings, "fill_keys")
        if settings.fill_keys:
            row = layout.row(align=True)
            row.prop(settings, "fill_start")
            row.prop(settings, "fill_end")
            layout.prop(settings, "fill_keyed_only")
        labelled(layout, settings, "path_object", "Follow curve")
        if settings.path_object is not None:
            column = layout.column(align=True)
            column.active = settings.path_facing == "PROMPT"  # facing the curve or keeping it: constant
            labelled(column, settings, "path_speed", "Speed")
            labelled(layout, settings, "path_facing", "Facing")
        labelled(layout, settings, "loop", "Loop")
        if settings.loop != "NONE":
            layout.prop(settings, "cycles_modifier")
        column = layout.column(align=True)
        column.label(text="Keep from action")
        parts_grid(column, settings, "keep_parts")
        column = layout.column(align=True)
        column.label(text="Layer")
        column.prop(settings, "layer_prompt", text="")
        if settings.layer_prompt.strip():
            parts_grid(column, settings, "layer_parts")
        column = layout.column(align=True)
        column.prop(settings, "extend_seconds")
        column.operator("flowmotion.extend", icon="TRACKING_FORWARDS")


class VIEW3D_PT_flowmotion_timeline(_Sidebar, bpy.types.Panel):
    """Rows of (prompt, seconds) generated as one motion."""
    bl_label = "Timeline"
    bl_parent_id = "VIEW3D_PT_flowmotion"
    bl_options = {"DEFAULT_CLOSED"}

    def draw_header(self, context):
        self.layout.prop(context.scene.flowmotion, "use_timeline", text="")

    def draw(self, context):
        layout = self.layout
        settings = context.scene.flowmotion
        layout.active = settings.use_timeline
        layout.template_list("FLOWMOTION_UL_timeline", "", settings, "timeline", settings, "timeline_index", rows=3)
        row = layout.row(align=True)
        row.operator("flowmotion.timeline_add", text="", icon="ADD")
        row.operator("flowmotion.timeline_remove", text="", icon="REMOVE")
        layout.prop(settings, "timeline_strips")
        total = sum(row.seconds for row in settings.timeline)
        row = layout.row()
        row.active = False
        wrapped_label(row, f"{len(settings.timeline)} rows, {total:.1f} s (at most 60 s)", content_width(context))


class VIEW3D_PT_flowmotion_variations(_Sidebar, bpy.types.Panel):
    bl_label = "Variations"
    bl_parent_id = "VIEW3D_PT_flowmotion"

    @classmethod
    def poll(cls, context):
        return len(context.scene.flowmotion.variation_list) > 0

    def draw(self, context):
        settings = context.scene.flowmotion
        variations = settings.variation_list
        first = variations[0]
        each = " each" if len(variations) > 1 else ""
        wrapped_label(self.layout, f"{first.frames} frames ({first.seconds:.1f} s){each}", content_width(context))
        self.layout.template_list("FLOWMOTION_UL_variations", "", settings, "variation_list", settings,
                                  "variation_index", rows=3)


CLASSES = (FLOWMOTION_UL_mapping, FLOWMOTION_UL_variations, FLOWMOTION_UL_timeline, VIEW3D_PT_flowmotion,
           VIEW3D_PT_flowmotion_target, VIEW3D_PT_flowmotion_directing, VIEW3D_PT_flowmotion_timeline,
           VIEW3D_PT_flowmotion_variations)

# Each module registers its own classes (in order) and unregisters them in reverse.
register, unregister = bpy.utils.register_classes_factory(CLASSES)
