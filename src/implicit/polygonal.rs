//! The polygonal baseline (docs/DESIGN.md Sec. 4.3): signed distance to the closest point of a
//! triangle mesh, the sign from the angle-weighted pseudo-normal of the closest feature
//! (Baerentzen & Aanaes 2005): face normal, sum of the adjacent face normals for an edge,
//! angle-weighted sum of the incident face normals for a vertex.

use std::collections::HashMap;

use super::bvh::Bvh;
use crate::math::Vec3;

/// The feature of a triangle that holds the closest point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feature {
    Face,
    /// Edge k joins corners k and (k + 1) % 3.
    Edge(u8),
    /// Corner k.
    Vertex(u8),
}

/// The closest point of a triangle (a, b, c) to p: (point, barycentric weights, feature).
/// Ericson, Real-Time Collision Detection, Sec. 5.1.5 (Voronoi regions), with a fallback for
/// zero-area triangles (the closest of the three edges).
pub fn closest_point_on_triangle(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> (Vec3, [f64; 3], Feature) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (*a, [1.0, 0.0, 0.0], Feature::Vertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (*b, [0.0, 1.0, 0.0], Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + v * ab, [1.0 - v, v, 0.0], Feature::Edge(0));
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (*c, [0.0, 0.0, 1.0], Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + w * ac, [1.0 - w, 0.0, w], Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + w * (c - b), [0.0, 1.0 - w, w], Feature::Edge(1));
    }
    let denom = va + vb + vc;
    if denom > 0.0 && denom.is_finite() {
        let v = vb / denom;
        let w = vc / denom;
        return (a + ab * v + ac * w, [1.0 - v - w, v, w], Feature::Face);
    }
    // Zero-area triangle: the closest point of its three edges.
    let mut best: Option<(f64, Vec3, [f64; 3], Feature)> = None;
    for k in 0..3usize {
        let (x, y) = match k {
            0 => (a, b),
            1 => (b, c),
            _ => (c, a),
        };
        let e = y - x;
        let l2 = e.norm_squared();
        let t = if l2 > 0.0 { ((p - x).dot(&e) / l2).clamp(0.0, 1.0) } else { 0.0 };
        let pt = x + e * t;
        let mut bary = [0.0; 3];
        bary[k] = 1.0 - t;
        bary[(k + 1) % 3] += t;
        let f = if t <= 0.0 {
            Feature::Vertex(k as u8)
        } else if t >= 1.0 {
            Feature::Vertex(((k + 1) % 3) as u8)
        } else {
            Feature::Edge(k as u8)
        };
        let d2 = (p - pt).norm_squared();
        if best.is_none_or(|bst| d2 < bst.0) {
            best = Some((d2, pt, bary, f));
        }
    }
    let (_, pt, bary, f) = best.expect("three edges");
    (pt, bary, f)
}

/// Incidence lists in compressed rows: for `count` items and (item, triangle) pairs,
/// (start, triangles) with item i's triangles at `triangles[start[i]..start[i + 1]]`.
/// `OutOfMemory` when they do not fit.
fn incidence(
    count: usize,
    pairs: impl Iterator<Item = (u32, u32)> + Clone,
) -> crate::error::Result<(Vec<u32>, Vec<u32>)> {
    let mut start = crate::alloc::filled(count + 1, 0u32, "the incidence lists")?;
    for (i, _) in pairs.clone() {
        start[i as usize + 1] += 1;
    }
    for i in 0..count {
        start[i + 1] += start[i];
    }
    let mut fill = crate::alloc::copy(&start, "the incidence lists")?;
    let mut tris = crate::alloc::filled(start[count] as usize, 0u32, "the incidence lists")?;
    for (i, t) in pairs {
        tris[fill[i as usize] as usize] = t;
        fill[i as usize] += 1;
    }
    Ok((start, tris))
}

/// The result of a closest-point query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosestPoint {
    pub triangle: u32,
    pub point: Vec3,
    pub barycentric: [f64; 3],
    pub feature: Feature,
    /// Signed distance.
    pub distance: f64,
    /// Unit gradient of the signed distance: `sign (q - point) / |q - point|`, or the unit
    /// pseudo-normal of the feature when q is on the surface.
    pub gradient: Vec3,
}

/// Signed distance to a triangle mesh (the polygonal baseline).
#[derive(Clone, Debug)]
pub struct PolygonalSurface {
    triangles: Vec<[u32; 3]>,
    positions: Vec<Vec3>,
    /// Per triangle: the edge index of edge k (corners k, k + 1).
    tri_edges: Vec<[u32; 3]>,
    edge_count: usize,
    /// Per edge: shared by exactly one triangle (an open edge of the mesh).
    boundary_edges: Vec<bool>,
    /// Per vertex: on an open edge.
    boundary_vertices: Vec<bool>,
    /// The triangles of edge e are `edge_tris[edge_start[e]..edge_start[e + 1]]`.
    edge_start: Vec<u32>,
    edge_tris: Vec<u32>,
    /// The triangles of vertex v are `vertex_tris[vertex_start[v]..vertex_start[v + 1]]`.
    vertex_start: Vec<u32>,
    vertex_tris: Vec<u32>,
    face_normals: Vec<Vec3>,
    edge_normals: Vec<Vec3>,
    vertex_normals: Vec<Vec3>,
    bvh: Bvh,
    /// Corners of the triangles in BVH leaf order.
    leaf_corners: Vec<[Vec3; 3]>,
    /// A sheet seen from both sides: the distance unsigned.
    two_sided: bool,
}

impl PolygonalSurface {
    /// `triangles` must index `positions` (validated by the caller). Aborts like any `Vec`
    /// when the allocator refuses; [`PolygonalSurface::try_new`] reports that.
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]]) -> PolygonalSurface {
        Self::try_new(positions, triangles).unwrap_or_else(|_| {
            std::alloc::handle_alloc_error(std::alloc::Layout::array::<Vec3>(positions.len().max(1)).expect("a layout"))
        })
    }

    /// [`PolygonalSurface::new`], with `OutOfMemory` when the surface, or the room its
    /// updates need (reserved here, so that [`PolygonalSurface::update`] allocates
    /// nothing), does not fit.
    pub fn try_new(positions: &[Vec3], triangles: &[[u32; 3]]) -> crate::error::Result<PolygonalSurface> {
        use crate::alloc::{collect, filled, reserve};
        // an edge is in one triangle at least, so there are at most 3 per triangle
        let mut edges: HashMap<(u32, u32), u32> = crate::alloc::hash_map(triangles.len() * 3 / 2 + 1, "the edge map")?;
        let edge_of = |t: &[u32; 3], edges: &mut HashMap<(u32, u32), u32>| {
            [0, 1, 2].map(|k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                let next = edges.len() as u32;
                *edges.entry(key).or_insert(next)
            })
        };
        let mut tri_edges: Vec<[u32; 3]> = crate::alloc::vec_with_capacity(triangles.len(), "the triangles' edges")?;
        for t in triangles {
            if edges.len() + 3 > edges.capacity() {
                // the map grows past its first guess (an open mesh): fallibly, as it would
                edges
                    .try_reserve(edges.len())
                    .map_err(|_| crate::alloc::out_of_memory::<((u32, u32), u32)>("the edge map", 2 * edges.len()))?;
            }
            tri_edges.push(edge_of(t, &mut edges));
        }
        let mut uses = filled(edges.len(), 0u32, "the edge uses")?;
        for e in tri_edges.iter().flatten() {
            uses[*e as usize] += 1;
        }
        let boundary_edges: Vec<bool> = collect(uses.iter().map(|&u| u == 1), "the open edges")?;
        let mut boundary_vertices = filled(positions.len(), false, "the open edges' vertices")?;
        for (t, tri) in triangles.iter().enumerate() {
            for k in 0..3 {
                if boundary_edges[tri_edges[t][k] as usize] {
                    boundary_vertices[tri[k] as usize] = true;
                    boundary_vertices[tri[(k + 1) % 3] as usize] = true;
                }
            }
        }
        let (edge_start, edge_tris) =
            incidence(edges.len(), tri_edges.iter().enumerate().flat_map(|(t, es)| es.map(|e| (e, t as u32))))?;
        let (vertex_start, vertex_tris) =
            incidence(positions.len(), triangles.iter().enumerate().flat_map(|(t, tri)| tri.map(|v| (v, t as u32))))?;
        let mut me = PolygonalSurface {
            triangles: crate::alloc::copy(triangles, "the surface's triangles")?,
            positions: Vec::new(),
            tri_edges,
            edge_count: edges.len(),
            boundary_edges,
            boundary_vertices,
            two_sided: false,
            edge_start,
            edge_tris,
            vertex_start,
            vertex_tris,
            face_normals: Vec::new(),
            edge_normals: Vec::new(),
            vertex_normals: Vec::new(),
            bvh: Bvh::default(),
            leaf_corners: Vec::new(),
        };
        me.positions = filled(positions.len(), Vec3::zeros(), "the surface's positions")?;
        let nt = triangles.len();
        reserve(&mut me.face_normals, nt, "the face normals")?;
        reserve(&mut me.edge_normals, me.edge_count, "the edge normals")?;
        reserve(&mut me.vertex_normals, positions.len(), "the vertex normals")?;
        reserve(&mut me.leaf_corners, nt, "the triangles in leaf order")?;
        me.bvh.reserve(nt)?;
        me.update(positions);
        Ok(me)
    }

    /// Moves the surface (same topology): recomputes the pseudo-normals, rebuilds the BVH
    /// (in place: no allocation).
    pub fn update(&mut self, positions: &[Vec3]) {
        self.update_normals(positions);
        self.bvh.rebuild(self.triangles.iter().enumerate().map(|(t, tri)| {
            let [a, b, c] = tri.map(|i| positions[i as usize]);
            (t as u32, a.inf(&b).inf(&c), a.sup(&b).sup(&c))
        }));
        self.copy_leaf_corners();
    }

    /// Triangle corners in BVH leaf order, so that a query reads them contiguously.
    fn copy_leaf_corners(&mut self) {
        self.leaf_corners.clear();
        let (tris, pos) = (&self.triangles, &self.positions);
        self.leaf_corners.extend(self.bvh.prims().iter().map(|&t| tris[t as usize].map(|i| pos[i as usize])));
    }

    /// Like [`update`](Self::update), but refits the BVH boxes instead of rebuilding the
    /// tree: cheaper per step, the same results; queries slow down if the mesh has moved
    /// far (relative to its triangles) from where the tree was last built.
    pub fn update_refit(&mut self, positions: &[Vec3]) {
        self.update_normals(positions);
        let (tris, pos) = (&self.triangles, &self.positions);
        self.bvh.refit(|t| {
            let [a, b, c] = tris[t as usize].map(|i| pos[i as usize]);
            (a.inf(&b).inf(&c), a.sup(&b).sup(&c))
        });
        self.copy_leaf_corners();
    }

    fn update_normals(&mut self, positions: &[Vec3]) {
        assert_eq!(positions.len(), self.positions.len(), "update: vertex count changed");
        self.positions.copy_from_slice(positions);
        let nt = self.triangles.len();
        self.face_normals.clear();
        self.edge_normals.clear();
        self.edge_normals.resize(self.edge_count, Vec3::zeros());
        self.vertex_normals.clear();
        self.vertex_normals.resize(positions.len(), Vec3::zeros());
        for t in 0..nt {
            let tri = self.triangles[t];
            let x = tri.map(|i| positions[i as usize]);
            let m = (x[1] - x[0]).cross(&(x[2] - x[0]));
            let len = m.norm();
            let n = if len > 0.0 && len.is_finite() { m / len } else { Vec3::zeros() };
            self.face_normals.push(n);
            for k in 0..3 {
                self.edge_normals[self.tri_edges[t][k] as usize] += n;
                let e1 = x[(k + 1) % 3] - x[k];
                let e2 = x[(k + 2) % 3] - x[k];
                let angle = e1.cross(&e2).norm().atan2(e1.dot(&e2));
                self.vertex_normals[tri[k] as usize] += angle * n;
            }
        }
    }

    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// The (unnormalised) pseudo-normal of a feature of triangle t.
    pub fn pseudo_normal(&self, t: u32, feature: Feature) -> Vec3 {
        match feature {
            Feature::Face => self.face_normals[t as usize],
            Feature::Edge(k) => self.edge_normals[self.tri_edges[t as usize][k as usize] as usize],
            Feature::Vertex(k) => self.vertex_normals[self.triangles[t as usize][k as usize] as usize],
        }
    }

    /// The closest point of the mesh to q with its signed distance, among the points closer
    /// than `max_distance` (pass `f64::INFINITY` for an unbounded search). `None` when there
    /// is none (or the mesh has no triangles).
    pub fn closest_point_within(&self, q: &Vec3, max_distance: f64) -> Option<ClosestPoint> {
        self.closest_point_where(q, max_distance, |_| true)
    }

    /// As [`closest_point_within`](Self::closest_point_within), among the triangles `t` with
    /// `keep(t)` only (the sign still from the whole mesh's pseudo-normal of the feature).
    pub fn closest_point_where(&self, q: &Vec3, max_distance: f64, keep: impl Fn(u32) -> bool) -> Option<ClosestPoint> {
        let corners = |t: u32| self.triangles[t as usize].map(|i| self.positions[i as usize]);
        let bound2 = if max_distance.is_finite() { max_distance * max_distance } else { f64::INFINITY };
        let leaf = &self.leaf_corners[..];
        let prims = self.bvh.prims();
        let (slot, _) = self.bvh.nearest_slot(q, bound2, |slot| {
            if !keep(prims[slot]) {
                return f64::INFINITY;
            }
            let [a, b, c] = &leaf[slot];
            (q - closest_point_on_triangle(q, a, b, c).0).norm_squared()
        })?;
        let t = self.bvh.prims()[slot];
        let [a, b, c] = corners(t);
        let (point, barycentric, feature) = closest_point_on_triangle(q, &a, &b, &c);
        let d = q - point;
        let dist = d.norm();
        let pn = self.pseudo_normal(t, feature);
        let sign = if self.two_sided || d.dot(&pn) >= 0.0 { 1.0 } else { -1.0 };
        let gradient = if dist > 0.0 {
            d * (sign / dist)
        } else {
            let l = pn.norm();
            if l > 0.0 {
                pn / l
            } else {
                self.face_normals[t as usize]
            }
        };
        Some(ClosestPoint { triangle: t, point, barycentric, feature, distance: sign * dist, gradient })
    }

    /// Makes the distance that of a sheet with two sides (a shell): unsigned, `|q - c|`,
    /// its gradient pointing from the closest point to q on either side.
    pub fn set_two_sided(&mut self, on: bool) {
        self.two_sided = on;
    }

    /// Whether the distance is a two-sided sheet's ([`PolygonalSurface::set_two_sided`]).
    pub fn is_two_sided(&self) -> bool {
        self.two_sided
    }

    /// Whether a closest point lies on an open edge or vertex of the mesh (one shared by
    /// a single triangle): a point there is beside an open sheet, not through it, so the
    /// sign of its distance says nothing about an inside.
    pub fn on_boundary(&self, c: &ClosestPoint) -> bool {
        match c.feature {
            Feature::Face => false,
            Feature::Edge(k) => self.boundary_edges[self.tri_edges[c.triangle as usize][k as usize] as usize],
            Feature::Vertex(k) => self.boundary_vertices[self.triangles[c.triangle as usize][k as usize] as usize],
        }
    }

    /// Whether every triangle around a closest point's feature passes `keep` and the feature
    /// is not on an open edge: then its pseudo-normal, so the distance's sign, is that of the
    /// kept triangles alone. (A face: its own triangle.)
    pub fn feature_among(&self, c: &ClosestPoint, keep: impl Fn(u32) -> bool) -> bool {
        let t = c.triangle as usize;
        let around = match c.feature {
            Feature::Face => return keep(c.triangle),
            Feature::Edge(k) => {
                let e = self.tri_edges[t][k as usize] as usize;
                &self.edge_tris[self.edge_start[e] as usize..self.edge_start[e + 1] as usize]
            }
            Feature::Vertex(k) => {
                let v = self.triangles[t][k as usize] as usize;
                &self.vertex_tris[self.vertex_start[v] as usize..self.vertex_start[v + 1] as usize]
            }
        };
        !self.on_boundary(c) && around.iter().all(|&u| keep(u))
    }

    /// The current corners of triangle t.
    pub fn corners(&self, t: u32) -> [Vec3; 3] {
        self.triangles[t as usize].map(|i| self.positions[i as usize])
    }

    /// The unit normal of triangle t (zero for a triangle without area).
    pub fn face_normal(&self, t: u32) -> Vec3 {
        self.face_normals[t as usize]
    }

    /// The closest point of the mesh to q (unbounded search).
    pub fn closest_point(&self, q: &Vec3) -> Option<ClosestPoint> {
        self.closest_point_within(q, f64::INFINITY)
    }

    /// Signed distance to the mesh: negative inside (triangles counter-clockwise seen from
    /// outside). Without triangles: `+inf`.
    pub fn signed_distance(&self, q: &Vec3) -> f64 {
        self.closest_point(q).map_or(f64::INFINITY, |c| c.distance)
    }

    /// Signed distance and its unit gradient `sign (q - closest) / |q - closest|`.
    pub fn signed_distance_gradient(&self, q: &Vec3) -> (f64, Vec3) {
        self.closest_point(q).map_or((f64::INFINITY, Vec3::zeros()), |c| (c.distance, c.gradient))
    }

    /// The mesh vertices a closest point moves with: (vertex, barycentric weight), the
    /// non-zero weights of its triangle (three distinct vertices), in triangle order.
    pub fn closest_weights<'a>(&'a self, c: &'a ClosestPoint) -> impl Iterator<Item = (u32, f64)> + 'a {
        self.triangles[c.triangle as usize].into_iter().zip(c.barycentric).filter(|&(_, beta)| beta != 0.0)
    }

    /// d(sd)/dx_v at a closest point: `-beta_v grad` for the vertices of its feature, sorted
    /// by vertex (`out` is cleared first).
    pub fn closest_jacobian(&self, c: &ClosestPoint, out: &mut Vec<(u32, Vec3)>) {
        out.clear();
        out.extend(self.closest_weights(c).map(|(v, beta)| (v, -beta * c.gradient)));
        out.sort_unstable_by_key(|e| e.0);
    }

    /// d(sd)/dx_v at `q` (see [`PolygonalSurface::closest_jacobian`]); empty for an empty mesh.
    pub fn vertex_jacobian(&self, q: &Vec3, out: &mut Vec<(u32, Vec3)>) {
        out.clear();
        if let Some(c) = self.closest_point(q) {
            self.closest_jacobian(&c, out);
        }
    }

    /// Signed distances (and, if asked, gradients) at many points, in parallel on the
    /// world's rayon pool (sequentially off one); bitwise the same for any number of threads.
    pub fn distances(&self, qs: &[Vec3], out_phi: &mut [f64], out_grad: Option<&mut [Vec3]>) {
        let (value, value_gradient) = (|q: &Vec3| self.signed_distance(q), |q: &Vec3| self.signed_distance_gradient(q));
        super::batch::query_many("distances", qs, out_phi, out_grad, value, value_gradient);
    }
}
