"""How the tests look at a pop-up: an orthographic camera on the page's
normal under a white sky. Plain bpy (no pytest, no add-on), so that the
probe a plain Blender runs imports it too."""
import bpy


def orthographic_camera(scene, ortho_scale, location=(0.0, 0.0, 0.3)):
    """The scene's camera, orthographic, looking down -Z from `location`
    (metres); the world white."""
    camera = bpy.data.objects.new("test camera", bpy.data.cameras.new("test camera"))
    camera.data.type = "ORTHO"
    camera.data.ortho_scale = ortho_scale
    camera.location = location
    scene.collection.objects.link(camera)
    scene.camera = camera
    scene.world = bpy.data.worlds.new("white")
    scene.world.color = (1, 1, 1)
    return camera
