"""The lattice mesher and embedding of smoothcontact.tetmesh (pure Python, no library)."""

import math
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from smoothcontact.tetmesh import LatticeMesh  # noqa: E402


def cube_surface(half=1.0):
    v = [(x, y, z) for z in (-half, half) for y in (-half, half) for x in (-half, half)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    return v, [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]


def uv_sphere(radius, rings, segments):
    v = [(0.0, 0.0, radius)]
    for i in range(1, rings):
        th = math.pi * i / rings
        for j in range(segments):
            ph = 2 * math.pi * j / segments
            v.append((radius * math.sin(th) * math.cos(ph), radius * math.sin(th) * math.sin(ph), radius * math.cos(th)))
    v.append((0.0, 0.0, -radius))
    south = len(v) - 1
    t = []
    for j in range(segments):
        t.append((0, 1 + j, 1 + (j + 1) % segments))
    for i in range(rings - 2):
        for j in range(segments):
            a = 1 + i * segments + j
            b = 1 + i * segments + (j + 1) % segments
            c, d = a + segments, b + segments
            t += [(a, c, d), (a, d, b)]
    base = 1 + (rings - 2) * segments
    for j in range(segments):
        t.append((south, base + (j + 1) % segments, base + j))
    return v, t


def volume(mesh):
    x, t = mesh.positions, mesh.tets
    total = 0.0
    for e in range(mesh.tet_count):
        a, b, c, d = (x[3 * t[4 * e + k] : 3 * t[4 * e + k] + 3] for k in range(4))
        u = [b[r] - a[r] for r in range(3)]
        v = [c[r] - a[r] for r in range(3)]
        w = [d[r] - a[r] for r in range(3)]
        det = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])
        assert det > 0, "tet %d is not positively oriented" % e
        total += det / 6.0
    return total


class Lattice(unittest.TestCase):
    def test_a_cube_is_meshed_exactly_at_every_resolution(self):
        # The faces are lattice planes and the face diagonals pass through cell centres at
        # even resolutions: every cell must be kept, once (volume 8 to rounding, 1e-12).
        v, t = cube_surface()
        for n in range(1, 7):
            m = LatticeMesh(v, t, n)
            self.assertEqual(m.cell_count, n ** 3)
            self.assertEqual(m.tet_count, 6 * n ** 3)
            self.assertEqual(m.vertex_count, (n + 1) ** 3)
            self.assertAlmostEqual(volume(m), 8.0, delta=1e-12)

    def test_reversed_or_open_surfaces_are_refused(self):
        v, t = cube_surface()
        with self.assertRaises(ValueError):
            LatticeMesh(v, [(a, c, b) for a, b, c in t], 3)  # inside out: winding -1
        with self.assertRaises(ValueError):
            LatticeMesh(v, t, 0)
        with self.assertRaises(ValueError):
            LatticeMesh(v, [(0, 1, 99)], 2)

    def test_sphere_volume_converges(self):
        # Staircase error ~ surface area x cell size / 2 at worst; the error must shrink with
        # the resolution and be within 5% at 16 cells across (h = r / 8). The polygon sphere
        # itself is 0.5% smaller than the round one at 32 x 64 facets.
        r = 1.0
        v, t = uv_sphere(r, 32, 64)
        exact = 4.0 / 3.0 * math.pi * r ** 3
        errors = []
        for n in (4, 8, 16):
            m = LatticeMesh(v, t, n)
            errors.append(abs(volume(m) - exact) / exact)
        self.assertLess(errors[-1], 0.05, errors)
        self.assertLess(errors[2], errors[0], errors)

    def test_embedding_is_exact_for_affine_motion(self):
        # Barycentric weights (also extrapolated ones, for vertices outside the staircase)
        # reproduce any affine map of the tet mesh exactly: 1e-12 is rounding.
        v, t = uv_sphere(1.0, 8, 12)
        m = LatticeMesh(v, t, 5)
        emb = m.embed(v)
        rest = m.interpolate(emb, m.positions)
        for i, p in enumerate(v):
            for r in range(3):
                self.assertAlmostEqual(rest[3 * i + r], p[r], delta=1e-12)

        def f(p):
            return (2.0 * p[0] + 0.3 * p[1] + 1.0, -0.2 * p[0] + 0.9 * p[2], 0.5 * p[1] + 1.1 * p[2] - 3.0)

        moved = [c for k in range(m.vertex_count) for c in f(m.positions[3 * k : 3 * k + 3])]
        out = m.interpolate(emb, moved)
        for i, p in enumerate(v):
            q = f(p)
            for r in range(3):
                self.assertAlmostEqual(out[3 * i + r], q[r], delta=1e-12)
        # Vertices outside the kept cells use a tet of the nearest kept cell. The weights of
        # a Kuhn tet of edge h are 1 - x, x - y, y - z, z (in units of h): gradients of norm
        # <= sqrt(2) / h, so a point at distance d from its tet has weights <= 1 + sqrt(2) d / h.
        # A surface vertex is within a cell diagonal (sqrt(3) h) of a kept cell, hence < 3.5;
        # a search that picked a far tet would give weights of many units.
        self.assertLess(max(max(abs(x) for x in w) for _, w in emb), 4.0)


if __name__ == "__main__":
    unittest.main()
