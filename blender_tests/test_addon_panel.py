"""The sidebar panels at the sidebar's default width: no label, check box, button or menu is cut.

Headless Blender draws no interface, so the panels' draw() runs on a recording layout that gives
each item the width Blender's layout gives it (interface_layout.cc, Blender 3.4): a column's items
its whole width; a row's items widths in proportion to their estimates (10 units for an item with
text, 1 for an icon alone); a split's first column its factor; a menu's or picker's label, when the
item has one, a third of the item's width. An item's text is measured in the interface font (blf at
the widget style's size) and needs its padding besides; the content of a panel at the default sidebar
width (220 pixels at UI scale 1) is taken as 166 pixels wide (the category tabs, the panel's borders and
the layout's margins taken off)."""

import types

import blf
import bpy
import pytest

from addon_support import addon, addon_zip, installed, skeleton, tiny_checkpoint  # noqa: F401  (fixtures)
from test_addon_generate import settings  # noqa: F401  (fixture)
from test_addon_retarget import add_rig

SIDEBAR_WIDTH = 220
CONTENT_WIDTH = 166
UNIT = 20           # UI_UNIT_X at UI scale 1
PADDING = 16        # around a label's or a button's text
CHECKBOX = UNIT     # a check box and the space before its text
BOX_MARGIN = 12     # a box's borders and inner margins
LIST_MARGIN = 26    # a list's borders, its scroll bar and its row margins
MAX_SEED = "2147483647"


def measure(text: str) -> float:
    blf.size(0, bpy.context.preferences.ui_styles[0].widget.points)
    return blf.dimensions(0, text)[0]


class Leaf(types.SimpleNamespace):
    """One drawn item: kind (label, operator, prop, search), text (what it shows), and once laid out its
    width and what it needs."""


class Recorder:
    """Records what a draw() function lays out (the parts of bpy.types.UILayout the panels use)."""

    def __init__(self, context, kind="column", factor=0.0):
        self.context, self.kind, self.factor, self.children = context, kind, factor, []
        self.use_property_split = self.use_property_decorate = False
        self.active = self.enabled = True
        self.alert, self.alignment, self.scale_x, self.scale_y = False, "EXPAND", 1.0, 1.0

    def _sub(self, kind, factor=0.0):
        child = Recorder(self.context, kind, factor)
        child.use_property_split = self.use_property_split
        self.children.append(child)
        return child

    def row(self, align=False, heading="", **_):
        return self._sub("row")

    def column(self, align=False, heading="", **_):
        return self._sub("column")

    def box(self):
        return self._sub("box")

    def split(self, factor=0.0, align=False):
        return self._sub("split", factor)

    def separator(self, factor=1.0):
        pass

    def _leaf(self, **fields):
        leaf = Leaf(**fields)
        self.children.append(leaf)
        return leaf

    def label(self, text="", icon="NONE", **_):
        self._leaf(kind="label", text=text, icon=icon)

    def operator(self, idname, text=None, icon="NONE", **_):
        module, name = idname.split(".")
        label = getattr(getattr(bpy.ops, module), name).get_rna_type().name if text is None else text
        self._leaf(kind="operator", text=label, icon=icon)
        return types.SimpleNamespace()  # the operator's properties, set by the caller

    def prop(self, data, name, text=None, icon="NONE", expand=False, icon_only=False, **_):
        rna = data.bl_rna.properties[name]
        self._leaf(kind="prop", rna=rna, value=getattr(data, name), text=rna.name if text is None else text,
                   icon=icon, expand=expand, icon_only=icon_only, split=self.use_property_split)

    def prop_enum(self, data, name, value, text=None, icon="NONE", **_):
        item = data.bl_rna.properties[name].enum_items[value]
        self._leaf(kind="toggle", text=item.name if text is None else text, icon=icon)

    def prop_search(self, data, name, _search_data, _search_name, text=None, icon="NONE", **_):
        rna = data.bl_rna.properties[name]
        self._leaf(kind="search", rna=rna, text=rna.name if text is None else text, icon=icon,
                   split=self.use_property_split)

    def template_list(self, list_type, _list_id, data, name, _active_data, _active_name, rows=5, **_):
        ui_list = getattr(bpy.types, list_type)
        rows_layout = self._sub("list")
        for index, item in enumerate(getattr(data, name)):
            ui_list.draw_item(types.SimpleNamespace(), self.context, rows_layout._sub("row"), data, item, 0, data,
                              _active_name, index)


def estimate(item) -> float:
    """An item's estimated width in a row (Blender: 10 units for anything with text in a panel)."""
    if isinstance(item, Leaf):
        alone = not item.text and item.icon != "NONE" or getattr(item, "icon_only", False)
        return UNIT if alone else 10 * UNIT
    sizes = [estimate(c) for c in item.children] or [0.0]
    return sum(sizes) if item.kind in ("row", "split") else max(sizes)


def lay_out(layout, width, leaves):
    """Gives every leaf under layout its width (layout is width wide) and collects the leaves."""
    children = layout.children
    if layout.kind in ("column", "box", "list"):
        inner = width - {"column": 0, "box": BOX_MARGIN, "list": LIST_MARGIN}[layout.kind]
        widths = [inner] * len(children)
    elif layout.kind == "split" and children:
        first = width * layout.factor if layout.factor > 0.0 else width / len(children)
        rest = (width - first) / max(len(children) - 1, 1)
        widths = [first] + [rest] * (len(children) - 1)
    else:  # a row
        sizes = [estimate(c) for c in children]
        widths = [width * s / max(sum(sizes), 1e-9) for s in sizes]
    for child, child_width in zip(children, widths):
        if isinstance(child, Leaf):
            child.width = child_width
            leaves.append(child)
        else:
            lay_out(child, child_width, leaves)


def needs(leaf):
    """-> [(what, pixels needed, pixels it gets)] for the texts leaf shows."""
    icon = 0 if leaf.icon == "NONE" else UNIT
    w = leaf.width
    if leaf.kind == "label":
        return [(leaf.text, measure(leaf.text) + icon + PADDING, w)] if leaf.text else []
    if leaf.kind in ("operator", "toggle"):
        return [(leaf.text, measure(leaf.text) + icon + PADDING, w)] if leaf.text else []
    rna = leaf.rna
    label_share = 0.4 * w if leaf.split else w / 3
    checks = []
    if leaf.kind == "prop" and rna.type == "BOOLEAN":
        if leaf.text and not leaf.icon_only:
            checks.append((leaf.text, CHECKBOX + measure(leaf.text) + PADDING, w))
    elif leaf.kind == "prop" and rna.type == "ENUM":
        names = [item.name for item in rna.enum_items]
        if leaf.expand:
            checks += [(n, measure(n) + PADDING, w / len(names)) for n in names]
        else:
            field = w
            if leaf.text:
                checks.append((leaf.text, measure(leaf.text) + PADDING, label_share))
                field = w - label_share
            checks += [(n, measure(n) + PADDING + UNIT, field) for n in names]  # the menu's arrow
    elif leaf.kind == "prop" and rna.type in ("INT", "FLOAT"):
        value = MAX_SEED if rna.identifier == "seed" else (
            f"{leaf.value:.3f}" if rna.type == "FLOAT" and rna.unit == "NONE" else f"{leaf.value:.1f} s"
            if rna.type == "FLOAT" else str(leaf.value))
        shown = f"{leaf.text}: {value}" if leaf.text else value
        checks.append((shown, measure(shown) + PADDING, w))
    elif leaf.text:  # a string, a picker or a search field with a label beside it
        checks.append((leaf.text, measure(leaf.text) + PADDING, label_share))
    return checks


def draw_panels(addon, region_width=SIDEBAR_WIDTH):
    """Draws the FlowMotion panels the scene shows (as the sidebar would) -> their laid out leaves."""
    context = types.SimpleNamespace(
        scene=bpy.context.scene, window_manager=bpy.context.window_manager, preferences=bpy.context.preferences,
        active_object=bpy.context.active_object, region=types.SimpleNamespace(width=region_width))
    leaves = []
    panel = addon.panel
    for cls in (panel.VIEW3D_PT_flowmotion, panel.VIEW3D_PT_flowmotion_target, panel.VIEW3D_PT_flowmotion_directing,
                panel.VIEW3D_PT_flowmotion_timeline, panel.VIEW3D_PT_flowmotion_variations):
        if hasattr(cls, "poll") and not cls.poll(context):
            continue
        layout = Recorder(context)
        if hasattr(cls, "draw_header"):
            cls.draw_header(types.SimpleNamespace(layout=layout), context)
        cls.draw(types.SimpleNamespace(layout=layout), context)
        found = []
        lay_out(layout, CONTENT_WIDTH, found)
        for leaf in found:
            leaf.panel = cls.bl_label
        leaves += found
    return leaves


def cut_items(leaves):
    return [(leaf.panel, what, round(need), round(got)) for leaf in leaves for what, need, got in needs(leaf)
            if need > got]


def test_the_font_is_measured(addon):
    assert measure("One action at a time") > measure("Smooth") > 10.0


def test_the_recording_layout_finds_what_the_user_saw_cut(addon):
    """The layout before this change, on the recorder: the labels the user reported cut are cut."""
    settings = bpy.context.scene.flowmotion
    layout = Recorder(bpy.context)
    row = layout.row()
    row.prop(settings, "compose")
    row.prop(settings, "smooth")
    row = layout.row()
    row.prop(settings, "quality")
    row.label(text="~2.4 s (50 steps)")
    layout.prop(settings, "target")
    layout.prop(settings, "root_motion")
    leaves = []
    lay_out(layout, CONTENT_WIDTH, leaves)
    for leaf in leaves:
        leaf.panel = "before"
    cut = {what for _, what, _, _ in cut_items(leaves)}
    assert {"One action at a time", "Quality", "Standard", "Armature", "Root motion"} <= cut


def test_nothing_is_cut_without_an_armature(addon):
    leaves = draw_panels(addon)
    assert {leaf.panel for leaf in leaves} == {"FlowMotion", "Target", "Directing", "Timeline"}
    assert cut_items(leaves) == []


def test_nothing_is_cut_with_a_mapped_rig_variations_warnings_and_a_long_status(addon, settings, skeleton):
    add_rig("mixamo", skeleton)
    bpy.ops.flowmotion.detect_mapping()
    settings.variations, settings.seed = 3, 2 ** 31 - 4
    assert bpy.ops.flowmotion.generate(prompt="una persona camina y luego salta muy alto") == {"FINISHED"}
    state = bpy.context.window_manager.flowmotion_job
    assert state.warnings
    state.status = "Failed: " + "a rather long message about what went wrong " * 2
    addon.preferences.measured_runs().runs.clear()  # the expected time's longest text
    leaves = draw_panels(addon)
    assert {leaf.panel for leaf in leaves} == {"FlowMotion", "Target", "Directing", "Timeline", "Variations"}
    texts = [leaf.text for leaf in leaves if leaf.kind == "label"]
    assert "L shoulder" in texts and f"Seed {2 ** 31 - 2}" in texts
    assert cut_items(leaves) == []
    state.running = True  # progress and Cancel
    settings.auto_duration = True
    assert cut_items(draw_panels(addon)) == []


@pytest.mark.parametrize("kind", ["basic_human", "preview"])
def test_nothing_is_cut_on_other_rigs(addon, settings, skeleton, kind):
    add_rig(kind, skeleton)
    bpy.ops.flowmotion.detect_mapping()
    assert cut_items(draw_panels(addon)) == []


def test_long_texts_are_wrapped_to_the_panel(addon):
    from flowmotion_blender import panel

    lines = panel.wrap("a status line far too long for the sidebar of the 3D viewport at its default width", 166)
    assert len(lines) > 1 and all(measure(line) + panel.TEXT_PADDING <= 166 for line in lines)
    assert " ".join(lines) == "a status line far too long for the sidebar of the 3D viewport at its default width"
    assert panel.joint_label("left_shoulder") == "L shoulder" and panel.joint_label("spine3") == "Spine 3"


def test_nothing_is_cut_in_the_directing_and_timeline_panels_with_every_option_shown(addon, settings, skeleton):
    add_rig("human", skeleton)
    data = bpy.data.curves.new("a rather long curve name for a path", "CURVE")
    settings.path_object = bpy.data.objects.new("a rather long curve name for a path", data)
    settings.fill_keys, settings.loop, settings.layer_prompt = True, "IN_PLACE", "a person waves with the right hand"
    settings.fill_start, settings.fill_end = 1000, 2000
    settings.start_from, settings.end_frame = "ACTION", 12345
    for end_pose in ("FRAME", "ACTION"):
        settings.end_pose = end_pose
        for row in ("a person walks forward and then turns around to the left", "a person jumps"):
            settings.timeline.add().prompt = row
        leaves = draw_panels(addon)
        texts = {leaf.text for leaf in leaves}
        assert {"Fill between keys", "Lower body", "Right arm", "Extend", "Cycles modifier"} <= texts
        assert cut_items(leaves) == []
