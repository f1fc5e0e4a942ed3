"""Pull and the baked motion: the default curve, the bake against the solver, scrubbing,
re-baking an edited curve, and saving and reopening without the pictures."""
import json
import pathlib
import shutil

import bpy
import numpy as np
import pytest

from conftest import (PULL_PATH, max_pose_error, patch_objects, pull_of, set_generate_settings, set_pull,
                      world_vertices_blender)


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
