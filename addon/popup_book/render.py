"""Preview video of a pop-up: camera and lights framed on its motion,
Cycles or EEVEE, an H.264 MP4, progress per frame. From the panel it runs
in a background Blender on a copy of the file (PreviewJob); the headless
job renders its own scene (render_preview)."""
import collections
import json
import math
import os
import re
import shutil
import subprocess
import tempfile
import threading

import bpy
import numpy as np
from mathutils import Vector

from . import scene as popup_scene

# Workbench is not offered: it shows one texture per material, so the back
# faces (the target picture) cannot show.
ENGINES = ("CYCLES", "BLENDER_EEVEE")


def motion_bounds(root, native):
    """Corners (metres, world) of the box the patches sweep and the page."""
    design = popup_scene.design_of(root)
    ts = list(np.linspace(0.0, 1.0, 9))
    poses = native.Design(root.popup.design).poses_at(ts)
    points = []
    for k, patch in enumerate(design["patches"]):
        flat = np.array([[x, y, 0.0, 1.0] for x, y in patch["polygon"]])
        points.append(np.einsum("sij,vj->svi", poses[:, k], flat)[..., :3].reshape(-1, 3))
    w, h = design["page"]["width"], design["page"]["height"]
    points.append(np.array([[-w / 2, -h / 2, 0], [w / 2, h / 2, 0]]))
    points = np.concatenate(points) * popup_scene.MM
    world = np.array(root.matrix_world)
    points = (world @ np.c_[points, np.ones(len(points))].T).T[:, :3]
    return points.min(axis=0), points.max(axis=0)


def placement(root, native, resolution=(640, 480), lens=50.0):
    """Where the camera and lights go to frame the pop-up's whole motion
    from the front, as plain data (so a background render can take it):
    {camera: (location, rotation), clip: (start, end), lights: [(name,
    energy, location, rotation)]}."""
    lo, hi = motion_bounds(root, native)
    centre = Vector(((lo + hi) / 2).tolist())
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.01)
    sensor = 36.0  # mm, Blender's default, fitted to the wider side
    width, height = resolution
    fov = 2 * math.atan(sensor / 2 / lens * min(width, height) / max(width, height))  # the narrower side's
    distance = radius / math.sin(fov / 2) * 0.75  # the sphere round the box is loose
    elevation = math.radians(55)
    direction = Vector((0.0, -math.cos(elevation), math.sin(elevation)))

    def aimed(offset):
        return tuple(centre + offset), tuple((-offset).to_track_quat("-Z", "Y").to_euler())

    lights = []
    for name, energy, offset in (("Pop-up key light", 3.0, (0.3, -0.5, 1.0)),
                                 ("Pop-up fill light", 1.0, (-0.6, 0.4, 0.6))):
        location, rotation = aimed(Vector(offset) * distance)
        lights.append((name, energy, location, rotation))
    return {"camera": aimed(direction * distance), "lens": lens, "clip": (radius * 0.01, radius * 100),
            "lights": lights}


def stage(scene, where, name="Pop-up camera"):
    """Adds the camera (made active), the lights and a grey world to the scene."""
    cam_data = bpy.data.cameras.get(name) or bpy.data.cameras.new(name)
    cam_data.lens = where["lens"]
    cam_data.clip_start, cam_data.clip_end = where["clip"]
    camera = bpy.data.objects.get(name) or bpy.data.objects.new(name, cam_data)
    if camera.name not in scene.collection.objects:
        scene.collection.objects.link(camera)
    camera.location, camera.rotation_euler = where["camera"]
    scene.camera = camera
    for light_name, energy, location, rotation in where["lights"]:
        data = bpy.data.lights.get(light_name) or bpy.data.lights.new(light_name, "SUN")
        data.energy = energy
        light = bpy.data.objects.get(light_name) or bpy.data.objects.new(light_name, data)
        if light.name not in scene.collection.objects:
            scene.collection.objects.link(light)
        light.location, light.rotation_euler = location, rotation
    if scene.world is None:
        scene.world = bpy.data.worlds.new("Pop-up world")
    scene.world.use_nodes = True
    background = scene.world.node_tree.nodes.get("Background")
    if background is not None:
        background.inputs["Color"].default_value = (0.35, 0.37, 0.40, 1.0)
        background.inputs["Strength"].default_value = 0.6
    return camera


def configure(scene, engine="CYCLES", resolution=(640, 480), samples=16):
    if engine not in ENGINES:
        raise ValueError("engine must be one of %s, not '%s'" % (", ".join(ENGINES), engine))
    width, height = resolution
    if width < 16 or height < 16:
        raise ValueError("resolution must be at least 16x16, not %dx%d" % (width, height))
    scene.render.engine = engine
    # H.264 wants even sizes.
    scene.render.resolution_x, scene.render.resolution_y = width + width % 2, height + height % 2
    scene.render.resolution_percentage = 100
    if engine == "CYCLES":
        scene.cycles.device = "CPU"
        scene.cycles.samples = samples
        scene.cycles.use_denoising = False  # not every Blender build has a denoiser
        scene.cycles.use_adaptive_sampling = False
    else:
        scene.eevee.taa_render_samples = samples
    settings = scene.render.image_settings
    settings.file_format = "FFMPEG"
    scene.render.ffmpeg.format = "MPEG4"
    scene.render.ffmpeg.codec = "H264"
    scene.render.ffmpeg.constant_rate_factor = "HIGH"
    scene.render.ffmpeg.audio_codec = "NONE"
    scene.render.use_file_extension = True


def check_output(path):
    if not path.lower().endswith(".mp4"):
        raise ValueError("the preview path must end in .mp4: '%s'" % path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise OSError("the folder for the preview, '%s', does not exist" % folder)


def render_animation(scene, path, log=print):
    """Renders the scene's frame range (its step) to the MP4 at `path`,
    logging each frame as "popup: rendered frame F (k/n)". The video is
    rendered beside `path` and renamed over it once complete, so that a
    cancelled or failed render leaves the previous preview as it was."""
    folder = os.path.dirname(os.path.abspath(path))
    partial = os.path.join(folder, ".%s.%d.partial.mp4" % (os.path.basename(path), os.getpid()))
    scene.render.filepath = partial
    total = len(range(scene.frame_start, scene.frame_end + 1, scene.frame_step))
    done = []

    def after_frame(rendered_scene, *_):
        done.append(rendered_scene.frame_current)
        log("popup: rendered frame %d (%d/%d)" % (rendered_scene.frame_current, len(done), total))

    bpy.app.handlers.render_post.append(after_frame)
    try:
        bpy.ops.render.render(animation=True, scene=scene.name)
        if not os.path.isfile(partial):
            raise RuntimeError("rendering finished but '%s' was not written (is FFmpeg support built in?)" % path)
        if len(done) < total:
            raise RuntimeError("rendering stopped after %d of %d frames; the previous preview is kept" %
                               (len(done), total))
        os.replace(partial, path)
    finally:
        scene.render.filepath = path
        if os.path.exists(partial):
            os.remove(partial)
        bpy.app.handlers.render_post.remove(after_frame)
    return path


def render_preview(scene, root, native, path, engine="CYCLES", resolution=(640, 480), samples=16, log=print):
    """Stages the scene (camera, lights, engine) and writes the preview MP4
    to `path` in this Blender (the headless job, whose scene it is)."""
    check_output(path)
    configure(scene, engine, resolution, samples)
    stage(scene, placement(root, native, resolution))
    return render_animation(scene, path, log)


# A look at the motion in under a minute: car to robot over 250 frames is
# 63 frames at 320x240, 39 s on 2 shared cores (every other frame: 74 s).
QUICK = {"engine": "CYCLES", "samples": 4, "scale": 0.5, "max_frames": 80}
PROGRESS = re.compile(r"popup: rendered frame (\d+) \((\d+)/(\d+)\)")


def job_settings(root, native, path, quality, engine, resolution, samples, frame_count):
    """What the background render needs: the output, engine, samples,
    resolution, frame step and the camera placement. Quick renders Cycles
    at 4 samples, half size, and at most 80 frames of the range (the video
    keeps its length: fewer frames a second)."""
    if quality == "QUICK":
        engine, samples = QUICK["engine"], QUICK["samples"]
        resolution = tuple(max(16, int(v * QUICK["scale"])) for v in resolution)
        step = math.ceil(frame_count / QUICK["max_frames"])
    else:
        step = 1
    return {"path": path, "engine": engine, "samples": samples, "resolution": list(resolution), "frame_step": step,
            "placement": placement(root, native, resolution)}


class PreviewJob:
    """The preview rendered by a Blender of its own (`blender -b`) on a copy
    of the file, so this one stays responsive and its scene as it was."""

    def __init__(self, settings, total_frames):
        self.path = settings["path"]
        self.total = total_frames
        self.done = 0
        self.cancel_asked = False  # set by the Cancel button, acted on by the operator
        self.tail = collections.deque(maxlen=30)
        self.folder = tempfile.mkdtemp(prefix="popup_preview_")
        copy = os.path.join(self.folder, "preview.blend")
        bpy.ops.wm.save_as_mainfile(filepath=copy, copy=True, compress=False)
        script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "render_job.py")
        command = [bpy.app.binary_path, "-b", "--factory-startup", copy, "--python-exit-code", "1",
                   "--python", script, "--", json.dumps(settings)]
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                        bufsize=1)
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        for line in self.process.stdout:
            self.tail.append(line.rstrip())
            match = PROGRESS.search(line)
            if match:
                self.done, self.total = int(match.group(2)), int(match.group(3))

    @property
    def fraction(self):
        return self.done / max(self.total, 1)

    def finished(self):
        return self.process.poll() is not None and not self.reader.is_alive()

    def wait(self):
        self.process.wait()
        self.reader.join()

    def cancel(self):
        self.process.terminate()
        self.wait()
        self.close()

    def close(self):
        shutil.rmtree(self.folder, ignore_errors=True)

    def result(self):
        """The video's path; raises with the render's last words if it failed."""
        self.close()
        if self.process.returncode != 0 or not os.path.isfile(self.path):
            said = [line for line in self.tail if line.strip()][-3:]
            raise RuntimeError("the preview render failed (exit %s): %s" % (self.process.returncode,
                                                                          " / ".join(said) or "no output"))
        return self.path
