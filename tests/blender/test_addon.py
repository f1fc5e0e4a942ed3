"""The add-on inside Blender: enabling, the native module, reports for bad inputs and outputs,
the solver's worker thread, the headless job, the blueprint and the device preference."""
import json
import pathlib
import subprocess

import addon_utils
import bpy
import pytest

from conftest import ffprobe, operator_error, patch_objects, set_generate_settings


def test_enable_disable_and_enable_again():
    assert hasattr(bpy.types.Scene, "popup") and hasattr(bpy.ops.popup, "generate")
    addon_utils.disable("popup_book", default_set=True)
    assert not hasattr(bpy.types.Scene, "popup")
    assert "POPUP_PT_generate" not in dir(bpy.types)
    addon_utils.enable("popup_book", default_set=True)
    assert hasattr(bpy.types.Scene, "popup")
    assert "POPUP_PT_generate" in dir(bpy.types)
    assert bpy.ops.popup.generate.poll()


def test_bad_inputs_give_reports(fresh_scene, pictures, tmp_path):
    set_generate_settings(fresh_scene, tmp_path / "missing.png", pictures[1])
    assert "source picture" in operator_error(bpy.ops.popup.generate)
    not_an_image = tmp_path / "notes.png"
    not_an_image.write_text("not a picture")
    set_generate_settings(fresh_scene, pictures[0], not_an_image)
    assert "notes.png" in operator_error(bpy.ops.popup.generate)
    set_generate_settings(fresh_scene, "", pictures[1])
    assert "choose a source picture" in operator_error(bpy.ops.popup.generate)
    assert not [o for o in fresh_scene.objects if o.popup.is_root]  # nothing half-built


def test_bad_outputs_and_edits_give_reports(popup, fresh_scene, tmp_path):
    fresh_scene.popup.preview_path = str(tmp_path / "preview.avi")
    assert ".mp4" in operator_error(bpy.ops.popup.render_preview)
    fresh_scene.popup.preview_path = str(tmp_path / "gone" / "preview.mp4")
    assert "does not exist" in operator_error(bpy.ops.popup.render_preview)
    assert "there is no number" in operator_error(lambda: bpy.ops.popup.pick_alternative(number=40))
    # A patch reduced to nothing cannot be re-simulated; the design is kept.
    before = popup.popup.design
    patch = next(iter(patch_objects(popup).values()))
    patch.data.clear_geometry()
    assert "no face left" in operator_error(bpy.ops.popup.resimulate)
    assert popup.popup.design == before


def test_missing_native_module_says_how_to_build_it(monkeypatch):
    from popup_book import solver
    monkeypatch.setattr(solver, "module", None)
    monkeypatch.setattr(solver, "problem", "the native solver module is missing")
    with pytest.raises(RuntimeError, match="make build"):
        solver.require()
    assert not bpy.ops.popup.generate.poll()


def test_export_blueprint(popup, fresh_scene, tmp_path):
    fresh_scene.popup.blueprint_path = str(tmp_path / "blueprint.pdf")
    assert bpy.ops.popup.export_blueprint() == {"FINISHED"}
    assert (tmp_path / "blueprint.pdf").read_bytes()[:5] == b"%PDF-"
    assert b"<svg" in (tmp_path / "blueprint.svg").read_bytes()[:2000]


def test_worker_thread_cancel_keeps_the_best_so_far(pictures):
    """The solve Generate runs on a worker thread (outside `blender -b`):
    progress comes through, and cancelling returns the best design so far."""
    import time
    from popup_book import operators
    arguments = dict(source=str(pictures[0]), target=str(pictures[1]), preset="paper", seed=1, max_mechanisms=5,
                     max_extended=12, ground_collision=False, page_width=210.0, page_height=210.0, threads=1,
                     time_limit=0.0)  # the paper's search runs for hours: only a cancel ends it here
    job = operators.SolveJob(arguments)
    job.start()
    while job.is_alive() and not (job.progress.best_energy is not None and job.progress.best_energy < 1.0):
        time.sleep(0.05)
    job.progress.cancelled = True
    job.join()
    assert job.error is None, job.error
    design = json.loads(job.result)
    assert design["solve"]["cancelled"] is True
    assert design["patches"] and 0 < design["energy"]["E"] < 1
    assert 0 < job.progress.fraction < 1


def _headless(*args):
    """Runs addon/popup_cli.py in a Blender of its own."""
    cli = pathlib.Path(__file__).resolve().parents[2] / "addon" / "popup_cli.py"
    return subprocess.run([bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1",
                           "--python", str(cli), "--", *map(str, args)], capture_output=True, text=True, timeout=600)


def test_headless_writes_everything(pictures, tmp_path):
    done = _headless(*pictures, "--out", tmp_path, "--max-mechanisms", "1", "--max-extended", "0", "--seed", "3",
                     "--frames", "3", "--resolution", "64x48", "--samples", "1", "--dpi", "40")
    assert "popup: solving" in done.stdout and "popup: rendered frame 3 (3/3)" in done.stdout
    for name in ("popup.blend", "design.json", "preview.mp4"):
        assert (tmp_path / name).is_file(), name
    design = json.loads((tmp_path / "design.json").read_text())
    assert design["motion"]["t"] and design["textures"]
    assert int(ffprobe(tmp_path / "preview.mp4")["nb_read_frames"]) == 3
    assert done.returncode == 0, done.stderr  # the blueprint needs the native blueprint writer
    assert (tmp_path / "blueprint.pdf").is_file() and (tmp_path / "blueprint.svg").is_file()


def test_headless_refuses_bad_inputs_with_a_message(pictures, tmp_path):
    missing = _headless(tmp_path / "missing.png", pictures[1], "--out", tmp_path / "out")
    assert missing.returncode == 1
    assert "popup: error:" in missing.stderr and "missing.png" in missing.stderr
    assert "Traceback" not in missing.stderr + missing.stdout
    bad = _headless(*pictures, "--out", tmp_path / "out", "--max-mechanisms", "9")
    assert bad.returncode == 2 and "--max-mechanisms" in bad.stderr
    bad = _headless(*pictures, "--out", tmp_path / "out", "--resolution", "wide")
    assert bad.returncode == 2 and "WxH" in bad.stderr
    assert not (tmp_path / "out" / "popup.blend").exists()


def test_device_preference_reaches_the_solver(fresh_scene, pictures, native):
    """Auto by default; CUDA in a build without it fails Generate with the
    reason and leaves the scene as it was; CPU generates."""
    from popup_book import preferences
    prefs = bpy.context.preferences.addons["popup_book"].preferences
    assert prefs.device == "auto" and preferences.device() == "auto"
    set_generate_settings(fresh_scene, *pictures)
    why_not = native.gpu_unavailable_reason()
    try:
        prefs.device = "cuda"
        if why_not:
            message = operator_error(bpy.ops.popup.generate)
            assert "no GPU evaluation" in message and why_not in message
            assert not [o for o in fresh_scene.objects if o.popup.is_root]
        prefs.device = "cpu"
        assert bpy.ops.popup.generate() == {"FINISHED"}
        root = next(o for o in fresh_scene.objects if o.popup.is_root)
        assert json.loads(root.popup.design)["solve"]["device"] == "cpu"
    finally:
        prefs.device = "auto"
