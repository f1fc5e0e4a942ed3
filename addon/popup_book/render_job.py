"""The preview render, run by a background Blender on a copy of the user's
file (see render.PreviewJob):

    blender -b --factory-startup COPY.blend --python render_job.py -- SETTINGS_JSON

Pull is a custom property, so the copy plays without the add-on enabled;
this stages a camera and lights in the copy and renders it."""
import json
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from popup_book import render  # noqa: E402  (the package beside this file)


def main():
    settings = json.loads(sys.argv[sys.argv.index("--") + 1])
    scene = bpy.context.scene
    render.configure(scene, settings["engine"], tuple(settings["resolution"]), settings["samples"])
    step = settings["frame_step"]
    scene.frame_step = step
    scene.render.fps = max(1, round(scene.render.fps / step))  # the same length of video
    render.stage(scene, settings["placement"])
    render.render_animation(scene, settings["path"], log=lambda line: print(line, flush=True))


main()
