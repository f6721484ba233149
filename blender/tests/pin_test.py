"""Headless test of pinning and of animated SOLID transforms (run by tests/blender.rs): a
soft 0.2 m cube hangs from its 4 top corners (vertex group "top", the object's pin group)
while its object slides 0.1 m along +x over frames 1..12; 24 frames at 24 fps, 2 substeps.
Last line on success: SC_PIN_TEST_OK."""

import math
from array import array

import addon_utils
import bpy
import mathutils

SIZE, SLIDE, END = 0.2, 0.1, 24


def check(ok, what, value, bound):
    print("%s %-58s %.6g (bound %s)" % ("ok  " if ok else "FAIL", what, value, bound))
    if not ok:
        raise AssertionError("%s: %r, bound %s" % (what, value, bound))


def world_vertices(obj, frame):
    bpy.context.scene.frame_set(frame)
    ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = ev.to_mesh()
    co = array("f", bytes(12 * len(mesh.vertices)))
    mesh.vertices.foreach_get("co", co)
    m = ev.matrix_world.copy()
    ev.to_mesh_clear()
    return [tuple(m @ mathutils.Vector(co[n : n + 3])) for n in range(0, len(co), 3)], m.translation.x


def main():
    assert addon_utils.enable("smoothcontact_blender", default_set=True) is not None
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    scene = bpy.context.scene
    scene.render.fps, scene.frame_start, scene.frame_end = 24, 1, END
    scene.smoothcontact.substeps = 2
    bpy.ops.mesh.primitive_cube_add(size=SIZE, location=(0.0, 0.0, 1.0))
    cube = bpy.context.active_object
    top = [v.index for v in cube.data.vertices if v.co.z > 0]
    cube.vertex_groups.new(name="top").add(top, 1.0, "REPLACE")
    s = cube.smoothcontact
    s.kind, s.resolution, s.pin_group = "SOLID", 4, "top"
    cube.keyframe_insert("location", index=0, frame=1)
    cube.location.x = SLIDE
    cube.keyframe_insert("location", index=0, frame=12)
    rest, x0 = world_vertices(cube, 1)
    assert bpy.ops.smoothcontact.bake() == {"FINISHED"}

    # The pinned corners follow the object's transform exactly: each is a tet-mesh vertex
    # whose tet is all pinned, and the targets are reached exactly (API.md). 1e-5 m covers
    # float rounding of ~1 m coordinates through the local <-> world maps. Showing them at
    # rest + 2 dx would mean the bake was stored in the frame_start space (moved twice).
    worst = 0.0
    for frame in range(1, END + 1):
        x, tx = world_vertices(cube, frame)
        for i in top:
            expect = (rest[i][0] + tx - x0, rest[i][1], rest[i][2])
            worst = max(worst, math.dist(x[i], expect))
    check(worst < 1e-5, "pinned corners - rest moved with the object (m)", worst, 1e-5)
    check(abs(tx - x0 - SLIDE) < 1e-6, "object x displacement at the last frame - 0.1 m", tx - x0 - SLIDE, 1e-6)

    # It hangs: the free corners sag under gravity, but stay attached. Free fall over the
    # 23 frames would be 4.6 m; a hanging 8 kg cube stretches its corner tets by
    # millimetres to centimetres (E = 1e5 Pa): the bound is 5 cm.
    bottom = [i for i in range(len(rest)) if i not in top]
    sag = max(rest[i][2] - x[i][2] for i in bottom)
    check(1e-4 < sag < 0.05, "last frame: largest sag of the bottom corners (m)", sag, "(1e-4, 0.05)")
    print("SC_PIN_TEST_OK")


main()
