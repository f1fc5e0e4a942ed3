"""Settings of the Generate panel (per scene), of a pop-up's root (per
object) and of a running solve or render (per window manager).

The solver's options (their defaults, ranges, labels and tooltips) come from
the native option table, the one the command line and the headless job
read, so that the panel gives the same design for the same settings. Pull
is not here: it is an ID custom property of the root (see bake.py)."""
import bpy
from bpy.props import (BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty)

from . import solver

# The table's options the panel shows (the device is the add-on's preference).
PANEL_OPTIONS = ("page_width", "page_height", "max_mechanisms", "max_extended", "ground_collision", "refine",
                 "preset", "target_shift", "seed", "threads", "time_limit", "dpi", "redundant_paint", "paper")
CHOICE_LABELS = {"a4": "A4"}  # the rest are capitalised
# (label, width mm, height mm); square is the table's default page.
PAGE_SIZES = {"A4": ("A4", 210.0, 297.0), "A5": ("A5", 148.0, 210.0), "LETTER": ("Letter", 215.9, 279.4),
              "SQUARE": ("Square", 210.0, 210.0)}


def option_table():
    """{name: option} from the native module, or {} where it is missing."""
    return {} if solver.module is None else {o["name"]: o for o in solver.module.option_table()}


def label(option):
    return option["label"] + (" (%s)" % option["unit"] if option["unit"] else "")


def table_property(option, **extra):
    """The Blender property for one option of the table."""
    common = dict(name=label(option), description=option["help"] + ".", **extra)
    kind = option["type"]
    if kind == "int":
        return IntProperty(default=option["default"], min=option["min"], max=option["max"], **common)
    if kind == "float":
        return FloatProperty(default=option["default"], min=option["min"], max=option["max"], **common)
    if kind == "bool":
        return BoolProperty(default=option["default"], **common)
    items = [(c, CHOICE_LABELS.get(c, c.capitalize()), option["help"]) for c in option["choices"]]
    return EnumProperty(items=items, default=option["default"], **common)


_setting_page = False  # the page size preset is writing the size: not a custom size


def _page_preset_chosen(settings, _context):
    global _setting_page
    if settings.page_preset in PAGE_SIZES:
        _setting_page = True
        try:
            _, settings.page_width, settings.page_height = PAGE_SIZES[settings.page_preset]
        finally:
            _setting_page = False


def _page_size_typed(settings, _context):
    if not _setting_page and settings.page_preset != "CUSTOM":
        settings.page_preset = "CUSTOM"


def _settings_class():
    table = option_table()
    annotations = {
        "source": StringProperty(name="Source Picture", subtype="FILE_PATH",
                                 description="Picture of the flat state (PNG with a transparent background)"),
        "target": StringProperty(name="Target Picture", subtype="FILE_PATH",
                                 description="Picture of the pulled state (PNG with a transparent background)"),
        "thickness": FloatProperty(name="Paper Thickness (mm)", default=0.0, min=0.0, max=2.0,
                                   description="Solidify thickness of every patch; 0: no Solidify"),
        "quality": EnumProperty(name="Quality", items=[
            ("QUICK", "Quick", "Cycles at 4 samples, half the size and at most 80 frames of the range: a look "
                               "at the motion in about a minute"),
            ("FULL", "Full", "The engine, samples and resolution below, every frame")],
            description="How the preview is rendered"),
        "engine": EnumProperty(name="Engine", items=[("CYCLES", "Cycles", "Cycles on the CPU"),
                                                     ("BLENDER_EEVEE", "EEVEE", "EEVEE (needs a GPU)")],
                               description="Render engine of a full-quality preview"),
        "resolution_x": IntProperty(name="Width (px)", default=640, min=16, max=7680,
                                    description="Width of the preview video in pixels"),
        "resolution_y": IntProperty(name="Height (px)", default=480, min=16, max=4320,
                                    description="Height of the preview video in pixels"),
        "samples": IntProperty(name="Samples", default=16, min=1, max=4096,
                               description="Render samples per pixel of a full-quality preview"),
        "preview_path": StringProperty(name="Preview Video", subtype="FILE_PATH", default="//popup_preview.mp4",
                                       description="Where the preview MP4 is written (// is the .blend's folder)"),
        "blueprint_path": StringProperty(name="Blueprint PDF", subtype="FILE_PATH", default="//popup_blueprint.pdf",
                                         description="Where the blueprint PDF is written, its SVG beside it "
                                                     "(// is the .blend's folder)"),
    }
    for name in PANEL_OPTIONS:
        if name in table:
            typed_size = dict(update=_page_size_typed) if name in ("page_width", "page_height") else {}
            annotations[name] = table_property(table[name], **typed_size)
    if table:
        default_size = (table["page_width"]["default"], table["page_height"]["default"])
        items = [(key, text, "%g x %g mm" % (w, h)) for key, (text, w, h) in PAGE_SIZES.items()]
        items.append(("CUSTOM", "Custom", "The width and height typed in"))
        default = next((key for key, (_, w, h) in PAGE_SIZES.items() if (w, h) == default_size), "CUSTOM")
        annotations["page_preset"] = EnumProperty(name="Page Size", items=items, default=default,
                                                  update=_page_preset_chosen,
                                                  description="The page the pop-up is glued on")
    return type("POPUP_PG_settings", (bpy.types.PropertyGroup,), {"__annotations__": annotations})


class POPUP_PG_root(bpy.types.PropertyGroup):
    is_root: BoolProperty(default=False, options={"HIDDEN"})
    # The design as JSON text (its pictures' textures are packed in the .blend).
    design: StringProperty(options={"HIDDEN"})
    # The solve's alternatives (ranked, best first) as JSON text, and which one is built.
    alternatives: StringProperty(options={"HIDDEN"})
    alternative: IntProperty(default=0, options={"HIDDEN"})
    # The settings that made it, as JSON text (the panel may change since).
    made_with: StringProperty(options={"HIDDEN"})


class POPUP_PG_progress(bpy.types.PropertyGroup):
    running: BoolProperty(default=False)
    fraction: FloatProperty(name="Progress", subtype="PERCENTAGE", min=0.0, max=100.0, precision=0)
    best_energy: FloatProperty(name="Best Energy", default=-1.0)
    elapsed: FloatProperty(name="Elapsed", default=0.0)
    rendering: BoolProperty(default=False)
    render_fraction: FloatProperty(name="Rendering", subtype="PERCENTAGE", min=0.0, max=100.0, precision=0)
    render_status: StringProperty()
    last_result: StringProperty(name="Last Result")  # the latest operator's outcome, with its paths


classes = ()


def register():
    global classes
    classes = (_settings_class(), POPUP_PG_root, POPUP_PG_progress)
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.popup = PointerProperty(type=classes[0])
    bpy.types.Object.popup = PointerProperty(type=POPUP_PG_root)
    bpy.types.WindowManager.popup_progress = PointerProperty(type=POPUP_PG_progress)


def unregister():
    del bpy.types.WindowManager.popup_progress
    del bpy.types.Object.popup
    del bpy.types.Scene.popup
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
