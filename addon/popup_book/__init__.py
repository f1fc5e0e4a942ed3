"""popup-book: design transforming pop-ups from two pictures, in Blender.

A legacy add-on (bl_info) on Blender 3.4 and later, and an extension
(blender_manifest.toml) on 4.2 and later; relative imports only."""
bl_info = {
    "name": "Pop-up Book",
    "author": "popup-book",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > Pop-up",
    "description": "Design transforming pop-ups (two pictures in, a paper mechanism out)",
    "category": "Object",
}

import bpy

from . import operators, panel, properties

_classes = operators.classes + panel.classes


def register():
    properties.register()
    for cls in _classes:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(_classes):
        bpy.utils.unregister_class(cls)
    properties.unregister()
