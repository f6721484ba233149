"""Bakes a small scene with the add-on and renders one baked frame with Workbench:

    blender -b --factory-startup --python blender/examples/render_baked_frame.py -- OUT.png [FRAME]

(the add-on must be installed or BLENDER_USER_SCRIPTS point to a folder whose addons/ holds
it; the library is found as the add-on finds it). Scene: two soft cubes of different
stiffness and a tetrahedralised sphere fall onto a plane that slides along +x.
"""

import sys

import addon_utils
import bpy

argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
out = argv[0] if argv else "/tmp/smoothcontact_frame.png"
frame = int(argv[1]) if len(argv) > 1 else 60

assert addon_utils.enable("smoothcontact_blender", default_set=True) is not None
for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj)
scene = bpy.context.scene
scene.frame_start, scene.frame_end = 1, 72
scene.render.fps = 24
scene.smoothcontact.substeps = 2

bpy.ops.mesh.primitive_grid_add(x_subdivisions=12, y_subdivisions=12, size=1.6)
ground = bpy.context.active_object
ground.smoothcontact.kind = "KINEMATIC"
ground.keyframe_insert("location", index=0, frame=24)
ground.location.x = 0.15
ground.keyframe_insert("location", index=0, frame=60)


def solid(obj, stiffness, resolution, colour):
    s = obj.smoothcontact
    s.kind, s.youngs_modulus, s.resolution, s.friction = "SOLID", stiffness, resolution, 0.5
    obj.color = colour


bpy.ops.mesh.primitive_cube_add(size=0.3, location=(-0.35, 0.0, 0.3))
solid(bpy.context.active_object, 2e4, 5, (0.85, 0.35, 0.25, 1.0))
bpy.ops.mesh.primitive_cube_add(size=0.3, location=(0.1, 0.1, 0.25), rotation=(0.3, 0.2, 0.5))
solid(bpy.context.active_object, 2e5, 5, (0.3, 0.55, 0.85, 1.0))
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.15, location=(0.45, -0.2, 0.35), segments=24, ring_count=12)
bpy.ops.object.shade_smooth()
solid(bpy.context.active_object, 5e4, 8, (0.4, 0.75, 0.35, 1.0))

result = bpy.ops.smoothcontact.bake()
assert result == {"FINISHED"}, result

bpy.ops.object.camera_add(location=(1.9, -2.1, 1.25), rotation=(1.2, 0.0, 0.74))
scene.camera = bpy.context.active_object
scene.render.engine = "BLENDER_WORKBENCH"
scene.display.shading.color_type = "OBJECT"
scene.display.shading.show_shadows = True
scene.display.shading.show_cavity = True
scene.render.resolution_x, scene.render.resolution_y = 960, 540
scene.frame_set(frame)
scene.render.filepath = out
bpy.ops.render.render(write_still=True)
print("rendered frame %d to %s" % (frame, out))
