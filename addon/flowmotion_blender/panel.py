"""The FlowMotion tab in the 3D Viewport's sidebar."""

from __future__ import annotations

import bpy

from . import jobs, properties, retarget


class FLOWMOTION_UL_mapping(bpy.types.UIList):
    """Each source joint and the bone it drives; unmapped joints are marked."""

    def draw_item(self, context, layout, _data, item, _icon, _active_data, _active_property, _index):
        armature = context.scene.flowmotion.armature(context)
        row = layout.row(align=True)
        required = item.joint in retarget.REQUIRED_JOINTS
        icon = "BONE_DATA" if item.bone else ("ERROR" if required else "RADIOBUT_OFF")
        row.label(text=item.joint, icon=icon)
        if armature is not None:
            row.prop_search(item, "bone", armature.data, "bones", text="")
        else:
            row.prop(item, "bone", text="")


class FLOWMOTION_UL_variations(bpy.types.UIList):
    def draw_item(self, _context, layout, _data, item, _icon, _active_data, _active_property, index):
        row = layout.row(align=True)
        row.label(text=f"Variation {index + 1}: seed {item.seed}, {item.frames} frames")
        row.operator("flowmotion.apply_variation", text="", icon="PLAY").index = index


def expected_time_label(settings) -> str:
    """What the chosen quality preset will cost: '~2.4 s (50 steps)' once a run was timed (with the
    duration from the prompt, for each 4 s of motion: the duration is known once generated)."""
    steps = properties.QUALITY_PRESETS[settings.quality][0]
    seconds = jobs.ESTIMATE_SECONDS if settings.auto_duration else settings.seconds
    expected = jobs.expected_seconds(steps, settings.variations, seconds)
    if expected is None:
        return f"{steps} steps (time: run Test installation)"
    per = f", per {seconds:.0f} s of motion" if settings.auto_duration else ""
    return f"~{expected:.1f} s ({steps} steps{per})"


class _Sidebar:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "FlowMotion"


class VIEW3D_PT_flowmotion(_Sidebar, bpy.types.Panel):
    bl_label = "FlowMotion"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.flowmotion
        state = context.window_manager.flowmotion_job
        layout.prop(settings, "prompt", text="")
        layout.prop(settings, "prompt_text", text="Text")
        layout.prop(settings, "auto_duration")
        row = layout.row()
        row.active = not settings.auto_duration
        row.prop(settings, "seconds")
        row = layout.row(align=True)
        row.prop(settings, "seed")
        row.operator("flowmotion.random_seed", text="", icon="FILE_REFRESH")
        layout.prop(settings, "variations")
        layout.prop(settings, "guidance")
        row = layout.row()
        row.prop(settings, "compose")
        row.prop(settings, "smooth")
        row = layout.row()
        row.prop(settings, "quality")
        row.label(text=expected_time_label(settings))
        if state.running:
            layout.prop(state, "progress", text="Progress", slider=True)
            layout.operator("flowmotion.cancel", icon="CANCEL")
        else:
            layout.operator("flowmotion.generate", icon="PLAY")
        if state.status:
            layout.label(text=state.status)


class VIEW3D_PT_flowmotion_target(_Sidebar, bpy.types.Panel):
    bl_label = "Target"
    bl_parent_id = "VIEW3D_PT_flowmotion"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.flowmotion
        layout.prop(settings, "target")
        if settings.armature(context) is None:
            layout.label(text="No armature: select one or create the preview skeleton", icon="INFO")
        layout.operator("flowmotion.create_preview_skeleton", icon="ARMATURE_DATA")
        row = layout.row(align=True)
        row.prop(settings, "mapping_preset")
        row.operator("flowmotion.detect_mapping", text="", icon="VIEWZOOM")
        layout.template_list("FLOWMOTION_UL_mapping", "", settings, "mapping", settings, "mapping_index", rows=5)
        layout.prop(settings, "root_motion")
        layout.prop(settings, "foot_lock")
        layout.prop(settings, "start_frame")
        layout.prop(settings, "result_target")


class VIEW3D_PT_flowmotion_variations(_Sidebar, bpy.types.Panel):
    bl_label = "Variations"
    bl_parent_id = "VIEW3D_PT_flowmotion"

    @classmethod
    def poll(cls, context):
        return len(context.scene.flowmotion.variation_list) > 0

    def draw(self, context):
        settings = context.scene.flowmotion
        self.layout.template_list("FLOWMOTION_UL_variations", "", settings, "variation_list", settings,
                                  "variation_index", rows=3)


CLASSES = (FLOWMOTION_UL_mapping, FLOWMOTION_UL_variations, VIEW3D_PT_flowmotion, VIEW3D_PT_flowmotion_target,
           VIEW3D_PT_flowmotion_variations)

# Each module registers its own classes (in order) and unregisters them in reverse.
register, unregister = bpy.utils.register_classes_factory(CLASSES)
