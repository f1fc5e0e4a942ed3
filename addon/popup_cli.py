"""Headless pop-up: pictures in, a Blender scene, the design, a preview
video and the blueprint out.

    blender -b --python-exit-code 1 --python addon/popup_cli.py -- SOURCE TARGET --out DIR
        [--preset fast|paper] [--seed N] [--max-mechanisms N] [--max-extended N]
        [--no-ground-collision] [--no-refine] [--page-size WxH] [--threads N] [--device auto|cpu|cuda]
        [--time-limit S] [--dpi N] [--paper a4|letter]
        [--frames N] [--resolution WxH] [--engine cycles|eevee] [--samples N] [--thickness MM]
        [--ranked K]

The solver's and painter's options, their ranges and defaults, come from the
option table of the native module (the panel and popup-book solve read it
too), so the same pictures and settings give the same design everywhere.

Writes DIR/popup.blend, DIR/design.json (with its motion and textures),
DIR/preview.mp4, DIR/blueprint.pdf and DIR/blueprint.svg; exits 1 with a
message on failure (2 on bad arguments). It prints the solve's ranked
designs; --ranked K builds the K-th instead of the best (the same seed and
settings give the same ranking).

DIR always holds one run's complete set, or the previous one untouched: the
job works in a staging folder inside DIR and moves the finished set in at the
end. A run holds a lock on DIR (another run into it is refused), and SIGINT
or SIGTERM cancels it (exit 130 or 143), keeping nothing of it."""
import argparse
import errno
import fcntl
import json
import os
import shutil
import signal
import sys
from importlib import import_module
import tempfile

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
    ranked = table["alternatives"]["default"]  # what the panel's Ranked Designs lists too
    parser.add_argument("--ranked", type=in_range(int, 1, ranked), default=1,
                        help="build the solve's ranked design K instead of the best (1..%d; solve prints them)" % ranked)
    return parser.parse_args(argv)


OUTPUTS = ("design_textures", "design.json", "popup.blend", "preview.mp4", "blueprint.pdf", "blueprint.svg")
STAGING_PREFIX = ".popup-staging-"


class Interrupted(Exception):
    """SIGINT or SIGTERM: the run is cancelled."""

    def __init__(self, signal_number):
        super().__init__(signal.Signals(signal_number).name)
        self.signal_number = signal_number


class OutputFolder:
    """--out, locked for this run, and a staging folder inside it where the
    run writes; `commit` moves the finished set in. Until then --out holds
    the previous set as it was."""

    def __init__(self, path):
        self.path = os.path.abspath(path)
        if not path.strip():
            raise ValueError("--out needs a folder name, not an empty one")
        if os.path.exists(self.path) and not os.path.isdir(self.path):
            raise ValueError("--out '%s' is a file, not a folder" % path)
        try:
            os.makedirs(self.path, exist_ok=True)
            self._lock = open(os.path.join(self.path, ".popup.lock"), "a+")
        except OSError as error:
            raise OSError("cannot use --out '%s': %s" % (path, error.strerror)) from None
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as error:
            if error.errno not in (errno.EWOULDBLOCK, errno.EACCES):
                raise
            self._lock.seek(0)
            holder = self._lock.read().strip() or "another process"
            raise RuntimeError("another run (%s) is writing into '%s'; wait for it or choose another --out"
                               % (holder, path)) from None
        self._lock.seek(0)
        self._lock.truncate()
        self._lock.write("process %d" % os.getpid())
        self._lock.flush()
        # Left by a run that was killed outright (SIGKILL); ours now.
        for name in os.listdir(self.path):
            if name.startswith(STAGING_PREFIX):
                shutil.rmtree(os.path.join(self.path, name), ignore_errors=True)
        self.staging = tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=self.path)

    def previous_set(self):
        return [name for name in OUTPUTS if os.path.exists(os.path.join(self.path, name))]

    def commit(self):
        """Moves the staged set into --out: renames within one folder, so the
        set changes over in an instant; what the previous run left is
        replaced as a whole (its textures folder too)."""
        missing = [name for name in OUTPUTS if not os.path.exists(os.path.join(self.staging, name))]
        if missing:
            raise RuntimeError("the run did not write %s" % ", ".join(missing))
        old = os.path.join(self.staging, "previous")
        os.mkdir(old)
        for name in OUTPUTS:
            target = os.path.join(self.path, name)
            if os.path.isdir(target) and not os.path.islink(target):
                os.rename(target, os.path.join(old, name))  # a folder cannot be renamed over
            os.replace(os.path.join(self.staging, name), target)

    def discard(self):
        shutil.rmtree(self.staging, ignore_errors=True)


class InterruptHandler:
    """SIGINT and SIGTERM cancel the run. While the solver runs, the
    cancellation reaches it through its progress callback (it stops, and the
    job raises Interrupted after it returns); while Blender renders, bakes or
    saves, there is no way to stop it from Python, so the staging folder is
    removed and the process ends at once; while the set is being moved into
    place, the move finishes first."""

    def __init__(self, folder, progress=None):
        self.folder, self.progress = folder, progress
        self.phase, self.signal_number = "work", None
        for number in (signal.SIGINT, signal.SIGTERM):
            signal.signal(number, self._handle)

    def _handle(self, number, _frame):
        self.signal_number = number
        if self.phase == "solve" and self.progress is not None:
            self.progress.cancelled = True
        elif self.phase == "work":
            self.folder.discard()
            print("popup: %s" % interrupted_message(number, self.folder), file=sys.stderr, flush=True)
            sys.stdout.flush()
            os._exit(128 + number)

    def check(self):
        if self.signal_number is not None:
            raise Interrupted(self.signal_number)


def interrupted_message(number, folder):
    kept = folder.previous_set()
    return "interrupted (%s): nothing of this run was kept; %s" % (
        signal.Signals(number).name,
        "'%s' holds the previous run's outputs as they were (%s)" % (folder.path, ", ".join(kept)) if kept
        else "'%s' holds no outputs" % folder.path)


def save_relative(blend, root, base):
    """Saves with every path in it relative to `base`, the folder the .blend
    ends up in (it is written in the staging folder), so the folder can move."""
    def relative(path):
        return "//" + os.path.relpath(path, base) if path and not path.startswith("//") else path

    bpy.ops.wm.save_as_mainfile(filepath=blend, compress=True)
    settings = bpy.context.scene.popup
    settings.source, settings.target = relative(settings.source), relative(settings.target)
    design = json.loads(root.popup.design)
    for pattern in design.get("patterns", {}).values():
        pattern["path"] = relative(pattern["path"])
    root.popup.design = json.dumps(design)
    for image in bpy.data.images:
        if image.filepath and not image.filepath.startswith("//"):
            image.filepath = bpy.path.relpath(image.filepath)
        for packed in image.packed_files:
            packed.filepath = image.filepath
    scene = bpy.context.scene
    scene.render.filepath = bpy.path.relpath(scene.render.filepath)
    bpy.ops.wm.save_as_mainfile(filepath=blend, compress=True, relative_remap=False)


def relative_pictures(design_path, base):
    """The staged design.json with its pictures named relative to `base`."""
    with open(design_path) as f:
        design = json.load(f)
    staged = os.path.dirname(design_path)
    for pattern in design.get("patterns", {}).values():
        pattern["path"] = os.path.relpath(os.path.normpath(os.path.join(staged, pattern["path"])), base)
    temporary = design_path + ".partial"
    with open(temporary, "w") as f:
        json.dump(design, f)
    os.replace(temporary, design_path)


def main(argv):
    addon = the_addon()
    solver, pipeline, render = (import_module(addon.__name__ + "." + m) for m in ("solver", "pipeline", "render"))
    nat = solver.require()
    table = {o["name"]: o for o in nat.option_table()}
    args = arguments(argv, table)
    bpy.context.preferences.filepaths.save_version = 0  # no popup.blend1 beside it
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    settings = scene.popup
    settings.source, settings.target = os.path.abspath(args.source), os.path.abspath(args.target)
    for name in table:
        if hasattr(args, name) and hasattr(settings, name):
            setattr(settings, name, getattr(args, name))
    settings.page_width, settings.page_height = args.page_size
    scene.frame_start, scene.frame_end = 1, args.frames
    settings_arguments = pipeline.solve_arguments(settings, args.device)  # the pictures checked

    folder = OutputFolder(args.out)
    progress = pipeline.Progress(echo=True)
    interrupts = InterruptHandler(folder, progress)
    try:
        run(args, nat, pipeline, render, scene, settings_arguments, progress, interrupts, folder.staging)
        interrupts.phase = "commit"
        folder.commit()
    except Interrupted as stop:
        print("popup: %s" % interrupted_message(stop.signal_number, folder), file=sys.stderr, flush=True)
        return 128 + stop.signal_number
    except BaseException:
        kept = folder.previous_set()
        print("popup: nothing of this run was kept; %s" % (
            "'%s' holds the previous run's outputs as they were" % folder.path if kept
            else "'%s' holds no outputs" % folder.path), file=sys.stderr, flush=True)
        raise
    finally:
        folder.discard()
    print("popup: done; everything is in %s" % folder.path)
    if interrupts.signal_number is not None:  # came while the set was moved in: it is complete
        print("popup: interrupted (%s) as the outputs were put in place; '%s' holds this run's complete set"
              % (signal.Signals(interrupts.signal_number).name, folder.path), file=sys.stderr, flush=True)
        return 128 + interrupts.signal_number
    return 0


def run(args, nat, pipeline, render, scene, solve_arguments, progress, interrupts, stage):
    """The job, every file into `stage`."""
    out = os.path.dirname(stage)
    print("popup: designing %s -> %s" % (args.source, args.target), flush=True)
    interrupts.phase = "solve"
    try:
        design_text = pipeline.solve(nat, solve_arguments, progress)
    except Exception:
        interrupts.check()  # cancelled before it had a design to return
        raise
    finally:
        interrupts.phase = "work"
    interrupts.check()
    solved = json.loads(design_text)
    ranked = pipeline.alternatives_of(solved, nat)
    for k, entry in enumerate(ranked):
        iou = (entry.get("fidelity") or {}).get("iou")
        moved = pipeline.picture_shift_text(entry.get("target_bounds"))
        print("popup: ranked design %d%s: %s%d patches, %s%s" % (
            k + 1, " (built)" if k + 1 == args.ranked else "", "IoU %.3f / %.3f, " % tuple(iou) if iou else "",
            entry["patches"], entry["configuration"], "; target picture moved " + moved if moved else ""),
            flush=True)
    if args.ranked > len(ranked):
        raise RuntimeError("the search found %d ranked design%s, so there is no ranked design %d: run again with "
                           "--ranked %d or less, or another --seed" % (len(ranked), "" if len(ranked) == 1 else "s",
                                                                       args.ranked, len(ranked)))
    if args.ranked > 1:
        design_text = json.dumps(pipeline.alternative_design(solved, ranked[args.ranked - 1], nat, ranked))
    print("popup: painting the faces at %d dpi" % args.dpi, flush=True)
    design = pipeline.paint(nat, design_text, stage, args.dpi, args.redundant_paint)
    relative_pictures(os.path.join(stage, "design.json"), out)
    root = pipeline.build(scene, nat, design, stage, args.thickness, name="Pop-up")
    root.popup.alternatives = json.dumps(ranked)  # the solve's ranking, as the panel's Ranked Designs
    root.popup.alternative = args.ranked - 1
    energy = design.get("energy", {})
    print("popup: %d patches, energy %.4f, %s" % (len(design["patches"]), energy.get("E", float("nan")),
                                                 "collision-free" if energy.get("collision_free") else "COLLIDES"))
    blend = os.path.join(stage, "popup.blend")
    save_relative(blend, root, out)
    print("popup: rendering %d frames with %s at %dx%d" % (args.frames, args.engine, *map(int, args.resolution)),
          flush=True)
    render.render_preview(scene, root, nat, os.path.join(stage, "preview.mp4"), ENGINES[args.engine],
                          tuple(int(v) for v in args.resolution), args.samples)
    save_relative(blend, root, out)  # with the camera and lights
    summary = pipeline.export_blueprint(nat, root, os.path.join(stage, "blueprint.pdf"),
                                        os.path.join(stage, "blueprint.svg"), args.paper)
    print("popup: wrote popup.blend, design.json, preview.mp4, blueprint.pdf and blueprint.svg (%s pages)"
          % summary["pages"], flush=True)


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
