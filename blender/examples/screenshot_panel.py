"""Screenshots the add-on's Physics panel (needs a display; headless: xvfb-run). Give a
.blend file on the command line (any, e.g. an empty factory file): Blender shows no splash
screen then.

    blender -b --factory-startup --python-expr \
        "import bpy; bpy.ops.wm.save_as_mainfile(filepath='/tmp/empty.blend')"
    xvfb-run -a -s "-screen 0 900x950x24" blender --factory-startup /tmp/empty.blend \
        --python blender/examples/screenshot_panel.py -- docs/blender_panel.png
"""

import sys

import addon_utils
import bpy

argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
out = argv[0] if argv else "/tmp/smoothcontact_panel.png"

assert addon_utils.enable("smoothcontact_blender", default_set=True) is not None
cube = bpy.data.objects["Cube"]
cube.smoothcontact.kind = "SOLID"
cube.smoothcontact.resolution = 4
bpy.context.view_layer.objects.active = cube
cube.select_set(True)


def shoot():
    window = bpy.context.window_manager.windows[0]
    # The largest area (the 3D viewport) becomes a Properties editor: room for the panel.
    area = max(window.screen.areas, key=lambda a: a.width * a.height)
    area.type = "PROPERTIES"

    def show_physics():  # the new editor's space exists after a redraw
        area.spaces.active.context = "PHYSICS"
        area.tag_redraw()
        bpy.app.timers.register(take, first_interval=1.5)
        return None

    def take():
        with bpy.context.temp_override(window=window, area=area, screen=window.screen):
            bpy.ops.screen.screenshot_area(filepath=out)
        print("panel screenshot:", out)
        bpy.ops.wm.quit_blender()

    bpy.app.timers.register(show_physics, first_interval=0.5)
    return None


bpy.app.timers.register(shoot, first_interval=2.0)
