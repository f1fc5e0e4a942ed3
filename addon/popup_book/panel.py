"""The 3D View sidebar's "Pop-up" tab, ordered by use and with the buttons
first, so that Generate and the outputs stay in reach with every panel open:
Generate Pop-up (the pictures and Generate; its options, locked while
solving, in sub-panels), the pop-up itself (Pull, its tools, Render Preview
and Export Blueprint, then what it is), the preview's and blueprint's
settings, and the ranked designs, each a panel of its own."""
import json

import bpy

from . import bake, operators, pipeline, scene as popup_scene, solver


class _Sidebar:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Pop-up"


def _split(layout):
    """Labels on the left, as Blender's own panels have them."""
    layout.use_property_split = True
    layout.use_property_decorate = False
    return layout


class POPUP_PT_generate(_Sidebar, bpy.types.Panel):
    bl_label = "Generate Pop-up"
    bl_idname = "POPUP_PT_generate"

    def draw(self, context):
        layout = self.layout
        if solver.module is None:
            box = layout.box()
            box.alert = True
            box.label(text="Solver unavailable:", icon="ERROR")
            for line in _wrap(solver.problem, 40):
                box.label(text=line)
            box.label(text="Build it with: make build")
            box.label(text="(in the popup-book folder)")
            return
        settings = context.scene.popup
        progress = context.window_manager.popup_progress
        paths = _split(layout.column())
        paths.enabled = not progress.running  # a solve uses the settings it started with
        paths.prop(settings, "source", text="Source")
        paths.prop(settings, "target", text="Target")
        if progress.running:
            box = layout.box()
            box.prop(progress, "fraction", slider=True, text="Solving")
            best = "none yet" if progress.best_energy < 0 else "%.4f" % progress.best_energy
            box.label(text="Best so far (search estimate): %s" % best)
            box.label(text="Elapsed: %.1f s" % progress.elapsed)
            box.operator("popup.cancel_generate", icon="CANCEL")
        else:
            layout.operator("popup.generate", icon="MOD_ARRAY")


class _GenerateOptions(_Sidebar):
    """A closed sub-panel of Generate's options, locked while solving."""
    bl_parent_id = "POPUP_PT_generate"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        return solver.module is not None

    def draw(self, context):
        col = self.layout.column()
        col.enabled = not context.window_manager.popup_progress.running
        self.draw_options(col, context.scene.popup)


class POPUP_PT_generate_page(_GenerateOptions, bpy.types.Panel):
    bl_label = "Page and Mechanisms"
    bl_idname = "POPUP_PT_generate_page"

    def draw_options(self, col, settings):
        _split(col.column()).prop(settings, "page_preset", text="Page")
        sub = col.column(align=True)
        sub.prop(settings, "page_width", text="Width (mm)")
        sub.prop(settings, "page_height", text="Height (mm)")
        sub = col.column(align=True)
        sub.prop(settings, "max_mechanisms", text="Mechanisms")
        sub.prop(settings, "max_extended", text="Extended Patches")
        col.prop(settings, "ground_collision")
        _split(col.column()).prop(settings, "preset")
        shift = col.column()
        shift.active = settings.preset == "fast"  # the paper preset keeps the target centred
        shift.prop(settings, "target_shift", text="Target Shift (mm)")


class POPUP_PT_generate_more(_GenerateOptions, bpy.types.Panel):
    bl_label = "More Options"
    bl_idname = "POPUP_PT_generate_more"

    def draw_options(self, col, settings):
        sub = col.column(align=True)
        sub.prop(settings, "seed")
        sub.prop(settings, "threads")
        sub.prop(settings, "time_limit", text="Time Limit (s)")
        col.prop(settings, "refine")
        sub = col.column(align=True)
        sub.prop(settings, "dpi", text="Texture (dpi)")
        sub.prop(settings, "thickness", text="Thickness (mm)")
        _split(col.column()).prop(settings, "redundant_paint", text="Bare Paper")


def _energy_text(energy):
    return "?" if not energy or energy.get("E") is None else "%.4f" % energy["E"]


def _fidelity_text(fidelity):
    """IoU of both states, or '' for designs made before fidelity existed."""
    iou = (fidelity or {}).get("iou")
    return "" if not iou else "IoU %.2f / %.2f" % tuple(iou)


def _ranked_text(number, alternative):
    """A ranked design's row: short enough for a narrow sidebar, which cuts
    a row's middle. The energy (where there is no fidelity to show) and the
    configuration are in the button's tooltip."""
    parts = ["%d." % number, _fidelity_text(alternative.get("fidelity"))
             or "E %s" % _energy_text(alternative.get("energy"))]
    if alternative.get("patches") is not None:
        parts.append("%d patches" % alternative["patches"])
    if not (alternative.get("energy") or {}).get("collision_free"):
        parts.append("collides")
    return "  ".join(parts)


class POPUP_PT_popup(_Sidebar, bpy.types.Panel):
    bl_label = ""  # the header names the pop-up (draw_header)
    bl_idname = "POPUP_PT_popup"

    def draw_header(self, context):
        root = operators.active_root(context)
        self.layout.label(text="Pop-up" if root is None else root.name, icon="EMPTY_ARROWS")

    def draw(self, context):
        layout = self.layout
        root = operators.active_root(context)
        if root is None:
            layout.label(text="Select a pop-up (or generate one)")
            _last_result(layout, context)
            return
        design = popup_scene.design_of(root)
        if bake.PULL in root:
            layout.prop(root, bake.PULL_PATH, text="Pull", slider=True)
        progress = context.window_manager.popup_progress
        if progress.rendering:
            box = layout.box()
            box.prop(progress, "render_fraction", slider=True, text="Rendering")
            box.label(text=progress.render_status)
            box.operator("popup.cancel_render", icon="CANCEL")
            layout.operator("popup.export_blueprint", icon="FILE_BLANK")
        else:
            row = layout.row(align=True)
            row.operator("popup.render_preview", text="Preview", icon="RENDER_ANIMATION")
            row.operator("popup.export_blueprint", text="Blueprint", icon="FILE_BLANK")
        col = layout.column(align=True)
        col.operator("popup.bake", icon="KEYINGSET")
        col.operator("popup.resimulate", icon="FILE_REFRESH")
        col.operator("popup.check", icon="CHECKMARK")
        col = layout.column(align=True)
        energy = design.get("energy") or {}
        col.label(text="Energy %s" % _energy_text(energy))
        col.label(text="%d patches, %s" % (len(design["patches"]),
                                           "collision-free" if energy.get("collision_free") else "collides"))
        fidelity = _fidelity_text(design.get("fidelity"))
        if fidelity:
            col.label(text=fidelity)
        moved = pipeline.picture_shift_text(design.get("patterns", {}).get("target", {}).get("bounds"))
        for line in _wrap("Target moved %s" % moved if moved else "", 24):
            col.label(text=line)
        made_with = json.loads(root.popup.made_with or "{}")
        if made_with:
            col.label(text="%s, %d + %d, seed %d" % (made_with["preset"].capitalize(), made_with["max_mechanisms"],
                                                    made_with["max_extended"], made_with["seed"]))
        active = context.active_object
        if active is not None and "popup_patch_id" in active and active != root:
            hint = layout.column(align=True)
            if active["popup_glued"]:
                hint.label(text="Glued flat onto its parent:", icon="INFO")
                hint.label(text="edit its outline in Edit Mode")
            else:
                hint.label(text="Turned by Pull about its hinge:", icon="INFO")
                hint.label(text="move Pull; edit outlines in Edit Mode")
        _last_result(layout, context)


def _last_result(layout, context):
    text = context.window_manager.popup_progress.last_result
    if text:
        box = layout.box()
        for i, line in enumerate(_wrap(text, 26)):
            box.label(text=line, icon="INFO" if i == 0 else "BLANK1")


class POPUP_PT_ranked(_Sidebar, bpy.types.Panel):
    bl_label = "Ranked Designs"
    bl_idname = "POPUP_PT_ranked"

    @classmethod
    def poll(cls, context):
        root = operators.active_root(context)
        return root is not None and bool(json.loads(root.popup.alternatives or "[]"))

    def draw(self, context):
        root = operators.active_root(context)
        col = self.layout.column(align=True)
        for k, alternative in enumerate(json.loads(root.popup.alternatives)):
            op = col.operator("popup.pick_alternative", text=_ranked_text(k + 1, alternative),
                              depress=k == root.popup.alternative)
            op.number = k + 1


class POPUP_PT_output(_Sidebar, bpy.types.Panel):
    """The settings of Render Preview and Export Blueprint (their buttons are
    the Pop-up panel's)."""
    bl_label = "Preview and Blueprint Settings"
    bl_idname = "POPUP_PT_output"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        return solver.module is not None

    def draw(self, context):
        layout = self.layout
        settings = context.scene.popup
        col = layout.column()
        _split(col.column()).prop(settings, "quality")
        full = col.column()
        full.active = settings.quality == "FULL"
        _split(full.column()).prop(settings, "engine")
        sub = full.column(align=True)
        sub.prop(settings, "resolution_x")
        sub.prop(settings, "resolution_y")
        sub.prop(settings, "samples")
        _split(col.column()).prop(settings, "preview_path", text="Video")
        col = _split(layout.column())
        col.prop(settings, "blueprint_path", text="PDF")
        col.prop(settings, "paper")


def _wrap(text, width):
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = (line + " " + word).strip()
    return lines + ([line] if line else [])


classes = (POPUP_PT_generate, POPUP_PT_generate_page, POPUP_PT_generate_more, POPUP_PT_popup, POPUP_PT_output,
           POPUP_PT_ranked)
