"""Baking a pop-up's motion from its Pull, and re-simulating after edits.

Pull is an ID custom property of the root (`root["popup_pull"]`), not an
add-on property, so that a plain Blender (a render-farm worker, a
colleague without the add-on) evaluates the drivers and plays the motion.
Each hinged patch's rotation about its hinge (local X) is driven by Pull
through a driver whose F-curve maps t (Pull) to the angle: its keyframes
(inserted in bulk) are the solver's closed-form kinematics at every frame's
Pull value, plus an even grid of t for scrubbing in between. So keyframing
or scrubbing Pull poses the mechanism, and at every frame the pose is
exact; Re-bake after Pull's F-curve changes refreshes the samples."""
import json

import bpy
import numpy as np

from . import core, scene as popup_scene

PULL = "popup_pull"
PULL_PATH = '["%s"]' % PULL
OLD_PULL_PATH = "popup.pull"  # files made before Pull became a custom property
FRAME_RANGE = "popup_frame_range"  # the frame range Pull was last baked over
GRID = 129  # t samples between 0 and 1 besides the frames' own
LAYER_STEP_MM = 0.02  # between stacked layers, so the flat states do not z-fight
NEAR_FLAT = 0.02  # how far into the motion the stacking of a flat state is read
FLAT_TOLERANCE_MM = 0.01  # how far a vertex may lie off its paper's plane


def add_pull(root, value=0.0):
    """Gives the root its Pull property, 0..1, with a tooltip."""
    root[PULL] = float(value)
    root.id_properties_ui(PULL).update(min=0.0, max=1.0, soft_min=0.0, soft_max=1.0, default=0.0,
                                       description="How far the tab is pulled: 0 flat source, 1 flat target")


def set_pull(root, value):
    """Sets Pull and has the drivers that read it evaluated again."""
    root[PULL] = float(value)
    root.update_tag()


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
    set_pull(root, 0.0)
    root.keyframe_insert(PULL_PATH, frame=frame_start)
    set_pull(root, 1.0)
    root.keyframe_insert(PULL_PATH, frame=frame_end)
    fc = root.animation_data.action.fcurves.find(PULL_PATH)
    for k in fc.keyframe_points:
        k.interpolation = "BEZIER"
        k.handle_left_type = k.handle_right_type = "AUTO_CLAMPED"
    fc.update()
    root[FRAME_RANGE] = [frame_start, frame_end]
    return fc


def fit_pull_to_frame_range(root, scene):
    """When the scene's frame range changed since the last bake and Pull's
    keys still span the old one (the animator has not retimed them), moves
    the keys (and handles) to the new range, keeping the curve's shape;
    returns a note saying so, or None."""
    old = tuple(root[FRAME_RANGE]) if FRAME_RANGE in root else None
    new = (scene.frame_start, scene.frame_end)
    fc = pull_fcurve(root)
    root[FRAME_RANGE] = list(new)
    if fc is None or old is None or old == new or old[1] <= old[0]:
        return None
    keys = [k.co.x for k in fc.keyframe_points]
    if abs(min(keys) - old[0]) > 1e-6 or abs(max(keys) - old[1]) > 1e-6:
        return None
    scale = (new[1] - new[0]) / (old[1] - old[0])

    def moved(x):
        return new[0] + (x - old[0]) * scale

    for k in fc.keyframe_points:
        k.co.x, k.handle_left.x, k.handle_right.x = moved(k.co.x), moved(k.handle_left.x), moved(k.handle_right.x)
    fc.update()
    return "fitted Pull's keys from frames %d-%d to %d-%d" % (old[0], old[1], new[0], new[1])


def pull_by_frame(root, scene):
    """[(frame, t)] over the scene's frame range, t clamped to 0..1."""
    fc = pull_fcurve(root, create=True, frame_start=scene.frame_start, frame_end=scene.frame_end)
    return [(f, min(1.0, max(0.0, fc.evaluate(f)))) for f in range(scene.frame_start, scene.frame_end + 1)]


def hinge_angles(root, design, ts, solved):
    """{patch id: angle per t} for the patches hinged to their tree parent
    (`solved`: the native Design)."""
    poses = solved.poses_at(list(ts))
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


def layer_offsets(design, solved):
    """{patch id: (offset at t = 0, offset at t = 1)} along the patch's local
    normal (metres): in each flat state a patch lies above the ones under it
    there (the stacking changes between the states, and flipped patches
    face down at the end)."""
    near_start, near_end, final = solved.poses_at([NEAR_FLAT, 1.0 - NEAR_FLAT, 1.0])
    start, end = core.layer_ranks(design, near_start), core.layer_ranks(design, near_end)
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
    """Bakes every patch from Pull's F-curve, its keys first fitted to a
    changed frame range; returns ([(frame, t)], notes for the user)."""
    design = popup_scene.design_of(root)
    solved = native.Design(root.popup.design)  # read once for every pose below
    fitted = fit_pull_to_frame_range(root, scene)
    by_frame = pull_by_frame(root, scene)
    ts = np.unique(np.concatenate([[t for _, t in by_frame], np.linspace(0.0, 1.0, GRID)]))
    # Neighbours closer than a float32 key can tell apart would make one step.
    keep = np.concatenate([[True], np.diff(ts.astype(np.float32)) > 0])
    ts = ts[keep]
    angles = hinge_angles(root, design, ts, solved)
    offsets = layer_offsets(design, solved)
    for pid, obj in popup_scene.patch_objects(root).items():
        if pid in angles:
            _drive(obj, root, "rotation_euler", 0, ts, angles[pid])
        _drive(obj, root, 'modifiers["Layer offset"].strength', -1, [0.0, 1.0], offsets[pid])
    scene.frame_set(scene.frame_current)
    return by_frame, ([fitted] if fitted else []) + core.range_warnings(by_frame)


def upgrade_old_pull():
    """Files made when Pull was the add-on's property: their keys and drivers
    move to the custom property, which a plain Blender evaluates."""
    for obj in bpy.data.objects:
        anim = obj.animation_data
        if obj.get("popup") is not None and obj["popup"].get("is_root") and PULL not in obj:
            add_pull(obj, obj["popup"].get("pull", 0.0))
        if anim and anim.action:
            fc = anim.action.fcurves.find(OLD_PULL_PATH)
            if fc is not None:
                fc.data_path = PULL_PATH
        for fc in anim.drivers if anim else ():
            for var in fc.driver.variables:
                if var.targets[0].data_path == OLD_PULL_PATH:
                    var.targets[0].data_path = PULL_PATH
                    fc.driver.is_valid = True


def first_frame_at(by_frame, t):
    """The first frame whose Pull reaches t, or None."""
    return next((f for f, value in by_frame if value >= t - 1e-9), None)


def moved_off_their_hinges(root):
    """Patches turned or moved as whole objects in ways the mechanism cannot
    follow, as messages: a glued patch has no hinge of its own, and a patch
    only turns about its hinge (its X rotation, which Pull drives)."""
    problems = []
    for obj in popup_scene.patch_objects(root).values():
        basis = obj.matrix_basis
        if obj["popup_glued"]:
            off = max(abs(v) for row in (basis - basis.Identity(4)) for v in row)
            if off > 1e-6:
                problems.append("'%s' is glued flat onto '%s' and cannot turn or move on its own: undo the "
                                "transform, or edit its outline in Edit Mode" % (obj.name, obj.parent.name))
        elif any(abs(v) > 1e-6 for v in (*obj.location, obj.rotation_euler[1], obj.rotation_euler[2])) or \
                any(abs(v - 1.0) > 1e-6 for v in obj.scale):
            problems.append("'%s' turns only about its hinge, as Pull drives it: undo the transform, or edit "
                            "its outline in Edit Mode" % obj.name)
    return problems


def edited_outlines(root):
    """Patch outlines (flat layout, mm) read back from the meshes, undoing the
    object transforms: [{patch, polygon}] for the patches that changed. A
    patch that is no longer one flat face is refused, by name."""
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
        off_plane = np.abs(local[:, 2])
        if off_plane.max() > FLAT_TOLERANCE_MM:
            raise ValueError("patch '%s' is paper and must stay flat: vertex %d lies %.1f mm off its plane "
                             "(move it back, or scale the vertices to 0 along the patch's Z in Edit Mode)"
                             % (obj.name, mesh.polygons[0].vertices[int(off_plane.argmax())], off_plane.max()))
        flat = (frame @ np.c_[local, np.ones(len(local))].T).T[:, :2]
        before = core.counter_clockwise(stored[pid])
        if len(before) != len(flat) or np.abs(core.counter_clockwise(flat) - before).max() > 1e-4:
            outlines[pid] = {"patch": pid, "polygon": core.counter_clockwise(flat).tolist()}
    return [outlines[k] for k in sorted(outlines)]


def object_names(root):
    """{patch id: the name of its object}, as messages name patches."""
    return {pid: obj.name for pid, obj in popup_scene.patch_objects(root).items()}


def check(root, scene, native):
    """What is wrong with the pop-up's mechanism, as messages (none: all good)."""
    report = json.loads(native.check(root.popup.design))
    problems = moved_off_their_hinges(root)
    names = object_names(root)
    problems += core.collision_messages(names, report, pull_by_frame(root, scene))
    problems += [core.named_by_object(f, names) for f in report["invariants"]["failures"]]
    if report["degrees_of_freedom"] != 1:
        problems.append("%d degrees of freedom (one expected)" % report["degrees_of_freedom"])
    return problems


def resimulate(root, scene, native):
    """Reads the edited geometry back, rechecks the mechanism with the solver
    and re-bakes. Returns (collisions and bake notes as messages,
    [(frame, t)]). A patch moved off its hinge, a broken hinge or an invalid
    outline raises, naming the objects (nothing changes)."""
    moved = moved_off_their_hinges(root)
    if moved:
        raise ValueError("; ".join(moved))
    design = popup_scene.design_of(root)
    design["outlines"] = edited_outlines(root)
    for key in ("patches", "hinges", "slits", "motion"):
        design.pop(key, None)
    try:
        native.validate_design(json.dumps(design))  # a broken hinge or a bad outline stops here
    except native.PopupError as error:
        raise ValueError(core.named_by_object(str(error), object_names(root))) from None
    updated = json.loads(native.simulate(json.dumps(design)))
    report = json.loads(native.check(json.dumps(updated)))
    root.popup.design = json.dumps(updated)
    _refresh_uvs(root, updated)
    by_frame, notes = bake(root, scene, native)
    return core.collision_messages(object_names(root), report, by_frame), notes, by_frame


def _refresh_uvs(root, design):
    textures = core.texture_entries(design)
    for pid, obj in popup_scene.patch_objects(root).items():
        frame = popup_scene.flat_frame(obj)
        mesh = obj.data
        local = np.array([v.co for v in mesh.vertices]) / popup_scene.MM
        flat = (frame @ np.c_[local, np.ones(len(local))].T).T[:, :2]
        popup_scene.set_uvs(mesh, flat, textures.get((pid, "front")), textures.get((pid, "back")))
