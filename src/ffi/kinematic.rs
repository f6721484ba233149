//! Kinematic triangle meshes and point sets: moved only by the host.

use super::args::{check_element_count, check_point_count, clear, read_elements, read_points, require, require_buffer};
use super::body::ScBodyId;
use super::opaque;
use super::status::{guard, Failure, ScStatus};
use super::world::ScWorld;

/// Adds a triangle mesh moved only by the host: all its vertices are animated, in mesh order
/// (see sc_body_set_animated_positions). `positions` holds `vertex_count` points (m, 3 floats
/// each), `triangles` holds `triangle_count` triangles (3 vertex indices each). A triangle
/// (p0, p1, p2) faces the side (p1 - p0) x (p2 - p0) points to; that side is outside. Never
/// reoriented; zero-area triangles are accepted and produce no contact sample. On failure
/// `*out_body` is {0, 0}.
///
/// # Safety
/// `world` is NULL or a live world; `positions` is NULL or valid for `3 * vertex_count`
/// reads, `triangles` for `3 * triangle_count`; `out_body` is NULL or valid for a write.
#[no_mangle]
pub unsafe extern "C" fn sc_world_add_kinematic_mesh(
    world: *mut ScWorld,
    positions: *const f32,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    out_body: *mut ScBodyId,
) -> ScStatus {
    clear(out_body, ScBodyId::default());
    guard("sc_world_add_kinematic_mesh", || {
        let w = opaque::get_mut(world, "world")?;
        require_buffer(positions, vertex_count, "positions", "vertex_count")?;
        require_buffer(triangles, triangle_count, "triangles", "triangle_count")?;
        require(out_body, "out_body")?;
        check_point_count(vertex_count, "vertex_count")?;
        // arguments left to right: the coordinates are checked before the element count
        let points = read_points(positions, vertex_count, "positions")?;
        crate::error::check_finite_points("positions", &points)?;
        check_element_count::<3>(triangle_count, "triangle_count")?;
        let id = w.add_kinematic_mesh(points, read_elements(triangles, triangle_count, "triangles")?)?;
        out_body.write(id.into());
        Ok(())
    })
}

/// Adds a point cloud moved only by the host (e.g. a sampled collider): all its points are
/// animated, in the given order (see sc_body_set_animated_positions). `positions` holds
/// `point_count` points (m, 3 floats each), at least one. A point body only: as
/// `surface_body` of a contact it is SC_ERROR_INVALID_ARGUMENT. On failure `*out_body` is
/// {0, 0}.
///
/// # Safety
/// `world` is NULL or a live world; `positions` is NULL or valid for `3 * point_count`
/// reads; `out_body` is NULL or valid for a write.
#[no_mangle]
pub unsafe extern "C" fn sc_world_add_kinematic_points(
    world: *mut ScWorld,
    positions: *const f32,
    point_count: usize,
    out_body: *mut ScBodyId,
) -> ScStatus {
    clear(out_body, ScBodyId::default());
    guard("sc_world_add_kinematic_points", || {
        let w = opaque::get_mut(world, "world")?;
        require_buffer(positions, point_count, "positions", "point_count")?;
        require(out_body, "out_body")?;
        if point_count == 0 {
            return Err(Failure::invalid_argument("point_count = 0: a point set needs points".to_string()));
        }
        check_point_count(point_count, "point_count")?;
        let id = w.add_kinematic_points(read_points(positions, point_count, "positions")?)?;
        out_body.write(id.into());
        Ok(())
    })
}
