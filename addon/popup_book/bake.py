"""Baking a pop-up's motion from its Pull, and re-simulating after edits.

Each hinged patch's rotation about its hinge (local X) is driven by the
root's Pull through a driver whose F-curve maps t (Pull) to the angle: its
keyframes (inserted in bulk) are the solver's closed-form kinematics at
every frame's Pull value, plus an even grid of t for scrubbing in between.
So keyframing or scrubbing Pull poses the mechanism, and at every frame the
pose is exact; Re-bake after Pull's F-curve changes refreshes the samples."""
import json

import bpy
import numpy as np

from . import scene as popup_scene

PULL_PATH = "popup.pull"
GRID = 129  # t samples between 0 and 1 besides the frames' own
LAYER_STEP_MM = 0.02  # between stacked layers, so the flat states do not z-fight
NEAR_FLAT = 0.02  # how far into the motion the stacking of a flat state is read


def pull_fcurve(root, create=False, frame_start=1, frame_end=250):
    """Pull's F-curve; when asked, a new one from 0 to 1 over the frame range,
    eased (first frame t = 0, last t = 1)."""
    anim = root.animation_data
    if anim and anim.action:
        fc = anim.action.fcurves.find(PULL_PATH)
        if fc is not None and len(fc.keyframe_points):
            return fc
    if not create:
        return None
    root.popup.pull = 0.0
    root.keyframe_insert(PULL_PATH, frame=frame_start)
    root.popup.pull = 1.0
    root.keyframe_insert(PULL_PATH, frame=frame_end)
    fc = root.animation_data.action.fcurves.find(PULL_PATH)
    for k in fc.keyframe_points:
        k.interpolation = "BEZIER"
        k.handle_left_type = k.handle_right_type = "AUTO_CLAMPED"
    fc.update()
    return fc


def pull_by_frame(root, scene):
    """[(frame, t)] over the scene's frame range, t clamped to 0..1."""
    fc = pull_fcurve(root, create=True, frame_start=scene.frame_start, frame_end=scene.frame_end)
    return [(f, min(1.0, max(0.0, fc.evaluate(f)))) for f in range(scene.frame_start, scene.frame_end + 1)]


def hinge_angles(root, design, ts, native):
    """{patch id: angle per t} for the patches hinged to their tree parent."""
    poses = np.asarray(native.poses_at(json.dumps(design), list(ts))).reshape(len(ts), -1, 4, 4)
    index = {p["id"]: k for k, p in enumerate(design["patches"])}
    angles = {}
    for pid, obj in popup_scene.patch_objects(root).items():
        parent_id = obj.parent.get("popup_patch_id") if obj.parent is not None else None
        if parent_id is None or obj["popup_glued"]:
            continue
        frame = popup_scene.flat_frame(obj)
        own, up = poses[:, index[pid]], poses[:, index[parent_id]]
        # The patch relative to its parent, in its own hinge frame: a turn about X.
        relative = np.linalg.inv(frame) @ np.linalg.inv(up) @ own @ frame
        angles[pid] = np.unwrap(np.arctan2(relative[:, 2, 1], relative[:, 1, 1]))
    return angles


def layer_offsets(design, native):
    """{patch id: (offset at t = 0, offset at t = 1)} along the patch's local
    normal (metres): in each flat state a patch lies above the ones under it
    there (the stacking changes between the states, and flipped patches
    face down at the end)."""
    start = popup_scene.layer_ranks(design, native, NEAR_FLAT)
    end = popup_scene.layer_ranks(design, native, 1.0 - NEAR_FLAT)
    final = np.asarray(native.poses_at(json.dumps(design), [1.0])[0]).reshape(-1, 4, 4)
    step = LAYER_STEP_MM * popup_scene.MM
    return {p["id"]: (start[p["id"]] * step, end[p["id"]] * step * np.sign(final[k][2, 2]))
            for k, p in enumerate(design["patches"])}


def _drive(obj, root, path, index, ts, values):
    """Drives obj.path[index] from Pull through an F-curve of (t, value) keys."""
    obj.driver_remove(path, index)
    fc = obj.driver_add(path, index)
    driver = fc.driver
    driver.type = "AVERAGE"
    var = driver.variables.new()
    var.name = "pull"
    var.type = "SINGLE_PROP"
    var.targets[0].id_type = "OBJECT"
    var.targets[0].id = root
    var.targets[0].data_path = PULL_PATH
    while fc.modifiers:
        fc.modifiers.remove(fc.modifiers[0])
    points = fc.keyframe_points
    points.add(len(ts))
    points.foreach_set("co", np.column_stack([ts, values]).astype(np.float32).ravel().tolist())
    points.foreach_set("interpolation", [1] * len(ts))  # LINEAR
    fc.extrapolation = "CONSTANT"
    fc.update()


def bake(root, scene, native):
    """Bakes every patch from Pull's F-curve; returns [(frame, t)]."""
    design = popup_scene.design_of(root)
    by_frame = pull_by_frame(root, scene)
    ts = np.unique(np.concatenate([[t for _, t in by_frame], np.linspace(0.0, 1.0, GRID)]))
    # Neighbours closer than a float32 key can tell apart would make one step.
    keep = np.concatenate([[True], np.diff(ts.astype(np.float32)) > 0])
    ts = ts[keep]
    angles = hinge_angles(root, design, ts, native)
    offsets = layer_offsets(design, native)
    for pid, obj in popup_scene.patch_objects(root).items():
        if pid in angles:
            _drive(obj, root, "rotation_euler", 0, ts, angles[pid])
        _drive(obj, root, 'modifiers["Layer offset"].strength', -1, [0.0, 1.0], offsets[pid])
    scene.frame_set(scene.frame_current)
    return by_frame


def revive_drivers():
    """Drivers that read Pull before the add-on registered it were marked
    invalid (a file opened first); they are valid now."""
    for obj in bpy.data.objects:
        if "popup_patch_id" in obj and obj.animation_data:
            for fc in obj.animation_data.drivers:
                fc.driver.is_valid = True
                fc.mute = False


def first_frame_at(by_frame, t):
    """The first frame whose Pull reaches t, or None."""
    return next((f for f, value in by_frame if value >= t - 1e-9), None)


def edited_outlines(root):
    """Patch outlines (flat layout, mm) read back from the meshes, undoing the
    object transforms: [{patch, polygon}] for the patches that changed."""
    design = popup_scene.design_of(root)
    stored = {p["id"]: np.asarray(p["polygon"], dtype=float) for p in design["patches"]}
    outlines = {o["patch"]: o for o in design.get("outlines", [])}
    for pid, obj in popup_scene.patch_objects(root).items():
        if obj.mode == "EDIT":
            obj.update_from_editmode()
        mesh = obj.data
        if not mesh.polygons:
            raise ValueError("patch '%s' has no face left: undo the edit" % obj.name)
        if len(mesh.polygons) > 1:
            raise ValueError("patch '%s' must stay one face (it has %d)" % (obj.name, len(mesh.polygons)))
        frame = popup_scene.flat_frame(obj)
        local = np.array([mesh.vertices[v].co for v in mesh.polygons[0].vertices]) / popup_scene.MM
        flat = (frame @ np.c_[local, np.ones(len(local))].T).T[:, :2]
        before = popup_scene.counter_clockwise(stored[pid])
        if len(before) != len(flat) or np.abs(popup_scene.counter_clockwise(flat) - before).max() > 1e-4:
            outlines[pid] = {"patch": pid, "polygon": popup_scene.counter_clockwise(flat).tolist()}
    return [outlines[k] for k in sorted(outlines)]


def collision_messages(root, report, by_frame):
    """The check report's collisions, by patch name and Pull frame."""
    names = {pid: obj.name for pid, obj in popup_scene.patch_objects(root).items()}
    messages = []
    for c in report["collisions"]:
        i, j = c["patches"]
        frame = first_frame_at(by_frame, c["first_t"])
        other = "the page" if j is None else "'%s'" % names.get(j, j)
        when = "at frame %d" % frame if frame is not None else "beyond this Pull's range"
        messages.append("'%s' collides with %s %s (t = %.3f to %.3f)"
                        % (names.get(i, i), other, when, c["first_t"], c["last_t"]))
    return messages


def check(root, scene, native):
    """What is wrong with the pop-up's mechanism, as messages (none: all good)."""
    report = json.loads(native.check(root.popup.design))
    problems = collision_messages(root, report, pull_by_frame(root, scene))
    problems += report["invariants"]["failures"]
    if report["degrees_of_freedom"] != 1:
        problems.append("%d degrees of freedom (one expected)" % report["degrees_of_freedom"])
    return problems


def resimulate(root, scene, native):
    """Reads the edited geometry back, rechecks the mechanism with the solver
    and re-bakes. Returns (collisions as messages, [(frame, t)]). A broken
    hinge or an invalid outline raises the solver's error (nothing changes)."""
    design = popup_scene.design_of(root)
    design["outlines"] = edited_outlines(root)
    for key in ("patches", "hinges", "slits", "motion"):
        design.pop(key, None)
    native.validate_design(json.dumps(design))  # a broken hinge or a bad outline stops here
    updated = json.loads(native.simulate(json.dumps(design)))
    report = json.loads(native.check(json.dumps(updated)))
    root.popup.design = json.dumps(updated)
    _refresh_uvs(root, updated)
    by_frame = bake(root, scene, native)
    return collision_messages(root, report, by_frame), by_frame


def _refresh_uvs(root, design):
    textures = popup_scene.texture_entries(design)
    for pid, obj in popup_scene.patch_objects(root).items():
        frame = popup_scene.flat_frame(obj)
        mesh = obj.data
        local = np.array([v.co for v in mesh.vertices]) / popup_scene.MM
        flat = (frame @ np.c_[local, np.ones(len(local))].T).T[:, :2]
        popup_scene.set_uvs(mesh, flat, textures.get((pid, "front")), textures.get((pid, "back")))
