"""Operators of the Generate Pop-up panel. Every failure becomes one
Blender report; the work itself is in pipeline, scene, bake and render."""
import json
import os
import threading
import traceback

import bpy
from bpy.props import IntProperty

from . import bake, native, pipeline, preferences, render, scene as popup_scene


def _message(error):
    if isinstance(error, native.error_types()):
        return str(error)
    traceback.print_exception(type(error), error, error.__traceback__)
    return "unexpected %s: %s (details in the system console)" % (type(error).__name__, error)


def reported(method):
    """Runs an operator method; a failure becomes an ERROR report and CANCELLED."""
    def wrapper(self, context, *args):
        try:
            return method(self, context, *args)
        except Exception as error:  # every failure reaches the user as a report
            self.report({"ERROR"}, _message(error))
            return {"CANCELLED"}
    wrapper.__name__, wrapper.__doc__ = method.__name__, method.__doc__
    return wrapper


def active_root(context):
    """The pop-up of the active object, else the only visible one in the scene."""
    root = popup_scene.find_root(context.active_object)
    if root is None:
        roots = [r for r in popup_scene.scene_roots(context.scene) if not r.hide_viewport]
        root = roots[0] if len(roots) == 1 else None
    return root


def require_root(context):
    root = active_root(context)
    if root is None:
        raise ValueError("select a pop-up (its root or one of its patches) first")
    return root


class _OnPopup:
    @classmethod
    def poll(cls, context):
        return native.module is not None and active_root(context) is not None


class SolveJob(threading.Thread):
    """The solver on a worker thread (it releases the GIL while it works)."""

    def __init__(self, arguments):
        super().__init__(daemon=True)
        self.arguments = arguments
        self.progress = pipeline.Progress()
        self.result, self.error = None, None

    def run(self):
        try:
            self.result = pipeline.solve(native.module, self.arguments, self.progress)
        except Exception as error:
            self.error = error


_running = None  # the SolveJob of the Generate in progress, if any


class POPUP_OT_generate(bpy.types.Operator):
    """Design a pop-up from the two pictures (Esc cancels, keeping the best so far)"""
    bl_idname = "popup.generate"
    bl_label = "Generate"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return native.module is not None and _running is None

    @reported
    def execute(self, context):
        """The synchronous path (headless, or called from a script): prints progress."""
        nat = native.require()
        arguments = pipeline.solve_arguments(context.scene.popup, preferences.device())
        progress = pipeline.Progress(echo=True)
        design_text = pipeline.solve(nat, arguments, progress)
        return self._finish(context, design_text, progress)

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        return self._start(context)

    @reported
    def _start(self, context):
        global _running
        native.require()
        _running = SolveJob(pipeline.solve_arguments(context.scene.popup, preferences.device()))
        _running.start()
        wm = context.window_manager
        wm.popup_progress.running = True
        wm.popup_progress.fraction, wm.popup_progress.best_energy, wm.popup_progress.elapsed = 0.0, -1.0, 0.0
        self._timer = wm.event_timer_add(0.25, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        job = _running
        if event.type == "ESC" and event.value == "PRESS":
            job.progress.cancelled = True  # the solver returns its best so far
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        shown = context.window_manager.popup_progress
        shown.fraction = 100.0 * job.progress.fraction
        best = job.progress.best_energy
        shown.best_energy = -1.0 if best is None or best != best else best
        shown.elapsed = job.progress.elapsed()
        for area in context.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()
        if job.is_alive():
            return {"RUNNING_MODAL"}
        self._stop(context)
        if job.error is not None:
            self.report({"ERROR"}, _message(job.error))
            return {"CANCELLED"}
        return self._finish_reported(context, job.result, job.progress)

    def cancel(self, context):
        if _running is not None:
            _running.progress.cancelled = True
            _running.join()
        self._stop(context)

    def _stop(self, context):
        global _running
        _running = None
        context.window_manager.event_timer_remove(self._timer)
        context.window_manager.popup_progress.running = False

    @reported
    def _finish_reported(self, context, design_text, progress):
        return self._finish(context, design_text, progress)

    def _finish(self, context, design_text, progress):
        settings = context.scene.popup
        name = os.path.splitext(os.path.basename(settings.source))[0] + " to " + \
            os.path.splitext(os.path.basename(settings.target))[0]
        folder = pipeline.work_folder(name)
        design = pipeline.paint(native.module, design_text, folder, settings.dpi)
        root = pipeline.build(context.scene, native.module, design, folder, settings.thickness,
                              name="Pop-up " + name)
        _select(context, root)
        energy = design.get("energy", {})
        cancelled = " (cancelled: the best so far)" if design.get("solve", {}).get("cancelled") else ""
        self.report({"INFO"}, "generated %s: %d patches, energy %.4f, %s, %.1f s%s" % (
            root.name, len(design["patches"]), energy.get("E", float("nan")),
            "collision-free" if energy.get("collision_free") else "COLLIDES", progress.elapsed(), cancelled))
        return {"FINISHED"}


def _select(context, root):
    for obj in context.view_layer.objects:
        obj.select_set(False)
    if root.name in context.view_layer.objects:
        root.select_set(True)
        context.view_layer.objects.active = root


class POPUP_OT_cancel_generate(bpy.types.Operator):
    """Stop the solver, keeping the best design found so far"""
    bl_idname = "popup.cancel_generate"
    bl_label = "Cancel"

    @classmethod
    def poll(cls, context):
        return _running is not None

    def execute(self, context):
        _running.progress.cancelled = True
        return {"FINISHED"}


class POPUP_OT_pick_alternative(_OnPopup, bpy.types.Operator):
    """Rebuild the pop-up from this one of the solver's ranked designs"""
    bl_idname = "popup.pick_alternative"
    bl_label = "Pick Alternative"
    bl_options = {"REGISTER", "UNDO"}

    index: IntProperty(name="Alternative", min=0)

    @reported
    def execute(self, context):
        root = require_root(context)
        alternatives = json.loads(root.popup.alternatives or "[]")
        if not 0 <= self.index < len(alternatives):
            raise ValueError("this pop-up has %d ranked designs; there is no number %d"
                             % (len(alternatives), self.index + 1))
        current = popup_scene.design_of(root)
        design = pipeline.alternative_design(current, alternatives[self.index], native.module)
        folder = pipeline.work_folder(root.name)
        painted = all(os.path.isfile(pipeline.picture_path(current.get("patterns", {}).get(k, {}).get("path", "")))
                      for k in ("source", "target"))
        if painted:
            design = pipeline.paint(native.module, json.dumps(design), folder, context.scene.popup.dpi)
        root_name, thickness = root.name, context.scene.popup.thickness
        new_root = pipeline.build(context.scene, native.module, design, folder, thickness, name=root_name,
                                  replace=root)
        new_root.popup.alternatives = json.dumps(alternatives)  # the solve's ranking, not the rebuilt one's
        new_root.popup.alternative = self.index
        _select(context, new_root)
        if not painted:
            self.report({"WARNING"}, "the pictures are gone: alternative %d has plain colours" % (self.index + 1))
        else:
            self.report({"INFO"}, "rebuilt %s from alternative %d" % (new_root.name, self.index + 1))
        return {"FINISHED"}


class POPUP_OT_bake(_OnPopup, bpy.types.Operator):
    """Bake every patch's motion from the Pull F-curve (after retiming or reshaping Pull)"""
    bl_idname = "popup.bake"
    bl_label = "Re-bake"
    bl_options = {"REGISTER", "UNDO"}

    @reported
    def execute(self, context):
        by_frame = bake.bake(require_root(context), context.scene, native.module)
        self.report({"INFO"}, "baked frames %d to %d" % (by_frame[0][0], by_frame[-1][0]))
        return {"FINISHED"}


class POPUP_OT_resimulate(_OnPopup, bpy.types.Operator):
    """Read edited vertices and hinges back, recompute and check the motion, then re-bake"""
    bl_idname = "popup.resimulate"
    bl_label = "Re-simulate"
    bl_options = {"REGISTER", "UNDO"}

    @reported
    def execute(self, context):
        collisions, _ = bake.resimulate(require_root(context), context.scene, native.module)
        if collisions:
            self.report({"WARNING"}, "re-baked, but the edit collides: " + "; ".join(collisions))
        else:
            self.report({"INFO"}, "re-simulated and re-baked: no collision, every hinge holds")
        return {"FINISHED"}


class POPUP_OT_check(_OnPopup, bpy.types.Operator):
    """Check the mechanism: degrees of freedom, hinges and rigidity, collisions"""
    bl_idname = "popup.check"
    bl_label = "Check Mechanism"

    @reported
    def execute(self, context):
        problems = bake.check(require_root(context), context.scene, native.module)
        if problems:
            self.report({"WARNING"}, "check: " + "; ".join(problems))
        else:
            self.report({"INFO"}, "check: one degree of freedom, hinges hold, collision-free")
        return {"FINISHED"}


class POPUP_OT_render_preview(_OnPopup, bpy.types.Operator):
    """Render the transformation to an MP4 (camera and lights framed on the pop-up)"""
    bl_idname = "popup.render_preview"
    bl_label = "Render Preview"

    @reported
    def execute(self, context):
        settings = context.scene.popup
        path = bpy.path.abspath(settings.preview_path)
        render.render_preview(context.scene, require_root(context), native.module, path, settings.engine,
                              (settings.resolution_x, settings.resolution_y), settings.samples)
        self.report({"INFO"}, "wrote the preview %s" % path)
        return {"FINISHED"}


class POPUP_OT_export_blueprint(_OnPopup, bpy.types.Operator):
    """Write the printable blueprint (PDF and SVG beside it)"""
    bl_idname = "popup.export_blueprint"
    bl_label = "Export Blueprint"

    @reported
    def execute(self, context):
        pdf = bpy.path.abspath(context.scene.popup.blueprint_path)
        svg = os.path.splitext(pdf)[0] + ".svg"
        summary = pipeline.export_blueprint(native.module, require_root(context), pdf, svg,
                                            context.scene.popup.paper)
        self.report({"INFO"}, "wrote the blueprint %s and %s (%s pages, %s pieces)" % (
            pdf, svg, summary.get("pages"), summary.get("pieces")))
        return {"FINISHED"}


classes = (POPUP_OT_generate, POPUP_OT_cancel_generate, POPUP_OT_pick_alternative, POPUP_OT_bake,
           POPUP_OT_resimulate, POPUP_OT_check, POPUP_OT_render_preview, POPUP_OT_export_blueprint)
