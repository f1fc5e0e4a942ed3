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
from bpy.app.handlers import persistent

from . import bake, hints, operators, panel, preferences, properties

_classes = preferences.classes + operators.classes + hints.classes + panel.classes


@persistent
def _upgrade_old_pull(*_):
    bake.upgrade_old_pull()


def register():
    properties.register()
    for cls in _classes:
        bpy.utils.register_class(cls)
    bpy.app.handlers.load_post.append(_upgrade_old_pull)
    hints.register()
    if hasattr(bpy.data, "objects"):  # not while Blender starts (load_post comes then)
        bake.upgrade_old_pull()


def unregister():
    hints.unregister()
    if _upgrade_old_pull in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_upgrade_old_pull)
    for cls in reversed(_classes):
        bpy.utils.unregister_class(cls)
    properties.unregister()
