//! The implicit surface on its own: `ScImplicitSurface`, `sc_implicit_surface_create`,
//! `sc_implicit_surface_destroy`, `sc_implicit_surface_potential`.
//!
//! `sc_implicit_surface_create` checks, in order: NULL pointers (positions, triangles, def,
//! out_surface), the def cookie, the argument values left to right (vertex_count, the
//! coordinates, triangle_count, the def's fields in declaration order), then the mesh
//! contents (an index >= vertex_count, a repeated index in a triangle, and last a mesh
//! without any triangle of positive area).

use std::mem::size_of;

use super::args::{
    check_element_count, check_point_count, clear, read_elements, read_points, require, require_buffer, write_points,
};
use super::contact::ScContactDef;
use super::defs::check_def;
use super::opaque::{self, Opaque};
use super::status::{guard, guard_query, Failure, ScStatus};
use crate::contact::ContactSurface;
use crate::error::check_finite_points;
use crate::math::Vec3;
use crate::mesh::TriMesh;

/// A standalone implicit surface (opaque), for hosts that want the potential, e.g. to draw
/// it. Made by `sc_implicit_surface_create`, freed by `sc_implicit_surface_destroy`.
/// Immutable once made: `sc_implicit_surface_potential` may run on any number of threads at
/// once on the same surface.
pub struct ScImplicitSurface {
    surface: ContactSurface,
}

impl Opaque for ScImplicitSurface {
    type Inner = ContactSurface;
    fn wrap(surface: ContactSurface) -> ScImplicitSurface {
        ScImplicitSurface { surface }
    }
    fn inner(&self) -> &ContactSurface {
        &self.surface
    }
    fn inner_mut(&mut self) -> &mut ContactSurface {
        &mut self.surface
    }
}

/// The largest point_count of one query: the copies of the points and results (32 bytes a
/// point) must be addressable.
const MAX_QUERY_POINTS: usize = isize::MAX as usize / size_of::<(f64, Vec3)>();

/// Builds the implicit surface of a triangle mesh, once, from these positions: `positions`
/// holds `vertex_count` points (m, 3 floats each), `triangles` holds `triangle_count`
/// triangles (3 vertex indices each), counter-clockwise seen from outside (phi > 0); never
/// reoriented. `def->surface` is honoured (SC_SURFACE_POLYGONAL: the signed distance to the
/// mesh), as are radius_multiplier and kernel_tolerance; `def->friction` is checked but has
/// no effect, and `def->offset` is checked but not subtracted.
///
/// vertex_count 0, triangle_count 0 or a non-finite coordinate is SC_ERROR_INVALID_ARGUMENT.
/// An index >= vertex_count or a repeated index in a triangle is SC_ERROR_INVALID_MESH.
/// Zero-area triangles are accepted and carry no sample, but a mesh with no triangle of
/// positive area has no surface at all: SC_ERROR_INVALID_MESH, as is a triangle of positive
/// area given twice with opposite orientations (the message names both indices); given twice
/// with the same orientation, the repeat is accepted and ignored. On failure `*out_surface` is
/// set to NULL.
///
/// # Safety
/// `positions` is NULL or valid for `3 * vertex_count` reads, `triangles` for
/// `3 * triangle_count`; `def` is NULL or points to an `ScContactDef`; `out_surface` is NULL
/// or valid for a write.
#[no_mangle]
pub unsafe extern "C" fn sc_implicit_surface_create(
    positions: *const f32,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    def: *const ScContactDef,
    out_surface: *mut *mut ScImplicitSurface,
) -> ScStatus {
    clear(out_surface, std::ptr::null_mut());
    guard("sc_implicit_surface_create", || {
        require_buffer(positions, vertex_count, "positions", "vertex_count")?;
        require_buffer(triangles, triangle_count, "triangles", "triangle_count")?;
        require(def, "def")?;
        require(out_surface, "out_surface")?;
        let def = *def;
        check_def(&def, "def")?;
        if vertex_count == 0 {
            return Err(Failure::invalid_argument("vertex_count = 0: a surface needs vertices"));
        }
        check_point_count(vertex_count, "vertex_count")?;
        let points = read_points(positions, vertex_count, "positions")?;
        check_finite_points("positions", &points)?;
        if triangle_count == 0 {
            return Err(Failure::invalid_argument("triangle_count = 0: a surface needs triangles"));
        }
        check_element_count::<3>(triangle_count, "triangle_count")?;
        let params = def.to_params()?;
        let mesh = TriMesh::new(points, read_elements(triangles, triangle_count, "triangles")?)?;
        let surface = ContactSurface::new(&mesh.positions, &mesh.triangles, &params)?;
        out_surface.write(opaque::into_raw(surface));
        Ok(())
    })
}

/// Frees a surface. NULL is a no-op. Does not change the last error message.
///
/// # Safety
/// `surface` is NULL or a live surface from `sc_implicit_surface_create`, not used
/// afterwards (and not in use by another thread).
#[no_mangle]
pub unsafe extern "C" fn sc_implicit_surface_destroy(surface: *mut ScImplicitSurface) {
    guard_query("sc_implicit_surface_destroy", (), || opaque::free(surface));
}

/// The potential phi (m) at each of `point_count` points (3 floats each) into
/// `out_potentials` (one float per point) and, unless `out_gradients` is NULL, its gradient
/// into `out_gradients` (3 floats per point). phi < 0 inside, > 0 outside. SC_SURFACE_SMOOTH:
/// the MLS potential within the kernel radius of the samples, beyond it the background
/// potential (the signed distance to the closest sample); SC_SURFACE_POLYGONAL: the signed
/// distance to the mesh everywhere. def->offset is not subtracted. A non-finite point is
/// SC_ERROR_INVALID_ARGUMENT (the message names its index). point_count 0 is fine (the
/// pointers may then be NULL). Runs on the calling thread; any number of threads may query
/// one surface at once. On failure the output buffers are not written.
///
/// # Safety
/// `surface` is NULL or a live surface; `points` is NULL or valid for `3 * point_count`
/// reads; `out_potentials` is NULL or valid for `point_count` writes; `out_gradients` is
/// NULL or valid for `3 * point_count` writes.
#[no_mangle]
pub unsafe extern "C" fn sc_implicit_surface_potential(
    surface: *const ScImplicitSurface,
    points: *const f32,
    point_count: usize,
    out_potentials: *mut f32,
    out_gradients: *mut f32,
) -> ScStatus {
    guard("sc_implicit_surface_potential", || {
        let surface = opaque::get(surface, "surface")?;
        require_buffer(points, point_count, "points", "point_count")?;
        require_buffer(out_potentials, point_count, "out_potentials", "point_count")?;
        if point_count > MAX_QUERY_POINTS {
            return Err(Failure::invalid_argument(format!(
                "point_count = {point_count} is too large (at most {MAX_QUERY_POINTS})"
            )));
        }
        let queries = read_points(points, point_count, "points")?;
        check_finite_points("points", &queries)?;
        // Everything is computed before anything is written: a failure (even a panic)
        // leaves the output buffers alone.
        let mut phi: Vec<f64> = crate::alloc::vec_with_capacity(point_count, "potentials")?;
        let mut gradients: Vec<Vec3> = crate::alloc::vec_with_capacity(point_count, "gradients")?;
        for q in &queries {
            let (p, g) = surface.potential_gradient(q);
            phi.push(p);
            gradients.push(g);
        }
        if point_count != 0 {
            let out = std::slice::from_raw_parts_mut(out_potentials, point_count);
            for (o, p) in out.iter_mut().zip(&phi) {
                *o = *p as f32;
            }
        }
        if !out_gradients.is_null() {
            write_points(out_gradients, &gradients);
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use std::ffi::CStr;
    use std::ptr::{null, null_mut};

    use super::*;
    use crate::ffi::*;

    fn last() -> String {
        unsafe { CStr::from_ptr(sc_last_error_message()) }.to_string_lossy().into_owned()
    }

    /// The octahedron |x| + |y| + |z| = 1, counter-clockwise seen from outside.
    const OCTA_X: [f32; 18] = [1., 0., 0., -1., 0., 0., 0., 1., 0., 0., -1., 0., 0., 0., 1., 0., 0., -1.];
    const OCTA_T: [u32; 24] = [0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5];

    fn create(x: &[f32], t: &[u32], def: &ScContactDef) -> (ScStatus, *mut ScImplicitSurface) {
        let mut s = 0x10 as *mut ScImplicitSurface;
        let st = unsafe { sc_implicit_surface_create(x.as_ptr(), x.len() / 3, t.as_ptr(), t.len() / 3, def, &mut s) };
        if st != SC_OK {
            assert!(s.is_null(), "out_surface not cleared");
        }
        (st, s)
    }

    fn query(s: *const ScImplicitSurface, q: &[f32]) -> (Vec<f32>, Vec<f32>) {
        let n = q.len() / 3;
        let mut phi = vec![0f32; n];
        let mut g = vec![0f32; 3 * n];
        let st = unsafe { sc_implicit_surface_potential(s, q.as_ptr(), n, phi.as_mut_ptr(), g.as_mut_ptr()) };
        assert_eq!(st, SC_OK, "{}", last());
        (phi, g)
    }

    #[test]
    fn sign_inside_outside_and_polygonal_distance() {
        let mut def = sc_default_contact_def();
        let (st, smooth) = create(&OCTA_X, &OCTA_T, &def);
        assert_eq!(st, SC_OK, "{}", last());
        def.surface = SC_SURFACE_POLYGONAL;
        let (st, polygonal) = create(&OCTA_X, &OCTA_T, &def);
        assert_eq!(st, SC_OK, "{}", last());
        let q = [0., 0., 0., 2., 0., 0., 0.2, 0.2, 0.2, 1., 1., 1.];
        let (phi, g) = query(smooth, &q);
        assert!(phi[0] < 0.0 && phi[1] > 0.0 && phi[3] > 0.0, "{phi:?}");
        assert!(g[3] > 0.9, "{g:?}");
        let (phi, g) = query(polygonal, &q);
        // The distance from the face x + y + z = 1 is (x + y + z - 1) / sqrt(3).
        let d = |s: f32| (s - 1.0) / 3f32.sqrt();
        assert!((phi[0] - d(0.0)).abs() < 1e-6 && (phi[2] - d(0.6)).abs() < 1e-6, "{phi:?}");
        assert!((phi[3] - d(3.0)).abs() < 1e-6 && (phi[1] - 1.0).abs() < 1e-6, "{phi:?}");
        assert!((g[9] - 1.0 / 3f32.sqrt()).abs() < 1e-6, "{g:?}");
        unsafe {
            sc_implicit_surface_destroy(smooth);
            sc_implicit_surface_destroy(polygonal);
            sc_implicit_surface_destroy(null_mut());
        }
    }

    #[test]
    fn gradients_may_be_null_and_do_not_change_phi() {
        let (_, s) = create(&OCTA_X, &OCTA_T, &sc_default_contact_def());
        let q = [0.1f32, 0.2, 0.3, 0.5, 0.5, 0.1, -3., 1., 0.];
        let (phi, _) = query(s, &q);
        let mut alone = [0f32; 3];
        let st = unsafe { sc_implicit_surface_potential(s, q.as_ptr(), 3, alone.as_mut_ptr(), null_mut()) };
        assert_eq!(st, SC_OK);
        assert_eq!(phi, alone);
        // No points: the pointers may be NULL.
        let st = unsafe { sc_implicit_surface_potential(s, null(), 0, null_mut(), null_mut()) };
        assert_eq!(st, SC_OK);
        unsafe { sc_implicit_surface_destroy(s) };
    }

    #[test]
    fn create_checks_in_the_order_of_the_contract() {
        let good = sc_default_contact_def();
        let mut zeroed = good;
        zeroed.internal_cookie = 0;
        let mut s = null_mut();
        unsafe {
            let st = sc_implicit_surface_create(null(), 6, OCTA_T.as_ptr(), 8, null(), &mut s);
            assert_eq!(st, SC_ERROR_NULL_ARGUMENT);
            assert!(last().contains("positions is NULL"), "{}", last());
            let st = sc_implicit_surface_create(OCTA_X.as_ptr(), 6, OCTA_T.as_ptr(), 8, &good, null_mut());
            assert_eq!(st, SC_ERROR_NULL_ARGUMENT);
            assert!(last().contains("out_surface"), "{}", last());
            // The cookie before counts.
            let st = sc_implicit_surface_create(null(), 0, null(), 0, &zeroed, &mut s);
            assert_eq!(st, SC_ERROR_UNINITIALIZED_DEF);
        }
        assert_eq!(create(&[], &OCTA_T, &good).0, SC_ERROR_INVALID_ARGUMENT);
        assert!(last().contains("vertex_count = 0"), "{}", last());
        assert_eq!(create(&OCTA_X, &[], &good).0, SC_ERROR_INVALID_ARGUMENT);
        assert!(last().contains("triangle_count = 0"), "{}", last());
        // Coordinates, then the def's values, then the mesh contents.
        let mut x = OCTA_X;
        x[7] = f32::NAN;
        let mut t = OCTA_T;
        t[5] = 6;
        let mut def = good;
        def.kernel_tolerance = 0.0;
        assert_eq!(create(&x, &t, &def).0, SC_ERROR_INVALID_ARGUMENT);
        assert!(last().contains("positions[2]"), "{}", last());
        assert_eq!(create(&OCTA_X, &t, &def).0, SC_ERROR_INVALID_ARGUMENT);
        assert!(last().contains("def->kernel_tolerance = 0"), "{}", last());
        def = good;
        def.surface = SC_SURFACE_POLYGONAL + 1;
        assert_eq!(create(&OCTA_X, &t, &def).0, SC_ERROR_INVALID_ARGUMENT);
        assert!(last().contains("def->surface = 2"), "{}", last());
        assert_eq!(create(&OCTA_X, &t, &good).0, SC_ERROR_INVALID_MESH);
        assert!(last().contains("triangles[1]"), "{}", last());
        t[5] = t[4];
        assert_eq!(create(&OCTA_X, &t, &good).0, SC_ERROR_INVALID_MESH);
        // A mesh with no triangle of positive area has no surface.
        let flat = [0f32, 0., 0., 1., 0., 0., 2., 0., 0.];
        for model in [SC_SURFACE_SMOOTH, SC_SURFACE_POLYGONAL] {
            def = good;
            def.surface = model;
            assert_eq!(create(&flat, &[0, 1, 2, 2, 1, 0], &def).0, SC_ERROR_INVALID_MESH);
            assert!(last().contains("positive area"), "{}", last());
        }
        // ... but zero-area triangles next to good ones are accepted.
        let mut x = [0f32; 21];
        x[..18].copy_from_slice(&OCTA_X);
        x[18..].copy_from_slice(&[1., 0., 0.]);
        let mut t = OCTA_T.to_vec();
        t.extend_from_slice(&[0, 6, 2]);
        let (st, s) = create(&x, &t, &good);
        assert_eq!(st, SC_OK, "{}", last());
        unsafe { sc_implicit_surface_destroy(s) };
    }

    #[test]
    fn non_finite_points_are_refused_by_index_and_nothing_is_written() {
        let (_, s) = create(&OCTA_X, &OCTA_T, &sc_default_contact_def());
        let mut q = [0f32; 12];
        q[10] = f32::INFINITY;
        let mut phi = [5f32; 4];
        let mut g = [5f32; 12];
        unsafe {
            let st = sc_implicit_surface_potential(s, q.as_ptr(), 4, phi.as_mut_ptr(), g.as_mut_ptr());
            assert_eq!(st, SC_ERROR_INVALID_ARGUMENT);
            assert!(last().contains("points[3]"), "{}", last());
            assert!(phi.iter().chain(&g).all(|&v| v == 5.0));
            let st = sc_implicit_surface_potential(null(), q.as_ptr(), 4, phi.as_mut_ptr(), null_mut());
            assert_eq!(st, SC_ERROR_NULL_ARGUMENT);
            let st = sc_implicit_surface_potential(s, q.as_ptr(), 4, null_mut(), g.as_mut_ptr());
            assert_eq!(st, SC_ERROR_NULL_ARGUMENT);
            assert!(last().contains("out_potentials"), "{}", last());
            let st = sc_implicit_surface_potential(s, q.as_ptr(), usize::MAX, phi.as_mut_ptr(), null_mut());
            assert_eq!(st, SC_ERROR_INVALID_ARGUMENT);
            assert!(phi.iter().all(|&v| v == 5.0));
            sc_implicit_surface_destroy(s);
        }
    }

    #[test]
    fn concurrent_queries_agree_bitwise() {
        let (_, s) = create(&OCTA_X, &OCTA_T, &sc_default_contact_def());
        let shared = s as usize;
        let q: Vec<f32> = (0..300).map(|i| ((i * 37 % 101) as f32 / 50.0) - 1.0).collect();
        let results: Vec<_> = (0..4)
            .map(|_| {
                let q = q.clone();
                std::thread::spawn(move || query(shared as *const ScImplicitSurface, &q))
            })
            .map(|h| h.join().unwrap())
            .collect();
        assert!(results.windows(2).all(|r| r[0] == r[1]));
        unsafe { sc_implicit_surface_destroy(s) };
    }
}
