"""The add-on inside Blender: enabling, Generate, the scene it builds, the
bake, the materials, re-bake and re-simulate, the preview, bad inputs,
saving and reopening."""
import json
import os
import pathlib
import shutil
import subprocess

import addon_utils
import bpy
import numpy as np
import pytest

from conftest import (PICTURES, max_pose_error, operator_error, patch_objects, set_generate_settings,
                      world_vertices_blender)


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
    assert root.popup.pull == pytest.approx(0.0)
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
    fc = popup.animation_data.action.fcurves.find("popup.pull")
    popup.animation_data.action.fcurves.remove(fc)
    for frame, k in enumerate(picked, start=1):
        popup.popup.pull = motion_t[k]
        popup.keyframe_insert("popup.pull", frame=frame)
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
    popup.popup.pull = 0.3711
    bpy.context.view_layer.update()
    assert max_pose_error(popup, native, fresh_scene, [(fresh_scene.frame_current, 0.3711)]) < 0.05
    popup.popup.pull = 0.9
    bpy.context.view_layer.update()
    assert max_pose_error(popup, native, fresh_scene, [(fresh_scene.frame_current, 0.9)]) < 0.05


def test_rebake_follows_an_edited_pull_curve(popup, native, fresh_scene):
    from popup_book import bake
    fc = popup.animation_data.action.fcurves.find("popup.pull")
    popup.animation_data.action.fcurves.remove(fc)
    # A hold, a reversal and an overshoot beyond 1 (clamped).
    for frame, value in ((1, 0.0), (8, 0.63), (12, 0.63), (16, 0.21), (24, 1.2)):
        popup.popup.pull = min(value, 1.0)
        popup.keyframe_insert("popup.pull", frame=frame)
    fc = popup.animation_data.action.fcurves.find("popup.pull")
    fc.keyframe_points[-1].co.y = 1.2  # animators can key past the range: the curve goes there
    fc.update()
    assert bpy.ops.popup.bake() == {"FINISHED"}
    by_frame = bake.pull_by_frame(popup, fresh_scene)
    assert by_frame[-1][1] == 1.0 and by_frame[10][1] == pytest.approx(0.63)
    assert max_pose_error(popup, native, fresh_scene, by_frame) < 0.01
