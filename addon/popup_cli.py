"""Headless pop-up: pictures in, a Blender scene, the design, a preview
video and the blueprint out.

    blender -b --python-exit-code 1 --python addon/popup_cli.py -- SOURCE TARGET --out DIR
        [--preset fast|paper] [--seed N] [--max-mechanisms N] [--max-extended N]
        [--ground-collision] [--page-size WxH] [--threads N] [--device auto|cpu|cuda] [--time-limit S]
        [--frames N] [--resolution WxH] [--engine cycles|eevee|workbench] [--samples N]
        [--thickness MM] [--dpi N]

Writes DIR/popup.blend, DIR/design.json (with its motion and textures),
DIR/preview.mp4, DIR/blueprint.pdf and DIR/blueprint.svg; exits 1 with a
message on failure (2 on bad arguments)."""
import argparse
import json
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

ENGINES = {"cycles": "CYCLES", "eevee": "BLENDER_EEVEE", "workbench": "BLENDER_WORKBENCH"}


def size(text):
    try:
        w, h = (float(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError("expected WxH, like 640x480, not '%s'" % text)
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError("both sizes must be positive, not '%s'" % text)
    return w, h


def in_range(kind, lo, hi):
    def parse(text):
        value = kind(text)
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError("must lie in %s..%s, not %s" % (lo, hi, text))
        return value
    return parse


def arguments(argv):
    parser = argparse.ArgumentParser(prog="blender -b --python addon/popup_cli.py --",
                                     description="Designs a pop-up from two pictures and writes everything.")
    parser.add_argument("source")
    parser.add_argument("target")
    parser.add_argument("--out", required=True, help="folder for the outputs (made if missing)")
    parser.add_argument("--preset", choices=("fast", "paper"), default="fast")
    parser.add_argument("--seed", type=in_range(int, 0, 2 ** 63), default=1)
    parser.add_argument("--max-mechanisms", type=in_range(int, 1, 5), default=3)
    parser.add_argument("--max-extended", type=in_range(int, 0, 12), default=6)
    parser.add_argument("--ground-collision", dest="ground_collision", action="store_true", default=True,
                        help="the page is an obstacle (the default)")
    parser.add_argument("--no-ground-collision", dest="ground_collision", action="store_false",
                        help="parts may swing below the ground (a free-standing piece)")
    parser.add_argument("--page-size", type=size, default=(210.0, 210.0), help="mm, WxH")
    parser.add_argument("--threads", type=in_range(int, 0, 256), default=0)
    parser.add_argument("--device", choices=("auto", "cpu", "cuda"), default="auto",
                        help="where the search is evaluated (cuda: the GPU, with a module built for it)")
    parser.add_argument("--time-limit", type=in_range(float, 0, 1e6), default=0.0)
    parser.add_argument("--frames", type=in_range(int, 2, 100000), default=48)
    parser.add_argument("--resolution", type=size, default=(640, 480))
    parser.add_argument("--engine", choices=sorted(ENGINES), default="cycles")
    parser.add_argument("--samples", type=in_range(int, 1, 4096), default=16)
    parser.add_argument("--thickness", type=in_range(float, 0, 2), default=0.0, help="paper, mm")
    parser.add_argument("--dpi", type=in_range(int, 10, 1200), default=150)
    return parser.parse_args(argv)


def save_relative(blend, root):
    """Saves with every path in it relative to the .blend, so the folder can move."""
    bpy.ops.wm.save_as_mainfile(filepath=blend, compress=True)
    settings = bpy.context.scene.popup
    settings.source, settings.target = bpy.path.relpath(settings.source), bpy.path.relpath(settings.target)
    design = json.loads(root.popup.design)
    for pattern in design.get("patterns", {}).values():
        pattern["path"] = bpy.path.relpath(pattern["path"])
    root.popup.design = json.dumps(design)
    for image in bpy.data.images:
        if image.filepath and not image.filepath.startswith("//"):
            image.filepath = bpy.path.relpath(image.filepath)
        for packed in image.packed_files:
            packed.filepath = image.filepath
    scene = bpy.context.scene
    scene.render.filepath = bpy.path.relpath(scene.render.filepath)
    bpy.ops.wm.save_as_mainfile(filepath=blend, compress=True)


def main(argv):
    args = arguments(argv)
    import popup_book
    from popup_book import native, pipeline, render

    popup_book.register()
    bpy.context.preferences.filepaths.save_version = 0  # no popup.blend1 beside it
    nat = native.require()
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    settings = scene.popup
    settings.source, settings.target = os.path.abspath(args.source), os.path.abspath(args.target)
    settings.preset, settings.seed = args.preset, args.seed
    settings.max_mechanisms, settings.max_extended = args.max_mechanisms, args.max_extended
    settings.ground_collision = args.ground_collision
    settings.page_width, settings.page_height = args.page_size
    settings.threads, settings.time_limit = args.threads, args.time_limit
    scene.frame_start, scene.frame_end = 1, args.frames

    print("popup: designing %s -> %s" % (args.source, args.target), flush=True)
    progress = pipeline.Progress(echo=True)
    design_text = pipeline.solve(nat, pipeline.solve_arguments(settings, args.device), progress)
    print("popup: painting the faces at %d dpi" % args.dpi, flush=True)
    design = pipeline.paint(nat, design_text, out, args.dpi)
    root = pipeline.build(scene, nat, design, out, args.thickness, name="Pop-up")
    energy = design.get("energy", {})
    print("popup: %d patches, energy %.4f, %s" % (len(design["patches"]), energy.get("E", float("nan")),
                                                 "collision-free" if energy.get("collision_free") else "COLLIDES"))
    blend = os.path.join(out, "popup.blend")
    save_relative(blend, root)
    print("popup: wrote %s" % blend, flush=True)
    print("popup: rendering %d frames with %s at %dx%d" % (args.frames, args.engine, *map(int, args.resolution)),
          flush=True)
    video = render.render_preview(scene, root, nat, os.path.join(out, "preview.mp4"), ENGINES[args.engine],
                                  tuple(int(v) for v in args.resolution), args.samples)
    save_relative(blend, root)  # with the camera and lights
    print("popup: wrote %s" % video, flush=True)
    summary = pipeline.export_blueprint(nat, root, os.path.join(out, "blueprint.pdf"),
                                        os.path.join(out, "blueprint.svg"))
    print("popup: wrote %s and %s (%s pages)" % (summary["pdf"], summary["svg"], summary["pages"]), flush=True)
    print("popup: done; everything is in %s" % out)
    return 0


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    try:
        code = main(argv)
    except SystemExit as stop:  # argparse: bad arguments
        code = stop.code
    except Exception as error:  # every failure is one clear message
        print("popup: error: %s" % error, file=sys.stderr, flush=True)
        code = 1
    sys.stdout.flush()
    os._exit(code or 0)
