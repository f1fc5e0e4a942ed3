"""The scene Generate builds: one object per patch, the hierarchy on the hinges, hand rotation
about a hinge only, paper thickness, every kind of part, and keeping or rebuilding pop-ups."""
import json
import pathlib

import bpy
import numpy as np
import pytest

from conftest import max_pose_error, patch_objects, pull_of, set_generate_settings


def test_generate_builds_one_object_per_patch(fresh_scene, pictures):
    set_generate_settings(fresh_scene, *pictures)
    assert bpy.ops.popup.generate() == {"FINISHED"}
    roots = [o for o in fresh_scene.objects if o.popup.is_root]
    assert len(roots) == 1
    root = roots[0]
    design = json.loads(root.popup.design)
    objects = patch_objects(root)
    assert sorted(objects) == sorted(p["id"] for p in design["patches"])
    # Only patch objects carry the id, and each is named as the solver's messages name it: by its node.
    assert sum("popup_patch_id" in o for o in fresh_scene.objects) == len(design["patches"])
    for patch in design["patches"]:
        obj = objects[patch["id"]]
        assert obj.type == "MESH" and obj.name == patch["name"]
        if patch["role"] != "ground":
            assert ("node %d" % patch["node"] if patch["node"] is not None else "pull-tab") in obj.name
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
    assert design["patterns"]["target"]["bounds"] == alternatives[1]["target_bounds"]  # where its picture lies
    assert root.popup.alternative == 1
    # The rebuilt design names itself and lists the rest of the ranking, the best first, as its alternatives.
    assert design["solve"]["configuration"] == alternatives[1]["configuration"]
    assert [a["linkage_tree"] for a in design["alternatives"]] == [
        a["linkage_tree"] for k, a in enumerate(alternatives) if k != 1]
    assert sorted(patch_objects(root)) == sorted(p["id"] for p in design["patches"])
    assert len([o for o in fresh_scene.objects if o.popup.is_root]) == 1
    assert max_pose_error(root, native, fresh_scene, [(1, 0.0), (24, 1.0)]) < 0.01
    # And back to the best.
    assert bpy.ops.popup.pick_alternative(number=1) == {"FINISHED"}
    assert json.loads(bpy.data.objects[name].popup.design)["linkage_tree"] == alternatives[0]["linkage_tree"]


def test_going_back_to_the_best_design_keeps_its_refined_outlines(native):
    """A refined design rebuilt as its second ranked design and back is the
    design it was: its own cut outlines and the rest of the ranking."""
    from popup_book import pipeline
    sample = pathlib.Path(__file__).resolve().parents[2] / "blend_samples" / "disk_to_triangle" / "design.json"
    design = json.loads(sample.read_text())
    assert design.get("outlines")
    ranked = pipeline.alternatives_of(design, native)
    second = pipeline.alternative_design(design, ranked[1], native, ranked)
    assert second["outlines"] == design["alternatives"][0]["outlines"]
    # The refinement report names the best's patches: an alternative with
    # fewer would not even read with it.
    assert design.get("refinement") and "refinement" not in second
    back = pipeline.alternative_design(second, ranked[0], native, ranked)
    assert back["linkage_tree"] == design["linkage_tree"] and back["outlines"] == design["outlines"]
    assert back["refinement"] == design["refinement"]
    assert back["solve"]["configuration"] == design["solve"]["configuration"]
    assert [a["linkage_tree"] for a in back["alternatives"]] == [a["linkage_tree"] for a in design["alternatives"]]


def test_each_ranked_design_is_built_where_its_target_picture_lies(native, tmp_path):
    """The search may place each ranked design's target picture elsewhere:
    building one puts its picture where it lies (the picture's own file
    still), going back restores the best's, and building the third from the
    second takes the third's placement, not the second's."""
    from popup_book import pipeline
    sample = pathlib.Path(__file__).resolve().parents[2] / "blend_samples" / "disk_to_triangle" / "design.json"
    design = json.loads(sample.read_text())
    assert len(design["alternatives"]) >= 2
    target = design["patterns"]["target"]["bounds"]
    moved = [target[0] + 6, target[1] - 6, target[2] + 6, target[3] - 6]
    design["alternatives"][0]["target_bounds"] = moved
    for alternative in design["alternatives"][1:]:
        alternative.pop("target_bounds", None)  # the best's
    ranked = pipeline.alternatives_of(design, native)
    assert [r["target_bounds"] for r in ranked] == [target, moved] + [target] * (len(ranked) - 2)
    second = pipeline.alternative_design(design, ranked[1], native, ranked)
    assert second["patterns"]["target"] == dict(design["patterns"]["target"], bounds=moved)
    assert second["patterns"]["source"] == design["patterns"]["source"]
    assert pipeline.alternative_design(second, ranked[0], native, ranked)["patterns"] == design["patterns"]
    assert pipeline.alternative_design(second, ranked[2], native, ranked)["patterns"] == design["patterns"]
    # As the file keeps it: the rebuilt design's alternatives say where theirs lie.
    path = tmp_path / "second.json"
    path.write_text(json.dumps(second))
    kept = json.loads(native.read_design(str(path)))
    assert [a.get("target_bounds") for a in kept["alternatives"]] == [target] * (len(ranked) - 1)


def test_the_panel_says_where_the_target_picture_moved():
    from popup_book import pipeline
    assert pipeline.picture_shift_text([-89.0, -101.0, 101.0, 89.0]) == "6 mm right, 6 mm down"
    assert pipeline.picture_shift_text([-95.0, -91.5, 95.0, 98.5]) == "3.5 mm up"
    assert pipeline.picture_shift_text([-95.0, -95.0, 95.0, 95.0]) == ""
    assert pipeline.picture_shift_text(None) == ""
