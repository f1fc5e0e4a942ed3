"""Settings of the Generate panel (per scene), of a pop-up's root (per
object) and of a running solve (per window manager)."""
import bpy
from bpy.props import (BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty)


class POPUP_PG_settings(bpy.types.PropertyGroup):
    source: StringProperty(name="Source", subtype="FILE_PATH",
                           description="Picture of the flat state (PNG with transparent background)")
    target: StringProperty(name="Target", subtype="FILE_PATH",
                           description="Picture of the transformed state (PNG with transparent background)")
    page_width: FloatProperty(name="Page width", default=210.0, min=50.0, max=1000.0, description="Page width in mm")
    page_height: FloatProperty(name="Page height", default=210.0, min=50.0, max=1000.0,
                               description="Page height in mm")
    max_mechanisms: IntProperty(name="Max mechanisms", default=3, min=1, max=5)
    max_extended: IntProperty(name="Max extended patches", default=6, min=0, max=12)
    ground_collision: BoolProperty(name="Ground collision", default=True,
                                   description="Nothing may swing below the page (a pop-up inside a book)")
    preset: EnumProperty(name="Preset", items=[("fast", "Fast", "Grows the tree one node at a time"),
                                               ("paper", "Paper", "The published GA per configuration (slow)")])
    seed: IntProperty(name="Seed", default=1, min=0)
    threads: IntProperty(name="Threads", default=0, min=0, max=256, description="0: every core")
    time_limit: FloatProperty(name="Time limit", default=0.0, min=0.0, description="Seconds; 0: none")
    thickness: FloatProperty(name="Paper thickness", default=0.0, min=0.0, max=2.0,
                             description="Solidify thickness in mm (0: no Solidify)")
    dpi: IntProperty(name="Texture dpi", default=150, min=10, max=1200)
    engine: EnumProperty(name="Engine", items=[("CYCLES", "Cycles", "Cycles on the CPU"),
                                               ("BLENDER_EEVEE", "EEVEE", ""),
                                               ("BLENDER_WORKBENCH", "Workbench", "")])
    resolution_x: IntProperty(name="Width", default=640, min=16, max=7680)
    resolution_y: IntProperty(name="Height", default=480, min=16, max=4320)
    samples: IntProperty(name="Samples", default=16, min=1, max=4096)
    preview_path: StringProperty(name="Preview", subtype="FILE_PATH", default="//popup_preview.mp4")
    blueprint_path: StringProperty(name="Blueprint", subtype="FILE_PATH", default="//popup_blueprint.pdf")
    paper: EnumProperty(name="Paper", items=[("a4", "A4", ""), ("letter", "Letter", "")])


class POPUP_PG_root(bpy.types.PropertyGroup):
    is_root: BoolProperty(default=False, options={"HIDDEN"})
    # Setting it by hand must re-evaluate the drivers that read it.
    pull: FloatProperty(name="Pull", default=0.0, min=0.0, max=1.0, options={"ANIMATABLE"},
                        description="How far the tab is pulled: 0 flat source, 1 flat target",
                        update=lambda self, context: self.id_data.update_tag())
    # The design as JSON text (its pictures' textures are packed in the .blend).
    design: StringProperty(options={"HIDDEN"})
    # The solve's alternatives (ranked, best first) as JSON text, and which one is built.
    alternatives: StringProperty(options={"HIDDEN"})
    alternative: IntProperty(default=0, options={"HIDDEN"})


class POPUP_PG_progress(bpy.types.PropertyGroup):
    running: BoolProperty(default=False)
    fraction: FloatProperty(name="Progress", subtype="PERCENTAGE", min=0.0, max=100.0, precision=0)
    best_energy: FloatProperty(name="Best energy", default=-1.0)
    elapsed: FloatProperty(name="Elapsed", default=0.0)


classes = (POPUP_PG_settings, POPUP_PG_root, POPUP_PG_progress)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.popup = PointerProperty(type=POPUP_PG_settings)
    bpy.types.Object.popup = PointerProperty(type=POPUP_PG_root)
    bpy.types.WindowManager.popup_progress = PointerProperty(type=POPUP_PG_progress)


def unregister():
    del bpy.types.WindowManager.popup_progress
    del bpy.types.Object.popup
    del bpy.types.Scene.popup
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
