"""Headless pop-up: pictures in, a Blender scene, the design, a preview
video and the blueprint out.

    blender -b --python-exit-code 1 --python addon/popup_cli.py -- SOURCE TARGET --out DIR
        [--preset fast|paper] [--seed N] [--max-mechanisms N] [--max-extended N]
        [--no-ground-collision] [--no-refine] [--page-size WxH] [--threads N] [--device auto|cpu|cuda]
        [--time-limit S] [--dpi N] [--paper a4|letter]
        [--frames N] [--resolution WxH] [--engine cycles|eevee] [--samples N] [--thickness MM]

The solver's and painter's options, their ranges and defaults, come from the
option table of the native module (the panel and popup-book solve read it
too), so the same pictures and settings give the same design everywhere.

Writes DIR/popup.blend, DIR/design.json (with its motion and textures),
DIR/preview.mp4, DIR/blueprint.pdf and DIR/blueprint.svg; exits 1 with a
message on failure (2 on bad arguments)."""
import argparse
import json
import os
import sys
from importlib import import_module

import bpy

HERE = os.path.dirname(os.path.abspath(__file__))
ENGINES = {"cycles": "CYCLES", "eevee": "BLENDER_EEVEE"}


def the_addon():
    """The add-on: the one Blender has enabled (installed), used as it is,
    else this checkout's, registered here. Never registered twice."""
    names = ["popup_book"] + [n for n in sys.modules if n.startswith("bl_ext.") and n.endswith(".popup_book")]
    if hasattr(bpy.types.Scene, "popup"):
        for name in names:
            if name in sys.modules:
                print("popup: using the enabled add-on (%s)" % os.path.dirname(sys.modules[name].__file__),
                      flush=True)
                return sys.modules[name]
    sys.path.insert(0, HERE)
    import popup_book
    popup_book.register()
    print("popup: registered the add-on from %s" % os.path.dirname(popup_book.__file__), flush=True)
    return popup_book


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
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError("expected a %s, not '%s'" % ("whole number" if kind is int else "number",
                                                                         text))
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError("must lie in %s..%s, not %s" % (lo, hi, text))
        return value
    return parse


def page_size(width, height):
    """--page-size WxH, each side in the table's range."""
    def parse(text):
        w, h = size(text)
        for option, value in ((width, w), (height, h)):
            in_range(float, option["min"], option["max"])(str(value))
        return w, h
    return parse


def add_table_options(parser, table):
    """The solver's and painter's options, from the option table the panel
    and the command line read too."""
    for option in table.values():
        name, flag, kind = option["name"], option["flag"], option["type"]
        unit = " %s" % option["unit"] if option["unit"] else ""
        if option["command"] not in ("solve", "paint") and name != "paper" or name in ("page_height", "alternatives"):
            continue
        if name == "page_width":
            height = table["page_height"]
            parser.add_argument(flag, dest="page_size", type=page_size(option, height),
                                default=(option["default"], height["default"]),
                                help="the page, WxH in mm, each %g..%g (default %gx%g)" % (
                                    option["min"], option["max"], option["default"], height["default"]))
        elif kind == "bool":
            parser.add_argument(flag, dest=name, action="store_true", default=option["default"],
                                help=option["help"] + (" (the default)" if option["default"] else ""))
            parser.add_argument("--no-" + flag[2:], dest=name, action="store_false",
                                help="turns it off" + (" (the default)" if not option["default"] else ""))
        elif kind == "choice":
            parser.add_argument(flag, dest=name, choices=option["choices"], default=option["default"],
                                help="%s (default %s)" % (option["help"], option["default"]))
        else:
            parser.add_argument(flag, dest=name, type=in_range(int if kind == "int" else float, option["min"],
                                                               option["max"]),
                                default=option["default"], help="%s; %g..%g%s (default %g)" % (
                                    option["help"], option["min"], option["max"], unit, option["default"]))


def arguments(argv, table):
    parser = argparse.ArgumentParser(prog="blender -b --python addon/popup_cli.py --",
                                     description="Designs a pop-up from two pictures and writes everything.")
    parser.add_argument("source")
    parser.add_argument("target")
    parser.add_argument("--out", required=True, help="folder for the outputs (made if missing)")
    add_table_options(parser, table)
    parser.add_argument("--frames", type=in_range(int, 2, 100000), default=48)
    parser.add_argument("--resolution", type=size, default=(640, 480))
    parser.add_argument("--engine", choices=sorted(ENGINES), default="cycles")
    parser.add_argument("--samples", type=in_range(int, 1, 4096), default=16)
    parser.add_argument("--thickness", type=in_range(float, 0, 2), default=0.0, help="paper, mm")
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
    addon = the_addon()
    native, pipeline, render = (import_module(addon.__name__ + "." + m) for m in ("native", "pipeline", "render"))
    nat = native.require()
    table = {o["name"]: o for o in nat.option_table()}
    args = arguments(argv, table)
    bpy.context.preferences.filepaths.save_version = 0  # no popup.blend1 beside it
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    settings = scene.popup
    settings.source, settings.target = os.path.abspath(args.source), os.path.abspath(args.target)
    for name in table:
        if hasattr(args, name) and hasattr(settings, name):
            setattr(settings, name, getattr(args, name))
    settings.page_width, settings.page_height = args.page_size
    scene.frame_start, scene.frame_end = 1, args.frames

    print("popup: designing %s -> %s" % (args.source, args.target), flush=True)
    progress = pipeline.Progress(echo=True)
    design_text = pipeline.solve(nat, pipeline.solve_arguments(settings, args.device), progress)
    print("popup: painting the faces at %d dpi" % args.dpi, flush=True)
    design = pipeline.paint(nat, design_text, out, args.dpi, args.redundant_paint)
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
                                        os.path.join(out, "blueprint.svg"), args.paper)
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
