"""How each way of painting redundant paper looks from above: the add-on's
top-view renders of both flat states against each picture laid on the page.

    blender -b --python-exit-code 1 --python scripts/redundant_paint_study.py -- DESIGN.json... [--size PX]

Each design (solved, unpainted or not) is painted with every
--redundant-paint choice, built by the add-on and rendered in Cycles from
straight above at its first and last frame. The error of a render is the
mean absolute RGB difference (0..1, sRGB) over the page from the picture
composited onto the page's own colour (read from the render's corner, where
there is only page). Prints one row per design and the mean per choice; the
lower is the better default."""
import argparse
import json
import os
import sys
import tempfile
from importlib import import_module

import bpy
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CHOICES = ("average", "page")


def the_addon():
    sys.path.insert(0, os.path.join(ROOT, "addon"))
    import popup_book
    if not hasattr(bpy.types.Scene, "popup"):
        popup_book.register()
    return popup_book


def pixels(path, size=None):
    """RGBA, top row first, as the file holds it."""
    image = bpy.data.images.load(path, check_existing=False)
    if size is not None:
        image.scale(size, size)
    w, h = image.size
    rgba = np.empty(w * h * 4, dtype=np.float32)
    image.pixels.foreach_get(rgba)
    bpy.data.images.remove(image)
    return rgba.reshape(h, w, 4)[::-1]


def picture_on_page(path, bounds, page_mm, size, page_rgb):
    """The picture as printed on the page, sampled at the render's pixel centres."""
    picture = pixels(path)
    h, w = picture.shape[:2]
    xmin, ymin, xmax, ymax = bounds
    centres = (np.arange(size) + 0.5) / size * page_mm - page_mm / 2
    x, y = np.meshgrid(centres, centres[::-1])
    u = np.floor((x - xmin) / (xmax - xmin) * w).astype(int)
    v = np.floor((ymax - y) / (ymax - ymin) * h).astype(int)
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    rgba = np.zeros((size, size, 4))
    rgba[inside] = picture[v[inside], u[inside]]
    alpha = rgba[..., 3:4]
    return rgba[..., :3] * alpha + page_rgb * (1 - alpha)


def top_view(scene, page_mm, size, path):
    camera = bpy.data.objects.new("study camera", bpy.data.cameras.new("study camera"))
    camera.data.type = "ORTHO"
    camera.data.ortho_scale = page_mm / 1000.0
    camera.location = (0.0, 0.0, 0.5)
    scene.collection.objects.link(camera)
    scene.camera = camera
    scene.world = bpy.data.worlds.new("white")
    scene.world.color = (1, 1, 1)
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 16
    scene.cycles.use_denoising = False
    scene.view_settings.view_transform = "Standard"
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    errors = []
    for frame in (scene.frame_start, scene.frame_end):
        scene.frame_set(frame)
        scene.render.filepath = "%s_%d.png" % (path, frame)
        bpy.ops.render.render(write_still=True)
        errors.append(pixels(scene.render.filepath)[..., :3])
    bpy.data.objects.remove(camera)
    return errors


def main(argv):
    parser = argparse.ArgumentParser(prog="redundant_paint_study")
    parser.add_argument("designs", nargs="+")
    parser.add_argument("--size", type=int, default=128, help="render side, pixels")
    parser.add_argument("--dpi", type=float, default=100.0)
    parser.add_argument("--keep", help="folder to keep the renders in")
    args = parser.parse_args(argv)
    addon = the_addon()
    native, pipeline, popup_scene = (import_module(addon.__name__ + "." + m) for m in ("solver", "pipeline", "scene"))
    nat = native.require()
    for obj in list(bpy.context.scene.objects):  # the startup cube, camera and light
        bpy.data.objects.remove(obj)
    totals = {c: [] for c in CHOICES}
    print("%-36s %s" % ("design", "  ".join("%-7s first   last" % c for c in CHOICES)))
    for design_path in args.designs:
        text = open(design_path).read()
        pictures = json.loads(text)["patterns"]
        for pattern in pictures.values():
            if not os.path.isabs(pattern["path"]) and not os.path.exists(pattern["path"]):
                pattern["path"] = os.path.join(os.path.dirname(os.path.abspath(design_path)), pattern["path"])
        row = []
        for choice in CHOICES:
            with tempfile.TemporaryDirectory() as folder:
                design = pipeline.paint(nat, text, folder, args.dpi, choice)
                scene = bpy.context.scene
                root = pipeline.build(scene, nat, design, folder, name="Pop-up")
                page_mm = design["page"]["width"]
                name = "%s_%s" % (os.path.splitext(os.path.basename(design_path))[0], choice)
                renders = top_view(scene, page_mm, args.size, os.path.join(args.keep or folder, name))
                errors = []
                for rendered, key in zip(renders, ("source", "target")):
                    page_rgb = rendered[1, 1]
                    wanted = picture_on_page(pictures[key]["path"], pictures[key]["bounds"], page_mm, args.size,
                                             page_rgb)
                    errors.append(float(np.abs(rendered - wanted).mean()))
                totals[choice] += errors
                row.append("%-7s %.4f  %.4f" % ("", *errors))
                popup_scene.remove_popup(root)
        print("%-36s %s" % (os.path.basename(design_path)[:36], "  ".join(row)), flush=True)
    print("mean: " + "  ".join("%s %.4f" % (c, np.mean(v)) for c, v in totals.items()), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []))
