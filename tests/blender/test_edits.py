"""Checking and re-simulating an edited pop-up: Check Mechanism, a moved vertex that collides,
a broken hinge."""
import json

import bpy

from conftest import max_pose_error, operator_error, patch_objects


def test_check_mechanism(popup, native, fresh_scene):
    from popup_book import bake
    bpy.context.view_layer.objects.active = popup
    assert bpy.ops.popup.check() == {"FINISHED"}
    assert bake.check(popup, fresh_scene, native) == []
    _give_a_tooth_across_the_hinge(_patch_hinged_to_ground(popup, json.loads(popup.popup.design)))
    bake.resimulate(popup, fresh_scene, native)
    problems = bake.check(popup, fresh_scene, native)
    assert problems and all("collides" in p for p in problems)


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
