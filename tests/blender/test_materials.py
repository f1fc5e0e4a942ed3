"""The paper's two faces in a render: textured front and back, and the painted source picture
in the flat state."""
import json

import bpy
import numpy as np
import pytest

from conftest import patch_objects, set_pull, world_vertices_blender
from top_view import orthographic_camera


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
    camera = orthographic_camera(fresh_scene, 0.03)  # well inside the patch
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
    orthographic_camera(fresh_scene, 0.04)
    from popup_book import render
    render.configure(fresh_scene, "CYCLES", (32, 32), 4)
    fresh_scene.frame_set(1)
    r, g, b = _render_pixels(fresh_scene, tmp_path / "flat.png")[:, :3].mean(axis=0)
    assert r > 1.5 * b and r > g  # the disk's orange-red
