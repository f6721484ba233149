//! Contact declaration: pairs (surface body, point body), their points, and their share of
//! the world's contact surfaces (`contact::SurfaceCache`); one pair at a time
//! ([`World::add_contact`]) or every pair among a list of bodies
//! ([`World::add_contact_group`]). Both go through the same rules ([`Refusal`]) and the
//! same construction ([`contact_points`], [`World::push_pair`]).

use super::World;
use crate::body::{Body, BodyId, BodyKind, Kind};
use crate::contact::exclusion::EXCLUSION_RADII;
use crate::contact::{ContactPair, ContactParams, Exclusion};
use crate::error::{Error, ErrorKind, Problem, Result, Subject};

/// Why a pair of live bodies cannot be declared, from what the two bodies are:
/// [`World::add_contact`] refuses it with the error, a group skips it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Refusal {
    /// The same body twice, of a kind that cannot meet itself: a rigid body keeps its
    /// shape, a kinematic one is moved by the host.
    SameBody(Kind),
    /// The surface body has no triangles: a kinematic point set, a point-sampled rigid
    /// body, a kinematic mesh given without triangles.
    NoSurface(Kind),
    /// Both bodies are kinematic: nothing would be simulated.
    BothKinematic,
}

impl Refusal {
    /// The rule the pair (`s` surface, `p` points) breaks, if any, in the order
    /// `add_contact` has always checked them.
    fn of(surface_body: BodyId, s: &Body, point_body: BodyId, p: &Body) -> Option<Refusal> {
        if surface_body == point_body && (s.is_kinematic() || s.rigid().is_some()) {
            Some(Refusal::SameBody(s.kind()))
        } else if s.surface_triangles().is_empty() {
            Some(Refusal::NoSurface(s.kind()))
        } else if s.is_kinematic() && p.is_kinematic() {
            Some(Refusal::BothKinematic)
        } else {
            None
        }
    }

    /// `add_contact`'s error for it.
    fn error(self, surface_body: BodyId, point_body: BodyId) -> Error {
        Error::invalid_argument(match self {
            Refusal::SameBody(kind) => format!(
                "surface_body = point_body = {surface_body} is {}: it cannot meet itself (self-contact is for \
                 solids and shells)",
                match kind {
                    Kind::Rigid => "a rigid body",
                    _ => "kinematic",
                }
            ),
            Refusal::NoSurface(Kind::KinematicPoints) => format!(
                "surface_body = {surface_body} is a kinematic point set: it has no surface (use it as point_body)"
            ),
            Refusal::NoSurface(Kind::Rigid) => format!(
                "surface_body = {surface_body} is a point-sampled rigid body (no triangles): it has no surface (use \
                 it as point_body)"
            ),
            Refusal::NoSurface(Kind::KinematicMesh) => format!(
                "surface_body = {surface_body} is a kinematic mesh without triangles: it has no surface (use it as \
                 point_body)"
            ),
            Refusal::NoSurface(kind) => format!(
                "surface_body = {surface_body} ({kind:?}) has no triangles: it has no surface (use it as point_body)"
            ),
            Refusal::BothKinematic => format!(
                "surface_body = {surface_body} and point_body = {point_body} are both kinematic: nothing would be simulated"
            ),
        })
    }
}

/// The contact points of `p` as a point body, and a solid's interior vertices (empty for
/// the other kinds); allocated fallibly.
fn contact_points(p: &Body) -> Result<(Vec<u32>, Vec<u32>)> {
    let points = match &p.kind {
        BodyKind::Solid(solid) => crate::alloc::copy(&solid.mesh.boundary_vertices, "the contact points")?,
        // a rigid body with triangles: the vertices on them (a tet mesh's inner vertices,
        // kept for the shape, never touch anything); without: every point
        BodyKind::Rigid(r) if !r.mesh.triangles.is_empty() => {
            let mut on = crate::alloc::filled(p.vertex_count(), false, "the contact points")?;
            r.mesh.triangles.iter().flatten().for_each(|&v| on[v as usize] = true);
            crate::alloc::collect((0..p.vertex_count() as u32).filter(|&v| on[v as usize]), "the contact points")?
        }
        BodyKind::Kinematic(_) | BodyKind::KinematicPoints(_) | BodyKind::Shell(_) | BodyKind::Rigid(_) => {
            crate::alloc::collect(0..p.vertex_count() as u32, "the contact points")?
        }
    };
    let interior = match &p.kind {
        BodyKind::Solid(_) => {
            let mut boundary = crate::alloc::filled(p.vertex_count(), false, "the contact points")?;
            points.iter().for_each(|&v| boundary[v as usize] = true);
            let count = boundary.iter().filter(|&&b| !b).count();
            let mut interior = crate::alloc::vec_with_capacity(count, "the contact points")?;
            interior.extend((0..p.vertex_count() as u32).filter(|&v| !boundary[v as usize]));
            interior
        }
        _ => Vec::new(),
    };
    Ok((points, interior))
}

/// A pair about to be declared: its bodies and its points (see [`contact_points`]).
struct NewPair {
    surface_body: BodyId,
    point_body: BodyId,
    points: Vec<u32>,
    /// Empty for a self pair: a solid's interior lies within its own surface everywhere, so
    /// the self pair cannot tell one that went through from one that stayed (its pairs with
    /// other bodies still check them).
    interior: Vec<u32>,
    /// Filled once the pair's surface is known ([`World::exclusion_of`]).
    exclusion: Exclusion,
    /// The point body's edges carrying a contact point each (see `ContactPair::edges`).
    edges: Vec<[u32; 2]>,
}

impl NewPair {
    fn new(world: &World, surface_body: BodyId, point_body: BodyId) -> Result<NewPair> {
        let p = world.body(point_body)?;
        let (mut points, mut interior) = contact_points(p)?;
        if surface_body == point_body {
            interior = Vec::new();
        }
        // a sheet against a sheet: a point on each edge too (two sheets cannot pass each
        // other between their vertices)
        let edges = match (world.body(surface_body)?.shell(), p.shell()) {
            (Some(_), Some(shell)) => {
                let edges = crate::mesh::unique_edges(&shell.mesh.triangles)?;
                let base = p.vertex_count() as u32;
                let want = points.len() + edges.len();
                crate::alloc::reserve(&mut points, want, "the contact points")?;
                points.extend((0..edges.len() as u32).map(|k| base + k));
                edges
            }
            _ => Vec::new(),
        };
        Ok(NewPair { surface_body, point_body, points, interior, exclusion: Exclusion::default(), edges })
    }
}

impl World {
    /// Declares that the points of `point_body` are kept outside the surface of
    /// `surface_body`: a solid's boundary vertices, a rigid body's vertices on its triangles
    /// (all of them for a point-sampled one) or a mesh's vertices as points (and a solid's
    /// interior vertices once within reach of the surface: a body crushed through its own
    /// boundary carries them out), a solid's boundary or a mesh's triangles as the surface.
    /// An ordered pair may be
    /// declared once (declare the reverse too for two-way contact); a body with itself
    /// (self-contact is not supported), a surface body without triangles (a point set) and
    /// two kinematic bodies are refused.
    pub fn add_contact(&mut self, surface_body: BodyId, point_body: BodyId, params: &ContactParams) -> Result<()> {
        let s = self.body(surface_body)?;
        let p = self.body(point_body)?;
        params.validate()?;
        if let Some(refusal) = Refusal::of(surface_body, s, point_body, p) {
            return Err(refusal.error(surface_body, point_body));
        }
        if self.contacts.iter().any(|c| c.surface_body == surface_body && c.point_body == point_body) {
            return Err(Error::invalid_argument(format!(
                "the pair (surface_body = {surface_body}, point_body = {point_body}) is already declared"
            )));
        }
        let mut pair = NewPair::new(self, surface_body, point_body)?;
        self.reserve_pairs(1)?;
        // shared with the pairs that declared the same surface; built (fallibly) otherwise,
        // last but for a self pair's exclusion, which needs its radius (and drops it again
        // when it fails)
        let before = self.surfaces.len();
        let body = self.bodies[surface_body.index as usize].as_ref().expect("checked above");
        let surface = self.surfaces.entry_for(surface_body, body, params)?;
        match self.exclusion_of(&pair, surface) {
            Ok(e) => pair.exclusion = e,
            Err(e) => {
                self.surfaces.truncate(before);
                return Err(e);
            }
        }
        self.push_pair(pair, params, surface);
        Ok(())
    }

    /// Declares every pair among `bodies` with `params`; returns how many pairs it added.
    ///
    /// The pairs, in declaration order (part of what makes a run reproducible: the same
    /// list gives the same order): for each body of the list in turn as the surface body,
    /// each other body of the list in list order as the point body, i.e.
    /// `for i in 0..n { for j in 0..n { if j != i { (bodies[i], bodies[j]) } } }`, a body
    /// listed twice counting at its first place only. Skipped, not errors: a pair of two
    /// kinematic bodies, a pair whose surface body has no triangles (a kinematic point set,
    /// a point-sampled rigid body: they stay point bodies), a pair already declared (before
    /// the call or earlier in it: a body listed twice yields its pairs once), and a body
    /// against itself. An empty list, or one whose every pair is skipped, is `Ok(0)`.
    ///
    /// Errors, with nothing added (the pairs, the surface cache and the world's topology
    /// are as before the call): a handle that is not a live body of this world (names
    /// `bodies[k]`, `InvalidHandle`, checked first, in list order); `params` as
    /// [`World::add_contact`] checks them; `self_contact = true` (self pairs are not
    /// supported yet: `InvalidArgument` naming `self_contact`); and what building a pair
    /// can fail with other than the rules above: a surface that cannot be built (a mesh
    /// none of whose triangles has a positive area is `InvalidMesh`, a kernel radius too
    /// large for the mesh `InvalidArgument`) or memory (`OutOfMemory`).
    pub fn add_contact_group(
        &mut self,
        bodies: &[BodyId],
        params: &ContactParams,
        self_contact: bool,
    ) -> Result<usize> {
        for (k, &id) in bodies.iter().enumerate() {
            if !self.contains(id) {
                return Err(Error::input(
                    ErrorKind::InvalidHandle,
                    Subject::argument("bodies").at(k),
                    id,
                    Problem::Other("is not a body of this world: removed, from another world, or never made".into()),
                ));
            }
        }
        params.validate()?;
        let mut new = self.group_pairs(bodies, self_contact)?;
        self.reserve_pairs(new.len())?;
        // the surfaces last, as in add_contact; a failure drops the ones this call built
        let before = self.surfaces.len();
        let mut surfaces = crate::alloc::vec_with_capacity(new.len(), "the contact group's surfaces")?;
        for pair in &mut new {
            let body = self.bodies[pair.surface_body.index as usize].as_ref().expect("checked above");
            let built = self.surfaces.entry_for(pair.surface_body, body, params);
            match built.and_then(|surface| Ok((surface, self.exclusion_of(pair, surface)?))) {
                Ok((surface, exclusion)) => {
                    surfaces.push(surface);
                    pair.exclusion = exclusion;
                }
                Err(e) => {
                    self.surfaces.truncate(before);
                    return Err(e);
                }
            }
        }
        let count = new.len();
        for (pair, surface) in new.into_iter().zip(surfaces) {
            self.push_pair(pair, params, surface);
        }
        Ok(count)
    }

    /// The pairs a group of live bodies declares, in declaration order, with their points
    /// (see [`World::add_contact_group`]).
    fn group_pairs(&self, bodies: &[BodyId], self_contact: bool) -> Result<Vec<NewPair>> {
        // the distinct bodies, at their first place in the list
        let mut place = crate::alloc::filled(self.bodies.len(), usize::MAX, "the contact group's bodies")?;
        let mut members = crate::alloc::vec_with_capacity(bodies.len(), "the contact group's bodies")?;
        for &id in bodies {
            if place[id.index as usize] == usize::MAX {
                place[id.index as usize] = members.len();
                members.push(id);
            }
        }
        let n = members.len();
        // which ordered pairs among them are declared already (a pair's bodies are live, and
        // a slot holds one live body); n x n flags (an overflowing n x n is refused as memory)
        let mut declared = crate::alloc::filled(n.saturating_mul(n), false, "the contact group's pairs")?;
        let member = |id: BodyId| Some(place[id.index as usize]).filter(|&i| i != usize::MAX && members[i] == id);
        for c in &self.contacts {
            if let (Some(i), Some(j)) = (member(c.surface_body), member(c.point_body)) {
                declared[i * n + j] = true;
            }
        }
        let body = |i: usize| self.body(members[i]).expect("checked by the caller");
        let wanted = |i: usize, j: usize| {
            (i != j || self_contact)
                && !declared[i * n + j]
                && Refusal::of(members[i], body(i), members[j], body(j)).is_none()
        };
        let count = (0..n).map(|i| (0..n).filter(|&j| wanted(i, j)).count()).sum();
        let mut pairs = crate::alloc::vec_with_capacity(count, "the contact group's pairs")?;
        for i in 0..n {
            for j in (0..n).filter(|&j| wanted(i, j)) {
                pairs.push(NewPair::new(self, members[i], members[j])?);
            }
        }
        Ok(pairs)
    }

    /// Room for `count` more pairs, so that [`World::push_pair`] cannot fail.
    fn reserve_pairs(&mut self, count: usize) -> Result<()> {
        let total = self.contacts.len().saturating_add(count);
        crate::alloc::reserve(&mut self.contacts, total, "the contact pairs")
    }

    /// Appends a checked pair whose surface is entry `surface` of the cache (room reserved
    /// by [`World::reserve_pairs`]).
    fn push_pair(&mut self, pair: NewPair, params: &ContactParams, surface: u32) {
        let NewPair { surface_body, point_body, points, interior, exclusion, edges } = pair;
        let edge_base = self.bodies[point_body.index as usize].as_ref().map_or(0, |b| b.vertex_count() as u32);
        let half_thickness = self.bodies[surface_body.index as usize]
            .as_ref()
            .and_then(|b| b.shell())
            .map_or(0.0, |s| 0.5 * s.params.thickness);
        self.contacts.push(ContactPair {
            surface_body,
            point_body,
            params: *params,
            surface,
            points,
            interior,
            memory: Default::default(),
            exclusion,
            half_thickness,
            edges,
            edge_base,
        });
    }

    /// A self pair's exclusion (see `contact::exclusion`), from the rest shape and the
    /// radius of its surface (entry `surface` of the cache); a pair of two bodies has none.
    fn exclusion_of(&self, pair: &NewPair, surface: u32) -> Result<Exclusion> {
        if pair.surface_body != pair.point_body {
            return Ok(Exclusion::default());
        }
        let body = self.body(pair.surface_body)?;
        let radius = EXCLUSION_RADII * self.surfaces.radius(surface);
        let sheet = body.shell().is_some();
        Exclusion::of_rest_shape(
            body.rest_positions(),
            body.surface_triangles(),
            &pair.points,
            &pair.edges,
            radius,
            sheet,
        )
    }

    /// The declared pairs (surface body, point body), in declaration order.
    pub fn contact_pairs(&self) -> impl Iterator<Item = (BodyId, BodyId)> + '_ {
        self.contacts.iter().map(|c| (c.surface_body, c.point_body))
    }

    /// Removes a declared pair (the reverse pair, if declared, stays).
    pub fn remove_contact(&mut self, surface_body: BodyId, point_body: BodyId) -> Result<()> {
        self.body(surface_body)?;
        self.body(point_body)?;
        match self.contacts.iter().position(|c| c.surface_body == surface_body && c.point_body == point_body) {
            Some(i) => {
                self.contacts.remove(i);
                self.surfaces.retain_used(&mut self.contacts);
                Ok(())
            }
            None => Err(Error::invalid_argument(format!(
                "no contact is declared for the pair (surface_body = {surface_body}, point_body = {point_body})"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::body::RigidParams;
    use crate::contact::ContactParams;
    use crate::error::ErrorKind;
    use crate::math::Vec3;
    use crate::mesh::generate::{box_triangles, ground_grid};
    use crate::world::{World, WorldSettings};

    #[test]
    fn a_group_failing_at_its_last_surface_leaves_the_cache_and_the_pairs_as_they_were() {
        let mut w = World::new(WorldSettings { thread_count: 1, ..Default::default() }).unwrap();
        let (gp, gt) = ground_grid(0.0, 0.0, 1.0, 0.0, 1);
        let ground = w.add_kinematic_mesh(gp, gt).unwrap();
        let (bp, bt) = box_triangles(Vec3::repeat(0.1), Vec3::repeat(0.3));
        let block = w.add_rigid(&RigidParams::default(), bp, bt).unwrap();
        let c = ContactParams::default();
        w.add_contact(ground, block, &c).unwrap();
        // a kinematic mesh whose one triangle has no area: no surface can be built from it
        let flat = w.add_kinematic_mesh(vec![Vec3::zeros(), Vec3::x(), Vec3::x() * 2.0], vec![[0, 1, 2]]).unwrap();
        let (surfaces, topology) = (w.surfaces.len(), w.topology_version);
        assert_eq!(surfaces, 1);
        let e = w.add_contact_group(&[ground, block, flat], &c, false).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidMesh, "{}", e.message());
        // the block's surface was built for (block, ground) before the flat mesh failed
        assert_eq!((w.surfaces.len(), w.topology_version, w.contacts.len()), (surfaces, topology, 1));
        assert_eq!(w.add_contact_group(&[ground, block], &c, false).unwrap(), 1);
        assert_eq!((w.surfaces.len(), w.contacts[1].surface), (2, 1));
    }
}
