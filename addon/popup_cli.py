"""Headless pop-up: pictures in, a Blender scene, the design, a preview
video and the blueprint out.

    blender -b --python-exit-code 1 --python addon/popup_cli.py -- SOURCE TARGET --out DIR
        [--preset fast|paper] [--seed N] [--max-mechanisms N] [--max-extended N]
        [--ground-collision] [--page-size WxH] [--threads N] [--device auto|cpu|cuda] [--time-limit S]
        [--frames N] [--resolution WxH] [--engine cycles|eevee|workbench] [--samples N]
        [--thickness MM] [--dpi N]

Writes DIR/popup.blend, DIR/design.json (with its motion and textures),
DIR/preview.mp4, DIR/blueprint.pdf and DIR/blueprint.svg; exits 1 with a
message on failure (2 on bad arguments).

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
import tempfile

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
    args = arguments(argv)
    import popup_book
    from popup_book import native, pipeline, render

    popup_book.register()
    bpy.context.preferences.filepaths.save_version = 0  # no popup.blend1 beside it
    nat = native.require()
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
    print("popup: painting the faces at %d dpi" % args.dpi, flush=True)
    design = pipeline.paint(nat, design_text, stage, args.dpi)
    relative_pictures(os.path.join(stage, "design.json"), out)
    root = pipeline.build(scene, nat, design, stage, args.thickness, name="Pop-up")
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
                                        os.path.join(stage, "blueprint.svg"))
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
