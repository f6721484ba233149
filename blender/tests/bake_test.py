"""Headless test of the add-on (run by tests/blender.rs):

    BLENDER_USER_SCRIPTS=<dir with addons/smoothcontact_blender> SMOOTHCONTACT_LIB=<.so> \
    blender -b --factory-startup --python-exit-code 1 --python blender/tests/bake_test.py

A soft 0.2 m cube (rho 1000, E 1e5, nu 0.4, mu 0.5) falls from 0.1 m onto a kinematic
1 m grid that slides 0.2 m along +x between frames 20 and 50 (object transform, Blender's
default Bezier easing) and is lifted 5 cm by a shape key between frames 52 and 62; 72 frames at 24 fps, 2 substeps. Every check raises AssertionError (exit code 1);
the last line printed on success is SC_BLENDER_TEST_OK.
"""

import math
import os
import tempfile
import time
from array import array

import addon_utils
import bpy
import mathutils

ADDON = "smoothcontact_blender"
FPS, START, END, SUBSTEPS = 24, 1, 72, 2
SIZE, DROP, SLIDE, LIFT = 0.2, 0.1, 0.2, 0.05


def check(ok, what, value, bound):
    print("%s %-58s %.6g (bound %s)" % ("ok  " if ok else "FAIL", what, value, bound))
    if not ok:
        raise AssertionError("%s: %r, bound %s" % (what, value, bound))


def world_vertices(obj, frame):
    """The evaluated mesh of obj at frame, world space: list of (x, y, z)."""
    scene = bpy.context.scene
    scene.frame_set(frame)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(depsgraph)
    mesh = ev.to_mesh()
    co = array("f", bytes(12 * len(mesh.vertices)))
    mesh.vertices.foreach_get("co", co)
    m = ev.matrix_world.copy()
    ev.to_mesh_clear()
    return [tuple(m @ mathutils.Vector(co[n : n + 3])) for n in range(0, len(co), 3)]


def max_distance(a, b):
    return max(math.dist(p, q) for p, q in zip(a, b))


def build_scene():
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = FPS, 1.0
    scene.frame_start, scene.frame_end = START, END
    scene.smoothcontact.substeps = SUBSTEPS

    bpy.ops.mesh.primitive_grid_add(x_subdivisions=10, y_subdivisions=10, size=1.0, location=(0.0, 0.0, 0.0))
    ground = bpy.context.active_object
    ground.name = "Ground"
    ground.smoothcontact.kind = "KINEMATIC"
    ground.smoothcontact.friction = 0.5
    ground.keyframe_insert("location", index=0, frame=20)
    ground.location.x = SLIDE
    ground.keyframe_insert("location", index=0, frame=50)
    # A deformation too (KINEMATIC follows the evaluated mesh, not only the transform): a
    # shape key lifts the whole grid by LIFT between frames 52 and 62.
    ground.shape_key_add(name="Basis", from_mix=False)
    lifted = ground.shape_key_add(name="Lifted", from_mix=False)
    for point in lifted.data:
        point.co.z += LIFT
    lifted.value = 0.0
    lifted.keyframe_insert("value", frame=52)
    lifted.value = 1.0
    lifted.keyframe_insert("value", frame=62)

    bpy.ops.mesh.primitive_cube_add(size=SIZE, location=(0.0, 0.0, DROP + SIZE / 2))
    cube = bpy.context.active_object
    cube.name = "SoftCube"
    s = cube.smoothcontact
    s.kind = "SOLID"
    s.density, s.youngs_modulus, s.poisson_ratio, s.friction = 1000.0, 1e5, 0.4, 0.5
    s.resolution = 4
    return scene, ground, cube


def main():
    mod = addon_utils.enable(ADDON, default_set=True)
    assert mod is not None, "add-on %s did not enable (is BLENDER_USER_SCRIPTS set?)" % ADDON
    print("add-on:", mod.__file__, mod.bl_info["version"])
    scene, ground, cube = build_scene()
    first = world_vertices(cube, START)
    edges = [tuple(e.vertices) for e in cube.data.edges]

    clock = time.perf_counter()
    result = bpy.ops.smoothcontact.bake()
    seconds = time.perf_counter() - clock
    assert result == {"FINISHED"}, result
    tets = cube.smoothcontact.baked_tets
    print("SC_RESULT bake_seconds=%.3f tets=%d frames=%d substeps=%d" % (seconds, tets, END - START + 1, SUBSTEPS))
    check(tets == 6 * 4 ** 3, "tets of the 4x4x4 Kuhn lattice", tets, 384)

    # Free fall before the contact: backward Euler with h = 1/(fps substeps) gives a drop of
    # h^2 g n (n + 1) / 2 after n substeps (no stress in a translation). At frame 3 (n = 4:
    # 4.3 cm, bottom still 5.7 cm above the grid) it checks fps, substeps and Z-up gravity;
    # 1e-5 m is float rounding (6e-8 x 0.3 m) plus the solver tolerance (1e-6 x 0.35 m)
    # with 30x to spare, and one substep more or less is off by 1 cm.
    h = 1.0 / (FPS * SUBSTEPS)
    for frame in (2, 3):
        n = (frame - START) * SUBSTEPS
        expect = h * h * 9.81 * n * (n + 1) / 2
        x = world_vertices(cube, frame)
        drops = [p[2] - q[2] for p, q in zip(first, x)]
        check(max(abs(d - expect) for d in drops) < 1e-5, "frame %d: free-fall drop - h^2 g n(n+1)/2" % frame, max(abs(d - expect) for d in drops), 1e-5)

    last = world_vertices(cube, END)
    plane_z = max(p[2] for p in world_vertices(ground, END))
    plane_x = sum(p[0] for p in world_vertices(ground, END)) / len(ground.data.vertices)
    # At rest on the plane: the bottom face is held by active constraints at phi = 0 and over
    # a flat grid phi is the distance to the plane, so it sits within the solver's length
    # tolerance (1e-6 x 0.35 m) of it; the Blender vertices are lattice vertices (exact
    # embedding). 1 mm (0.5% of the cube) does not depend on how the solver splits that
    # tolerance, yet a cube that fell through, floats on the kernel support (R ~ 0.11 m)
    # or bounces is off by centimetres.
    bottom = sorted(p[2] for p in last)[:4]
    check(max(abs(z - plane_z) for z in bottom) < 1e-3, "last frame: bottom face - plane height (m)", max(abs(z - plane_z) for z in bottom), 1e-3)
    check(min(p[2] for p in last) > plane_z - 1e-4, "last frame: lowest vertex above plane - 0.1 mm", min(p[2] for p in last) - plane_z, -1e-4)
    # Size kept: every edge within 3% of 0.2 m. A column under its own weight shortens by
    # rho g L^2 / (2 E) = 2 mm (1%), its sides bulge by nu of that; 3% leaves room for the
    # coarse lattice and for the friction that holds the base, and a cube that inverted,
    # collapsed or exploded is off by far more.
    lengths = [math.dist(last[a], last[b]) for a, b in edges]
    check(max(abs(l / SIZE - 1) for l in lengths) < 0.03, "last frame: max |edge / 0.2 m - 1|", max(abs(l / SIZE - 1) for l in lengths), 0.03)
    height = max(p[2] for p in last) - min(p[2] for p in last)
    sag = 1 - height / SIZE
    check(0.002 < sag < 0.02, "last frame: relative sag (uniaxial estimate 0.0098)", sag, "(0.002, 0.02)")
    # At rest: the last two frames within 0.1 mm (a speed below 2.4 mm/s, against an impact
    # speed of 1.4 m/s and the plane's peak speed of ~1 cm/frame).
    check(max_distance(world_vertices(cube, END - 1), last) < 1e-4, "last two frames: max vertex distance (m)", max_distance(world_vertices(cube, END - 1), last), 1e-4)
    # Friction: the plane carried the cube. It landed at frame ~5 and the plane started
    # moving at frame 20, so a sticking contact moves the cube by the full 0.2 m (the
    # plane's peak acceleration ~1 m/s^2 is below mu g = 4.9 m/s^2); without friction it
    # would not move at all. 1 mm (0.5%) allows some slip of the regularised friction
    # (measured: 0.06 mm).
    moved = sum(p[0] for p in last) / len(last) - sum(p[0] for p in first) / len(first)
    check(abs(plane_x - SLIDE) < 1e-6, "plane x at the last frame - 0.2 m", plane_x - SLIDE, 1e-6)
    check(abs(plane_z - LIFT) < 1e-6, "plane height at the last frame - 0.05 m (shape key)", plane_z - LIFT, 1e-6)
    check(abs(moved - SLIDE) < 1e-3, "cube centre x displacement - plane displacement (m)", moved - SLIDE, 1e-3)

    # Scrubbing back shows the first frame (float rounding of the local <-> world maps).
    check(max_distance(world_vertices(cube, START), first) < 1e-6, "scrub to frame_start: distance to the first frame", max_distance(world_vertices(cube, START), first), 1e-6)

    # The bake survives save and reload without the add-on (shape keys are plain data).
    path = os.path.join(tempfile.mkdtemp(prefix="sc_blender_"), "baked.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    addon_utils.disable(ADDON, default_set=True)
    bpy.ops.wm.open_mainfile(filepath=path)
    cube = bpy.data.objects["SoftCube"]
    check(max_distance(world_vertices(cube, END), last) < 1e-6, "reloaded without the add-on: last frame unchanged", max_distance(world_vertices(cube, END), last), 1e-6)
    addon_utils.enable(ADDON, default_set=True)

    # Bad input is refused with a message naming the object, and the previous bake stays.
    bpy.ops.mesh.primitive_plane_add(size=0.5, location=(0.0, 0.0, 1.0))
    sheet = bpy.context.active_object
    sheet.name = "OpenSheet"
    sheet.smoothcontact.kind = "SOLID"
    try:
        bpy.ops.smoothcontact.bake()
    except RuntimeError as e:
        message = str(e)
    else:
        raise AssertionError("baking an open surface as SOLID did not fail")
    print("refused:", message)
    assert "OpenSheet" in message and "cannot tet-mesh" in message, message
    assert sheet.data.shape_keys is None
    keys = len(cube.data.shape_keys.key_blocks)
    check(keys == END - START + 2, "refused bake: baked keys kept (frames + Basis)", keys, END - START + 2)
    check(max_distance(world_vertices(cube, END), last) < 1e-6, "refused bake: last frame unchanged", max_distance(world_vertices(cube, END), last), 1e-6)
    bpy.data.objects.remove(sheet)

    # free_bake removes the keys: the cube is back to its rest shape at every frame.
    assert bpy.ops.smoothcontact.free_bake() == {"FINISHED"}
    check(cube.data.shape_keys is None, "free_bake: shape keys left", 0 if cube.data.shape_keys is None else len(cube.data.shape_keys.key_blocks), 0)
    check(max_distance(world_vertices(cube, END), first) < 1e-6, "free_bake: last frame shows the rest shape", max_distance(world_vertices(cube, END), first), 1e-6)
    ground_keys = [kb.name for kb in bpy.data.objects["Ground"].data.shape_keys.key_blocks]
    assert ground_keys == ["Basis", "Lifted"], "free_bake touched the ground's own keys: %s" % ground_keys

    addon_utils.disable(ADDON, default_set=True)
    assert not hasattr(bpy.types.Object, "smoothcontact"), "unregister left obj.smoothcontact"
    print("SC_BLENDER_TEST_OK")


main()
