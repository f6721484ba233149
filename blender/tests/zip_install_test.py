"""Headless test of the add-on zip (run by tests/blender.rs with SMOOTHCONTACT_ZIP set and
no SMOOTHCONTACT_LIB): installs the zip as a user would (Preferences > Install), enables
it, and bakes 8 frames of a soft cube falling freely: the binding must come from the
add-on's own python/ folder and the library from its lib/, and the drop must be the
backward Euler one. Last line on success: SC_ZIP_TEST_OK."""

import math
import os

import addon_utils
import bpy

ADDON = "smoothcontact_blender"


def main():
    zip_path = os.environ["SMOOTHCONTACT_ZIP"]
    assert "SMOOTHCONTACT_LIB" not in os.environ, "the zip test must not be given a library path"
    bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
    mod = addon_utils.enable(ADDON, default_set=True)
    assert mod is not None, "the installed zip did not enable"
    addon_dir = os.path.dirname(os.path.realpath(mod.__file__))

    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 30, 1.0
    scene.frame_start, scene.frame_end = 1, 8
    scene.smoothcontact.substeps = 1
    bpy.ops.mesh.primitive_cube_add(size=0.5, location=(0.0, 0.0, 2.0))
    cube = bpy.context.active_object
    cube.smoothcontact.kind = "SOLID"
    cube.smoothcontact.resolution = 2
    assert bpy.ops.smoothcontact.bake() == {"FINISHED"}

    import smoothcontact

    binding = os.path.realpath(smoothcontact.__file__)
    library = os.path.realpath(smoothcontact.library_path())
    print("binding:", binding)
    print("library:", library)
    assert binding.startswith(os.path.join(addon_dir, "python") + os.sep), binding
    assert library == os.path.join(addon_dir, "lib", "libsmoothcontact.so"), library

    # Free fall, Z-up, 7 steps of h = 1/30 s: drop h^2 g n (n + 1) / 2 = 0.305 m; 1e-5 m is
    # float rounding and solver tolerance with room (see bake_test.py).
    h, n = 1.0 / 30.0, 7
    scene.frame_set(8)
    ev = cube.evaluated_get(bpy.context.evaluated_depsgraph_get())
    z = [(ev.matrix_world @ v.co).z for v in ev.to_mesh().vertices]
    ev.to_mesh_clear()
    expect = 2.0 - h * h * 9.81 * n * (n + 1) / 2
    centre = sum(z) / len(z)
    print("centre z %.7f, expected %.7f" % (centre, expect))
    assert math.isclose(centre, expect, abs_tol=1e-5), (centre, expect)
    print("SC_ZIP_TEST_OK")


main()
