"""FlowMotion for Blender: type a sentence, get a keyframed action on your own armature."""

bl_info = {
    "name": "FlowMotion",
    "author": "FlowMotion contributors",
    # Restated from VERSION: Blender reads bl_info with ast, without importing (test_version.py checks it).
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D Viewport > Sidebar > FlowMotion",
    "description": "Text-driven human motion generation, retargeted onto your armature",
    "category": "Animation",
}

# After bl_info; api: the Python API.
from . import api, live_preview, operators, panel, preferences, properties  # noqa: E402, F401

# Registration order: properties before the classes that use them; unregistered in reverse.
_MODULES = (properties, preferences, live_preview, operators, panel)


def register():
    for module in _MODULES:
        module.register()


def unregister():
    for module in reversed(_MODULES):
        module.unregister()
