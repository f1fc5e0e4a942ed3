"""Preview video of a pop-up: camera and lights framed on its motion, one
engine of three, an H.264 MP4, progress per frame."""
import json
import math
import os

import bpy
import numpy as np
from mathutils import Vector

from . import scene as popup_scene

ENGINES = ("CYCLES", "BLENDER_EEVEE", "BLENDER_WORKBENCH")


def motion_bounds(root, native):
    """Corners (metres, world) of the box the patches sweep and the page."""
    design = popup_scene.design_of(root)
    ts = list(np.linspace(0.0, 1.0, 9))
    poses = np.asarray(native.poses_at(json.dumps(design), ts)).reshape(len(ts), -1, 4, 4)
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


def frame_camera(scene, root, native, name="Pop-up camera"):
    """A camera looking down at the pop-up from the front, and two lights."""
    lo, hi = motion_bounds(root, native)
    centre = Vector(((lo + hi) / 2).tolist())
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.01)
    cam_data = bpy.data.cameras.get(name) or bpy.data.cameras.new(name)
    cam_data.lens = 50
    cam_data.clip_start = radius * 0.01
    cam_data.clip_end = radius * 100
    camera = bpy.data.objects.get(name) or bpy.data.objects.new(name, cam_data)
    if camera.name not in scene.collection.objects:
        scene.collection.objects.link(camera)
    fov = min(cam_data.angle_x, cam_data.angle_y) if scene.render.resolution_x else cam_data.angle
    distance = radius / math.sin(fov / 2) * 0.75  # the sphere round the box is loose
    elevation = math.radians(55)
    direction = Vector((0.0, -math.cos(elevation), math.sin(elevation)))
    camera.location = centre + direction * distance
    camera.rotation_euler = (-direction).to_track_quat("-Z", "Y").to_euler()
    scene.camera = camera
    for light_name, kind, energy, offset in (("Pop-up key light", "SUN", 3.0, (0.3, -0.5, 1.0)),
                                             ("Pop-up fill light", "SUN", 1.0, (-0.6, 0.4, 0.6))):
        data = bpy.data.lights.get(light_name) or bpy.data.lights.new(light_name, kind)
        data.energy = energy
        light = bpy.data.objects.get(light_name) or bpy.data.objects.new(light_name, data)
        if light.name not in scene.collection.objects:
            scene.collection.objects.link(light)
        light.location = centre + Vector(offset) * distance
        light.rotation_euler = (-Vector(offset)).to_track_quat("-Z", "Y").to_euler()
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
    elif engine == "BLENDER_EEVEE":
        scene.eevee.taa_render_samples = samples
    else:
        scene.display.shading.light = "STUDIO"
        scene.display.shading.color_type = "TEXTURE"
    settings = scene.render.image_settings
    settings.file_format = "FFMPEG"
    scene.render.ffmpeg.format = "MPEG4"
    scene.render.ffmpeg.codec = "H264"
    scene.render.ffmpeg.constant_rate_factor = "HIGH"
    scene.render.ffmpeg.audio_codec = "NONE"
    scene.render.use_file_extension = True


def render_preview(scene, root, native, path, engine="CYCLES", resolution=(640, 480), samples=16, log=print):
    """Writes the preview MP4 to `path` (frames: the scene's range)."""
    if not path.lower().endswith(".mp4"):
        raise ValueError("the preview path must end in .mp4: '%s'" % path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise OSError("the folder for the preview, '%s', does not exist" % folder)
    configure(scene, engine, resolution, samples)
    frame_camera(scene, root, native)
    # Rendered beside the target and renamed over it once complete, so that a
    # cancelled or failed render leaves the previous preview as it was.
    partial = os.path.join(folder, ".%s.%d.partial.mp4" % (os.path.basename(path), os.getpid()))
    scene.render.filepath = partial
    total = scene.frame_end - scene.frame_start + 1
    done = []

    wm = None if bpy.app.background else bpy.context.window_manager

    def after_frame(rendered_scene, *_):
        done.append(rendered_scene.frame_current)
        log("popup: rendered frame %d (%d/%d)" % (rendered_scene.frame_current, len(done), total))
        if wm is not None:
            wm.progress_update(len(done))

    bpy.app.handlers.render_post.append(after_frame)
    if wm is not None:
        wm.progress_begin(0, total)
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
        if wm is not None:
            wm.progress_end()
    return path
