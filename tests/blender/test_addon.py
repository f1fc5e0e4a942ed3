"""The add-on inside Blender: enabling, Generate, the scene it builds, the
bake, the materials, re-bake and re-simulate, the preview, bad inputs,
saving and reopening."""
import json
import pathlib
import shutil
import subprocess

import addon_utils
import bpy
import numpy as np
import pytest

from conftest import (PULL_PATH, ffprobe, max_pose_error, operator_error, patch_objects, pull_of,
                      set_generate_settings, set_pull, world_vertices_blender)


def test_enable_disable_and_enable_again():
    assert hasattr(bpy.types.Scene, "popup") and hasattr(bpy.ops.popup, "generate")
    addon_utils.disable("popup_book", default_set=True)
    assert not hasattr(bpy.types.Scene, "popup")
    assert "POPUP_PT_generate" not in dir(bpy.types)
    addon_utils.enable("popup_book", default_set=True)
    assert hasattr(bpy.types.Scene, "popup")
    assert "POPUP_PT_generate" in dir(bpy.types)
    assert bpy.ops.popup.generate.poll()


def test_generate_builds_one_object_per_patch(fresh_scene, pictures):
    set_generate_settings(fresh_scene, *pictures)
    assert bpy.ops.popup.generate() == {"FINISHED"}
    roots = [o for o in fresh_scene.objects if o.popup.is_root]
    assert len(roots) == 1
    root = roots[0]
    design = json.loads(root.popup.design)
    objects = patch_objects(root)
    assert sorted(objects) == sorted(p["id"] for p in design["patches"])
    # Only patch objects carry the id, and each is named by its role and node.
    assert sum("popup_patch_id" in o for o in fresh_scene.objects) == len(design["patches"])
    for patch in design["patches"]:
        obj = objects[patch["id"]]
        assert obj.type == "MESH" and obj.name.startswith(patch["role"].capitalize())
        if patch["node"] is not None:
            assert "N%d." % patch["node"] in obj.name
    # The mesh is the patch at true scale (metres): its flat layout is the design's polygon.
    for patch in design["patches"]:
        obj = objects[patch["id"]]
        frame = np.asarray(obj["popup_flat_frame"]).reshape(4, 4)
        local = np.array([v.co for v in obj.data.vertices]) * 1000.0
        flat = (frame @ np.c_[local, np.ones(len(local))].T).T[:, :2]
        polygon = np.asarray(patch["polygon"])
        assert len(flat) == len(polygon)
        assert min(np.abs(np.roll(flat[::s], k, axis=0) - polygon).max()
                   for s in (1, -1) for k in range(len(flat))) < 1e-4  # float32 metres
    assert pull_of(root) == pytest.approx(0.0)
    assert json.loads(root.popup.alternatives)[0]["linkage_tree"] == design["linkage_tree"]


def test_hierarchy_origins_on_hinges_and_hinge_constraints(popup):
    design = json.loads(popup.popup.design)
    objects = patch_objects(popup)
    hinges = {frozenset(h["patches"]): h for h in design["hinges"]}
    by_id = {p["id"]: p for p in design["patches"]}
    tree_hinges = set()
    for pid, obj in objects.items():
        parent = obj.parent
        assert parent is popup or "popup_patch_id" in parent
        if parent is popup:
            assert by_id[pid]["body"] == 0  # the ground carries the tree
            continue
        frame = np.asarray(obj["popup_flat_frame"]).reshape(4, 4)
        if obj["popup_glued"]:
            assert by_id[pid]["glued_to"] == parent["popup_patch_id"] or \
                by_id[parent["popup_patch_id"]]["glued_to"] == pid
            continue
        hinge = hinges[frozenset((pid, parent["popup_patch_id"]))]
        tree_hinges.add(hinge["id"])
        a, b = np.asarray(hinge["line"])
        along = (b - a) / np.linalg.norm(b - a)
        # Origin on the hinge line, local X along it.
        offset = frame[:2, 3] - a
        assert abs(offset[0] * along[1] - offset[1] * along[0]) < 1e-6
        assert np.allclose(frame[:2, 0], along) and np.allclose(frame[:3, 2], [0, 0, 1])
        # One free channel: the rotation about the hinge.
        assert tuple(obj.lock_rotation) == (False, True, True) and all(obj.lock_location)
        limit = obj.constraints["Hinge"]
        assert limit.type == "LIMIT_ROTATION" and limit.use_limit_y and limit.use_limit_z
        assert not limit.use_limit_x
    closing = [o for o in popup.children_recursive if "popup_hinge_id" in o]
    assert {o["popup_hinge_id"] for o in closing} == {h["id"] for h in design["hinges"]} - tree_hinges
    assert len(closing) >= 1  # a parallel mechanism is a loop


def test_hand_rotated_patch_turns_about_its_hinge_only(popup, fresh_scene):
    obj = next(o for o in patch_objects(popup).values()
               if o.parent is not popup and not o["popup_glued"])
    obj.driver_remove("rotation_euler", 0)
    fresh_scene.frame_set(1)
    on_hinge_before = np.array(obj.matrix_world.translation)
    obj.rotation_euler = (0.7, 0.5, -0.4)  # a hand rotation, off axis too
    bpy.context.view_layer.update()
    local = obj.matrix_parent_inverse.inverted() @ obj.parent.matrix_world.inverted() @ obj.matrix_world
    euler = local.to_euler()
    assert euler.x == pytest.approx(0.7, abs=1e-5)
    assert euler.y == pytest.approx(0.0, abs=1e-5) and euler.z == pytest.approx(0.0, abs=1e-5)
    assert np.allclose(obj.matrix_world.translation, on_hinge_before, atol=1e-9)


def test_default_pull_is_eased_over_the_frame_range(popup, fresh_scene):
    from popup_book import bake
    by_frame = bake.pull_by_frame(popup, fresh_scene)
    frames, ts = zip(*by_frame)
    assert frames == tuple(range(1, 25))
    assert ts[0] == 0.0 and ts[-1] == pytest.approx(1.0)
    assert all(b >= a for a, b in zip(ts, ts[1:]))
    steps = np.diff(ts)
    assert steps[0] < 0.5 * steps[len(steps) // 2] and steps[-1] < 0.5 * steps[len(steps) // 2]


def test_baked_motion_equals_the_design_motion(popup, native, fresh_scene):
    design = json.loads(popup.popup.design)
    motion_t = design["motion"]["t"]
    picked = list(range(0, len(motion_t), max(1, len(motion_t) // 20))) + [len(motion_t) - 1]
    # Pull keyed to hit the design's own motion samples at these frames.
    fc = popup.animation_data.action.fcurves.find(PULL_PATH)
    popup.animation_data.action.fcurves.remove(fc)
    for frame, k in enumerate(picked, start=1):
        set_pull(popup, motion_t[k])
        popup.keyframe_insert(PULL_PATH, frame=frame)
    fresh_scene.frame_end = len(picked)
    assert bpy.ops.popup.bake() == {"FINISHED"}
    index = {p["id"]: k for k, p in enumerate(design["patches"])}
    poses = np.asarray(design["motion"]["poses"])
    worst = 0.0
    for frame, k in enumerate(picked, start=1):
        fresh_scene.frame_set(frame)
        for pid, obj in patch_objects(popup).items():
            frame_mm = np.asarray(obj["popup_flat_frame"]).reshape(4, 4)
            local = np.array([v.co for v in obj.data.vertices]) * 1000.0
            flat = (frame_mm @ np.c_[local, np.ones(len(local))].T).T
            expected = (poses[k][index[pid]].reshape(4, 4) @ flat.T).T[:, :3]
            worst = max(worst, float(np.abs(world_vertices_blender(obj) - expected).max()))
    assert worst < 0.01
    # And the motion is real: something moved far between the first and the last frame.
    assert np.abs(poses[picked[-1]] - poses[0]).max() > 10


def test_scrubbing_pull_poses_the_mechanism(popup, native, fresh_scene):
    popup.animation_data.action = None  # no Pull keys: the animator drags the slider
    set_pull(popup, 0.3711)
    bpy.context.view_layer.update()
    assert max_pose_error(popup, native, fresh_scene, [(fresh_scene.frame_current, 0.3711)]) < 0.05
    set_pull(popup, 0.9)
    bpy.context.view_layer.update()
    assert max_pose_error(popup, native, fresh_scene, [(fresh_scene.frame_current, 0.9)]) < 0.05


def test_rebake_follows_an_edited_pull_curve(popup, native, fresh_scene):
    from popup_book import bake
    fc = popup.animation_data.action.fcurves.find(PULL_PATH)
    popup.animation_data.action.fcurves.remove(fc)
    # A hold, a reversal and an overshoot beyond 1 (clamped).
    for frame, value in ((1, 0.0), (8, 0.63), (12, 0.63), (16, 0.21), (24, 1.2)):
        set_pull(popup, min(value, 1.0))
        popup.keyframe_insert(PULL_PATH, frame=frame)
    fc = popup.animation_data.action.fcurves.find(PULL_PATH)
    fc.keyframe_points[-1].co.y = 1.2  # animators can key past the range: the curve goes there
    fc.update()
    assert bpy.ops.popup.bake() == {"FINISHED"}
    by_frame = bake.pull_by_frame(popup, fresh_scene)
    assert by_frame[-1][1] == 1.0 and by_frame[10][1] == pytest.approx(0.63)
    assert max_pose_error(popup, native, fresh_scene, by_frame) < 0.01


def _solid(image, rgba):
    w, h = image.size
    image.pixels.foreach_set(np.tile(np.asarray(rgba, dtype=np.float32), w * h))
    image.update()


def _render_pixels(scene, path):
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(str(path))
    pixels = np.empty(image.size[0] * image.size[1] * 4, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    return pixels.reshape(-1, 4)


@pytest.mark.parametrize("engine", ["CYCLES", "BLENDER_EEVEE"])
def test_both_faces_are_textured(popup, native, fresh_scene, tmp_path, engine):
    """A patch folded over (its back up at t = 1), rendered from above, shows
    its back texture; from below, its front."""
    design = json.loads(popup.popup.design)
    final = np.asarray(native.poses_at(popup.popup.design, [1.0])[0]).reshape(-1, 4, 4)
    flipped = [p["id"] for k, p in enumerate(design["patches"]) if final[k][2, 2] < -0.99 and p["role"] == "mechanism"]
    assert flipped
    patch = patch_objects(popup)[flipped[0]]
    material = patch.material_slots[0].material
    images = {n.image.name: n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeTexImage"}
    uv_of_image = {name: node.inputs["Vector"].links[0].from_node.uv_map for name, node in images.items()}
    front = next(bpy.data.images[n] for n, uv in uv_of_image.items() if uv == "front")
    back = next(bpy.data.images[n] for n, uv in uv_of_image.items() if uv == "back")
    assert front.packed_file is not None and back.packed_file is not None
    _solid(front, (0.0, 0.8, 0.0, 1.0))   # green front
    _solid(back, (0.8, 0.0, 0.8, 1.0))    # magenta back
    for obj in fresh_scene.objects:
        obj.hide_render = obj is not patch
    popup.animation_data.action = None
    set_pull(popup, 1.0)
    bpy.context.view_layer.update()
    centre = np.mean(world_vertices_blender(patch), axis=0) / 1000.0
    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    camera.data.type = "ORTHO"
    camera.data.ortho_scale = 0.03  # well inside the patch
    fresh_scene.collection.objects.link(camera)
    fresh_scene.camera = camera
    fresh_scene.world = bpy.data.worlds.new("white")
    fresh_scene.world.color = (1, 1, 1)
    from popup_book import render
    render.configure(fresh_scene, engine, (32, 32), 4)
    seen = {}
    for side, z, rotation in (("above", 0.2, (0, 0, 0)), ("below", -0.2, (np.pi, 0, 0))):
        camera.location = (centre[0], centre[1], z)
        camera.rotation_euler = rotation
        pixels = _render_pixels(fresh_scene, tmp_path / ("%s.png" % side))
        seen[side] = pixels[:, :3].mean(axis=0)
    r, g, b = seen["above"]
    assert r > 2 * g and b > 2 * g, seen  # magenta: the back, face up after the fold
    r, g, b = seen["below"]
    assert g > 2 * r and g > 2 * b, seen  # green: the front


def test_painted_textures_show_in_the_flat_source_state(popup, native, fresh_scene, tmp_path):
    """The front textures at t = 0 make the source picture (orange disk):
    a Cycles render from above at its centre is orange, not the role colour."""
    for obj in fresh_scene.objects:
        obj.hide_render = "popup_patch_id" not in obj
    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    camera.data.type = "ORTHO"
    camera.data.ortho_scale = 0.04
    camera.location = (0.0, 0.0, 0.3)
    fresh_scene.collection.objects.link(camera)
    fresh_scene.camera = camera
    fresh_scene.world = bpy.data.worlds.new("white")
    fresh_scene.world.color = (1, 1, 1)
    from popup_book import render
    render.configure(fresh_scene, "CYCLES", (32, 32), 4)
    fresh_scene.frame_set(1)
    r, g, b = _render_pixels(fresh_scene, tmp_path / "flat.png")[:, :3].mean(axis=0)
    assert r > 1.5 * b and r > g  # the disk's orange-red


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
    from popup_book import native
    monkeypatch.setattr(native, "module", None)
    monkeypatch.setattr(native, "problem", "the native solver module is missing")
    with pytest.raises(RuntimeError, match="make build"):
        native.require()
    assert not bpy.ops.popup.generate.poll()


def test_generate_keeps_the_previous_popup(fresh_scene, pictures):
    set_generate_settings(fresh_scene, *pictures)
    assert bpy.ops.popup.generate() == {"FINISHED"}
    first = next(o for o in fresh_scene.objects if o.popup.is_root)
    fresh_scene.popup.seed = 4
    assert bpy.ops.popup.generate() == {"FINISHED"}
    roots = [o for o in fresh_scene.objects if o.popup.is_root]
    assert len(roots) == 2 and first in roots
    assert first.hide_viewport and first.hide_render
    assert all(o.hide_render for o in first.children_recursive)


def test_picking_an_alternative_rebuilds_the_popup(popup, native, fresh_scene):
    alternatives = json.loads(popup.popup.alternatives)
    assert len(alternatives) >= 2
    name = popup.name
    assert bpy.ops.popup.pick_alternative(number=2) == {"FINISHED"}
    root = bpy.data.objects[name]
    design = json.loads(root.popup.design)
    assert design["linkage_tree"] == alternatives[1]["linkage_tree"]
    assert root.popup.alternative == 1
    assert sorted(patch_objects(root)) == sorted(p["id"] for p in design["patches"])
    assert len([o for o in fresh_scene.objects if o.popup.is_root]) == 1
    assert max_pose_error(root, native, fresh_scene, [(1, 0.0), (24, 1.0)]) < 0.01
    # And back to the best.
    assert bpy.ops.popup.pick_alternative(number=1) == {"FINISHED"}
    assert json.loads(bpy.data.objects[name].popup.design)["linkage_tree"] == alternatives[0]["linkage_tree"]


def test_check_mechanism(popup, native, fresh_scene):
    from popup_book import bake
    bpy.context.view_layer.objects.active = popup
    assert bpy.ops.popup.check() == {"FINISHED"}
    assert bake.check(popup, fresh_scene, native) == []
    _give_a_tooth_across_the_hinge(_patch_hinged_to_ground(popup, json.loads(popup.popup.design)))
    bake.resimulate(popup, fresh_scene, native)
    problems = bake.check(popup, fresh_scene, native)
    assert problems and all("collides" in p for p in problems)


def test_save_reopen_and_rebake_without_the_pictures(fresh_scene, pictures, native, tmp_path):
    source, target = tmp_path / "src.png", tmp_path / "dst.png"
    shutil.copy(pictures[0], source)
    shutil.copy(pictures[1], target)
    set_generate_settings(fresh_scene, source, target)
    assert bpy.ops.popup.generate() == {"FINISHED"}
    blend = tmp_path / "saved.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    for folder in tmp_path.glob("popup_*"):
        shutil.rmtree(folder)
    source.unlink()
    target.unlink()
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    scene = bpy.context.scene
    root = next(o for o in scene.objects if o.popup.is_root)
    assert all(img.packed_file is not None for img in bpy.data.images if img.source == "FILE")
    scene.frame_set(12)  # the drivers work in the reopened file, before any re-bake
    assert max_pose_error(root, native, scene, [(12, pull_of(root))]) < 0.01
    fc = root.animation_data.action.fcurves.find(PULL_PATH)
    fc.keyframe_points[-1].co.x = 12  # retimed: fully pulled at frame 12
    fc.update()
    bpy.context.view_layer.objects.active = root
    assert bpy.ops.popup.bake() == {"FINISHED"}
    from popup_book import bake
    by_frame = bake.pull_by_frame(root, scene)
    assert by_frame[11][1] == pytest.approx(1.0)
    assert max_pose_error(root, native, scene, by_frame) < 0.01
    # Its blueprint still comes out of the packed textures (once the module has a writer).
    from popup_book import pipeline
    design_path = pipeline.write_design_files(root, str(tmp_path / "out"))
    design = json.loads(pathlib.Path(design_path).read_text())
    assert all((tmp_path / "out" / t["path"]).is_file() for t in design["textures"])


def test_export_blueprint(popup, fresh_scene, tmp_path):
    fresh_scene.popup.blueprint_path = str(tmp_path / "blueprint.pdf")
    assert bpy.ops.popup.export_blueprint() == {"FINISHED"}
    assert (tmp_path / "blueprint.pdf").read_bytes()[:5] == b"%PDF-"
    assert b"<svg" in (tmp_path / "blueprint.svg").read_bytes()[:2000]


def _patch_hinged_to_ground(root, design):
    by_id = {p["id"]: p for p in design["patches"]}
    for pid, obj in patch_objects(root).items():
        parent = obj.parent
        if parent is not root and "popup_patch_id" in parent and not obj["popup_glued"] \
                and by_id[parent["popup_patch_id"]]["role"] == "ground" and by_id[pid]["role"] == "mechanism":
            return obj
    raise AssertionError("no mechanism patch hinged to the ground")


def _give_a_tooth_across_the_hinge(obj, depth_m=0.01):
    """Splits a side edge of a patch (one end on its hinge to the parent, local
    y = 0) and moves the new vertex across the hinge line and outwards. Of the
    two side edges, the one leaning least inwards: from the other, steeply
    slanted, the tooth's edge could cross the hinge edge."""
    import bmesh
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    centre_x = sum(v.co.x for v in bm.verts) / len(bm.verts)
    on_hinge = [abs(v.co.y) < 1e-7 for v in bm.verts]

    def outward_lean(edge):
        foot, far = sorted(edge.verts, key=lambda v: not on_hinge[v.index])
        return (1.0 if foot.co.x > centre_x else -1.0) * (far.co.x - foot.co.x)

    sides = [e for e in bm.edges if on_hinge[e.verts[0].index] != on_hinge[e.verts[1].index]]
    side = max(sides, key=outward_lean)
    foot_x = next(v.co.x for v in side.verts if on_hinge[v.index])
    new = bmesh.ops.subdivide_edges(bm, edges=[side], cuts=1)["geom_inner"][0]
    outwards = 1.0 if foot_x > centre_x else -1.0
    new.co.x, new.co.y = foot_x + outwards * depth_m, -depth_m
    bm.to_mesh(obj.data)
    bm.free()


def test_resimulate_reports_a_collision_from_a_moved_vertex(popup, native, fresh_scene):
    """A patch hinged to the page, given a tooth across its hinge line, swings
    that tooth under the page as it rises: Re-simulate says which patch and
    from which frame, and re-bakes with the new outline."""
    from popup_book import bake
    design = json.loads(popup.popup.design)
    obj = _patch_hinged_to_ground(popup, design)
    sides = len(obj.data.vertices)
    _give_a_tooth_across_the_hinge(obj)
    messages, _, by_frame = bake.resimulate(popup, fresh_scene, native)
    assert messages and any(obj.name in m and "the page" in m and "frame" in m for m in messages), messages
    updated = json.loads(popup.popup.design)
    outline = next(o for o in updated["outlines"] if o["patch"] == obj["popup_patch_id"])
    assert len(outline["polygon"]) == sides + 1
    patch = next(p for p in updated["patches"] if p["id"] == obj["popup_patch_id"])
    assert len(patch["polygon"]) == sides + 1
    assert max_pose_error(popup, native, fresh_scene, by_frame[::5]) < 0.01
    # Through the operator: a warning, the pop-up re-baked.
    assert bpy.ops.popup.resimulate() == {"FINISHED"}


def test_resimulate_refuses_a_broken_hinge(popup, fresh_scene):
    design = json.loads(popup.popup.design)
    obj = _patch_hinged_to_ground(popup, design)
    before = popup.popup.design
    vertex = next(v for v in obj.data.vertices if abs(v.co.y) < 1e-7)
    vertex.co.y -= 0.005  # a hinge end moved 5 mm off its hinge, away from the patch (no self-crossing)
    message = operator_error(bpy.ops.popup.resimulate)
    assert "hinge" in message
    assert popup.popup.design == before


def test_paper_thickness_and_layer_offsets(fresh_scene, pictures, native):
    set_generate_settings(fresh_scene, *pictures, thickness=0.3)
    assert bpy.ops.popup.generate() == {"FINISHED"}
    root = next(o for o in fresh_scene.objects if o.popup.is_root)
    patches = list(patch_objects(root).values())
    for obj in patches:
        solid = obj.modifiers["Paper thickness"]
        assert solid.type == "SOLIDIFY" and solid.thickness == pytest.approx(0.0003)
        assert solid.material_offset == 1 and len(obj.material_slots) == 2  # the shell shows the back
    # In each flat state the patches stand apart (no two at one height), by
    # offsets far below the paper's size (under a millimetre).
    for frame in (fresh_scene.frame_start, fresh_scene.frame_end):
        fresh_scene.frame_set(frame)
        heights = sorted(o.modifiers["Layer offset"].strength for o in patches)
        assert len(set(np.round(np.abs(heights), 9))) == len(patches)
        assert max(np.abs(heights)) < 0.001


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


def test_an_example_design_with_every_kind_of_part(native, fresh_scene, tmp_path):
    """The paper's Figure 9 design (parallel and V-folds, a slide, extended
    patches, the tab), unpainted: plain role colours, exact bake, the loop-
    closing hinges and the slit staying where both their patches put them."""
    from popup_book import pipeline
    root_dir = pathlib.Path(__file__).resolve().parents[2]
    design = json.loads(native.simulate(native.read_design(str(root_dir / "blend_samples/designs/figure9.json"))))
    root = pipeline.build(fresh_scene, native, design, str(tmp_path), name="Figure 9")
    objects = patch_objects(root)
    assert len(objects) == len(design["patches"])
    roles = {p["role"] for p in design["patches"]}
    assert {"ground", "mechanism", "extended", "slide", "tab"} <= roles
    from popup_book import bake
    by_frame = bake.pull_by_frame(root, fresh_scene)
    assert max_pose_error(root, native, fresh_scene, by_frame[::3]) < 0.01
    hinges = {h["id"]: h for h in design["hinges"]}
    closing = [o for o in root.children_recursive if "popup_hinge_id" in o]
    slits = [o for o in root.children_recursive if o.name.startswith("Slit")]
    assert len(slits) == len(design["slits"]) == 1
    index = {p["id"]: k for k, p in enumerate(design["patches"])}
    fresh_scene.frame_set(14)
    poses = np.asarray(native.poses_at(root.popup.design, [pull_of(root)])[0]).reshape(-1, 4, 4)
    for empty in closing:
        hinge = hinges[empty["popup_hinge_id"]]
        start = np.array([*hinge["line"][0], 0.0, 1.0])
        for pid in hinge["patches"]:  # the same point, carried by either patch
            assert np.allclose(np.array(empty.matrix_world.translation) * 1000, (poses[index[pid]] @ start)[:3],
                               atol=0.01)
    for obj in objects.values():  # unpainted: a plain colour each side, still two-sided
        nodes = obj.material_slots[0].material.node_tree.nodes
        assert "Backfacing mix" in nodes and not any(n.bl_idname == "ShaderNodeTexImage" for n in nodes)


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
