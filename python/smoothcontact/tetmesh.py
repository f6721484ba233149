"""A tet mesh for a closed triangle surface, and the barycentric embedding of the surface
in it. Pure Python (runs in Blender's Python without numpy).

The mesh is a lattice of cubic cells split into 6 Kuhn tets each (conforming: neighbouring
cells share faces), keeping the cells whose centre is inside the surface. "Inside" is the
winding number of the surface around the centre, computed along vertical lines through
the cell centres (one line per column of cells): a line crosses a triangle where the
triangle's xy-projection contains the line's (x, y), and each crossing adds -1 for a
triangle whose normal points up (+z), +1 for one pointing down, so the sum of crossings
below a point is its winding number. The containment test is exact about edges and vertices
(a symbolic perturbation of the line, with each edge evaluated in one canonical direction,
so a line through a shared edge or vertex crosses exactly one of the triangles that meet
there): a cube whose faces lie on cell boundaries or whose diagonals pass through cell
centres is meshed right. Cost: O(triangles x columns they cover + cells).

The surface is staircased at the cell size: the cells' union is the volume that is
simulated, and the surface vertices follow it by barycentric embedding (a vertex outside
every kept tet uses the nearest one, extrapolated linearly).
"""

import math

# The 6 Kuhn tets of the unit cube: a path from corner (0,0,0) to (1,1,1) along the axes in
# the order of the permutation; every such tet has the cube's main diagonal as an edge.
_PERMUTATIONS = ((0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0))


def _edge_side(ax, ay, bx, by, px, py):
    """The sign (+1/-1, never 0) of (b - a) x (p' - a) for p' = p + (e, e^2), e -> 0+: the side
    of the line a->b the perturbed point is on. Evaluated with the endpoints in lexicographic
    order and negated when swapped, so edge (a, b) and edge (b, a) give exactly opposite
    signs in floating point too."""
    swap = (ax, ay) > (bx, by)
    if swap:
        ax, ay, bx, by = bx, by, ax, ay
    e = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
    if e > 0:
        s = 1
    elif e < 0:
        s = -1
    else:
        # Perturbation terms: -(by - ay) e + (bx - ax) e^2.
        dy = by - ay
        if dy != 0:
            s = -1 if dy > 0 else 1
        else:
            s = 1 if bx > ax else -1  # a != b here: the triangle has no repeated vertex
    return -s if swap else s


def _column_crossings(tri, px, py):
    """(z, contribution) where the vertical line at (px, py) crosses triangle tri (three
    (x, y, z) points), or None."""
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = tri
    if (ax, ay) == (bx, by) or (bx, by) == (cx, cy) or (cx, cy) == (ax, ay):
        return None  # projects to a segment or a point: a vertical face, never crossed
    s0 = _edge_side(ax, ay, bx, by, px, py)
    s1 = _edge_side(bx, by, cx, cy, px, py)
    s2 = _edge_side(cx, cy, ax, ay, px, py)
    if not (s0 == s1 == s2):
        return None
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)  # twice the signed projected area
    if area == 0:
        return None
    # Barycentric weights of (px, py) for the height of the crossing.
    wa = ((bx - px) * (cy - py) - (by - py) * (cx - px)) / area
    wb = ((cx - px) * (ay - py) - (cy - py) * (ax - px)) / area
    z = wa * az + wb * bz + (1.0 - wa - wb) * cz
    # Normal up (area > 0, counter-clockwise seen from above): the line leaves the solid.
    return z, (-1 if area > 0 else 1)


class LatticeMesh:
    """A Kuhn-lattice tet mesh of a closed surface.

    Attributes: ``positions`` (flat list, 3 floats per tet-mesh vertex, m), ``tets``
    (flat list, 4 indices per tet, positively oriented), ``cell_size`` (m),
    ``cell_count`` (kept cells), ``shape`` (cells along x, y, z)."""

    def __init__(self, vertices, triangles, resolution):
        """vertices: sequence of (x, y, z); triangles: sequence of (i, j, k), outward facing
        by the right-hand rule; resolution: cells along the longest side of the bounding
        box (>= 1). Raises ValueError for an empty surface, a bad index or a surface that
        encloses no cell centre (say, not closed, or thinner than a cell)."""
        resolution = int(resolution)
        if resolution < 1:
            raise ValueError("resolution must be >= 1, got %d" % resolution)
        if len(vertices) == 0 or len(triangles) == 0:
            raise ValueError("the surface is empty (%d vertices, %d triangles)" % (len(vertices), len(triangles)))
        n = len(vertices)
        for t in triangles:
            for i in t:
                if not 0 <= i < n:
                    raise ValueError("triangle index %d out of range (%d vertices)" % (i, n))
        lo = [min(v[r] for v in vertices) for r in range(3)]
        hi = [max(v[r] for v in vertices) for r in range(3)]
        extent = [hi[r] - lo[r] for r in range(3)]
        longest = max(extent)
        if not longest > 0 or not math.isfinite(longest):
            raise ValueError("the surface has no extent (bounding box %s .. %s)" % (lo, hi))
        h = longest / resolution
        shape = [max(1, int(math.ceil(extent[r] / h - 1e-9))) for r in range(3)]
        # The lattice is centred on the bounding box.
        origin = [lo[r] + 0.5 * (extent[r] - shape[r] * h) for r in range(3)]
        self.cell_size = h
        self.shape = tuple(shape)
        self.origin = tuple(origin)
        nx, ny, nz = shape

        # Crossings per column (i, j), from triangles binned by their xy bounding box.
        columns = {}
        for t in triangles:
            tri = (vertices[t[0]], vertices[t[1]], vertices[t[2]])
            x0 = min(p[0] for p in tri)
            x1 = max(p[0] for p in tri)
            y0 = min(p[1] for p in tri)
            y1 = max(p[1] for p in tri)
            i0 = max(0, int(math.floor((x0 - origin[0]) / h - 0.5)))
            i1 = min(nx - 1, int(math.ceil((x1 - origin[0]) / h - 0.5)))
            j0 = max(0, int(math.floor((y0 - origin[1]) / h - 0.5)))
            j1 = min(ny - 1, int(math.ceil((y1 - origin[1]) / h - 0.5)))
            for i in range(i0, i1 + 1):
                px = origin[0] + (i + 0.5) * h
                for j in range(j0, j1 + 1):
                    py = origin[1] + (j + 0.5) * h
                    hit = _column_crossings(tri, px, py)
                    if hit is not None:
                        columns.setdefault((i, j), []).append(hit)

        inside = set()
        for (i, j), hits in columns.items():
            hits.sort()
            winding = 0
            h_index = 0
            for k in range(nz):
                pz = origin[2] + (k + 0.5) * h
                while h_index < len(hits) and hits[h_index][0] < pz:
                    winding += hits[h_index][1]
                    h_index += 1
                if winding > 0:
                    inside.add((i, j, k))
        if not inside:
            raise ValueError(
                "no cell centre is inside the surface (is it closed and outward facing? "
                "%d cells of %.4g m)" % (nx * ny * nz, h)
            )
        self.cell_count = len(inside)
        self._inside = inside

        # Vertices of the kept cells, numbered in first-use order.
        index = {}
        positions = []
        tets = []
        cell_tets = {}
        for cell in sorted(inside):
            first = len(tets) // 4
            for perm in _PERMUTATIONS:
                corner = list(cell)
                tet = []
                for step in range(4):
                    if step > 0:
                        corner[perm[step - 1]] += 1
                    key = tuple(corner)
                    v = index.get(key)
                    if v is None:
                        v = len(index)
                        index[key] = v
                        positions.extend(origin[r] + key[r] * h for r in range(3))
                    tet.append(v)
                if _det(positions, tet) < 0:
                    tet[2], tet[3] = tet[3], tet[2]
                tets.extend(tet)
            cell_tets[cell] = range(first, first + 6)
        self.positions = positions
        self.tets = tets
        self._cell_tets = cell_tets

    @property
    def vertex_count(self):
        return len(self.positions) // 3

    @property
    def tet_count(self):
        return len(self.tets) // 4

    def barycentric(self, tet, p):
        """The 4 barycentric weights of point p in tet number ``tet`` (rest shape)."""
        x = self.positions
        t = self.tets[4 * tet : 4 * tet + 4]
        a = x[3 * t[0] : 3 * t[0] + 3]
        cols = [[x[3 * t[c] + r] - a[r] for r in range(3)] for c in (1, 2, 3)]
        rhs = [p[r] - a[r] for r in range(3)]
        w = _solve3(cols, rhs)
        return (1.0 - w[0] - w[1] - w[2], w[0], w[1], w[2])

    def embed(self, points):
        """For each point, (tet, (w0, w1, w2, w3)): a kept tet that contains it, else a tet
        of the kept cells nearest to it (weights then extrapolate; an affine motion of the
        tet mesh still moves the point exactly). Cells are searched in growing shells around
        the point's cell, one shell beyond the first hit (a cell there can be nearer)."""
        out = []
        h = self.cell_size
        o = self.origin
        for p in points:
            own = tuple(int(math.floor((p[r] - o[r]) / h)) for r in range(3))
            best = self._best_tet(own, p) if own in self._cell_tets else None
            if best is None or best[0] < -1e-9:  # 1e-9: rounding of points on a face
                best = self._best_tet_near(own, p)
            out.append((best[1], best[2]))
        return out

    def _best_tet(self, cell, p):
        """(min weight, tet, weights) of the tet of cell with the largest minimum weight."""
        best = None
        for tet in self._cell_tets[cell]:
            w = self.barycentric(tet, p)
            if best is None or min(w) > best[0]:
                best = (min(w), tet, w)
        return best

    def _best_tet_near(self, own, p):
        """The best tet among the kept cells nearest to p (distance to the cell's box)."""
        h = self.cell_size
        o = self.origin
        # The point's cell, clamped into the lattice: every kept cell is then within
        # max(shape) shells of it.
        c = [min(self.shape[r] - 1, max(0, own[r])) for r in range(3)]
        found = []
        found_at = None
        for radius in range(max(self.shape) + 1):
            for cell in _shell(c, radius):
                if cell in self._cell_tets:
                    d2 = 0.0
                    for r in range(3):
                        lo = o[r] + cell[r] * h
                        gap = max(lo - p[r], 0.0, p[r] - lo - h)
                        d2 += gap * gap
                    found.append((d2, cell))
            if found and found_at is None:
                found_at = radius
            elif found_at is not None:
                break
        found.sort()
        nearest = found[0][0]
        best = None
        # Cells at (nearly) the nearest distance: a point nearest to a shared face, edge or
        # corner is as near to every cell around it.
        for d2, cell in found:
            if d2 > nearest + 1e-12 * h * h and best is not None:
                break
            candidate = self._best_tet(cell, p)
            if best is None or candidate[0] > best[0]:
                best = candidate
        return best

    def interpolate(self, embedding, positions):
        """The embedded points for tet-mesh positions (flat, 3 per vertex): a flat list."""
        t = self.tets
        out = []
        for tet, w in embedding:
            base = 4 * tet
            for r in range(3):
                out.append(
                    w[0] * positions[3 * t[base] + r]
                    + w[1] * positions[3 * t[base + 1] + r]
                    + w[2] * positions[3 * t[base + 2] + r]
                    + w[3] * positions[3 * t[base + 3] + r]
                )
        return out


def _shell(c, radius):
    """The cells at Chebyshev distance exactly ``radius`` from cell c."""
    if radius == 0:
        yield tuple(c)
        return
    r = radius
    for i in range(-r, r + 1):
        for j in range(-r, r + 1):
            if abs(i) == r or abs(j) == r:
                ks = range(-r, r + 1)
            else:
                ks = (-r, r)
            for k in ks:
                yield (c[0] + i, c[1] + j, c[2] + k)


def _det(x, t):
    a = x[3 * t[0] : 3 * t[0] + 3]
    u = [x[3 * t[1] + r] - a[r] for r in range(3)]
    v = [x[3 * t[2] + r] - a[r] for r in range(3)]
    w = [x[3 * t[3] + r] - a[r] for r in range(3)]
    return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])


def _solve3(cols, rhs):
    """Solves [c0 c1 c2] w = rhs by Cramer's rule (the tets are well shaped: Kuhn tets)."""
    c0, c1, c2 = cols

    def det(a, b, c):
        return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])

    d = det(c0, c1, c2)
    return (det(rhs, c1, c2) / d, det(c0, rhs, c2) / d, det(c0, c1, rhs) / d)
