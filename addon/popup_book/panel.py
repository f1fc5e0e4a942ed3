"""The 3D View sidebar's "Pop-up" tab."""
import json

import bpy

from . import native, operators


class POPUP_PT_generate(bpy.types.Panel):
    bl_label = "Generate Pop-up"
    bl_idname = "POPUP_PT_generate"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Pop-up"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.popup
        if native.module is None:
            box = layout.box()
            box.alert = True
            box.label(text="Solver unavailable:", icon="ERROR")
            for line in _wrap(native.problem, 40):
                box.label(text=line)
            box.label(text="Build it with:")
            box.label(text="make build")
            box.label(text="(in the popup-book folder)")
        col = layout.column()
        col.prop(settings, "source")
        col.prop(settings, "target")
        row = col.row(align=True)
        row.prop(settings, "page_width", text="W mm")
        row.prop(settings, "page_height", text="H mm")
        col.prop(settings, "max_mechanisms")
        col.prop(settings, "max_extended")
        col.prop(settings, "ground_collision")
        col.prop(settings, "preset")
        row = col.row(align=True)
        row.prop(settings, "seed")
        row.prop(settings, "threads")
        col.prop(settings, "time_limit")
        col.prop(settings, "thickness")
        col.prop(settings, "dpi")
        progress = context.window_manager.popup_progress
        if progress.running:
            box = layout.box()
            box.prop(progress, "fraction", slider=True, text="Solving")
            best = "none yet" if progress.best_energy < 0 else "%.4f" % progress.best_energy
            box.label(text="Best energy: %s" % best)
            box.label(text="Elapsed: %.1f s" % progress.elapsed)
            box.operator("popup.cancel_generate", icon="CANCEL")
        else:
            layout.operator("popup.generate", icon="MOD_ARRAY")


class POPUP_PT_popup(bpy.types.Panel):
    bl_label = "Pop-up"
    bl_idname = "POPUP_PT_popup"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Pop-up"
    bl_parent_id = "POPUP_PT_generate"

    def draw(self, context):
        layout = self.layout
        root = operators.active_root(context)
        if root is None:
            layout.label(text="Select a pop-up (or generate one)")
            return
        layout.label(text=root.name, icon="EMPTY_ARROWS")
        layout.prop(root.popup, "pull", slider=True)
        alternatives = json.loads(root.popup.alternatives or "[]")
        if alternatives:
            layout.label(text="Ranked designs:")
            col = layout.column(align=True)
            for k, alternative in enumerate(alternatives):
                energy = (alternative.get("energy") or {}).get("E")
                text = "%d.  energy %s" % (k + 1, "?" if energy is None else "%.4f" % energy)
                op = col.operator("popup.pick_alternative", text=text, depress=k == root.popup.alternative)
                op.index = k
        col = layout.column(align=True)
        col.operator("popup.bake", icon="KEYINGSET")
        col.operator("popup.resimulate", icon="FILE_REFRESH")
        col.operator("popup.check", icon="CHECKMARK")


class POPUP_PT_output(bpy.types.Panel):
    bl_label = "Preview and Blueprint"
    bl_idname = "POPUP_PT_output"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Pop-up"
    bl_parent_id = "POPUP_PT_generate"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        settings = context.scene.popup
        col = layout.column()
        col.prop(settings, "engine")
        row = col.row(align=True)
        row.prop(settings, "resolution_x", text="X px")
        row.prop(settings, "resolution_y", text="Y px")
        col.prop(settings, "samples")
        col.prop(settings, "preview_path")
        col.operator("popup.render_preview", icon="RENDER_ANIMATION")
        col.separator()
        col.prop(settings, "blueprint_path")
        col.prop(settings, "paper")
        col.operator("popup.export_blueprint", icon="FILE_BLANK")


def _wrap(text, width):
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = (line + " " + word).strip()
    return lines + ([line] if line else [])


classes = (POPUP_PT_generate, POPUP_PT_popup, POPUP_PT_output)
