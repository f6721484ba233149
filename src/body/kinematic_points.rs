//! Kinematic point sets: a point cloud moved only by the host (a sampled collider). They
//! cost no unknowns and have no surface: in a contact pair they are always the point body.

use crate::error::{check_finite_points, Error, ErrorKind, Problem, Result, Subject};
use crate::math::Vec3;

/// A point cloud whose every point is animated, in the given order.
#[derive(Clone, Debug)]
pub struct KinematicPoints {
    /// The points as given at creation (m).
    pub rest: Vec<Vec3>,
}

impl KinematicPoints {
    /// Checks the points: at least one, every coordinate finite.
    pub fn new(positions: Vec<Vec3>) -> Result<KinematicPoints> {
        if positions.is_empty() {
            let need = "a point set needs points";
            let positions = Subject::argument("positions");
            return Err(Error::input_without_value(ErrorKind::InvalidArgument, positions, Problem::Empty { need }));
        }
        check_finite_points("positions", &positions)?;
        Ok(KinematicPoints { rest: positions })
    }
}
