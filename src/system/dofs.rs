//! Numbering of the unknowns: every free (not animated) solid vertex is a node of 3 DOFs.

use crate::body::{Body, BodyKind};

/// Marks a vertex without a node (animated, or of a kinematic body).
pub const NO_NODE: u32 = u32::MAX;

/// Which node each vertex of each body slot is, and back.
#[derive(Clone, Debug, Default)]
pub struct DofMap {
    /// Per body slot, per vertex: its node or [`NO_NODE`].
    pub node_of: Vec<Vec<u32>>,
    /// Per node: (body slot, vertex).
    pub vertex_of: Vec<(u32, u32)>,
}

impl DofMap {
    /// Numbers the free vertices of all solids, slot by slot, vertex by vertex.
    pub fn new(bodies: &[Option<Body>]) -> DofMap {
        let mut map = DofMap::default();
        for (slot, body) in bodies.iter().enumerate() {
            let Some(body) = body else {
                map.node_of.push(Vec::new());
                continue;
            };
            let nodes = match &body.kind {
                BodyKind::Solid(_) | BodyKind::Shell(_) => (0..body.vertex_count())
                    .map(|v| {
                        if body.animated.is_animated(v) {
                            NO_NODE
                        } else {
                            map.vertex_of.push((slot as u32, v as u32));
                            (map.vertex_of.len() - 1) as u32
                        }
                    })
                    .collect(),
                BodyKind::Kinematic(_) | BodyKind::KinematicPoints(_) => vec![NO_NODE; body.vertex_count()],
            };
            map.node_of.push(nodes);
        }
        map
    }

    pub fn node_count(&self) -> usize {
        self.vertex_of.len()
    }
}
