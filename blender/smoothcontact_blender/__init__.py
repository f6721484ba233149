"""smoothcontact for Blender: bakes frictional contact between soft solids and animated
geometry with the smoothcontact library (through its ctypes binding, python/smoothcontact).

Per object (Properties > Physics > smoothcontact): ``obj.smoothcontact.kind`` is 'NONE',
'SOLID' (a closed surface mesh simulated as an elastic solid, tet-meshed by the add-on) or
'KINEMATIC' (follows its animation: transform, modifiers, deformation). A SOLID's pin
group (a vertex group) follows the object's animated transform. Scene settings:
``scene.smoothcontact.substeps`` and the solver's tolerance and iteration limits.
``bpy.ops.smoothcontact.bake()`` simulates frame_start..frame_end and stores every frame as a
shape key of each SOLID object (keyed: value 1 on its frame, 0 on its neighbours), so the
result plays, scrubs, renders and survives save/reload without the add-on or the library.
``bpy.ops.smoothcontact.free_bake()`` removes the shape keys.
"""

bl_info = {
    "name": "smoothcontact",
    "author": "smoothcontact developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Physics > smoothcontact",
    "description": "Frictional contact of soft solids and animated meshes, baked to shape keys",
    "category": "Physics",
}

import bpy  # noqa: E402
from bpy.props import (  # noqa: E402
    BoolProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from . import bake as _bake  # noqa: E402

# The kinds the library has. RIGID and SHELL get an entry here and an adapter class in
# bake.KINDS when the library offers them; nothing else changes.
KIND_ITEMS = [
    ("NONE", "None", "Not simulated"),
    ("SOLID", "Soft solid", "A closed surface mesh simulated as an elastic solid (tet-meshed by the add-on)"),
    ("KINEMATIC", "Kinematic", "Follows its own animation; other bodies collide with its faces"),
]


class SmoothContactObjectSettings(bpy.types.PropertyGroup):
    kind: EnumProperty(name="Kind", items=KIND_ITEMS, default="NONE", description="How the object is simulated")
    density: FloatProperty(name="Density", description="kg/m^3", default=1000.0, min=1e-6, soft_max=20000.0)
    youngs_modulus: FloatProperty(
        name="Young's modulus", description="Stiffness (Pa)", default=1e5, min=1e-3, soft_max=1e9, precision=0
    )
    poisson_ratio: FloatProperty(
        name="Poisson ratio", description="In (-1, 0.5): 0.5 is incompressible", default=0.4, min=-0.99, max=0.49
    )
    damping: FloatProperty(
        name="Damping", description="Rayleigh stiffness damping beta (s)", default=0.0, min=0.0, soft_max=0.1, precision=4
    )
    friction: FloatProperty(
        name="Friction",
        description="Coulomb coefficient mu; a contact uses the geometric mean of its two objects'",
        default=0.5,
        min=0.0,
        soft_max=2.0,
    )
    resolution: IntProperty(
        name="Resolution",
        description="Lattice cells along the longest side of the bounding box (6 tets per cell)",
        default=6,
        min=1,
        soft_max=40,
    )
    pin_group: StringProperty(
        name="Pin group",
        description="Vertex group whose vertices (weight >= 0.5) follow the object's animated transform",
        default="",
    )
    initial_velocity: FloatVectorProperty(
        name="Initial velocity", description="m/s, world axes", default=(0.0, 0.0, 0.0), subtype="VELOCITY", size=3
    )
    # Set by the bake (read-only in the panel).
    baked_tets: IntProperty(name="Tets", default=0, min=0)
    created_basis: BoolProperty(default=False, options={"HIDDEN"})


class SmoothContactSceneSettings(bpy.types.PropertyGroup):
    substeps: IntProperty(name="Substeps", description="Simulation steps per frame", default=2, min=1, soft_max=32)
    tolerance: FloatProperty(
        name="Tolerance",
        description="Relative solver tolerance (of the bounding-box diagonal of the simulated vertices)",
        default=1e-6,
        min=1e-12,
        max=0.1,
        precision=8,
    )
    max_iterations: IntProperty(name="Newton iterations", description="Per solve", default=50, min=1, soft_max=500)
    friction_iterations: IntProperty(
        name="Friction iterations", description="Solve/friction passes per step", default=1, min=1, soft_max=10
    )
    threads: IntProperty(name="Threads", description="0: all cores", default=0, min=0, max=1024)
    # Set by the bake.
    bake_seconds: FloatProperty(name="Bake time (s)", default=0.0)
    bake_frames: IntProperty(name="Baked frames", default=0)


class SmoothContactPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    library_path: StringProperty(
        name="Library",
        description="libsmoothcontact.so; empty: the add-on's lib/ folder, then $SMOOTHCONTACT_LIB, then the search",
        subtype="FILE_PATH",
        default="",
    )

    def draw(self, context):
        self.layout.prop(self, "library_path")


class SMOOTHCONTACT_OT_bake(bpy.types.Operator):
    """Simulate the scene's frame range and store the result as shape keys"""

    bl_idname = "smoothcontact.bake"
    bl_label = "Bake"
    bl_options = {"REGISTER"}

    def execute(self, context):
        try:
            summary = _bake.bake(context, _library_preference(context))
        except _bake.BakeError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, summary)
        return {"FINISHED"}


class SMOOTHCONTACT_OT_free_bake(bpy.types.Operator):
    """Remove the baked shape keys of every object of the scene"""

    bl_idname = "smoothcontact.free_bake"
    bl_label = "Free Bake"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        count = _bake.free_bake(context.scene)
        self.report({"INFO"}, "smoothcontact: freed the bake of %d object(s)" % count)
        return {"FINISHED"}


class SMOOTHCONTACT_PT_physics(bpy.types.Panel):
    bl_label = "smoothcontact"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "physics"

    @classmethod
    def poll(cls, context):
        return context.object is not None and context.object.type == "MESH"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        s = context.object.smoothcontact
        layout.prop(s, "kind")
        if s.kind == "SOLID":
            col = layout.column()
            col.prop(s, "density")
            col.prop(s, "youngs_modulus")
            col.prop(s, "poisson_ratio")
            col.prop(s, "damping")
            col.prop(s, "resolution")
            col.prop_search(s, "pin_group", context.object, "vertex_groups")
            col.prop(s, "initial_velocity")
            if s.baked_tets:
                col.label(text="Baked with %d tets" % s.baked_tets)
        if s.kind != "NONE":
            layout.prop(s, "friction")

        scene = context.scene.smoothcontact
        box = layout.box()
        box.label(text="Scene")
        box.prop(scene, "substeps")
        box.prop(scene, "tolerance")
        box.prop(scene, "max_iterations")
        box.prop(scene, "friction_iterations")
        box.prop(scene, "threads")
        row = box.row()
        row.operator("smoothcontact.bake", icon="PHYSICS")
        row.operator("smoothcontact.free_bake", icon="TRASH")
        if scene.bake_frames:
            box.label(text="Last bake: %d frames in %.2f s" % (scene.bake_frames, scene.bake_seconds))


def _library_preference(context):
    addon = context.preferences.addons.get(__package__)
    if addon is None or addon.preferences is None:
        return ""
    return bpy.path.abspath(addon.preferences.library_path) if addon.preferences.library_path else ""


_CLASSES = (
    SmoothContactObjectSettings,
    SmoothContactSceneSettings,
    SmoothContactPreferences,
    SMOOTHCONTACT_OT_bake,
    SMOOTHCONTACT_OT_free_bake,
    SMOOTHCONTACT_PT_physics,
)


def register():
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Object.smoothcontact = PointerProperty(type=SmoothContactObjectSettings)
    bpy.types.Scene.smoothcontact = PointerProperty(type=SmoothContactSceneSettings)


def unregister():
    del bpy.types.Scene.smoothcontact
    del bpy.types.Object.smoothcontact
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
