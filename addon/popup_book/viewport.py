"""Showing a new pop-up in the 3D View: every 3D View of the open screens
framed on it, and Blender's untouched startup cube (a 2 m cube around a
0.2 m pop-up) hidden."""
import math

import numpy as np
from mathutils import Vector

# The 3D View's lens sees about a 72 mm sensor's worth across its wider
# side; half that leaves room for a narrow view (the sidebar open).
VIEW_SENSOR_MM = 36.0


def view_3d_spaces(screens):
    """The 3D View spaces of the given screens."""
    return [space for screen in screens for area in screen.areas if area.type == "VIEW_3D"
            for space in area.spaces if space.type == "VIEW_3D"]


def frame_box(spaces, lo, hi):
    """Aims every 3D View at the box (world metres) so that all of it shows,
    keeping each view's direction; clipping brought in to the box's size."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    centre = Vector(((lo + hi) / 2).tolist())
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.005)
    for space in spaces:
        view = space.region_3d
        half_angle = math.atan(VIEW_SENSOR_MM / 2 / space.lens)
        view.view_location = centre
        view.view_distance = radius / math.sin(half_angle)
        space.clip_start = min(space.clip_start, radius / 100)
        for quad in space.region_quadviews:
            quad.view_location = centre


def is_startup_cube(obj):
    """Blender's default cube, as the startup file makes it and untouched."""
    if obj.type != "MESH" or obj.name != "Cube" or obj.data.name != "Cube" or obj.modifiers or obj.parent:
        return False
    mesh = obj.data
    corners = np.array([v.co for v in mesh.vertices])
    return (len(mesh.vertices) == 8 and len(mesh.polygons) == 6 and np.allclose(np.abs(corners), 1.0)
            and np.allclose(np.array(obj.matrix_world), np.eye(4)))


def hide_startup_cube(scene):
    """Hides the untouched startup cube (viewport and render); returns it, or None."""
    cube = scene.objects.get("Cube")
    if cube is None or not is_startup_cube(cube) or cube.hide_render:
        return None
    cube.hide_set(True)
    cube.hide_render = True
    return cube
