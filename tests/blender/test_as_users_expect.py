"""The add-on as Blender users meet it: a .blend that plays in a plain
Blender, the headless job with the add-on installed or not, the pop-up
framed after Generate, the preview rendered in the background, results with
their paths, honest edits, the animator's Pull curve kept, one table of
option defaults and the panel's conventions."""
import json
import os
import pathlib
import re
import subprocess
import textwrap

import bpy
import numpy as np
import pytest

from conftest import (PICTURES, PULL_PATH, SMALL, ffprobe, operator_error, patch_objects, set_generate_settings,
                      set_pull, world_vertices_design)

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = ROOT / "addon" / "popup_cli.py"


def _blender(*args, env=None, timeout=600):
    return subprocess.run([bpy.app.binary_path, *map(str, args)], capture_output=True, text=True, timeout=timeout,
                          env=env)


def _image_pixels(path, size=None):
    """RGBA rows, top row first, as the PNG holds them (sRGB values)."""
    image = bpy.data.images.load(str(path), check_existing=False)
    if size is not None:
        image.scale(*size)
    w, h = image.size
    pixels = np.empty(w * h * 4, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return pixels.reshape(h, w, 4)[::-1]


# -- Item 2: the .blend animates in a plain Blender ------------------------------------------------------------

PLAIN_BLENDER_PROBE = textwrap.dedent('''
    import bpy, json, sys
    out, tests = sys.argv[sys.argv.index("--") + 1:]
    sys.path.insert(0, tests)
    from top_view import orthographic_camera
    scene = bpy.context.scene
    assert not hasattr(bpy.types.Scene, "popup"), "the add-on must not be enabled here"
    poses = {}
    for frame in (scene.frame_start, scene.frame_end):
        scene.frame_set(frame)
        poses[frame] = {o.name: [list(row) for row in o.matrix_world] for o in scene.objects
                        if "popup_patch_id" in o}
    invalid = [o.name for o in scene.objects if o.animation_data
               for fc in o.animation_data.drivers if not fc.driver.is_valid]
    # The last frame, seen from straight above in Cycles under a white sky.
    orthographic_camera(scene, 0.21, (0.0, 0.0, 0.5))
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 8
    scene.cycles.use_denoising = False
    scene.view_settings.view_transform = "Standard"
    scene.render.resolution_x = scene.render.resolution_y = 48
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = out + ".png"
    scene.frame_set(scene.frame_end)
    bpy.ops.render.render(write_still=True)
    json.dump({"poses": poses, "invalid": invalid, "frames": [scene.frame_start, scene.frame_end]},
              open(out + ".json", "w"))
''')


def _picture_on_page(path, bounds, size):
    """The picture as placed on the page, sampled at the render's pixel
    centres (top row first): RGB, and where the shape is."""
    picture = _image_pixels(path)
    h, w = picture.shape[:2]
    xmin, ymin, xmax, ymax = bounds
    centres = (np.arange(size) + 0.5) / size * 210.0 - 105.0
    x, y = np.meshgrid(centres, centres[::-1])
    u = ((x - xmin) / (xmax - xmin) * w).astype(int)
    v = ((ymax - y) / (ymax - ymin) * h).astype(int)
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    rgba = np.zeros((size, size, 4))
    rgba[inside] = picture[v[inside], u[inside]]
    return rgba[..., :3], rgba[..., 3] > 0.5


def test_a_saved_blend_plays_in_a_plain_blender(popup, native, fresh_scene, tmp_path):
    """`blender -b --factory-startup popup.blend`, without the add-on: the
    drivers are valid, the first frame is the flat source and the last the
    flat target (posed patches against the solver), and a render of the last
    frame shows the second picture, not the first."""
    blend = tmp_path / "popup.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    probe = tmp_path / "probe.py"
    probe.write_text(PLAIN_BLENDER_PROBE)
    done = _blender("-b", "--factory-startup", blend, "--python-exit-code", "1", "--python", probe, "--",
                    tmp_path / "probe", pathlib.Path(__file__).parent)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads((tmp_path / "probe.json").read_text())
    assert result["invalid"] == []
    design = json.loads(popup.popup.design)
    index = {p["id"]: k for k, p in enumerate(design["patches"])}
    first, last = result["frames"]
    for frame, t in ((first, 0.0), (last, 1.0)):
        at_t = native.poses_at(popup.popup.design, [t])[0]
        worst = 0.0
        for pid, obj in patch_objects(popup).items():
            matrix = np.array(result["poses"][str(frame)][obj.name])
            local = np.array([v.co for v in obj.data.vertices])
            placed = (matrix @ np.c_[local, np.ones(len(local))].T).T[:, :3] * 1000.0
            worst = max(worst, float(np.abs(placed - world_vertices_design(obj, at_t[index[pid]])).max()))
        assert worst < 0.01, (frame, worst)
    rendered = _image_pixels(tmp_path / "probe.png")[..., :3]
    source, source_shape = _picture_on_page(PICTURES / "disk.png", design["patterns"]["source"]["bounds"], 48)
    target, target_shape = _picture_on_page(PICTURES / "triangle.png", design["patterns"]["target"]["bounds"], 48)
    shapes = source_shape | target_shape
    # Where a picture is, the render has its colour: the target's, far from the source's.
    off_target = np.abs(rendered - np.where(target_shape[..., None], target, rendered))[target_shape].mean()
    off_source = np.abs(rendered - np.where(source_shape[..., None], source, rendered))[source_shape].mean()
    assert shapes.sum() > 100
    # (A one-mechanism design: its flat states show the pictures only roughly.)
    assert off_target < 0.2 and off_target < 0.75 * off_source, (off_target, off_source)


def test_an_older_file_driven_by_the_addon_property_is_upgraded(popup, native, fresh_scene):
    """Files made when Pull was the add-on's property: loading moves the keys
    and drivers onto the custom property."""
    from popup_book import bake
    fc = popup.animation_data.action.fcurves.find(PULL_PATH)
    fc.data_path = bake.OLD_PULL_PATH
    obj = next(o for o in patch_objects(popup).values() if o.animation_data and o.animation_data.drivers)
    for driver in obj.animation_data.drivers:
        driver.driver.variables[0].targets[0].data_path = bake.OLD_PULL_PATH
    bake.upgrade_old_pull()
    assert popup.animation_data.action.fcurves.find(PULL_PATH) is not None
    assert all(d.driver.variables[0].targets[0].data_path == PULL_PATH for d in obj.animation_data.drivers)


# -- Item 3: the headless job with and without the add-on installed ---------------------------------------------

HEADLESS_SMALL = ("--max-mechanisms", "1", "--max-extended", "0", "--seed", "3", "--frames", "2",
                  "--resolution", "32x32", "--samples", "1", "--dpi", "30")


def _installed_blender_env(tmp_path):
    """A user configuration with the add-on installed and enabled, as
    `make install-addon` leaves it."""
    config, scripts = tmp_path / "config", tmp_path / "scripts"
    (scripts / "addons").mkdir(parents=True)
    config.mkdir()
    os.symlink(ROOT / "addon" / "popup_book", scripts / "addons" / "popup_book")
    env = dict(os.environ, BLENDER_USER_CONFIG=str(config), BLENDER_USER_SCRIPTS=str(scripts))
    done = _blender("-b", "--python-exit-code", "1", "--python-expr",
                    "import addon_utils, bpy; addon_utils.enable('popup_book', default_set=True); "
                    "bpy.ops.wm.save_userpref()", env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    return env


def test_headless_job_with_the_addon_installed(pictures, tmp_path):
    env = _installed_blender_env(tmp_path)
    out = tmp_path / "out"
    done = _blender("-b", "--python-exit-code", "1", "--python", CLI, "--", *pictures, "--out", out,
                    *HEADLESS_SMALL, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "popup: using the enabled add-on" in done.stdout
    assert "already registered" not in done.stderr
    for name in ("popup.blend", "design.json", "preview.mp4", "blueprint.pdf"):
        assert (out / name).is_file(), name


def test_headless_job_without_the_addon(pictures, tmp_path):
    done = _blender("-b", "--factory-startup", "--python-exit-code", "1", "--python", CLI, "--", *pictures,
                    "--out", tmp_path, *HEADLESS_SMALL)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "popup: registered the add-on from" in done.stdout
    assert (tmp_path / "popup.blend").is_file() and (tmp_path / "preview.mp4").is_file()


# -- Item 1: the pop-up framed, the startup cube out of the way ---------------------------------------------------

def test_generate_frames_the_popup_and_hides_only_the_untouched_startup_cube(pictures):
    from popup_book import render, solver, viewport
    bpy.ops.wm.read_homefile(use_factory_startup=True)  # the startup file: its cube, its 3D View
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 12
    set_generate_settings(scene, *pictures)
    assert bpy.ops.popup.generate() == {"FINISHED"}
    cube = scene.objects["Cube"]
    assert not cube.visible_get() and cube.hide_render
    root = next(o for o in scene.objects if o.popup.is_root)
    lo, hi = render.motion_bounds(root, solver.module)
    spaces = viewport.view_3d_spaces([w.screen for w in bpy.context.window_manager.windows])
    assert spaces  # the Layout workspace's 3D View
    for space in spaces:
        view = space.region_3d
        assert np.allclose(view.view_location, (lo + hi) / 2, atol=1e-6)
        # The whole box within the view's cone (the narrower 36 mm sensor), and it fills a good part of it.
        radius = np.linalg.norm(hi - lo) / 2
        half_angle = np.arctan(18.0 / space.lens)
        assert radius / np.sin(half_angle) == pytest.approx(view.view_distance, rel=1e-4)
        assert view.view_distance < 2.0  # not the 2 m cube's framing
        assert space.clip_start < view.view_distance - radius
    # A cube the user moved is theirs: it stays.
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    scene = bpy.context.scene
    scene.objects["Cube"].location.x = 3.0
    set_generate_settings(scene, *pictures)
    assert bpy.ops.popup.generate() == {"FINISHED"}
    assert scene.objects["Cube"].visible_get() and not scene.objects["Cube"].hide_render


# -- Item 4: Render Preview in a background Blender, the scene left as it was ------------------------------------

def _scene_state(scene):
    return {"camera": scene.camera, "engine": scene.render.engine, "filepath": scene.render.filepath,
            "resolution": (scene.render.resolution_x, scene.render.resolution_y), "world": scene.world,
            "objects": sorted(o.name for o in scene.objects), "cameras": len(bpy.data.cameras),
            "lights": len(bpy.data.lights), "fps": scene.render.fps, "step": scene.frame_step}


@pytest.mark.parametrize("quality, engine, size", [("FULL", "CYCLES", (64, 48)), ("QUICK", "CYCLES", (32, 24)),
                                                    ("FULL", "BLENDER_EEVEE", (64, 48))])
def test_render_preview_in_the_background_leaves_the_scene_as_it_was(popup, fresh_scene, tmp_path, quality,
                                                                     engine, size):
    fresh_scene.frame_end = 3
    assert bpy.ops.popup.bake() == {"FINISHED"}
    settings = fresh_scene.popup
    settings.quality, settings.engine = quality, engine
    settings.preview_path = str(tmp_path / "preview.mp4")
    settings.resolution_x, settings.resolution_y, settings.samples = 64, 48, 2
    before = _scene_state(fresh_scene)
    assert bpy.ops.popup.render_preview() == {"FINISHED"}
    stream = ffprobe(tmp_path / "preview.mp4")
    assert stream["codec_name"] == "h264"
    assert (stream["width"], stream["height"]) == size
    assert int(stream["nb_read_frames"]) == 3
    assert _scene_state(fresh_scene) == before
    result = bpy.context.window_manager.popup_progress.last_result
    assert str(tmp_path / "preview.mp4") in result and "frames" in result


def test_a_quick_preview_renders_at_most_80_frames_of_a_long_range(popup, native):
    from popup_book import render
    quick = render.job_settings(popup, native, "x.mp4", "QUICK", "BLENDER_EEVEE", (640, 480), 64, 250)
    assert (quick["engine"], quick["samples"], quick["resolution"]) == ("CYCLES", 4, [320, 240])
    assert len(range(1, 251, quick["frame_step"])) <= 80 and quick["frame_step"] == 4
    full = render.job_settings(popup, native, "x.mp4", "FULL", "BLENDER_EEVEE", (640, 480), 64, 250)
    assert (full["engine"], full["samples"], full["resolution"], full["frame_step"]) == \
        ("BLENDER_EEVEE", 64, [640, 480], 1)


def test_preview_job_can_be_cancelled(popup, native, fresh_scene, tmp_path):
    from popup_book import render
    fresh_scene.frame_end = 200
    bpy.ops.popup.bake()
    path = str(tmp_path / "preview.mp4")
    job = render.PreviewJob(render.job_settings(popup, native, path, "FULL", "CYCLES", (64, 48), 64, 200), 200)
    job.cancel()
    assert job.finished() and job.process.returncode != 0
    assert not os.path.exists(job.folder)
    with pytest.raises(RuntimeError, match="preview render failed"):
        job.result()


# -- Item 5: results with their paths, unsaved files, one folder per pop-up ---------------------------------------

def test_results_name_their_paths_and_an_unsaved_file_is_refused(popup, fresh_scene, tmp_path):
    wm = bpy.context.window_manager
    assert bpy.ops.popup.check() == {"FINISHED"}
    assert popup.name in wm.popup_progress.last_result
    fresh_scene.popup.blueprint_path = "//popup_blueprint.pdf"
    message = operator_error(bpy.ops.popup.export_blueprint)
    assert "not saved yet" in message and "save the file first" in message
    fresh_scene.popup.preview_path = "//popup_preview.mp4"
    assert "not saved yet" in operator_error(bpy.ops.popup.render_preview)
    assert not pathlib.Path(os.getcwd(), "popup_blueprint.pdf").exists()
    fresh_scene.popup.blueprint_path = str(tmp_path / "print.pdf")
    assert bpy.ops.popup.export_blueprint() == {"FINISHED"}
    assert str(tmp_path / "print.pdf") in wm.popup_progress.last_result
    assert str(tmp_path / "print.svg") in wm.popup_progress.last_result


def test_generate_leaves_nothing_beside_the_blend(fresh_scene, pictures, tmp_path):
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "scene.blend"))
    set_generate_settings(bpy.context.scene, *pictures)
    for _ in range(2):
        assert bpy.ops.popup.generate() == {"FINISHED"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.blend"]
    # Staged in Blender's temporary folder, one folder for the pair however often it is generated.
    staged = [p for p in pathlib.Path(bpy.app.tempdir).iterdir() if p.name.startswith("popup_disk")]
    assert len(staged) == 1 and (staged[0] / "design.json").is_file()


# -- Item 6: honest edits ----------------------------------------------------------------------------------------

def _glued(root):
    return next(o for o in patch_objects(root).values() if o["popup_glued"])


def test_a_glued_patch_moved_off_is_refused_by_name(popup, fresh_scene):
    obj = _glued(popup)
    obj.rotation_euler[0] = 0.7  # turned 40 degrees off the piece it is glued to
    before = popup.popup.design
    message = operator_error(bpy.ops.popup.resimulate)
    assert obj.name in message and "glued" in message
    assert popup.popup.design == before
    assert bpy.ops.popup.check() == {"FINISHED"}
    assert "glued" in bpy.context.window_manager.popup_progress.last_result


def test_a_vertex_off_the_paper_plane_is_refused_by_name(popup, fresh_scene):
    obj = next(iter(patch_objects(popup).values()))
    obj.data.vertices[0].co.z += 0.010  # 10 mm out of the paper's plane
    message = operator_error(bpy.ops.popup.resimulate)
    assert obj.name in message and "10.0 mm off its plane" in message


def test_a_broken_hinge_names_the_object(popup, fresh_scene):
    design = json.loads(popup.popup.design)
    hinged = next(o for o in patch_objects(popup).values()
                  if not o["popup_glued"] and o.parent is not popup and "popup_patch_id" in o.parent)
    vertex = next(v for v in hinged.data.vertices if abs(v.co.y) < 1e-7)
    vertex.co.y -= 0.005
    message = operator_error(bpy.ops.popup.resimulate)
    assert "hinge" in message
    assert any("'%s'" % o.name in message for o in patch_objects(popup).values()), message
    assert not re.search(r"\bpatch \d+ \(", message), message  # the solver's own naming is gone
    assert json.loads(popup.popup.design) == design


# -- Item 7: the animator's timing is kept ------------------------------------------------------------------------

def test_picking_a_ranked_design_keeps_pulls_keys(popup, fresh_scene):
    fc = popup.animation_data.action.fcurves.find(PULL_PATH)
    fc.keyframe_points[-1].co.x = 20  # fully pulled at frame 20
    fc.update()
    assert bpy.ops.popup.pick_alternative(number=2) == {"FINISHED"}
    root = next(o for o in fresh_scene.objects if o.popup.is_root)  # the rebuilt one
    keys = [k.co.x for k in root.animation_data.action.fcurves.find(PULL_PATH).keyframe_points]
    assert keys == [1.0, 20.0]


def test_a_shorter_frame_range_fits_pull_and_a_short_curve_warns(popup, fresh_scene):
    from popup_book import bake
    fresh_scene.frame_end = 12  # was 24
    assert bpy.ops.popup.bake() == {"FINISHED"}
    assert "fitted Pull's keys from frames 1-24 to 1-12" in bpy.context.window_manager.popup_progress.last_result
    by_frame = bake.pull_by_frame(popup, fresh_scene)
    assert by_frame[-1] == (12, pytest.approx(1.0))
    fc = popup.animation_data.action.fcurves.find(PULL_PATH)
    fc.keyframe_points[-1].co.y = 0.5  # the animator stops halfway
    fc.update()
    assert bpy.ops.popup.bake() == {"FINISHED"}
    assert "reaches only 0.50 on the last frame (12)" in bpy.context.window_manager.popup_progress.last_result
    # Keys the animator retimed themselves are theirs: a new range leaves them.
    fc.keyframe_points[-1].co = (9.0, 1.0)
    fc.update()
    fresh_scene.frame_end = 30
    assert bpy.ops.popup.bake() == {"FINISHED"}
    assert [k.co.x for k in fc.keyframe_points] == [1.0, 9.0]
    assert "fitted" not in bpy.context.window_manager.popup_progress.last_result


# -- Item 9: one table of defaults -------------------------------------------------------------------------------

def test_panel_defaults_are_the_option_tables(native, fresh_scene):
    from popup_book import properties
    table = {o["name"]: o for o in native.option_table()}
    settings = fresh_scene.popup
    for name in properties.PANEL_OPTIONS:
        option = table[name]
        prop = settings.bl_rna.properties[name]
        assert getattr(settings, name) == pytest.approx(option["default"]) if option["type"] != "choice" \
            else getattr(settings, name) == option["default"], name
        assert prop.description, name
        if option["type"] in ("int", "float"):
            assert (prop.hard_min, prop.hard_max) == pytest.approx((option["min"], option["max"])), name
    assert table["ground_collision"]["default"] is True
    assert (table["max_mechanisms"]["default"], table["max_extended"]["default"]) == (5, 12)


def test_panel_headless_and_cli_give_the_same_design(fresh_scene, pictures, tmp_path):
    """The same pictures and settings (the defaults, but a quicker search)
    give one design from the panel, the headless job and `popup-book solve`."""
    quick = {"max_mechanisms": 2, "max_extended": 1, "seed": 5}
    cli = ROOT / "build" / "popup-book"
    if not cli.is_file():
        pytest.fail("build/popup-book is missing: make build")
    flags = [a for k, v in quick.items() for a in ("--" + k.replace("_", "-"), str(v))]
    solved = subprocess.run([str(cli), "solve", *map(str, pictures), "-o", str(tmp_path / "cli.json"), *flags],
                            capture_output=True, text=True, timeout=600)
    assert solved.returncode in (0, 1), solved.stderr
    headless = _blender("-b", "--factory-startup", "--python-exit-code", "1", "--python", CLI, "--", *pictures,
                        "--out", tmp_path / "headless", *flags, "--frames", "2", "--resolution", "16x16",
                        "--samples", "1", "--dpi", "20")
    assert headless.returncode == 0, headless.stderr[-2000:]
    settings = fresh_scene.popup
    settings.source, settings.target = map(str, pictures)
    for key, value in quick.items():
        setattr(settings, key, value)
    assert bpy.ops.popup.generate() == {"FINISHED"}
    panel = json.loads(next(o for o in fresh_scene.objects if o.popup.is_root).popup.design)
    by_cli = json.loads((tmp_path / "cli.json").read_text())
    by_headless = json.loads((tmp_path / "headless" / "design.json").read_text())
    for design in (by_cli, by_headless):
        assert design["linkage_tree"] == panel["linkage_tree"]
        assert design["energy"]["E"] == pytest.approx(panel["energy"]["E"], abs=1e-12)
        assert design["options"] == panel["options"]


def test_rotating_a_driven_patch_says_so_at_once(popup, fresh_scene):
    """The moment a hinged patch is rotated by hand (its angle is Pull's),
    the user is told; selecting it, moving Pull or changing the frame says
    nothing."""
    shown = bpy.context.window_manager.popup_progress
    driven = next(o for o in patch_objects(popup).values() if o.animation_data is not None
                  and any(fc.data_path == "rotation_euler" for fc in o.animation_data.drivers))
    for obj in fresh_scene.objects:
        obj.select_set(False)
    driven.select_set(True)
    shown.last_result = ""
    bpy.context.view_layer.update()
    set_pull(popup, 0.4)
    fresh_scene.frame_set(fresh_scene.frame_current + 1)
    assert shown.last_result == ""
    angle = driven.rotation_euler.x
    driven.rotation_euler.x = angle + 0.5
    bpy.context.view_layer.update()
    assert "'%s'" % driven.name in shown.last_result and "Pull" in shown.last_result, shown.last_result
    assert driven.rotation_euler.x == pytest.approx(angle)  # the driver kept it where Pull puts it


# -- Item 8: the panel's conventions -----------------------------------------------------------------------------

def test_the_buttons_come_first_and_settings_wait_in_closed_panels():
    """With every panel open, Generate and the outputs stay in reach: the
    panels with the buttons are open and first, the settings closed below."""
    from popup_book import panel
    order = [c.bl_idname for c in panel.classes if not getattr(c, "bl_parent_id", "")]
    assert order[:2] == ["POPUP_PT_generate", "POPUP_PT_popup"]
    for cls in panel.classes:
        closed = "DEFAULT_CLOSED" in getattr(cls, "bl_options", set())
        assert closed == (cls.bl_idname not in ("POPUP_PT_generate", "POPUP_PT_popup", "POPUP_PT_ranked")), cls

def test_every_option_has_a_tooltip_and_a_title_case_label(fresh_scene):
    settings = fresh_scene.popup
    for prop in settings.bl_rna.properties:
        if prop.identifier in ("rna_type", "name"):
            continue
        assert prop.description, prop.identifier
        assert prop.name[0].isupper() and all(w[0].isupper() or not w[0].isalpha() for w in prop.name.split()), \
            prop.name


def test_page_size_presets(fresh_scene):
    settings = fresh_scene.popup
    settings.page_preset = "A4"
    assert (settings.page_width, settings.page_height) == (210.0, 297.0)
    settings.page_preset = "LETTER"
    assert (settings.page_width, settings.page_height) == pytest.approx((215.9, 279.4))
    settings.page_width = 200.0
    assert settings.page_preset == "CUSTOM"


def test_pull_and_ranked_designs_have_panels_of_their_own(popup):
    for name in ("POPUP_PT_popup", "POPUP_PT_ranked", "POPUP_PT_output"):
        panel = getattr(bpy.types, name)
        assert getattr(panel, "bl_parent_id", "") == "", name
    assert bpy.types.POPUP_PT_ranked.poll(bpy.context)


def test_ranked_designs_are_numbered_from_one_and_the_best_is_the_built(popup, native):
    ranked = json.loads(popup.popup.alternatives)
    design = json.loads(popup.popup.design)
    assert ranked[0]["energy"]["E"] == design["energy"]["E"]
    assert ranked[0]["patches"] == len(design["patches"])
    assert all(isinstance(r["patches"], int) and r["patches"] > 0 for r in ranked)
    prop = bpy.ops.popup.pick_alternative.get_rna_type().properties["number"]
    assert prop.hard_min == 1 and prop.default == 1
    # Each row's tooltip gives what the row leaves out: its energy and configuration.
    from popup_book import operators

    class Properties:
        number = 2

    bpy.context.view_layer.objects.active = popup
    tooltip = operators.POPUP_OT_pick_alternative.description(bpy.context, Properties)
    assert "ranked design 2" in tooltip and ranked[1]["configuration"] in tooltip
    assert ("Energy %.4f" % ranked[1]["energy"]["E"]) in tooltip
    Properties.number = len(ranked) + 1
    assert operators.POPUP_OT_pick_alternative.description(bpy.context, Properties).startswith("Rebuild")


def test_a_solve_keeps_the_settings_it_started_with(fresh_scene, pictures):
    """What Generate used is read when it starts and recorded on the pop-up."""
    set_generate_settings(fresh_scene, *pictures)
    assert bpy.ops.popup.generate() == {"FINISHED"}
    root = next(o for o in fresh_scene.objects if o.popup.is_root)
    made_with = json.loads(root.popup.made_with)
    assert {k: made_with[k] for k in SMALL} == SMALL
    assert json.loads(root.popup.design)["options"]["ground_collision"] is True


def test_fidelity_is_shown_where_the_design_has_it(painted, native, fresh_scene):
    """Designs of a solver that reports fidelity show it, per ranked design
    too; older designs, without the key, show nothing for it."""
    from popup_book import panel, pipeline
    folder, design = painted
    with_fidelity = json.loads(json.dumps(design))
    with_fidelity["fidelity"] = {"iou": [0.91, 0.875], "redundant_share": [0.1, 0.2],
                                 "unrepresented_share": [0.05, 0.07]}
    for k, alternative in enumerate(with_fidelity.get("alternatives", [])):
        alternative["fidelity"] = {"iou": [0.8 - 0.1 * k, 0.7], "redundant_share": [0, 0],
                                   "unrepresented_share": [0, 0]}
    root = pipeline.build(fresh_scene, native, with_fidelity, str(folder), name="With fidelity")
    ranked = json.loads(root.popup.alternatives)
    assert panel._fidelity_text(ranked[0]["fidelity"]) == "IoU 0.91 / 0.88"
    assert panel._fidelity_text(ranked[1]["fidelity"]) == "IoU 0.80 / 0.70"
    assert panel._fidelity_text(None) == ""
    # A row leads with what a reader sees; the energy is left to the tooltip
    # once there is fidelity to show, and to the row only without it.
    row = panel._ranked_text(2, ranked[1])
    assert row.startswith("2.  IoU 0.80 / 0.70  %d patches" % ranked[1]["patches"]) and "E " not in row
    older = dict(ranked[1], fidelity=None)
    assert panel._ranked_text(2, older).startswith("2.  E %.4f" % ranked[1]["energy"]["E"])
    assert "collides" in panel._ranked_text(2, dict(ranked[1], energy=dict(ranked[1]["energy"], collision_free=False)))
