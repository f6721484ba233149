"""Known answers through the ctypes binding (run: python3 -m unittest discover -s python/tests,
or by tests/python.rs in cargo test --release). The library comes from SMOOTHCONTACT_LIB
or the binding's search (see smoothcontact/__init__.py)."""

import os
import subprocess
import sys
import unittest
from array import array

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

import smoothcontact as sc  # noqa: E402
from smoothcontact.tetmesh import LatticeMesh  # noqa: E402

TET = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, 0.1, 0.0), (0.0, 0.0, 0.1)]


def box(lo, hi, n):
    """A Kuhn tet mesh of the box [lo, hi], n cells a side (through the add-on's mesher,
    which is exact for a box whose faces are lattice planes)."""
    corners = [(x, y, z) for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0])]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return LatticeMesh(corners, tris, n)


def ground_grid(size, cells, up_y=True):
    """A size x size grid at height 0 facing +y, cells x cells squares of 2 triangles."""
    n = cells + 1
    x = []
    for k in range(n):
        for i in range(n):
            x += [-size / 2 + size * i / cells, 0.0, -size / 2 + size * k / cells]
    t = []
    for k in range(cells):
        for i in range(cells):
            a = i + n * k
            b, c, d = a + 1, a + 1 + n, a + n
            t += [a, c, b, a, d, c]  # (c - a) x (b - a) points to +y
    return x, t


class KinematicPoints(unittest.TestCase):
    def test_points_hold_a_tet_up_and_are_never_a_surface(self):
        # a tet with one face down resting on three points under its bottom face: in the
        # last step the impulses on it add up to its weight x dt (1%), and the points stay
        # where the host put them
        with sc.World(thread_count=1) as w:
            tet = w.add_solid([(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, 0.0, 0.1), (0.0, 0.1, 0.0)], [0, 1, 2, 3])
            pts = [0.02, -0.0005, 0.02, 0.05, -0.0005, 0.02, 0.02, -0.0005, 0.05]
            points = w.add_kinematic_points(pts)
            self.assertEqual(points.library_kind, sc.BODY_KINEMATIC_POINTS)
            self.assertEqual(tet.library_kind, sc.BODY_SOLID)
            with self.assertRaises(sc.Error) as e:
                w.add_contact(points, tet)
            self.assertEqual(e.exception.status, sc.INVALID_ARGUMENT)
            w.add_contact(tet, points)
            h = 0.01
            for _ in range(100):
                w.step(h)
            weight_dt = 1000.0 * 0.1 ** 3 / 6.0 * 9.81 * h
            self.assertAlmostEqual(sum(tet.contact_impulses()[1::3]), weight_dt, delta=0.01 * weight_dt)
            self.assertEqual(list(points.positions()), [float(array("f", [p])[0]) for p in pts])


class Shells(unittest.TestCase):
    def test_a_shell_falls_freely_and_keeps_its_pinned_corners(self):
        # a square sheet pinned at two corners: those stay exactly where they were (floats
        # in, floats out); a free corner falls; a bad thickness is refused by name
        x, t = ground_grid(0.2, 4)
        with sc.World(thread_count=1) as w:
            sheet = w.add_shell(x, t, bending_stiffness=1e-4, damping=0.01)
            self.assertEqual(sheet.library_kind, sc.BODY_SHELL)
            sheet.set_animated_vertices([0, 4])
            for _ in range(20):
                w.step(0.01)
            p = sheet.positions()
            self.assertEqual(list(p[0:3]), [float(array("f", [v])[0]) for v in x[0:3]])
            self.assertLess(p[3 * 24 + 1], -0.01)
            with self.assertRaises(sc.Error) as e:
                w.add_shell(x, t, thickness=0.0)
            self.assertIn("thickness", e.exception.message)


CUBE_X = [(x, y, z) for z in (0.0, 0.1) for y in (0.0, 0.1) for x in (0.0, 0.1)]
CUBE_T = [0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4, 2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5]


class Rigid(unittest.TestCase):
    def test_a_spinning_rigid_cube_falls_exactly(self):
        # a 0.1 m cube spinning about z (a principal axis) keeps its angular velocity, and
        # its centre falls as backward Euler's discrete answer; floats out: 1e-5
        h, n = 0.01, 20
        with sc.World(gravity=(0.0, -9.81, 0.0), thread_count=1) as w:
            cube = w.add_rigid(CUBE_X, CUBE_T)
            self.assertEqual(cube.library_kind, sc.BODY_RIGID)
            cube.set_rigid_velocity((0.0, 0.0, 0.0), (0.0, 0.0, 3.0))
            for _ in range(n):
                w.step(h)
            v, omega = cube.rigid_velocity()
            self.assertAlmostEqual(v[1], -9.81 * n * h, delta=1e-5)
            self.assertAlmostEqual(omega[2], 3.0, delta=1e-5)
            t, q = cube.transform()
            import math
            self.assertAlmostEqual(q[0], math.cos(3.0 * n * h / 2), delta=1e-6)
            self.assertAlmostEqual(q[3], math.sin(3.0 * n * h / 2), delta=1e-6)
            with self.assertRaises(sc.Error) as e:
                cube.set_positions(cube.positions())
            self.assertIn("set_transform", e.exception.message)
            with self.assertRaises(sc.Error) as e:
                cube.set_transform((0.0, 0.0, 0.0), (2.0, 0.0, 0.0, 0.0))
            self.assertIn("rotation", e.exception.message)


class FreeFall(unittest.TestCase):
    def test_free_fall_is_the_discrete_backward_euler_solution(self):
        # Backward Euler with no elastic force (a rigid translation has zero stress):
        # v_k = k h g and x_k = x_0 + h^2 g k (k + 1) / 2. Positions are floats of ~0.1-1 m
        # (6e-8 relative rounding); 1e-6 m is 15x that and far below one step's h^2 g.
        h, g = 1.0 / 60.0, (0.0, 0.0, -9.81)
        with sc.World(gravity=g, thread_count=1) as w:
            body = w.add_solid(TET, [0, 1, 2, 3])
            for k in range(1, 31):
                w.step(h)
                x = body.positions()
                v = body.velocities()
                for i, p in enumerate(TET):
                    for r in range(3):
                        expect = p[r] + h * h * g[r] * k * (k + 1) / 2
                        self.assertAlmostEqual(x[3 * i + r], expect, delta=1e-6)
                        self.assertAlmostEqual(v[3 * i + r], k * h * g[r], delta=1e-5)
            self.assertEqual(w.stats().substeps, 1)

    def test_buffers_of_every_accepted_kind(self):
        # The same tet as array('f'), a memoryview of doubles, flat numbers and tuples.
        flat = [c for p in TET for c in p]
        kinds = [array("f", flat), memoryview(array("d", flat)), flat, TET]
        with sc.World(thread_count=1) as w:
            for data in kinds:
                body = w.add_solid(data, array("I", [0, 1, 2, 3]))
                self.assertEqual(body.vertex_count, 4)
                self.assertEqual(list(body.positions()), list(array("f", flat)))
                self.assertEqual(sorted(body.surface_triangles()), sorted([0, 1, 2, 3] * 3))


class RestingCube(unittest.TestCase):
    def test_contact_impulses_balance_the_weight(self):
        # A 0.1 m cube (rho 1000: m = 1 kg, the lumped masses sum to rho V) dropped 5 cm onto
        # a kinematic ground comes to rest; the y-impulses on it then sum to m g dt, and the
        # ground gets the opposite. 1%: the last step's momentum balance is impulse - m g dt
        # = m dv, and at rest |dv| is ~1e-7 m/s (examples_c/drop_on_ground.c measures the
        # same scene), so 1% only fails for a wrong mass, dt, substep count or sign.
        h, g = 1.0 / 60.0, 9.81
        cube = box((-0.05, 0.05, -0.05), (0.05, 0.15, 0.05), 3)
        gx, gt = ground_grid(1.0, 10)
        with sc.World(thread_count=1) as w:
            body = w.add_solid(cube.positions, cube.tets)
            ground = w.add_kinematic_mesh(gx, gt)
            w.add_contact(ground, body, friction=0.5)
            for _ in range(90):
                w.step(h)
            stats = w.stats()
            self.assertGreater(stats.active_contacts, 0)
            impulse = body.contact_impulses()
            jy = sum(impulse[1::3])
            self.assertAlmostEqual(jy, 1.0 * g * h, delta=0.01 * g * h)
            self.assertAlmostEqual(sum(impulse[0::3]), 0.0, delta=0.01 * g * h)
            ground_jy = sum(ground.contact_impulses()[1::3])
            self.assertAlmostEqual(ground_jy, -jy, delta=1e-5 * g * h)
            # Geometry: the bottom is on the ground (within 1 mm, 1% of the cube: the solver
            # keeps penetration below 1e-6 x diagonal) and the cube kept its 0.1 m height.
            y = body.positions()[1::3]
            self.assertGreater(min(y), -1e-6)
            self.assertLess(min(y), 1e-3)
            self.assertAlmostEqual(max(y) - min(y), 0.1, delta=0.002)


class ContactGroups(unittest.TestCase):
    def drop(self, declare):
        """A 0.1 m cube dropped 5 cm onto a ground for 30 steps, its pairs declared by
        ``declare(world, ground, cube)``; the cube's positions."""
        cube = box((-0.05, 0.05, -0.05), (0.05, 0.15, 0.05), 1)
        gx, gt = ground_grid(1.0, 2)
        with sc.World(thread_count=1) as w:
            ground = w.add_kinematic_mesh(gx, gt)
            body = w.add_solid(cube.positions, cube.tets)
            declare(w, ground, body)
            for _ in range(30):
                w.step(1.0 / 60.0)
            self.assertGreater(w.stats().active_contacts, 0)
            return list(body.positions())

    def test_a_group_is_its_pairs_declared_one_by_one(self):
        def by_hand(w, ground, body):
            w.add_contact(ground, body, friction=0.4)
            w.add_contact(body, ground, friction=0.4)

        def group(w, ground, body):
            w.add_contact_group([ground, body], friction=0.4)
            # both pairs are declared now, and a second group adds nothing
            for s, p in ((ground, body), (body, ground)):
                with self.assertRaises(sc.Error) as e:
                    w.add_contact(s, p)
                self.assertIn("already declared", e.exception.message)
            w.add_contact_group([body, ground, body])

        self.assertEqual(self.drop(group), self.drop(by_hand))

    def test_self_contact_pairs_a_solid_with_itself_not_a_kinematic_mesh(self):
        with sc.World(thread_count=1) as w:
            gx, gt = ground_grid(1.0, 1)
            ground = w.add_kinematic_mesh(gx, gt)
            body = w.add_solid(TET, [0, 1, 2, 3])
            w.add_contact_group([ground, body], self_contact=True)
            for s, p in [(ground, body), (body, ground), (body, body)]:
                with self.assertRaises(sc.Error) as e:
                    w.add_contact(s, p)
                self.assertIn("already declared", e.exception.message)
            with self.assertRaises(sc.Error) as e:
                w.add_contact(ground, ground)
            self.assertEqual(e.exception.status, sc.INVALID_ARGUMENT)
            self.assertIn("cannot meet itself", e.exception.message)


class BadArguments(unittest.TestCase):
    def assertFails(self, status, words, function, *args, **kwargs):
        with self.assertRaises(sc.Error) as caught:
            function(*args, **kwargs)
        e = caught.exception
        self.assertEqual(e.status, status, str(e))
        for word in words:
            self.assertIn(word, e.message)
        self.assertIn(e.status_name, str(e))
        return e

    def test_library_statuses_and_messages(self):
        w = sc.World(thread_count=1)
        self.assertFails(sc.INVALID_MESH, ["sc_world_add_solid", "vertex 4", "vertex_count = 4"], w.add_solid, TET, [0, 1, 2, 4])
        self.assertFails(sc.INVALID_ARGUMENT, ["sc_world_step", "dt = -1"], w.step, -1.0)
        self.assertFails(sc.INVALID_ARGUMENT, ["youngs_modulus = -5"], w.add_solid, TET, [0, 1, 2, 3], youngs_modulus=-5)
        self.assertFails(sc.INVALID_ARGUMENT, ["gravity[1] = NaN"], sc.World, gravity=(0, float("nan"), 0))
        body = w.add_solid(TET, [0, 1, 2, 3])
        # A failed call changes nothing: the body is still there with its rest positions.
        self.assertEqual(list(body.positions()), list(array("f", [c for p in TET for c in p])))
        self.assertFails(sc.INVALID_ARGUMENT, ["count"], body.set_positions, TET[:3])
        gx, gt = ground_grid(1.0, 1)
        ground = w.add_kinematic_mesh(gx, gt)
        self.assertFails(sc.INVALID_ARGUMENT, ["surface_body = point_body", "cannot meet itself"], w.add_contact, ground, ground)
        w.remove_body(body)
        self.assertFails(sc.INVALID_HANDLE, ["is not a body of this world"], body.positions)
        w.close()
        self.assertFails(sc.NULL_ARGUMENT, ["world is NULL"], w.step, 0.01)

    def test_shapes_checked_by_the_binding(self):
        with sc.World(thread_count=1) as w:
            self.assertFails(sc.INVALID_ARGUMENT, ["positions", "not a multiple of 3"], w.add_solid, [0.0] * 11, [0, 1, 2, 3])
            self.assertFails(sc.INVALID_ARGUMENT, ["tets", "not a multiple of 4"], w.add_solid, TET, [0, 1, 2])
            self.assertFails(sc.INVALID_ARGUMENT, ["tets"], w.add_solid, TET, [0, 1, 2, -3])
            self.assertFails(sc.INVALID_ARGUMENT, ["positions"], w.add_solid, ["a", "b", "c"], [0, 1, 2, 3])

    def test_library_not_found_is_a_clear_error(self):
        # In a fresh interpreter: SMOOTHCONTACT_LIB naming a missing file must not fall back.
        code = (
            "import sys; sys.path.insert(0, %r)\n"
            "import smoothcontact as sc\n"
            "try:\n    sc.World()\nexcept sc.LibraryNotFoundError as e:\n    print('NOTFOUND', e)\n"
        ) % os.path.dirname(HERE)
        env = dict(os.environ, SMOOTHCONTACT_LIB="/nonexistent/libsmoothcontact.so")
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        self.assertIn("NOTFOUND", out.stdout)
        self.assertIn("/nonexistent/libsmoothcontact.so", out.stdout)


class Surface(unittest.TestCase):
    def test_potential_of_a_flat_grid_is_the_height(self):
        # Over a flat grid with one normal the smooth potential is the distance to the plane
        # (examples_c/drop_on_ground.c), gradient +y; float output: 1e-6. Only within the
        # samples' reach: the 0.1 m cells are bisected to the spacing cap (diagonal / 32 =
        # 0.044 m), leaves with 0.025 m legs, radius 1.5 x 0.0186 = 0.028 m; every point of the
        # plane is within 0.0186 m of a sample, so heights up to sqrt(0.028^2 - 0.0186^2) =
        # 0.021 m are inside the support (beyond it phi is the distance to the closest sample).
        gx, gt = ground_grid(1.0, 10)
        with sc.ImplicitSurface(gx, gt) as s:
            phi, grad = s.potential([(0.01, 0.015, -0.02), (0.2, -0.012, 0.1)])
            self.assertAlmostEqual(phi[0], 0.015, delta=1e-6)
            self.assertAlmostEqual(phi[1], -0.012, delta=1e-6)
            for r, expect in enumerate((0.0, 1.0, 0.0)):
                self.assertAlmostEqual(grad[r], expect, delta=1e-5)


if __name__ == "__main__":
    unittest.main()
