"""Says at once when a viewport edit cannot do what it seems to: a hinged
patch's angle is driven by Pull, so rotating it (R in the 3D View) leaves it
where it was. A depsgraph handler notices the transform the moment it
happens and reports it in the status bar, as Blender reports a refused
action; the panel's last-result line keeps it.

It looks only at updates that move selected patches and what hangs below
them: a change of Pull or a re-bake moves the whole pop-up and is no edit.
A new frame (scrubbing, playback) does not come here (frame_change_post
does), and while playing it returns at once."""
import time

import bpy
from bpy.app.handlers import persistent

from . import operators

REPEAT_SECONDS = 3.0  # one report per patch for a gesture, not one per mouse move

_warned = {}  # object name -> when it was last reported


def message(obj):
    return ("'%s' turns only with Pull: its hinge angle is driven, so rotating it does nothing. Move Pull "
            "(sidebar > Pop-up), or reshape its outline in Edit Mode and Re-simulate" % obj.name)


def _driven(obj):
    return ("popup_patch_id" in obj and not obj.get("popup_glued", True) and obj.animation_data is not None
            and any(fc.data_path == "rotation_euler" for fc in obj.animation_data.drivers))


def _moved_by_hand(depsgraph):
    """The driven patches that this update moved by themselves (selected,
    the rest of what moved hanging below them), or none."""
    moved, touched = [], set()
    for update in depsgraph.updates:
        if not isinstance(update.id, bpy.types.Object):
            continue
        obj = update.id.original
        touched.add(obj)
        if update.is_updated_transform:
            moved.append(obj)
    if any(o.popup.is_root for o in touched):
        return []  # Pull changed (or the whole pop-up moved)
    selected = [o for o in moved if o.select_get()]

    def below_selected(obj):
        while obj is not None:
            if obj in selected:
                return True
            obj = obj.parent
        return False

    if not selected or not all(below_selected(o) for o in moved):
        return []
    return [o for o in selected if _driven(o)]


def _report(text):
    """The warning where Blender users look for it (it needs a window to show in)."""
    windows = bpy.context.window_manager.windows
    if not windows:
        return
    with bpy.context.temp_override(window=windows[0]):
        bpy.ops.popup.notice(text=text)


@persistent
def tell_about_driven_rotation(scene, depsgraph):
    screen = bpy.context.screen
    if screen is not None and screen.is_animation_playing:
        return
    now = time.monotonic()
    for obj in _moved_by_hand(depsgraph):
        if now - _warned.get(obj.name, -REPEAT_SECONDS) < REPEAT_SECONDS:
            continue
        _warned[obj.name] = now
        text = message(obj)
        bpy.context.window_manager.popup_progress.last_result = text
        if not bpy.app.background:  # operators cannot run inside a depsgraph handler: right after it
            bpy.app.timers.register(lambda text=text: _report(text), first_interval=0.0)


class POPUP_OT_notice(bpy.types.Operator):
    """Report a message in the status bar"""
    bl_idname = "popup.notice"
    bl_label = "Pop-up Notice"
    bl_options = {"INTERNAL"}

    text: bpy.props.StringProperty()

    def execute(self, context):
        operators.announce(self, context, "WARNING", self.text)  # a report, and the status bar's text a while
        return {"FINISHED"}


classes = (POPUP_OT_notice,)


def register():
    bpy.app.handlers.depsgraph_update_post.append(tell_about_driven_rotation)


def unregister():
    if tell_about_driven_rotation in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.remove(tell_about_driven_rotation)
