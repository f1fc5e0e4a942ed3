"""Operators of the Generate Pop-up panel. Every failure becomes one
Blender report; the work itself is in pipeline, scene, bake and render."""
import json
import os
import threading
import traceback

import bpy
from bpy.props import IntProperty

from . import bake, core, pipeline, preferences, render, scene as popup_scene, solver, viewport


def _message(error):
    if isinstance(error, solver.error_types()):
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


STATUS_SECONDS = 12.0  # how long a result stays in the status bar


def announce(operator, context, level, text):
    """One result, where the user looks: a report (the status bar's banner
    and the Info editor), the status bar's text for a while, and the panel's
    last-result line."""
    operator.report({level}, text)
    context.window_manager.popup_progress.last_result = text
    workspace = getattr(context, "workspace", None)
    if workspace is not None and not bpy.app.background:
        workspace.status_text_set(text)

        def clear():
            try:
                workspace.status_text_set(None)
            except ReferenceError:  # another file was opened since
                pass
        bpy.app.timers.register(clear, first_interval=STATUS_SECONDS)


def output_path(path, what):
    """An output path as an absolute one; '//' needs a saved file."""
    if path.startswith("//") and not bpy.data.filepath:
        raise ValueError("the %s path '%s' is relative to the .blend, which is not saved yet: save the file "
                         "first, or choose a folder for the %s" % (what, path, what))
    return os.path.abspath(bpy.path.abspath(path))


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
        return solver.module is not None and active_root(context) is not None


class SolveJob(threading.Thread):
    """The solver on a worker thread (it releases the GIL while it works)."""

    def __init__(self, arguments):
        super().__init__(daemon=True)
        self.arguments = arguments
        self.progress = pipeline.Progress()
        self.result, self.error = None, None

    def run(self):
        try:
            self.result = pipeline.solve(solver.module, self.arguments, self.progress)
        except Exception as error:
            self.error = error


class _InBackground:
    """A modal operator whose work runs beside Blender's main loop (a thread
    or a process), one at a time: invoke starts it and polls it on a timer,
    execute (headless, scripts) waits for it. A subclass gives _start_job
    (returns the job), _cancel_job, modal and _finish; the job in progress is
    the class's `job`, and popup_progress's `running_flag` is on meanwhile."""
    job = None
    running_flag = ""
    poll_seconds = 0.25

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        return self._start(context)

    @reported
    def _start(self, context):
        type(self).job = self._start_job(context)
        wm = context.window_manager
        setattr(wm.popup_progress, self.running_flag, True)
        self._timer = wm.event_timer_add(self.poll_seconds, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def cancel(self, context):
        if type(self).job is not None:
            self._cancel_job(type(self).job)
        self._stop(context)

    def _stop(self, context):
        type(self).job = None
        context.window_manager.event_timer_remove(self._timer)
        setattr(context.window_manager.popup_progress, self.running_flag, False)

    @reported
    def _finish_reported(self, context, *args):
        return self._finish(context, *args)


def generate_request(settings):
    """Everything a Generate uses, read once when it starts: an undo or an
    edit of the panel during the solve changes nothing of this one."""
    return {"solve": pipeline.solve_arguments(settings, preferences.device()), "dpi": settings.dpi,
            "redundant_paint": settings.redundant_paint, "thickness": settings.thickness}


class POPUP_OT_generate(_InBackground, bpy.types.Operator):
    """Design a pop-up from the two pictures (Esc cancels, keeping the best so far)"""
    bl_idname = "popup.generate"
    bl_label = "Generate"
    bl_options = {"REGISTER", "UNDO"}
    running_flag = "running"

    @classmethod
    def poll(cls, context):
        return solver.module is not None and cls.job is None

    @reported
    def execute(self, context):
        """The synchronous path (headless, or called from a script): prints progress."""
        nat = solver.require()
        request = generate_request(context.scene.popup)
        progress = pipeline.Progress(echo=True)
        design_text = pipeline.solve(nat, request["solve"], progress)
        return self._finish(context, request, design_text, progress)

    def _start_job(self, context):
        solver.require()
        self._request = generate_request(context.scene.popup)
        job = SolveJob(self._request["solve"])
        job.start()
        shown = context.window_manager.popup_progress
        shown.fraction, shown.best_energy, shown.elapsed = 0.0, -1.0, 0.0
        return job

    def _cancel_job(self, job):
        job.progress.cancelled = True
        job.join()

    def modal(self, context, event):
        job = self.job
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
        _redraw_3d_views(context)
        if job.is_alive():
            return {"RUNNING_MODAL"}
        self._stop(context)
        if job.error is not None:
            announce(self, context, "ERROR", _message(job.error))
            return {"CANCELLED"}
        return self._finish_reported(context, self._request, job.result, job.progress)

    def _finish(self, context, request, design_text, progress):
        arguments = request["solve"]
        name = os.path.splitext(os.path.basename(arguments["source"]))[0] + " to " + \
            os.path.splitext(os.path.basename(arguments["target"]))[0]
        folder = pipeline.work_folder(name)
        design = pipeline.paint(solver.module, design_text, folder, request["dpi"], request["redundant_paint"])
        root = pipeline.build(context.scene, solver.module, design, folder, request["thickness"],
                              name="Pop-up " + name)
        root.popup.made_with = json.dumps({k: v for k, v in arguments.items() if k not in ("source", "target")})
        cube = viewport.hide_startup_cube(context.scene)
        _select(context, root)
        viewport.frame_box(viewport.view_3d_spaces(_open_screens(context)), *render.motion_bounds(root, solver.module))
        energy = design.get("energy", {})
        cancelled = " (cancelled: the best so far)" if design.get("solve", {}).get("cancelled") else ""
        moved = pipeline.picture_shift_text(design.get("patterns", {}).get("target", {}).get("bounds"))
        announce(self, context, "INFO", "generated %s: %d patches, energy %.4f, %s, %.1f s%s%s%s" % (
            root.name, len(design["patches"]), energy.get("E", float("nan")),
            "collision-free" if energy.get("collision_free") else "COLLIDES", progress.elapsed(), cancelled,
            "; the target picture moved %s, where the pop-up shows it better" % moved if moved else "",
            "; hid the startup cube" if cube is not None else ""))
        return {"FINISHED"}


def _open_screens(context):
    """The screens shown in the windows (every screen where there is no window)."""
    windows = context.window_manager.windows if context.window_manager else ()
    return [w.screen for w in windows] or list(bpy.data.screens)


def _redraw_3d_views(context):
    for area in context.screen.areas if context.screen else ():
        if area.type == "VIEW_3D":
            area.tag_redraw()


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
        return POPUP_OT_generate.job is not None

    def execute(self, context):
        POPUP_OT_generate.job.progress.cancelled = True
        return {"FINISHED"}


class POPUP_OT_pick_alternative(_OnPopup, bpy.types.Operator):
    """Rebuild the pop-up from this one of the solver's ranked designs, keeping Pull's keys"""
    bl_idname = "popup.pick_alternative"
    bl_label = "Pick Ranked Design"
    bl_options = {"REGISTER", "UNDO"}

    number: IntProperty(name="Design", min=1, default=1, description="Which ranked design, 1 the best")

    @classmethod
    def description(cls, context, properties):
        """The ranked design's energy and configuration, which its row in the panel leaves out."""
        root = active_root(context)
        alternatives = json.loads(root.popup.alternatives or "[]") if root is not None else []
        if not 1 <= properties.number <= len(alternatives):
            return cls.__doc__
        alternative = alternatives[properties.number - 1]
        energy = alternative.get("energy") or {}
        text = "Rebuild the pop-up from ranked design %d" % properties.number
        if energy.get("E") is not None:
            text += ".\nEnergy %.4f, %s" % (energy["E"], "collision-free" if energy.get("collision_free") else "colliding")
        if alternative.get("configuration"):
            text += ".\n" + alternative["configuration"]
        moved = pipeline.picture_shift_text(alternative.get("target_bounds"))
        if moved:
            text += ".\nThe target picture moved %s from the page's centre" % moved
        return text

    @reported
    def execute(self, context):
        root = require_root(context)
        alternatives = json.loads(root.popup.alternatives or "[]")
        if not 1 <= self.number <= len(alternatives):
            raise ValueError("this pop-up has %d ranked designs; there is no number %d"
                             % (len(alternatives), self.number))
        current = popup_scene.design_of(root)
        design = pipeline.alternative_design(current, alternatives[self.number - 1], solver.module, alternatives)
        folder = pipeline.work_folder(root.name)
        painted = all(os.path.isfile(pipeline.picture_path(current.get("patterns", {}).get(k, {}).get("path", "")))
                      for k in ("source", "target"))
        if painted:
            design = pipeline.paint(solver.module, json.dumps(design), folder, context.scene.popup.dpi,
                                    context.scene.popup.redundant_paint)
        root_name, thickness, made_with = root.name, context.scene.popup.thickness, root.popup.made_with
        new_root = pipeline.build(context.scene, solver.module, design, folder, thickness, name=root_name,
                                  replace=root)
        new_root.popup.alternatives = json.dumps(alternatives)  # the solve's ranking, not the rebuilt one's
        new_root.popup.alternative = self.number - 1
        new_root.popup.made_with = made_with
        _select(context, new_root)
        if not painted:
            announce(self, context, "WARNING", "the pictures are gone: ranked design %d of %s has plain colours"
                     % (self.number, new_root.name))
        else:
            announce(self, context, "INFO", "rebuilt %s from ranked design %d" % (new_root.name, self.number))
        return {"FINISHED"}


class POPUP_OT_bake(_OnPopup, bpy.types.Operator):
    """Bake every patch's motion from the Pull F-curve (after retiming or reshaping Pull, or a new frame range)"""
    bl_idname = "popup.bake"
    bl_label = "Re-bake"
    bl_options = {"REGISTER", "UNDO"}

    @reported
    def execute(self, context):
        root = require_root(context)
        by_frame, notes = bake.bake(root, context.scene, solver.module)
        text = "baked %s over frames %d to %d" % (root.name, by_frame[0][0], by_frame[-1][0])
        announce(self, context, "WARNING" if core.range_warnings(by_frame) else "INFO",
                 "; ".join([text] + notes))
        return {"FINISHED"}


class POPUP_OT_resimulate(_OnPopup, bpy.types.Operator):
    """Read edited vertices and hinges back, recompute and check the motion, then re-bake"""
    bl_idname = "popup.resimulate"
    bl_label = "Re-simulate"
    bl_options = {"REGISTER", "UNDO"}

    @reported
    def execute(self, context):
        root = require_root(context)
        collisions, notes, _ = bake.resimulate(root, context.scene, solver.module)
        if collisions:
            announce(self, context, "WARNING", "re-baked %s, but the edit collides: %s"
                     % (root.name, "; ".join(collisions + notes)))
        else:
            announce(self, context, "WARNING" if notes else "INFO", "; ".join(
                ["re-simulated and re-baked %s: no collision, every hinge holds" % root.name] + notes))
        return {"FINISHED"}


class POPUP_OT_check(_OnPopup, bpy.types.Operator):
    """Check the mechanism: degrees of freedom, hinges and rigidity, collisions, patches moved off their hinges"""
    bl_idname = "popup.check"
    bl_label = "Check Mechanism"

    @reported
    def execute(self, context):
        root = require_root(context)
        problems = bake.check(root, context.scene, solver.module)
        if problems:
            announce(self, context, "WARNING", "check of %s: %s" % (root.name, "; ".join(problems)))
        else:
            announce(self, context, "INFO", "check of %s: one degree of freedom, hinges hold, collision-free"
                     % root.name)
        return {"FINISHED"}


class POPUP_OT_render_preview(_InBackground, _OnPopup, bpy.types.Operator):
    """Render the transformation to an MP4 in a background Blender, on a copy of this file (Esc cancels)"""
    bl_idname = "popup.render_preview"
    bl_label = "Render Preview"
    running_flag = "rendering"
    poll_seconds = 0.5

    @classmethod
    def poll(cls, context):
        return cls.job is None and super().poll(context)

    def _start_job(self, context):
        settings, scene = context.scene.popup, context.scene
        path = output_path(settings.preview_path, "preview")
        render.check_output(path)
        root = require_root(context)
        frame_count = scene.frame_end - scene.frame_start + 1
        job_settings = render.job_settings(root, solver.module, path, settings.quality, settings.engine,
                                           (settings.resolution_x, settings.resolution_y), settings.samples,
                                           frame_count)
        frames = len(range(scene.frame_start, scene.frame_end + 1, job_settings["frame_step"]))
        job = render.PreviewJob(job_settings, frames)
        shown = context.window_manager.popup_progress
        shown.render_fraction, shown.render_status = 0.0, "starting a background Blender"
        return job

    def _cancel_job(self, job):
        job.cancel()

    @reported
    def execute(self, context):
        """The synchronous path (headless, or a script): waits for the render."""
        job = self._start_job(context)
        job.wait()
        return self._finish(context, job)

    def modal(self, context, event):
        job = self.job
        if (event.type == "ESC" and event.value == "PRESS") or job.cancel_asked:
            job.cancel()
            self._stop(context)
            announce(self, context, "WARNING", "preview render cancelled (nothing written to %s)" % job.path)
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        shown = context.window_manager.popup_progress
        shown.render_fraction = 100.0 * job.fraction
        if job.done:
            shown.render_status = "frame %d of %d" % (job.done, job.total)
        _redraw_3d_views(context)
        if not job.finished():
            return {"RUNNING_MODAL"}
        self._stop(context)
        return self._finish_reported(context, job)

    def _finish(self, context, job):
        path = job.result()
        announce(self, context, "INFO", "wrote the preview %s (%d frames)" % (path, job.total))
        return {"FINISHED"}


class POPUP_OT_cancel_render(bpy.types.Operator):
    """Stop the preview render (nothing is written)"""
    bl_idname = "popup.cancel_render"
    bl_label = "Cancel Render"

    @classmethod
    def poll(cls, context):
        return POPUP_OT_render_preview.job is not None

    def execute(self, context):
        POPUP_OT_render_preview.job.cancel_asked = True
        return {"FINISHED"}


class POPUP_OT_export_blueprint(_OnPopup, bpy.types.Operator):
    """Write the printable blueprint (PDF and SVG beside it)"""
    bl_idname = "popup.export_blueprint"
    bl_label = "Export Blueprint"

    @reported
    def execute(self, context):
        pdf = output_path(context.scene.popup.blueprint_path, "blueprint")
        svg = os.path.splitext(pdf)[0] + ".svg"
        summary = pipeline.export_blueprint(solver.module, require_root(context), pdf, svg,
                                            context.scene.popup.paper)
        announce(self, context, "INFO", "wrote the blueprint %s and %s (%s pages, %s pieces)" % (
            pdf, svg, summary.get("pages"), summary.get("pieces")))
        return {"FINISHED"}


classes = (POPUP_OT_generate, POPUP_OT_cancel_generate, POPUP_OT_pick_alternative, POPUP_OT_bake,
           POPUP_OT_resimulate, POPUP_OT_check, POPUP_OT_render_preview, POPUP_OT_cancel_render,
           POPUP_OT_export_blueprint)
