"""Renders Blender's world (an equirectangular environment texture) through a perspective
camera at the origin with Cycles, for checking mirrorball's `blender` convention against
Blender itself (tests/conventions.rs).

    blender -b --factory-startup -P blender_world.py -- ENV.exr OUT.exr DX DY DZ [W H FOV]

(DX, DY, DZ) is the view direction in mirrorball's world (Y up). Blender's Z-up world is
taken as its glTF exporter turns it Y-up, so mirrorball's (x, y, z) is Blender's (x, -z, y).
The camera's up is mirrorball's +Y (Blender's +Z) and FOV the vertical angle in degrees. Each
pixel is sampled about its centre (a box filter a hundredth of a pixel wide, 16 samples), to
compare with mirrorball's one sample a pixel.
"""
import math
import sys

import bpy
from mathutils import Vector

argv = sys.argv[sys.argv.index("--") + 1 :]
env, out = argv[0], argv[1]
d = Vector((float(argv[2]), float(argv[3]), float(argv[4])))
w, h = (int(argv[5]), int(argv[6])) if len(argv) > 6 else (128, 96)
fov = float(argv[7]) if len(argv) > 7 else 60.0

scene = bpy.context.scene
for o in list(scene.objects):
    bpy.data.objects.remove(o, do_unlink=True)
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 16
scene.cycles.use_denoising = False
scene.cycles.filter_width = 0.01
scene.render.resolution_x, scene.render.resolution_y = w, h
scene.render.resolution_percentage = 100
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_depth = "32"
scene.view_settings.view_transform = "Standard"

world = bpy.data.worlds.new("mirrorball") if scene.world is None else scene.world
scene.world = world
world.use_nodes = True
nodes, links = world.node_tree.nodes, world.node_tree.links
nodes.clear()
tex = nodes.new("ShaderNodeTexEnvironment")
tex.image = bpy.data.images.load(env)
tex.image.colorspace_settings.name = "Non-Color"
tex.interpolation = "Linear"
tex.projection = "EQUIRECTANGULAR"
bg = nodes.new("ShaderNodeBackground")
bg.inputs["Strength"].default_value = 1.0
outn = nodes.new("ShaderNodeOutputWorld")
links.new(tex.outputs["Color"], bg.inputs["Color"])
links.new(bg.outputs["Background"], outn.inputs["Surface"])

cam_data = bpy.data.cameras.new("camera")
cam_data.sensor_fit = "VERTICAL"
cam_data.angle_y = math.radians(fov)
cam = bpy.data.objects.new("camera", cam_data)
scene.collection.objects.link(cam)
scene.camera = cam
look = Vector((d.x, -d.z, d.y)).normalized()  # mirrorball (x, y, z) -> Blender (x, -z, y)
cam.location = (0.0, 0.0, 0.0)
cam.rotation_mode = "QUATERNION"
cam.rotation_quaternion = look.to_track_quat("-Z", "Y")
scene.render.filepath = out
bpy.ops.render.render(write_still=True)
