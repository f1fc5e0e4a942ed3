"""Fixtures for the add-on tests run inside Blender (see run.py): the add-on
enabled, a fresh empty scene around each test, a solved design shared by
the tests that only need a pop-up to build."""
import json
import pathlib
import shutil
import subprocess

import addon_utils
import bpy
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PICTURES = ROOT / "blend_samples" / "pictures"
# A small, quick search (fixed seed): one parallel mechanism and the tab.
SMALL = dict(max_mechanisms=1, max_extended=0, seed=7, ground_collision=True)


@pytest.fixture(scope="session", autouse=True)
def addon():
    addon_utils.enable("popup_book", default_set=True)
    import popup_book
    yield popup_book


@pytest.fixture(autouse=True)
def fresh_scene(addon):
    bpy.ops.wm.read_homefile(use_empty=True)
    if not hasattr(bpy.types.Scene, "popup"):  # a test disabled it
        addon_utils.enable("popup_book", default_set=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 24
    yield scene


@pytest.fixture(scope="session")
def native(addon):
    from popup_book import solver
    assert solver.module is not None, solver.problem
    return solver.module


@pytest.fixture(scope="session")
def pictures(tmp_path_factory):
    """Copies of a picture pair, in a folder of their own."""
    folder = tmp_path_factory.mktemp("pictures")
    for name in ("disk.png", "triangle.png"):
        shutil.copy(PICTURES / name, folder / name)
    return folder / "disk.png", folder / "triangle.png"


@pytest.fixture(scope="session")
def painted(native, pictures, tmp_path_factory):
    """A solved and painted design: (its folder, the design). Unrefined, so
    that the tests that edit its meshes start from the tree's convex patches
    (Generate, in the tests that press it, refines)."""
    from popup_book import pipeline
    folder = tmp_path_factory.mktemp("design")
    text = native.solve(str(pictures[0]), str(pictures[1]), alternatives=3, refine=False, **SMALL)
    return folder, pipeline.paint(native, text, str(folder), 60)


@pytest.fixture
def popup(painted, native, fresh_scene):
    """A pop-up built and baked from the shared design: its root."""
    from popup_book import pipeline
    folder, design = painted
    return pipeline.build(fresh_scene, native, design, str(folder), name="Pop-up test")


def set_generate_settings(scene, source, target, **options):
    settings = scene.popup
    settings.source, settings.target = str(source), str(target)
    for key, value in {**SMALL, **options}.items():
        setattr(settings, key, value)


# Pull is an ID custom property of the root, which a plain Blender evaluates.
PULL_PATH = '["popup_pull"]'


def pull_of(root):
    return root["popup_pull"]


def set_pull(root, value):
    """Pull set by hand, as the slider does: the drivers follow."""
    root["popup_pull"] = float(value)
    root.update_tag()
    bpy.context.view_layer.update()


def patch_objects(root):
    return {o["popup_patch_id"]: o for o in root.children_recursive if "popup_patch_id" in o}


def world_vertices_blender(obj):
    """The patch's mesh vertices in world space, mm (no modifiers)."""
    m = np.array(obj.matrix_world)
    local = np.array([v.co for v in obj.data.vertices])
    return (m @ np.c_[local, np.ones(len(local))].T).T[:, :3] * 1000.0


def world_vertices_design(obj, pose):
    """The same vertices placed by a solver pose (4x4, mm): flat layout, then the pose."""
    frame = np.asarray(obj["popup_flat_frame"]).reshape(4, 4)
    local = np.array([v.co for v in obj.data.vertices]) * 1000.0
    flat = (frame @ np.c_[local, np.ones(len(local))].T).T
    return (np.asarray(pose).reshape(4, 4) @ flat.T).T[:, :3]


def max_pose_error(root, native, scene, frames_and_ts):
    """Largest distance (mm) between the baked patch vertices and the solver's,
    over the given frames and their t."""
    design = json.loads(root.popup.design)
    index = {p["id"]: k for k, p in enumerate(design["patches"])}
    poses = native.poses_at(root.popup.design, [t for _, t in frames_and_ts])
    worst = 0.0
    for (frame, _), at_t in zip(frames_and_ts, poses):
        scene.frame_set(frame)
        for pid, obj in patch_objects(root).items():
            error = world_vertices_blender(obj) - world_vertices_design(obj, at_t[index[pid]])
            worst = max(worst, float(np.abs(error).max()))
    return worst


def ffprobe(path):
    """The first stream of a video, as ffprobe counts it."""
    done = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-show_entries",
                           "stream=codec_name,nb_read_frames,width,height", "-of", "json", str(path)],
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout)["streams"][0]


def operator_error(call):
    """Runs an operator that must fail; returns the report it failed with."""
    with pytest.raises(RuntimeError) as failure:
        call()
    message = str(failure.value)
    assert "Traceback" not in message
    return message
