//! Geometric checks shared by the integration tests (each test file includes this module).

use smoothcontact::{BodyId, World};

/// How far the vertices `points` of body `pb` lie on the wrong side of the faces of body
/// `sb` whose outward normal has a y component of sign `facing` (+1: upward faces, points
/// must be above them; -1: downward faces, points must be below): the max over points of
/// the vertical distance to the face above/below them, found by barycentric coordinates in
/// the x-z projection (m; <= 0 when nothing penetrates). Points over no such face count 0.
pub fn interface_depth(w: &World, sb: BodyId, facing: f64, pb: BodyId, points: &[usize]) -> f64 {
    let sp = w.positions(sb).unwrap();
    let pp = w.positions(pb).unwrap();
    let mut depth = f64::NEG_INFINITY;
    for &i in points {
        let q = pp[i];
        for tri in w.surface_triangles(sb).unwrap() {
            let [a, b, c] = tri.map(|k| sp[k as usize]);
            if (b - a).cross(&(c - a)).y * facing <= 0.0 {
                continue;
            }
            let d = (b.x - a.x) * (c.z - a.z) - (c.x - a.x) * (b.z - a.z);
            let u = ((q.x - a.x) * (c.z - a.z) - (c.x - a.x) * (q.z - a.z)) / d;
            let v = ((b.x - a.x) * (q.z - a.z) - (q.x - a.x) * (b.z - a.z)) / d;
            if u >= 0.0 && v >= 0.0 && u + v <= 1.0 {
                let y = a.y + u * (b.y - a.y) + v * (c.y - a.y);
                // facing up: penetration when the point is below the face (y - q.y > 0)
                depth = depth.max(facing * (y - q.y));
            }
        }
    }
    depth
}
