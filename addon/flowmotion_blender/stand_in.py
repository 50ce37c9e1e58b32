"""A stand-in body for renders of a rig without a mesh (an armature's bones do not render): a box
around each deforming bone, parented to it, in a collection of its own so that it can be taken away.
The batch's preview stills and the demo's contact sheets use it."""

from __future__ import annotations

import bpy
from mathutils import Matrix

LIMB_RADIUS = 0.035  # metres in the world, whatever the rig's own units
COLLECTION_NAME = "FlowMotion stand-in body"


def has_body(armature, scene) -> bool:
    """Whether a mesh in scene moves with armature: one with an Armature modifier on it, or a child."""
    for obj in scene.objects:
        if obj.type == "MESH" and (obj.parent == armature or any(
                m.type == "ARMATURE" and m.object == armature for m in obj.modifiers)):
            return True
    return False


def _unit_box() -> bpy.types.Mesh:
    """A box from y = 0 to 1 with x, z in [-1, 1]: scaled per bone to its length and radius."""
    corners = [(x, y, z) for x in (-1, 1) for y in (0, 1) for z in (-1, 1)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    mesh = bpy.data.meshes.new("FlowMotion limb")
    mesh.from_pydata(corners, [], faces)
    return mesh


def add_stand_in_body(armature, scene, radius: float = LIMB_RADIUS) -> bpy.types.Collection:
    """A box of radius (world metres) around each deforming bone of armature, parented to the bone, in
    a new collection linked to scene -> the collection (remove_stand_in_body takes it away)."""
    collection = bpy.data.collections.new(COLLECTION_NAME)
    scene.collection.children.link(collection)
    mesh = _unit_box()
    scale = sum(armature.matrix_world.to_scale()) / 3.0  # a rig in centimetres (FBX): 0.01
    for bone in armature.data.bones:
        if not bone.use_deform or bone.length * scale < 1e-3:
            continue
        limb = bpy.data.objects.new(f"limb {bone.name}", mesh)
        collection.objects.link(limb)
        limb.parent = armature
        limb.parent_type = "BONE"
        limb.parent_bone = bone.name
        size = Matrix.Diagonal((radius / scale, bone.length, radius / scale, 1.0))
        # Placed on the bone as it is posed now: the parenting keeps it there in every pose.
        limb.matrix_world = armature.matrix_world @ armature.pose.bones[bone.name].matrix @ size
    return collection


def remove_stand_in_body(collection) -> None:
    meshes = {obj.data for obj in collection.objects}
    for obj in list(collection.objects):
        bpy.data.objects.remove(obj)
    for mesh in meshes:
        bpy.data.meshes.remove(mesh)
    bpy.data.collections.remove(collection)
