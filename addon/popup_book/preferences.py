"""The add-on's preferences (Edit > Preferences > Add-ons > Pop-up Book):
where the search evaluates its candidates."""
import textwrap

import bpy
from bpy.props import EnumProperty

from . import solver

DEVICES = [("auto", "Auto", "A CUDA GPU for the Paper preset where one can be used, the CPU otherwise"),
           ("cpu", "CPU", "Every core of this computer"),
           ("cuda", "CUDA GPU", "An NVIDIA GPU; needs a native module built with POPUP_CUDA=ON")]


class POPUP_AP_preferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    device: EnumProperty(name="Device", items=DEVICES, default="auto",
                         description="Where the search evaluates its candidate designs")

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "device")
        if solver.module is None:
            _lines(layout, "The native solver is missing: " + solver.problem, "ERROR")
            return
        why_not = solver.module.gpu_unavailable_reason()
        if not why_not:
            layout.label(text="A CUDA GPU is available.", icon="CHECKMARK")
        elif self.device == "cuda":
            _lines(layout, "Generate will fail: " + why_not, "ERROR")
        else:
            _lines(layout, "No CUDA GPU: " + why_not, "INFO")


def _lines(layout, text, icon):
    column = layout.column(align=True)
    for i, line in enumerate(textwrap.wrap(text, 64)):
        column.label(text=line, icon=icon if i == 0 else "BLANK1")


def device():
    """The device chosen in the preferences; auto where the add-on runs
    without them (registered by a script rather than enabled)."""
    addon = bpy.context.preferences.addons.get(__package__)
    return addon.preferences.device if addon is not None and addon.preferences is not None else "auto"


classes = (POPUP_AP_preferences,)
