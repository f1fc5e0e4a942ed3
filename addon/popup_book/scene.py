"""Builds a pop-up in the scene from a design (no UI here).

One root Empty per pop-up carries the design and the Pull property. Every
patch is a mesh at true scale (metres; the design is in mm). Patches form a
spanning tree of the hinge graph rooted at the ground: a patch's origin lies
on the hinge to its parent and its local X runs along that hinge, so with
the constant offset from its parent kept in matrix_parent_inverse, its
matrix_basis is a pure rotation about local X: one channel per hinge. The
hinges that close the loops, and the slits, are shown as arrow empties."""
import json
import os

import bpy
import numpy as np
from mathutils import Matrix

from . import materials
from .core import counter_clockwise, hinge_frame, patch_frame, spanning_tree, texture_entries, uv_of

MM = 0.001  # metres per millimetre
PAGE_DROP_MM = 0.05  # the page lies just under the ground patch


def to_metres(matrix_mm):
    """A rigid transform in mm as a Blender Matrix in metres."""
    m = Matrix([list(row) for row in matrix_mm])
    m.translation = m.translation * MM
    return m


def load_image(path, images):
    """A texture image, packed into the .blend (loaded once per path)."""
    if path not in images:
        if not os.path.isfile(path):
            raise OSError("texture '%s' is missing" % path)
        image = bpy.data.images.load(path, check_existing=False)
        image.pack()
        images[path] = image
    return images[path]


def set_uvs(mesh, polygon_mm, front, back):
    """UV maps 'front' and 'back', per face corner, from the texture rectangles
    (a patch without textures maps its own bounding box)."""
    lo, hi = np.min(polygon_mm, axis=0), np.max(polygon_mm, axis=0)
    own = {"origin": [lo[0], hi[1]], "size": [max(hi[0] - lo[0], 1e-6), max(hi[1] - lo[1], 1e-6)]}
    corners = [polygon_mm[v] for v in mesh.polygons[0].vertices]
    for name, entry in (("front", front or own), ("back", back or own)):
        layer = mesh.uv_layers.get(name) or mesh.uv_layers.new(name=name)
        layer.data.foreach_set("uv", [c for uv in uv_of(corners, entry) for c in uv])


def _patch_mesh(name, polygon_mm, frame_mm):
    local = (np.linalg.inv(frame_mm) @ np.c_[polygon_mm, np.zeros(len(polygon_mm)), np.ones(len(polygon_mm))].T).T
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(v[:3] * MM) for v in local], [], [list(range(len(polygon_mm)))])
    mesh.update()
    return mesh


def _lock_to_hinge(obj):
    """Only the rotation about the hinge (local X) is free."""
    obj.lock_location = (True, True, True)
    obj.lock_rotation = (False, True, True)
    obj.lock_scale = (True, True, True)
    limit = obj.constraints.new("LIMIT_ROTATION")
    limit.name = "Hinge"
    limit.owner_space = "LOCAL"
    limit.use_limit_y = limit.use_limit_z = True
    limit.min_y = limit.max_y = limit.min_z = limit.max_z = 0.0


def _add_modifiers(obj, thickness_mm):
    # Its strength, driven by Pull, stacks the flat states (see bake.py).
    layer = obj.modifiers.new("Layer offset", "DISPLACE")
    layer.direction = "Z"
    layer.space = "LOCAL"
    layer.mid_level = 0.0
    layer.strength = 0.0
    if thickness_mm > 0:
        solid = obj.modifiers.new("Paper thickness", "SOLIDIFY")
        solid.thickness = thickness_mm * MM
        solid.offset = -1.0
        solid.material_offset = 1  # the shell under the paper shows the back


def patch_objects(root):
    """{patch id: object} of a pop-up."""
    return {o["popup_patch_id"]: o for o in root.children_recursive if "popup_patch_id" in o}


def find_root(obj):
    while obj is not None and not obj.popup.is_root:
        obj = obj.parent
    return obj


def scene_roots(scene):
    return [o for o in scene.objects if o.popup.is_root]


def build_popup(scene, design, design_dir, name="Pop-up", thickness_mm=0.0, collection=None):
    """Creates the pop-up's objects in a new collection; returns the root."""
    if collection is None:
        collection = bpy.data.collections.new(name)
        scene.collection.children.link(collection)
    root = bpy.data.objects.new(name, None)
    root.empty_display_type = "ARROWS"
    root.empty_display_size = 0.02
    root.popup.is_root = True
    root.popup.design = json.dumps(design)
    collection.objects.link(root)

    parent, order, closing = spanning_tree(design)
    by_id = {p["id"]: p for p in design["patches"]}
    textures = texture_entries(design)
    images = {}  # file -> image, each loaded once
    packed = {}  # texture path in the design -> image name, to write them out again

    def image(pid, face):
        entry = textures.get((pid, face))
        if entry is None:
            return None
        img = load_image(os.path.join(design_dir, entry["path"]), images)
        packed[entry["path"]] = img.name
        return img

    frames, objects = {}, {}
    for pid in order:
        patch = by_id[pid]
        parent_id, hinge = parent[pid]
        frame = patch_frame(patch, hinge)
        frames[pid] = frame
        polygon = counter_clockwise(patch["polygon"])  # the front faces +z: winding decides it
        name_ = patch["name"]
        mesh = _patch_mesh(name_, polygon, frame)
        set_uvs(mesh, polygon, textures.get((pid, "front")), textures.get((pid, "back")))
        colour = materials.ROLE_COLOURS.get(patch["role"], (0.8, 0.8, 0.8))
        front_image, back_image = image(pid, "front"), image(pid, "back")
        mesh.materials.append(materials.paper_material(name_, front_image, back_image, colour))
        if thickness_mm > 0:  # the Solidify shell under the paper shows the back
            mesh.materials.append(materials.back_material(name_ + " back", back_image, materials.back_colour(colour)))
        obj = bpy.data.objects.new(name_, mesh)
        obj["popup_patch_id"] = pid
        obj["popup_flat_frame"] = [float(v) for v in frame.ravel()]
        obj["popup_glued"] = hinge is None and parent_id is not None
        collection.objects.link(obj)
        obj.parent = root if parent_id is None else objects[parent_id]
        offset = frame if parent_id is None else np.linalg.inv(frames[parent_id]) @ frame
        obj.matrix_parent_inverse = to_metres(offset)
        obj.matrix_basis = Matrix.Identity(4)
        _lock_to_hinge(obj)
        _add_modifiers(obj, thickness_mm)
        objects[pid] = obj

    for hinge in closing:
        empty = _line_empty("Hinge %d (closes a loop)" % hinge["id"], hinge["line"], objects[hinge["patches"][0]],
                            collection)
        empty["popup_hinge_id"] = hinge["id"]
    for slit in design.get("slits", []):
        empty = _line_empty("Slit for %s" % by_id[slit["slide_patch"]]["name"], slit["line"], objects[slit["patch"]],
                            collection)

    page = _page_object(design, image, name + " page")
    collection.objects.link(page)
    page.parent = root
    root["popup_images"] = packed
    return root


def _line_empty(name, line, owner, collection):
    """An arrow empty along a line of the flat layout (mm), moving with `owner`."""
    a, b = np.asarray(line, dtype=float)
    empty = bpy.data.objects.new(name, None)
    empty.empty_display_type = "SINGLE_ARROW"
    empty.empty_display_size = float(np.linalg.norm(b - a)) * MM
    collection.objects.link(empty)
    empty.parent = owner
    # The arrow (local Z) along the line, from its first end.
    along = hinge_frame(a, b - a) @ np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)
    empty.matrix_parent_inverse = to_metres(np.linalg.inv(flat_frame(owner)) @ along)
    return empty


def _page_object(design, image, name):
    w, h = design["page"]["width"], design["page"]["height"]
    corners = np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]])
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([(x * MM, y * MM, -PAGE_DROP_MM * MM) for x, y in corners], [], [[0, 1, 2, 3]])
    entry = texture_entries(design).get((None, "front"))
    set_uvs(mesh, corners, entry, None)
    page_image = image(None, "front")
    mesh.materials.append(materials.paper_material(name, page_image, None, materials.PAGE_COLOUR,
                                                   back=materials.PAGE_COLOUR))
    if page_image is not None:
        # The painted page is transparent where nothing is painted: paper shows there.
        _page_over_paper(mesh.materials[0])
    obj = bpy.data.objects.new(name, mesh)
    obj["popup_page"] = True
    return obj


def _page_over_paper(material):
    nodes, links = material.node_tree.nodes, material.node_tree.links
    tex = next(n for n in nodes if n.bl_idname == "ShaderNodeTexImage")
    mix = nodes.new("ShaderNodeMixRGB")
    mix.location = (-350, 500)
    mix.inputs["Color1"].default_value = (*materials.PAGE_COLOUR, 1.0)
    links.new(tex.outputs["Alpha"], mix.inputs["Fac"])
    links.new(tex.outputs["Color"], mix.inputs["Color2"])
    links.new(mix.outputs["Color"], nodes["Backfacing mix"].inputs["Front"])


def remove_popup(root, keep_collection=False):
    """Deletes a pop-up's objects, their meshes and materials, and its collection if emptied."""
    objects = [root] + list(root.children_recursive)
    collections = {c for o in objects for c in o.users_collection}
    for obj in objects:
        data = obj.data
        bpy.data.objects.remove(obj)
        if data is not None and data.users == 0:
            mats = list(data.materials)
            bpy.data.meshes.remove(data)
            for m in mats:
                if m is not None and m.users == 0:
                    bpy.data.materials.remove(m)
    for c in () if keep_collection else collections:
        if c.name in bpy.data.collections and not c.objects and not c.children:
            bpy.data.collections.remove(c)


def hide_popup(root, hidden=True):
    """Hides a pop-up in the viewport and in renders (kept, unlike remove_popup)."""
    for obj in [root] + list(root.children_recursive):
        obj.hide_viewport = hidden
        obj.hide_render = hidden


def flat_frame(obj):
    return np.asarray(obj["popup_flat_frame"], dtype=float).reshape(4, 4)


def design_of(root):
    return json.loads(root.popup.design)

