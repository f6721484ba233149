"""The bake: Blender scene -> smoothcontact world -> shape keys.

World space, Z up, metres (Blender units are taken as metres), gravity scene.gravity (zero
when scene.use_gravity is off), dt = 1 / (fps x substeps). Each simulated kind is an adapter
class in KINDS with the same five methods (add, begin_frame, substep, record, store); a new
library kind (RIGID, SHELL) is one more class there and one more item in KIND_ITEMS.
"""

import math
import os
import sys
import time
from array import array

import bpy

FRAME_KEY_PREFIX = "sc_frame_"
ACTION_PREFIX = "smoothcontact_"


class BakeError(Exception):
    """A bake that cannot start or could not finish; the message is shown to the user."""


def binding(library_path=""):
    """The smoothcontact ctypes module with its library loaded. The binding comes from the
    add-on's own python/ folder (the zip) or the repository's python/ (a folder install
    linked to a checkout); the library from ``library_path``, the add-on's lib/ folder, or
    the binding's search ($SMOOTHCONTACT_LIB, $SMOOTHCONTACT_PREFIX, the repo build, system)."""
    here = os.path.dirname(os.path.realpath(__file__))
    for candidate in (os.path.join(here, "python"), os.path.join(os.path.dirname(os.path.dirname(here)), "python")):
        if os.path.isfile(os.path.join(candidate, "smoothcontact", "__init__.py")):
            if candidate not in sys.path:
                sys.path.insert(0, candidate)
            break
    try:
        import smoothcontact
    except ImportError as e:
        raise BakeError("smoothcontact: the Python binding is missing (%s); reinstall the add-on zip" % e)
    bundled = os.path.join(here, "lib", "libsmoothcontact.so")
    path = library_path or (bundled if os.path.isfile(bundled) and not os.environ.get("SMOOTHCONTACT_LIB") else None)
    try:
        smoothcontact.load(path)
    except smoothcontact.LibraryNotFoundError as e:
        raise BakeError("smoothcontact: %s" % e)
    return smoothcontact


# --- geometry helpers ----------------------------------------------------------------------


def _matrix_rows(m):
    """A mathutils 4x4 matrix as 12 Python floats (3 rows of 4)."""
    return [float(m[r][c]) for r in range(3) for c in range(4)]


def _transform(rows, flat):
    """Applies the affine map (12 floats, row-major 3x4) to flat points: a flat list."""
    a, b, c, d, e, f, g, h, i, j, k, l = rows
    out = [0.0] * len(flat)
    for n in range(0, len(flat), 3):
        x, y, z = flat[n], flat[n + 1], flat[n + 2]
        out[n] = a * x + b * y + c * z + d
        out[n + 1] = e * x + f * y + g * z + h
        out[n + 2] = i * x + j * y + k * z + l
    return out


def _mesh_arrays(mesh):
    """(vertex coordinates, loop-triangle indices) of a mesh, local space, flat arrays."""
    co = array("f", bytes(12 * len(mesh.vertices)))
    mesh.vertices.foreach_get("co", co)
    mesh.calc_loop_triangles()
    tris = array("i", bytes(12 * len(mesh.loop_triangles)))
    mesh.loop_triangles.foreach_get("vertices", tris)
    return co, tris


def _oriented(tris, matrix):
    """Triangles as a list, reversed when the object's transform mirrors (det < 0), so that
    they still face outward in world space."""
    if matrix.determinant() >= 0:
        return list(tris)
    out = []
    for n in range(0, len(tris), 3):
        out += [tris[n], tris[n + 2], tris[n + 1]]
    return out


def _friction(a, b):
    # The geometric mean: equal coefficients give that coefficient, and 0 on either side
    # means frictionless (like a greased surface).
    return math.sqrt(max(a, 0.0) * max(b, 0.0))


# --- kinds ---------------------------------------------------------------------------------


class SolidAdapter:
    """A closed surface mesh simulated as an elastic solid: a Kuhn-lattice tet mesh of its
    inside at frame_start (world space), its vertices embedded in the tets. The base mesh
    (obj.data, without modifiers) is simulated; its transform at frame_start places it.
    Each frame is stored in the object's local space of that frame, so an animated
    transform does not move the result. With a pin group, the 4 tet-mesh vertices of the
    tet that each pinned vertex (weight >= 0.5) is embedded in follow the object's animated
    transform (rigidly, from their frame_start place)."""

    def __init__(self, sc, obj, depsgraph):
        from smoothcontact.tetmesh import LatticeMesh

        self.obj = obj
        settings = obj.smoothcontact
        mesh = obj.data
        if mesh.users > 1:
            raise BakeError("%s: its mesh %r is shared by %d users; make it single-user" % (obj.name, mesh.name, mesh.users))
        if mesh.shape_keys is not None:
            foreign = [kb.name for kb in mesh.shape_keys.key_blocks if not kb.name.startswith(FRAME_KEY_PREFIX) and kb.name != "Basis"]
            if foreign:
                raise BakeError("%s: has shape keys of its own (%s); a SOLID object needs none" % (obj.name, ", ".join(foreign)))
        co, tris = _mesh_arrays(mesh)
        if len(tris) == 0:
            raise BakeError("%s: SOLID needs a closed surface mesh with faces; it has none" % obj.name)
        matrix = obj.evaluated_get(depsgraph).matrix_world.copy()
        self.start_inverse = _matrix_rows(matrix.inverted_safe())
        self.inverse = self.start_inverse  # of the current frame
        world = _transform(_matrix_rows(matrix), co)
        points = [tuple(world[n : n + 3]) for n in range(0, len(world), 3)]
        triangles = _oriented(tris, matrix)
        triangles = [tuple(triangles[n : n + 3]) for n in range(0, len(triangles), 3)]
        try:
            self.lattice = LatticeMesh(points, triangles, settings.resolution)
        except ValueError as e:
            raise BakeError("%s: cannot tet-mesh it (resolution %d): %s" % (obj.name, settings.resolution, e))
        self.embedding = self.lattice.embed(points)
        self.pins = self._pinned_lattice_vertices(mesh, settings.pin_group)
        x = self.lattice.positions
        self.pin_rest = [x[3 * v + r] for v in self.pins for r in range(3)]
        self.pin_targets = self.pin_prev = self.pin_rest
        self.frames = []
        self.body = None

    def _pinned_lattice_vertices(self, mesh, group_name):
        if not group_name:
            return []
        group = self.obj.vertex_groups.get(group_name)
        if group is None:
            raise BakeError("%s: pin group %r is not a vertex group of the object" % (self.obj.name, group_name))
        pinned = set()
        for v in mesh.vertices:
            for g in v.groups:
                if g.group == group.index and g.weight >= 0.5:
                    tet = self.embedding[v.index][0]
                    pinned.update(self.lattice.tets[4 * tet : 4 * tet + 4])
        if not pinned:
            raise BakeError("%s: pin group %r has no vertex of weight >= 0.5" % (self.obj.name, group_name))
        return sorted(pinned)

    def add(self, sc, world):
        s = self.obj.smoothcontact
        try:
            self.body = world.add_solid(
                self.lattice.positions,
                self.lattice.tets,
                density=s.density,
                youngs_modulus=s.youngs_modulus,
                poisson_ratio=s.poisson_ratio,
                damping=s.damping,
            )
            v = tuple(s.initial_velocity)
            if any(v):
                self.body.set_velocities(list(v) * self.lattice.vertex_count)
            if self.pins:
                self.body.set_animated_vertices(self.pins)
        except sc.Error as e:
            raise BakeError("%s: %s" % (self.obj.name, e))
        s.baked_tets = self.lattice.tet_count

    def begin_frame(self, depsgraph):
        matrix = self.obj.evaluated_get(depsgraph).matrix_world.copy()
        self.inverse = _matrix_rows(matrix.inverted_safe())
        if self.pins:
            self.pin_prev = self.pin_targets
            self.pin_targets = _transform(_matrix_rows(matrix), _transform(self.start_inverse, self.pin_rest))

    def substep(self, alpha):
        if self.pins:
            p, q = self.pin_prev, self.pin_targets
            self.body.set_animated_positions([a + alpha * (b - a) for a, b in zip(p, q)])

    def record(self):
        self.frames.append((self.lattice.interpolate(self.embedding, self.body.positions()), self.inverse))

    def store(self, first_frame):
        """Writes frame k as shape key sc_frame_<k>, keyed 1 at k and 0 at k -/+ 1 (linear:
        subframes blend neighbouring frames; constant extrapolation holds the first and last
        frames outside the range)."""
        obj = self.obj
        if obj.data.shape_keys is None:
            obj.shape_key_add(name="Basis", from_mix=False)
            obj.smoothcontact.created_basis = True
        names = []
        for n, (world, inverse) in enumerate(self.frames):
            frame = first_frame + n
            kb = obj.shape_key_add(name="%s%05d" % (FRAME_KEY_PREFIX, frame), from_mix=False)
            kb.data.foreach_set("co", array("f", _transform(inverse, world)))
            kb.value = 0.0
            names.append((kb.name, frame))
        key = obj.data.shape_keys
        anim = key.animation_data or key.animation_data_create()
        action = bpy.data.actions.new(ACTION_PREFIX + obj.name)
        anim.action = action
        last = first_frame + len(self.frames) - 1
        for name, frame in names:
            points = [(frame, 1.0)]
            if frame > first_frame:
                points.insert(0, (frame - 1, 0.0))
            if frame < last:
                points.append((frame + 1, 0.0))
            curve = action.fcurves.new('key_blocks["%s"].value' % name)
            curve.keyframe_points.add(len(points))
            curve.keyframe_points.foreach_set("co", [c for p in points for c in p])
            for point in curve.keyframe_points:
                point.interpolation = "LINEAR"
            curve.update()


class KinematicAdapter:
    """A mesh that follows its evaluated animation (transform, modifiers, shape keys,
    armatures): every vertex animated, its world positions at each frame the targets,
    reached linearly over the frame's substeps. Its vertex count must not change."""

    def __init__(self, sc, obj, depsgraph):
        self.obj = obj
        self.x, self.triangles = self._evaluate(depsgraph)
        if not self.triangles:
            raise BakeError("%s: KINEMATIC needs faces; its evaluated mesh has none" % obj.name)
        self.prev = self.x
        self.body = None

    def _evaluate(self, depsgraph):
        evaluated = self.obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        try:
            co, tris = _mesh_arrays(mesh)
            matrix = evaluated.matrix_world.copy()
        finally:
            evaluated.to_mesh_clear()
        return _transform(_matrix_rows(matrix), co), _oriented(tris, matrix)

    def add(self, sc, world):
        try:
            self.body = world.add_kinematic_mesh(self.x, self.triangles)
        except sc.Error as e:
            raise BakeError("%s: %s" % (self.obj.name, e))

    def begin_frame(self, depsgraph):
        self.prev = self.x
        self.x, triangles = self._evaluate(depsgraph)
        if len(self.x) != len(self.prev) or triangles != self.triangles:
            raise BakeError(
                "%s: its evaluated mesh changed topology (%d -> %d vertices); a KINEMATIC mesh must keep it"
                % (self.obj.name, len(self.prev) // 3, len(self.x) // 3)
            )

    def substep(self, alpha):
        p, q = self.prev, self.x
        self.body.set_animated_positions([a + alpha * (b - a) for a, b in zip(p, q)])

    def record(self):
        pass

    def store(self, first_frame):
        pass


KINDS = {"SOLID": SolidAdapter, "KINEMATIC": KinematicAdapter}


# --- bake and free -------------------------------------------------------------------------


def simulated_objects(scene):
    return [o for o in scene.objects if o.type == "MESH" and o.smoothcontact.kind in KINDS]


def bake(context, library_path=""):
    """Bakes scene.frame_start..frame_end; returns a one-line summary. Raises BakeError with
    the library's message (frames simulated before a solver failure are kept)."""
    scene = context.scene
    settings = scene.smoothcontact
    start, end = scene.frame_start, scene.frame_end
    if end <= start:
        raise BakeError("smoothcontact: frame_end (%d) must be after frame_start (%d)" % (end, start))
    fps = scene.render.fps / scene.render.fps_base
    if not fps > 0:
        raise BakeError("smoothcontact: the scene's frame rate is %g" % fps)
    objects = simulated_objects(scene)
    if not any(o.smoothcontact.kind == "SOLID" for o in objects):
        raise BakeError("smoothcontact: no object of kind SOLID in the scene; nothing to simulate")
    sc = binding(library_path)
    substeps = settings.substeps
    dt = 1.0 / (fps * substeps)
    gravity = tuple(scene.gravity) if scene.use_gravity else (0.0, 0.0, 0.0)

    saved_frame = scene.frame_current
    clock = time.perf_counter()
    wm = context.window_manager
    wm.progress_begin(start, end)
    try:
        # A bake left on an object that is no longer SOLID would show in its evaluated mesh.
        free_bake(scene, [o for o in scene.objects if o.smoothcontact.kind != "SOLID"])
        scene.frame_set(start)
        depsgraph = context.evaluated_depsgraph_get()
        # Building the bodies checks the scene; a refused scene keeps its previous bake.
        bodies = [KINDS[o.smoothcontact.kind](sc, o, depsgraph) for o in objects]
        free_bake(scene, [b.obj for b in bodies if isinstance(b, SolidAdapter)])
        meshing = time.perf_counter() - clock
        try:
            world = sc.World(
                gravity=gravity,
                tolerance=settings.tolerance,
                max_iterations=settings.max_iterations,
                friction_iterations=settings.friction_iterations,
                thread_count=settings.threads,
            )
        except sc.Error as e:
            raise BakeError("smoothcontact: %s" % e)
        with world:
            for b in bodies:
                b.add(sc, world)
            for n, a in enumerate(bodies):
                for b in bodies[n + 1 :]:
                    _declare_contacts(sc, world, a, b)
            for b in bodies:
                b.record()
            failure = None
            solver = 0.0
            for frame in range(start + 1, end + 1):
                wm.progress_update(frame)
                scene.frame_set(frame)
                depsgraph = context.evaluated_depsgraph_get()
                for b in bodies:
                    b.begin_frame(depsgraph)
                try:
                    for s in range(substeps):
                        for b in bodies:
                            b.substep((s + 1) / substeps)
                        world.step(dt)
                        solver += world.stats().seconds
                except sc.Error as e:
                    failure = "smoothcontact: frame %d: %s (frames %d..%d are stored)" % (frame, e, start, frame - 1)
                    break
                for b in bodies:
                    b.record()
        for b in bodies:
            b.store(start)
    finally:
        wm.progress_end()
        scene.frame_set(saved_frame)
    seconds = time.perf_counter() - clock
    settings.bake_seconds = seconds
    solids = [b for b in bodies if isinstance(b, SolidAdapter)]
    settings.bake_frames = len(solids[0].frames)
    if failure:
        raise BakeError(failure)
    tets = sum(b.lattice.tet_count for b in solids)
    return "smoothcontact: baked %d frames of %d object(s), %d tets, in %.2f s (meshing %.2f s, solver %.2f s)" % (
        len(solids[0].frames),
        len(bodies),
        tets,
        seconds,
        meshing,
        solver,
    )


def _declare_contacts(sc, world, a, b):
    """Contacts between two bodies: a kinematic mesh is only ever a surface; two deformable
    bodies get both ordered pairs (two-way contact)."""
    mu = _friction(a.obj.smoothcontact.friction, b.obj.smoothcontact.friction)
    pairs = []
    if isinstance(a, KinematicAdapter) and isinstance(b, KinematicAdapter):
        return
    if isinstance(a, KinematicAdapter):
        pairs = [(a, b)]
    elif isinstance(b, KinematicAdapter):
        pairs = [(b, a)]
    else:
        pairs = [(a, b), (b, a)]
    for surface, points in pairs:
        try:
            world.add_contact(surface.body, points.body, friction=mu)
        except sc.Error as e:
            raise BakeError("smoothcontact: contact %s / %s: %s" % (surface.obj.name, points.obj.name, e))


def free_bake(scene, objects=None):
    """Removes the baked shape keys (and their action) of the given objects (default: every
    object of the scene); returns how many objects had a bake."""
    count = 0
    for obj in scene.objects if objects is None else objects:
        if obj.type != "MESH" or obj.data.shape_keys is None:
            continue
        key = obj.data.shape_keys
        ours = [kb for kb in key.key_blocks if kb.name.startswith(FRAME_KEY_PREFIX)]
        if not ours:
            continue
        count += 1
        action = key.animation_data.action if key.animation_data else None
        if action is not None and action.name.startswith(ACTION_PREFIX):
            key.animation_data.action = None
            bpy.data.actions.remove(action)
        others = [kb for kb in key.key_blocks if not kb.name.startswith(FRAME_KEY_PREFIX)]
        if obj.smoothcontact.created_basis and len(others) <= 1:
            obj.shape_key_clear()
            obj.smoothcontact.created_basis = False
        else:
            for kb in ours:
                obj.shape_key_remove(kb)
        obj.smoothcontact.baked_tets = 0
    return count
