"""Two-sided paper: front and back textures (or role colours before
painting) mixed by the Geometry node's Backfacing output, in one node group
every paper material shares. The materials differ only in their images and
colours, so EEVEE compiles their shader once (Material Preview used to
compile one per material, two materials per patch)."""
import bpy

SIDES_GROUP = "Pop-up paper sides"

ROLE_COLOURS = {
    "ground": (0.85, 0.82, 0.74),
    "mechanism": (0.92, 0.62, 0.25),
    "extended": (0.30, 0.58, 0.90),
    "slide": (0.62, 0.35, 0.82),
    "tab": (0.86, 0.22, 0.20),
}
PAGE_COLOUR = (0.93, 0.91, 0.86)


def back_colour(rgb):
    """A paler shade, so the back of an unpainted patch reads as its back."""
    return tuple(0.55 + 0.45 * c for c in rgb)


def _texture_node(nodes, image, uv_map, location):
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = image
    tex.interpolation = "Linear"
    tex.extension = "EXTEND"
    tex.location = location
    uv = nodes.new("ShaderNodeUVMap")
    uv.uv_map = uv_map
    uv.location = (location[0] - 220, location[1])
    nodes.id_data.links.new(uv.outputs["UV"], tex.inputs["Vector"])
    return tex


def _colour_source(nodes, image, uv_map, colour, location):
    """A node output giving the face's colour: its texture, or a plain RGB."""
    if image is not None:
        return _texture_node(nodes, image, uv_map, location).outputs["Color"]
    rgb = nodes.new("ShaderNodeRGB")
    rgb.outputs[0].default_value = (*colour, 1.0)
    rgb.location = location
    return rgb.outputs[0]


def _new_material(name):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    material.use_backface_culling = False
    nodes = material.node_tree.nodes
    bsdf = nodes.get("Principled BSDF")
    bsdf.inputs["Roughness"].default_value = 0.85
    bsdf.inputs["Specular"].default_value = 0.2
    return material, nodes, bsdf


def sides_group():
    """The shared node group: Front where the face is seen from its front
    (winding), Back where seen from behind."""
    group = bpy.data.node_groups.get(SIDES_GROUP)
    if group is not None:
        return group
    group = bpy.data.node_groups.new(SIDES_GROUP, "ShaderNodeTree")
    group.inputs.new("NodeSocketColor", "Front")
    group.inputs.new("NodeSocketColor", "Back")
    group.outputs.new("NodeSocketColor", "Color")
    nodes, links = group.nodes, group.links
    inputs, outputs = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    geometry = nodes.new("ShaderNodeNewGeometry")
    mix = nodes.new("ShaderNodeMixRGB")
    links.new(geometry.outputs["Backfacing"], mix.inputs["Fac"])
    links.new(inputs.outputs["Front"], mix.inputs["Color1"])
    links.new(inputs.outputs["Back"], mix.inputs["Color2"])
    links.new(mix.outputs["Color"], outputs.inputs["Color"])
    return group


def paper_material(name, front_image=None, back_image=None, front_colour=(1, 1, 1), back=None):
    """Front where the face is seen from its front (winding), back where seen from behind."""
    material, nodes, bsdf = _new_material(name)
    links = material.node_tree.links
    front_out = _colour_source(nodes, front_image, "front", front_colour, (-500, 300))
    back_out = _colour_source(nodes, back_image, "back", back or back_colour(front_colour), (-500, -50))
    sides = nodes.new("ShaderNodeGroup")
    sides.node_tree = sides_group()
    sides.name = "Backfacing mix"
    sides.location = (-200, 300)
    links.new(front_out, sides.inputs["Front"])
    links.new(back_out, sides.inputs["Back"])
    links.new(sides.outputs["Color"], bsdf.inputs["Base Color"])
    # Solid shading in Texture colour shows the active texture node: the front.
    for node in nodes:
        if node.bl_idname == "ShaderNodeTexImage" and node.image is front_image:
            nodes.active = node
    material.diffuse_color = (*front_colour, 1.0)
    return material


def back_material(name, back_image=None, colour=(1, 1, 1)):
    """The back alone, for the shell a Solidify modifier adds under the paper."""
    material, nodes, bsdf = _new_material(name)
    out = _colour_source(nodes, back_image, "back", colour, (-300, 300))
    material.node_tree.links.new(out, bsdf.inputs["Base Color"])
    material.diffuse_color = (*colour, 1.0)
    return material
