"""The add-on's bpy-free core (addon/popup_book/core.py) under plain pytest:
the spanning tree the scene is built on, the hinge frames, windings, texture
coordinates, layer order and the messages that name Blender objects."""
import json
import sys

import numpy as np
import pytest

import core
from conftest import EXAMPLES, EXAMPLE_IDS, load


def shoelace(polygon):
    p = np.asarray(polygon, dtype=float)
    return 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])


def test_the_core_never_imports_blender():
    assert "bpy" not in sys.modules and "mathutils" not in sys.modules


@pytest.mark.parametrize("path", EXAMPLES, ids=EXAMPLE_IDS)
def test_spanning_tree_reaches_every_patch_once_over_hinges_and_glue(native, path):
    design = json.loads(native.validate_design(json.dumps(load(path))))
    parent, order, closing = core.spanning_tree(design)
    ids = sorted(p["id"] for p in design["patches"])
    assert sorted(order) == ids and sorted(parent) == ids
    position = {pid: k for k, pid in enumerate(order)}
    by_id = {p["id"]: p for p in design["patches"]}
    tree_hinges = set()
    for pid, (up, hinge) in parent.items():
        if up is None:
            assert by_id[pid]["body"] == 0 and by_id[pid]["glued_to"] is None  # the ground only
            continue
        assert position[up] < position[pid]  # parents are built first
        if hinge is None:  # glue: one of the two is glued onto the other
            assert by_id[pid]["glued_to"] == up or by_id[up]["glued_to"] == pid
        else:
            assert sorted(hinge["patches"]) == sorted([pid, up])
            tree_hinges.add(hinge["id"])
    assert sum(up is None for up, _ in parent.values()) == 1
    # Every hinge is a tree edge or closes a loop, never both.
    assert tree_hinges.isdisjoint(h["id"] for h in closing)
    assert len(tree_hinges) + len(closing) == len(design["hinges"])


def test_hinge_frame_is_right_handed_on_the_hinge():
    frame = core.hinge_frame(np.array([3.0, -2.0]), np.array([0.0, -5.0]))
    rotation = frame[:3, :3]
    assert np.allclose(rotation.T @ rotation, np.eye(3)) and np.isclose(np.linalg.det(rotation), 1.0)
    assert np.allclose(frame[:3, 0], [0, -1, 0])  # X along the hinge
    assert np.allclose(frame[:3, 2], [0, 0, 1])  # Z the page normal
    assert np.allclose(frame[:3, 3], [3, -2, 0])


def test_counter_clockwise_keeps_the_vertices_and_turns_the_winding():
    clockwise = [(0, 0), (0, 2), (3, 2), (3, 0)]
    assert shoelace(clockwise) < 0
    fixed = core.counter_clockwise(clockwise)
    assert shoelace(fixed) > 0 and sorted(map(tuple, fixed)) == sorted(clockwise)
    assert np.array_equal(core.counter_clockwise(fixed), fixed)


def test_uv_of_maps_the_texture_rectangle_onto_the_unit_square():
    entry = {"origin": [10.0, 50.0], "size": [40.0, 20.0]}  # top-left corner, y up
    corners = [(10.0, 50.0), (50.0, 50.0), (50.0, 30.0), (10.0, 30.0), (30.0, 40.0)]
    assert np.allclose(core.uv_of(corners, entry), [(0, 1), (1, 1), (1, 0), (0, 0), (0.5, 0.5)])


def test_texture_entries_by_patch_and_face():
    textures = [{"patch": 2, "face": "front", "path": "a"}, {"patch": None, "face": "front", "path": "page"}]
    found = core.texture_entries({"textures": textures})
    assert found[(2, "front")]["path"] == "a" and found[(None, "front")]["path"] == "page"
    assert core.texture_entries({}) == {}


def test_layers_follow_height_and_glued_patches_lie_above_their_hosts_when_level(native):
    design = json.loads(native.validate_design(json.dumps(load(EXAMPLES[EXAMPLE_IDS.index("ep_on_pm")]))))
    lifted = np.asarray(native.poses_at(json.dumps(design), [0.3])[0]).reshape(-1, 4, 4)
    ranks = core.layer_ranks(design, lifted)
    heights = {p["id"]: (lifted[k] @ np.r_[np.mean(p["polygon"], axis=0), 0.0, 1.0])[2]
               for k, p in enumerate(design["patches"])}
    for a in heights:
        for b in heights:
            if heights[a] < heights[b] - 1e-3:
                assert ranks[a] < ranks[b]
    # Flat, everything is level: the glue decides.
    poses = np.asarray(native.poses_at(json.dumps(design), [0.0])[0]).reshape(-1, 4, 4)
    ranks = core.layer_ranks(design, poses)
    assert sorted(ranks.values()) == list(range(len(design["patches"])))
    glued = [p for p in design["patches"] if p["glued_to"] is not None]
    assert glued
    for p in glued:
        assert ranks[p["id"]] > ranks[p["glued_to"]]


def test_collision_frames_and_pull_agree():
    by_frame = [(f, t) for f, t in zip(range(1, 11), np.linspace(0.0, 1.0, 10))]
    assert core.frames_of(by_frame, 0.0, 1.0) == "from frame 1 to 10"
    assert core.frames_of(by_frame, 0.5, 0.6) == "at frame 6"
    assert core.frames_of(by_frame, 0.12, 0.2) == "between frames 2 and 3"
    assert core.frames_of(by_frame[:5], 0.9, 1.0) == "beyond this Pull's range"


def test_messages_name_the_objects_the_user_sees():
    names = {3: "T4 of node 0", 6: "T3 of node 1"}
    report = {"collisions": [{"patches": [3, None], "first_t": 0.5, "last_t": 0.5},
                             {"patches": [3, 6], "first_t": 0.2, "last_t": 0.6}]}
    by_frame = [(f, t) for f, t in zip(range(1, 11), np.linspace(0.0, 1.0, 10))]
    assert core.collision_messages(names, report, by_frame) == [
        "'T4 of node 0' collides with the page between frames 5 and 6 (Pull 0.500)",
        "'T4 of node 0' collides with 'T3 of node 1' from frame 3 to 6 (Pull 0.200 to 0.600)"]
    message = "patch 3 (T4 of node 0): broken hinge 0 (to patch 6, from (1.00, 2.00))"
    assert core.named_by_object(message, names) == \
        "'T4 of node 0': broken hinge 0 (to 'T3 of node 1', from (1.00, 2.00))"
    assert core.named_by_object("patch 9 (T1 of node 4) is gone", names) == "patch 9 (T1 of node 4) is gone"


def test_range_warnings_say_which_flat_state_never_shows():
    assert core.range_warnings([(1, 0.0), (250, 1.0)]) == []
    warnings = core.range_warnings([(1, 0.3), (120, 0.47)])
    assert "flat source never shows" in warnings[0] and "(1)" in warnings[0]
    assert "only 0.47 on the last frame (120)" in warnings[1]
