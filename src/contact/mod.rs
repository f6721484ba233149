//! Contact: declared pairs (surface body, point body), the contact surfaces they share
//! (`cache.rs`: one per surface body and parameters), the broadphase that skips pairs out
//! of reach (`broadphase.rs`), and the linearised constraints `phi_S(x_i) - offset >= 0` on the points of the point
//! body (docs/DESIGN.md Sec. 4.2), with the polygonal baseline through the same path
//! (docs/DESIGN.md Sec. 4.3).

pub mod broadphase;
pub mod cache;
pub mod constraints;
pub mod exclusion;
pub mod memory;
pub mod surface;

pub use cache::{Placement, RigidFrame, SurfaceCache, SurfaceView};
pub use constraints::{ContactRow, ContactSet};
pub use exclusion::Exclusion;
pub use memory::{CarriedFriction, PairMemory, PointMemory, RowMemory};
pub use surface::{ContactSurface, GuardRow, Seen, GROUP_COS};

use crate::body::BodyId;
use crate::error::{Error, Params, Problem, Result, Subject};
pub use crate::implicit::KernelKind;
use crate::math::Vec3;

/// Which potential a pair's surface uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfaceModel {
    /// The MLS implicit surface (the paper's method).
    Smooth,
    /// Baseline: signed distance to the triangle mesh.
    Polygonal,
}

/// Parameters of a contact pair (see `ScContactDef`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// Coulomb coefficient mu, >= 0.
    pub friction: f64,
    /// Kernel radius over the base radius, > 0.
    pub radius_multiplier: f64,
    /// eps of the local kernel, > 0.
    pub kernel_tolerance: f64,
    /// Points are kept at phi >= offset (m).
    pub offset: f64,
    pub surface: SurfaceModel,
    /// The MLS kernel (Rust-side option, for comparisons): the C1-corrected local kernel
    /// by default.
    pub kernel: KernelKind,
}

impl Default for ContactParams {
    fn default() -> Self {
        ContactParams {
            friction: 0.0,
            radius_multiplier: 1.5,
            kernel_tolerance: 1e-3,
            offset: 0.0,
            surface: SurfaceModel::Smooth,
            kernel: KernelKind::Local,
        }
    }
}

impl ContactParams {
    pub fn validate(&self) -> Result<()> {
        let bad =
            |name, v: f64, want| Err(Error::bad_value(Subject::field(Params::Contact, name), v, Problem::Must(want)));
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("friction", self.friction, "finite and >= 0");
        }
        if !(self.radius_multiplier.is_finite() && self.radius_multiplier > 0.0) {
            return bad("radius_multiplier", self.radius_multiplier, "finite and > 0");
        }
        if !(self.kernel_tolerance.is_finite() && self.kernel_tolerance > 0.0) {
            return bad("kernel_tolerance", self.kernel_tolerance, "finite and > 0");
        }
        if !self.offset.is_finite() {
            return bad("offset", self.offset, "finite");
        }
        Ok(())
    }
}

/// A declared pair: the points of `point_body` are kept outside the surface of
/// `surface_body`.
#[derive(Clone, Debug)]
pub struct ContactPair {
    pub surface_body: BodyId,
    pub point_body: BodyId,
    pub params: ContactParams,
    /// The surface body's surface: an entry of the world's [`SurfaceCache`], shared by
    /// every pair with the same surface body, model and kernel parameters.
    pub surface: u32,
    /// The vertices of the point body that act as contact points.
    pub points: Vec<u32>,
    /// A solid point body's interior vertices (empty for other kinds). A body keeping its
    /// shape holds them an element's depth inside its own boundary, but one crushed
    /// through it (a collapsing material, an extreme load: its elements invert) carries
    /// them out through its bottom and on through the surface, which no boundary vertex
    /// sees. So they get rows once within reach of the surface, and the penetration check
    /// covers them.
    pub interior: Vec<u32>,
    /// What the last committed substep left at each contact point (by point): the next
    /// solve's warm start and the friction carried into the next step.
    pub memory: PairMemory,
    /// A self pair's exclusion (each point's own neighbourhood at rest); empty otherwise.
    pub exclusion: Exclusion,
    /// m: half the surface body's thickness when its surface is a two-sided sheet (a
    /// shell), else 0. Points are kept `offset + half_thickness` off the mid-surface.
    pub half_thickness: f64,
    /// Contact points on the point body's edges: point `edge_base + k` lies on `edges[k]`,
    /// where it comes nearest the surface (chosen at each linearisation: its row's
    /// `along`), for a sheet against a sheet, so that two sheets cannot pass through each
    /// other between their vertices; empty otherwise. Their ids follow the vertices', and
    /// are in `points` with them.
    pub edges: Vec<[u32; 2]>,
    /// The point body's vertex count: the first edge point's id.
    pub edge_base: u32,
}

impl ContactPair {
    /// m: how far the pair keeps its points off the surface's potential (the offset, and
    /// half a sheet's thickness).
    pub fn clearance(&self) -> f64 {
        self.params.offset + self.half_thickness
    }

    /// Where contact point `id` is, from the point body's vertex positions: a vertex, or
    /// the point at `along` (0 at its first end, 1 at its second) of an edge.
    pub fn point_at(&self, positions: &[Vec3], id: u32, along: f64) -> Vec3 {
        match self.is_edge_point(id) {
            false => positions[id as usize],
            true => {
                let [a, b] = self.edges[(id - self.edge_base) as usize];
                (1.0 - along) * positions[a as usize] + along * positions[b as usize]
            }
        }
    }

    /// The vertices contact point `id` (at `along`, see [`ContactPair::point_at`]) moves
    /// with and their weights (summing to 1): the vertex itself, or an edge's two ends.
    /// Rows, impulses and friction act on them with these weights.
    pub fn for_each_point_vertex(&self, id: u32, along: f64, mut f: impl FnMut(u32, f64)) {
        match self.is_edge_point(id) {
            false => f(id, 1.0),
            true => {
                let [a, b] = self.edges[(id - self.edge_base) as usize];
                f(a, 1.0 - along);
                f(b, along);
            }
        }
    }

    /// Whether contact point `id` lies on an edge (its place chosen per linearisation).
    pub fn is_edge_point(&self, id: u32) -> bool {
        id >= self.edge_base && !self.edges.is_empty()
    }

    /// Whether the pair keeps a body off itself.
    pub fn is_self(&self) -> bool {
        self.surface_body == self.point_body
    }

    /// What `point` sees of the surface (all of it but its own neighbourhood for a self
    /// pair).
    pub fn seen(&self, point: u32) -> Seen<'_> {
        self.exclusion.seen(point)
    }

    /// Forgets the multipliers and carried friction (the bodies moved, or a new pose).
    pub fn forget(&mut self) {
        self.memory.clear();
    }
}

/// Guard rows a contact point of a smooth surface can have: one on the distance to the
/// whole mesh and one per further face group (see [`ContactSurface::guard_rows`]).
pub const GUARD_SLOTS: usize = 3;

/// Which function a contact row constrains to `>= offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RowKind {
    /// The pair surface's own potential (the smooth phi, or the polygonal distance).
    Own,
    /// A guard of a smooth surface: the signed distance to the whole mesh (closest feature).
    Guard,
    /// A guard of a smooth surface: the signed distance to the mesh's triangles whose unit
    /// normal is within the group angle of `normal` (their closest point; `slot` 1 or 2
    /// in the order the groups were found, nearest first).
    Group { slot: u8, normal: Vec3 },
    /// The signed distance to the plane of a mesh triangle that was the point's closest at
    /// an earlier linearisation of the substep (see [`ContactSurface::guard_rows`]). It
    /// lives within the substep: no memory slot, so it does not warm-start the next step's
    /// multipliers nor carry friction into it (the friction rounds of its own substep do
    /// act on it).
    Face { triangle: u32 },
}

impl RowKind {
    /// 0 for the own row, 1 + the guard slot for a guard row: the row's memory slot.
    pub fn slot(&self) -> u8 {
        match self {
            RowKind::Own => 0,
            RowKind::Guard => 1,
            RowKind::Group { slot, .. } => 1 + slot,
            RowKind::Face { .. } => 1 + GUARD_SLOTS as u8,
        }
    }

    /// What identifies a row of one point from pass to pass: its slot, and for a face row
    /// its triangle.
    pub fn key(&self) -> (u8, u32) {
        match self {
            RowKind::Face { triangle } => (self.slot(), *triangle),
            _ => (self.slot(), 0),
        }
    }
}
