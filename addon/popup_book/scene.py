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
from collections import deque

import bpy
import numpy as np
from mathutils import Matrix

from . import materials

MM = 0.001  # metres per millimetre
PAGE_DROP_MM = 0.05  # the page lies just under the ground patch


def to_metres(matrix_mm):
    """A rigid transform in mm as a Blender Matrix in metres."""
    m = Matrix([list(row) for row in matrix_mm])
    m.translation = m.translation * MM
    return m


def hinge_frame(origin, direction):
    """Flat-layout frame (mm): origin on the hinge, X along it, Z the page normal."""
    x = np.array([direction[0], direction[1], 0.0])
    x /= np.linalg.norm(x)
    z = np.array([0.0, 0.0, 1.0])
    frame = np.eye(4)
    frame[:3, 0], frame[:3, 1], frame[:3, 2] = x, np.cross(z, x), z
    frame[:2, 3] = origin
    return frame


def spanning_tree(design):
    """Parents of the patches in a tree over hinges and glue, rooted at the
    ground body: {patch id: (parent id or None, hinge dict or None)}, the
    order to build them in (parents first) and the loop-closing hinges."""
    patches = {p["id"]: p for p in design["patches"]}
    edges = {pid: [] for pid in patches}
    for p in design["patches"]:
        if p.get("glued_to") is not None:
            edges[p["id"]].append((p["glued_to"], None))
            edges[p["glued_to"]].append((p["id"], None))
    for h in design["hinges"]:
        i, j = h["patches"]
        edges[i].append((j, h))
        edges[j].append((i, h))
    parent, order, used = {}, [], set()
    roots = [pid for pid, p in patches.items() if p["body"] == 0 and p.get("glued_to") is None]
    for start in roots + sorted(patches):  # any unreachable patch becomes a root of its own
        if start in parent:
            continue
        parent[start] = (None, None)
        queue = deque([start])
        while queue:
            current = queue.popleft()
            order.append(current)
            for other, hinge in edges[current]:
                if other not in parent:
                    parent[other] = (current, hinge)
                    if hinge is not None:
                        used.add(hinge["id"])
                    queue.append(other)
    closing = [h for h in design["hinges"] if h["id"] not in used]
    return parent, order, closing


def patch_frame(patch, hinge):
    if hinge is not None:
        a, b = np.asarray(hinge["line"], dtype=float)
        return hinge_frame(a, b - a)
    polygon = np.asarray(patch["polygon"], dtype=float)
    return hinge_frame(polygon[0], polygon[1] - polygon[0])


def patch_name(patch):
    role = patch["role"].capitalize()
    node = "" if patch["node"] is None else "N%d." % patch["node"]
    return "%s %sT%d #%d" % (role, node, patch["index"], patch["id"])


def counter_clockwise(polygon):
    p = np.asarray(polygon, dtype=float)
    area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
    return p if area > 0 else p[::-1]


def layer_ranks(design, native, t):
    """Stacking order of the patches near state t (lowest first), from their
    centroids' heights there; glued pieces above what they are glued to."""
    poses = np.asarray(native.poses_at(json.dumps(design), [t])[0]).reshape(-1, 4, 4)
    depth = {}
    by_id = {p["id"]: p for p in design["patches"]}

    def glue_depth(pid):
        if pid not in depth:
            g = by_id[pid].get("glued_to")
            depth[pid] = 0 if g is None else 1 + glue_depth(g)
        return depth[pid]

    keys = []
    for k, p in enumerate(design["patches"]):
        c = np.mean(np.asarray(p["polygon"], dtype=float), axis=0)
        height = (poses[k] @ np.array([c[0], c[1], 0.0, 1.0]))[2]
        keys.append((round(height, 4), glue_depth(p["id"]), p["id"]))
    order = sorted(range(len(keys)), key=lambda k: keys[k])
    return {design["patches"][k]["id"]: rank for rank, k in enumerate(order)}


def texture_entries(design):
    """{(patch id or None, 'front'|'back'): texture entry}."""
    return {(t["patch"], t["face"]): t for t in design.get("textures", [])}


def uv_of(points_mm, entry):
    """Texture coordinates of flat-layout points in a texture's rectangle."""
    (x0, y0), (w, h) = entry["origin"], entry["size"]
    return [((x - x0) / w, 1.0 - (y0 - y) / h) for x, y in points_mm]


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
        name_ = patch_name(patch)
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
        empty = _line_empty("Hinge #%d (closes %d-%d)" % (hinge["id"], *hinge["patches"]), hinge["line"],
                            objects[hinge["patches"][0]], collection)
        empty["popup_hinge_id"] = hinge["id"]
    for slit in design.get("slits", []):
        empty = _line_empty("Slit in #%d for #%d" % (slit["patch"], slit["slide_patch"]), slit["line"],
                            objects[slit["patch"]], collection)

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

