"""From pictures to a baked pop-up, shared by the operators and the
headless script (no UI here)."""
import json
import os
import shutil
import time

import bpy

from . import bake, scene as popup_scene


def solve_arguments(settings, device="auto"):
    """The solver's arguments from the panel's settings and the device (auto,
    cpu or cuda), the pictures checked first."""
    source, target = bpy.path.abspath(settings.source), bpy.path.abspath(settings.target)
    for label, path in (("source", source), ("target", target)):
        if not path.strip():
            raise ValueError("choose a %s picture first" % label)
        if not os.path.isfile(path):
            raise OSError("the %s picture '%s' does not exist" % (label, path))
    return dict(source=source, target=target, preset=settings.preset, seed=settings.seed,
                max_mechanisms=settings.max_mechanisms, max_extended=settings.max_extended,
                ground_collision=settings.ground_collision, refine=settings.refine, page_width=settings.page_width,
                page_height=settings.page_height, threads=settings.threads, time_limit=settings.time_limit,
                target_shift=settings.target_shift, device=device)


class Progress:
    """The solver's progress callback: keeps the latest numbers, asks to stop
    when cancelled, and prints (in the background) now and then."""

    def __init__(self, echo=False):
        self.fraction, self.best_energy = 0.0, None
        self.cancelled = False
        self.started = time.monotonic()
        self._echo, self._last_print = echo, -1.0

    def elapsed(self):
        return time.monotonic() - self.started

    def __call__(self, fraction, best_energy):
        self.fraction, self.best_energy = fraction, best_energy
        if self._echo and (fraction >= 1.0 or self.elapsed() - self._last_print >= 1.0):
            self._last_print = self.elapsed()
            best = "-" if best_energy is None or best_energy != best_energy else "%.4f" % best_energy
            print("popup: solving %3.0f%%  best energy %s  %.1f s" % (100 * fraction, best, self.elapsed()),
                  flush=True)
        return not self.cancelled


def solve(native, arguments, progress):
    """The solve, with the option table's defaults for what the arguments leave out."""
    return native.solve(**arguments, progress=progress)


def picture_path(path):
    """A picture path of a design: Blender-relative ('//...') ones resolved."""
    return bpy.path.abspath(path) if path.startswith("//") else path


def paint(native, design_text, folder, dpi, redundant_paint="average"):
    """Writes design.json (painted, textures beside it) into `folder`; returns
    the design. The file names its pictures relative to itself; the design
    returned, absolutely."""
    os.makedirs(folder, exist_ok=True)
    design = json.loads(design_text)
    pictures = {}
    for key, pattern in design.get("patterns", {}).items():
        pictures[key] = os.path.abspath(picture_path(pattern["path"]))
        pattern["path"] = os.path.relpath(pictures[key], folder)
    path = os.path.join(folder, "design.json")
    with open(path, "w") as f:
        json.dump(design, f)
    native.paint(path, path, float(dpi), redundant_paint)
    with open(path) as f:
        design = json.load(f)
    for key, pattern in design.get("patterns", {}).items():
        pattern["path"] = pictures[key]
    return design


def work_folder(name):
    """Where a pop-up's design and textures are written before they are
    packed into the .blend: one folder per pop-up, in Blender's temporary
    folder (nothing is left beside the .blend; the file carries it all)."""
    folder = os.path.join(bpy.app.tempdir, "popup_%s" % bpy.path.clean_name(name))
    shutil.rmtree(folder, ignore_errors=True)
    return folder


def build(context_scene, native, design, folder, thickness_mm=0.0, name="Pop-up", replace=None):
    """Builds and bakes a pop-up; older pop-ups are hidden (undo brings them
    back), or `replace`d in place keeping its collection and the animator's
    Pull curve."""
    collection, action, frame_range = None, None, None
    if replace is not None:
        collection = replace.users_collection[0]
        action = replace.animation_data.action if replace.animation_data else None
        frame_range = list(replace.get(bake.FRAME_RANGE, [])) or None
        if action is not None:
            action.use_fake_user = True  # kept while its pop-up is rebuilt
        popup_scene.remove_popup(replace, keep_collection=True)
    else:
        for old in popup_scene.scene_roots(context_scene):
            popup_scene.hide_popup(old)
    root = popup_scene.build_popup(context_scene, design, folder, name=name,
                                   thickness_mm=thickness_mm, collection=collection)
    bake.add_pull(root)
    if action is not None:
        root.animation_data_create().action = action
        action.use_fake_user = False
        if frame_range is not None:
            root[bake.FRAME_RANGE] = frame_range
    root.popup.alternatives = json.dumps(alternatives_of(design, native))
    bake.bake(root, context_scene, native)
    return root


def alternatives_of(design, native):
    """The ranked designs of a solve, best first: [{energy, fidelity (when
    the solver gives it), configuration, linkage_tree, patches, outlines
    (where refined), the best's refinement report, and target_bounds (where
    its target picture lies) when the design names its pictures}]."""
    best = {"energy": design.get("energy"), "fidelity": design.get("fidelity"),
            "configuration": design.get("solve", {}).get("configuration", ""),
            "linkage_tree": design["linkage_tree"], "patches": len(design["patches"])}
    for key in ("outlines", "refinement"):
        if design.get(key) is not None:
            best[key] = design[key]
    target = design.get("patterns", {}).get("target")
    ranked = [best]
    for alternative in design.get("alternatives", []):
        entry = dict(alternative)
        entry["patches"] = len(alternative_design(design, alternative, native)["patches"])
        ranked.append(entry)
    if target is not None:
        # Explicit for each, so that any of them can be built from any other.
        for entry in ranked:
            entry.setdefault("target_bounds", target["bounds"])
    return ranked


def picture_shift_text(bounds):
    """Where the solver moved the target picture (its bounds on the page)
    from the page's centre, as '6 mm right, 6 mm up', or '' for nowhere."""
    if not bounds:
        return ""
    moves = []
    for along, positive, negative in (((bounds[0] + bounds[2]) / 2, "right", "left"),
                                      ((bounds[1] + bounds[3]) / 2, "up", "down")):
        if abs(along) >= 0.05:
            moves.append("%g mm %s" % (round(abs(along), 1), positive if along > 0 else negative))
    return ", ".join(moves)


def alternative_design(design, alternative, native, ranking=None):
    """The design with another of its solve's linkage trees (and its refined
    outlines), re-simulated; given the solve's ranking (alternatives_of), the
    rest of it become its alternatives, in their order."""
    # The refinement report is the refined design's own (its patch numbers):
    # only the best's ranking entry carries it.
    chosen = {k: v for k, v in design.items()
              if k not in ("patches", "hinges", "slits", "motion", "textures", "outlines", "energy", "fidelity",
                           "refinement")}
    chosen["linkage_tree"] = alternative["linkage_tree"]
    for key in ("energy", "fidelity", "outlines", "refinement"):
        if alternative.get(key) is not None:
            chosen[key] = alternative[key]
    target = chosen.get("patterns", {}).get("target")
    if alternative.get("target_bounds") is not None and target is not None:  # its target picture lies elsewhere
        chosen["patterns"] = dict(chosen["patterns"], target=dict(target, bounds=alternative["target_bounds"]))
    if "solve" in chosen:
        chosen["solve"] = dict(chosen["solve"], configuration=alternative.get("configuration", ""))
    if ranking is not None:
        file_keys = ("energy", "configuration", "linkage_tree", "outlines", "fidelity", "target_bounds")
        chosen["alternatives"] = [{k: other[k] for k in file_keys if other.get(k) is not None} for other in ranking
                                  if other["linkage_tree"] != alternative["linkage_tree"]]
    return json.loads(native.simulate(json.dumps(chosen)))


def write_design_files(root, folder):
    """design.json and its textures (from the images packed in the .blend)
    into `folder`, so file-based tools (blueprint) work without the pictures."""
    design = popup_scene.design_of(root)
    os.makedirs(folder, exist_ok=True)
    names = root.get("popup_images", {})
    for entry in design.get("textures", []):
        target = os.path.join(folder, entry["path"])
        image = bpy.data.images.get(names.get(entry["path"], ""))
        if image is None or image.packed_file is None:
            raise RuntimeError("the texture '%s' is no longer in this file: Generate again" % entry["path"])
        os.makedirs(os.path.dirname(target), exist_ok=True)
        with open(target, "wb") as f:
            f.write(image.packed_file.data)
    path = os.path.join(folder, "design.json")
    with open(path, "w") as f:
        json.dump(design, f)
    return path


def export_blueprint(native, root, pdf_path, svg_path="", paper="a4"):
    """Writes the blueprint (PDF, and SVG when given); returns the writer's summary."""
    if not pdf_path.lower().endswith(".pdf"):
        raise ValueError("the blueprint path must end in .pdf: '%s'" % pdf_path)
    folder = os.path.dirname(os.path.abspath(pdf_path))
    if not os.path.isdir(folder):
        raise OSError("the folder for the blueprint, '%s', does not exist" % folder)
    design_path = write_design_files(root, os.path.join(bpy.app.tempdir, "popup_blueprint_%s" % os.getpid()))
    return native.blueprint(design_path, pdf_path, svg_path, paper)
