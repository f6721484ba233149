//! The C layer called directly from Rust, for what the C examples cannot see easily:
//! per-thread messages, check order inside a def, concurrent const calls.

use std::ffi::CStr;
use std::ptr::{null, null_mut};

use super::*;
use crate::math::Vec3;

fn last() -> String {
    unsafe { CStr::from_ptr(sc_last_error_message()) }.to_string_lossy().into_owned()
}

fn world() -> *mut ScWorld {
    let def = sc_default_world_def();
    let mut w = null_mut();
    assert_eq!(unsafe { sc_world_create(&def, &mut w) }, SC_OK, "{}", last());
    w
}

const TET_X: [f32; 12] = [0., 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1.];
const TET_T: [u32; 4] = [0, 1, 2, 3];

fn add_tet(w: *mut ScWorld, def: &ScSolidDef) -> (ScStatus, ScBodyId) {
    let mut id = ScBodyId { index: 9, generation: 9 };
    let st = unsafe { sc_world_add_solid(w, def, TET_X.as_ptr(), 4, TET_T.as_ptr(), 1, &mut id) };
    (st, id)
}

#[test]
fn create_clears_out_world_on_failure_and_destroy_accepts_null() {
    let mut def = sc_default_world_def();
    def.tolerance = f64::NAN;
    let mut w = 0x10 as *mut ScWorld;
    assert_eq!(unsafe { sc_world_create(&def, &mut w) }, SC_ERROR_INVALID_ARGUMENT);
    assert!(w.is_null());
    assert!(last().contains("tolerance"), "{}", last());
    unsafe { sc_world_destroy(null_mut()) };
    assert!(last().contains("tolerance"), "destroy(NULL) reset the message");
}

#[test]
fn messages_are_per_thread() {
    let w = world();
    assert_eq!(unsafe { sc_world_step(w, -1.0) }, SC_ERROR_INVALID_ARGUMENT);
    let here = last();
    assert!(here.starts_with("sc_world_step: "), "{here}");
    let there = std::thread::spawn(last).join().unwrap();
    assert_eq!(there, "");
    assert_eq!(last(), here);
    unsafe { sc_world_destroy(w) };
}

#[test]
fn solid_def_fields_are_checked_in_order() {
    let w = world();
    let mut def = sc_default_solid_def();
    def.density = -1.0;
    def.model = 7;
    let (st, id) = add_tet(w, &def);
    assert_eq!(st, SC_ERROR_INVALID_ARGUMENT);
    assert_eq!(id, ScBodyId::default());
    assert!(last().contains("density"), "{}", last());
    def.density = 1000.0;
    let (st, _) = add_tet(w, &def);
    assert_eq!(st, SC_ERROR_INVALID_ARGUMENT);
    assert!(last().contains("model = 7"), "{}", last());
    def.model = SC_ELASTIC_NEO_HOOKEAN;
    def.poisson_ratio = -0.1;
    assert_eq!(add_tet(w, &def).0, SC_ERROR_INVALID_ARGUMENT);
    def.poisson_ratio = 0.3;
    let (st, id) = add_tet(w, &def);
    assert_eq!(st, SC_OK, "{}", last());
    assert_ne!(id.generation, 0);
    assert_eq!(last(), "");
    unsafe { sc_world_destroy(w) };
}

#[test]
fn cookie_comes_after_null_and_before_values() {
    let w = world();
    let mut def = sc_default_solid_def();
    def.internal_cookie = 0;
    def.density = f64::NAN;
    assert_eq!(add_tet(w, &def).0, SC_ERROR_UNINITIALIZED_DEF);
    let mut id = ScBodyId::default();
    let st = unsafe { sc_world_add_solid(w, &def, null(), 4, TET_T.as_ptr(), 1, &mut id) };
    assert_eq!(st, SC_ERROR_NULL_ARGUMENT);
    unsafe { sc_world_destroy(w) };
}

#[test]
fn external_forces_null_clears_with_zero_or_the_vertex_count() {
    let w = world();
    let (st, id) = add_tet(w, &sc_default_solid_def());
    assert_eq!(st, SC_OK);
    let f = [1.0f32; 12];
    unsafe {
        assert_eq!(sc_body_set_external_forces(w, id, f.as_ptr(), 4), SC_OK);
        assert_eq!(sc_body_set_external_forces(w, id, null(), 0), SC_OK);
        assert_eq!(sc_body_set_external_forces(w, id, null(), 4), SC_OK);
        assert_eq!(sc_body_set_external_forces(w, id, null(), 5), SC_ERROR_INVALID_ARGUMENT);
        sc_world_destroy(w);
    }
}

/// Known answer: with zero gravity, a uniform per-vertex force f on a free single tet at rest
/// moves it rigidly. Backward Euler, M (v1 - v0) / h = f + f_el(x0 + h v1): the rigid
/// translation x0 + h^2 f / m (every vertex has the same lumped mass m = rho V / 4) has
/// f_el = 0 (rest shape; no damping force either), so it is the exact solution and
/// dv = h f / m on every vertex, to round-off. After clearing the forces with NULL the
/// tet keeps that velocity: dv = 0.
#[test]
fn external_forces_give_h_f_over_m_and_clearing_them_stops_the_acceleration() {
    let mut wdef = sc_default_world_def();
    wdef.gravity = [0.0; 3];
    let mut w = null_mut();
    assert_eq!(unsafe { sc_world_create(&wdef, &mut w) }, SC_OK, "{}", last());
    let sdef = sc_default_solid_def();
    let (st, id) = add_tet(w, &sdef);
    assert_eq!(st, SC_OK);
    // the unit right tet: V = 1/6, lumped mass rho V / 4 per vertex
    let m = sdef.density / 6.0 / 4.0;
    let rust_id = crate::BodyId::from(id);
    let masses = unsafe { (*w).world.masses(rust_id).unwrap().to_vec() };
    assert!(masses.iter().all(|&mv| (mv - m).abs() <= 1e-14 * m), "masses {masses:?} vs rho V / 4 = {m}");
    let force = [1.0f32, -2.0, 0.5];
    let f: Vec<f32> = (0..4).flat_map(|_| force).collect();
    let h = 0.01;
    let want: Vec<f64> = force.iter().map(|&c| h * c as f64 / m).collect();
    unsafe {
        assert_eq!(sc_body_set_external_forces(w, id, f.as_ptr(), 4), SC_OK);
        assert_eq!(sc_world_step(w, h), SC_OK, "{}", last());
        // f64, from the world itself: exact to round-off. The velocity comes from positions
        // of size ~1 m (v = (x1 - x0) / h), so round-off is a few eps |x| / h = 2.2e-14 m/s
        // per eps, against dv ~ 2.4e-4 m/s: 4 eps |x|_max / h (8.9e-14 m/s; measured 6.9e-15).
        let round = 4.0 * f64::EPSILON * 1.0 / h;
        let v1 = (*w).world.velocities(rust_id).unwrap().to_vec();
        for v in &v1 {
            for k in 0..3 {
                assert!((v[k] - want[k]).abs() <= round, "dv {v:?} vs h f / m = {want:?}");
            }
        }
        // the C read-back: the same numbers rounded to f32
        let mut vc = [0f32; 12];
        assert_eq!(sc_body_get_velocities(w, id, vc.as_mut_ptr(), 4), SC_OK);
        for (i, c) in vc.iter().enumerate() {
            assert_eq!(*c, v1[i / 3][i % 3] as f32, "f32 read-back of velocity component {i}");
        }
        // cleared: no acceleration in the next step
        assert_eq!(sc_body_set_external_forces(w, id, null(), 0), SC_OK);
        assert_eq!(sc_world_step(w, h), SC_OK, "{}", last());
        let v2 = (*w).world.velocities(rust_id).unwrap().to_vec();
        for (a, b) in v2.iter().zip(&v1) {
            assert!((a - b).norm() <= round, "dv after clearing: {:?}", a - b);
        }
        sc_world_destroy(w);
    }
}

#[test]
fn const_calls_run_concurrently() {
    let w = world();
    let (st, id) = add_tet(w, &sc_default_solid_def());
    assert_eq!(st, SC_OK);
    assert_eq!(unsafe { sc_world_step(w, 0.01) }, SC_OK, "{}", last());
    let shared = w as usize;
    let readers: Vec<_> = (0..4)
        .map(|_| {
            std::thread::spawn(move || {
                let w = shared as *const ScWorld;
                let mut x = [0f32; 12];
                for _ in 0..200 {
                    assert_eq!(unsafe { sc_body_get_positions(w, id, x.as_mut_ptr(), 4) }, SC_OK);
                }
                x
            })
        })
        .map(|h| h.join().unwrap())
        .collect();
    assert!(readers.windows(2).all(|p| p[0] == p[1]));
    unsafe { sc_world_destroy(w) };
}

#[test]
fn surface_triangles_count_then_fill() {
    let w = world();
    let (_, id) = add_tet(w, &sc_default_solid_def());
    let mut n = 99usize;
    unsafe {
        assert_eq!(sc_body_get_surface_triangles(w, id, null_mut(), 0, &mut n), SC_OK);
        assert_eq!(n, 4);
        let mut t = [u32::MAX; 12];
        assert_eq!(sc_body_get_surface_triangles(w, id, t.as_mut_ptr(), 3, &mut n), SC_ERROR_INVALID_ARGUMENT);
        assert_eq!(n, 0);
        assert!(t.iter().all(|&v| v == u32::MAX));
        assert_eq!(sc_body_get_surface_triangles(w, id, t.as_mut_ptr(), 4, &mut n), SC_OK);
        assert_eq!(n, 4);
        assert!(t.iter().all(|&v| v < 4));
        // exactly the four faces of the tet, each once ...
        let mut faces: Vec<[u32; 3]> = t
            .chunks(3)
            .map(|c| {
                let mut f = [c[0], c[1], c[2]];
                f.sort_unstable();
                f
            })
            .collect();
        faces.sort_unstable();
        assert_eq!(faces, vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]], "{t:?}");
        // ... each oriented outward: normal . (face centroid - tet centroid) > 0
        let p = |i: u32| {
            Vec3::new(TET_X[3 * i as usize] as f64, TET_X[3 * i as usize + 1] as f64, TET_X[3 * i as usize + 2] as f64)
        };
        let centre = (p(0) + p(1) + p(2) + p(3)) / 4.0;
        for c in t.chunks(3) {
            let (a, b, d) = (p(c[0]), p(c[1]), p(c[2]));
            let normal = (b - a).cross(&(d - a));
            assert!(normal.dot(&((a + b + d) / 3.0 - centre)) > 0.0, "face {c:?} faces inward");
        }
        sc_world_destroy(w);
    }
}

/// The core's errors are values in Rust terms; the C layer words the same values in C terms,
/// exactly as the C contract's messages read (these strings are the messages of the library
/// before the core's errors became values).
#[test]
fn core_errors_are_rust_shaped_and_worded_in_c_terms_here() {
    use crate::error::{Detail, Params, Problem, Subject};
    use crate::mesh::TetMesh;
    use crate::world::ElasticModel;
    use crate::{SolidParams, WorldSettings};
    let c = |e: crate::Error| super::status::Failure::from(e).message;

    let e = WorldSettings { tolerance: 0.0, ..WorldSettings::default() }.validate().unwrap_err();
    let Detail::Input(input) = &e.detail else { panic!("{e}") };
    assert_eq!(input.subject, Subject::Field { of: Params::World, name: "tolerance", index: None });
    assert_eq!((input.value.as_deref(), &input.problem), (Some("0"), &Problem::Must("finite and > 0")));
    assert_eq!(e.message(), "WorldSettings.tolerance = 0 must be finite and > 0");
    assert_eq!(c(e), "def->tolerance = 0 must be finite and > 0");

    let g = Vec3::new(0.0, 0.0, f64::INFINITY);
    let e = WorldSettings { gravity: g, ..WorldSettings::default() }.validate().unwrap_err();
    assert_eq!(e.message(), "WorldSettings.gravity[2] = inf is not finite");
    assert_eq!(c(e), "def->gravity[2] = inf is not finite");

    let nh = SolidParams { poisson_ratio: -0.25, model: ElasticModel::NeoHookean, ..SolidParams::default() };
    let e = nh.validate().unwrap_err();
    assert_eq!(
        e.message(),
        "SolidParams.poisson_ratio = -0.25 must be >= 0 for ElasticModel::NeoHookean (lambda < 0 makes it unbounded below)"
    );
    assert_eq!(
        c(e),
        "def->poisson_ratio = -0.25 must be >= 0 for SC_ELASTIC_NEO_HOOKEAN (lambda < 0 makes it unbounded below)"
    );

    let x: Vec<Vec3> = TET_X.chunks(3).map(|p| Vec3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect();
    let e = TetMesh::new(vec![], vec![[0, 1, 2, 3]]).unwrap_err();
    assert_eq!(e.message(), "positions is empty: a solid needs vertices");
    assert_eq!(c(e), "vertex_count = 0: a solid needs vertices");
    let e = TetMesh::new(x.clone(), vec![]).unwrap_err();
    assert_eq!(c(e), "tet_count = 0: a solid needs at least one tet");
    let e = TetMesh::new(x.clone(), vec![[0, 1, 2, 7]]).unwrap_err();
    assert_eq!(e.kind, crate::ErrorKind::InvalidMesh);
    assert_eq!(e.message(), "tets[0] corner 3 is vertex 7, but there are 4 vertices");
    assert_eq!(c(e), "tets[0] corner 3 is vertex 7, but vertex_count = 4");

    let e = crate::body::Animated::from_list(&[3, 1, 3], &x).unwrap_err();
    assert_eq!(e.input_detail().unwrap().subject, Subject::argument("vertex_indices").at(2));
    assert_eq!(c(e), "vertex_indices[2] = 3 repeats vertex_indices[0]");

    // The Rust API takes gravity as one vector; the C function has three arguments.
    let w = world();
    let e = unsafe { &mut *w }.world.set_gravity(Vec3::new(0.0, f64::NAN, 0.0)).unwrap_err();
    assert_eq!(e.message(), "gravity[1] = NaN is not finite");
    assert_eq!(unsafe { sc_world_set_gravity(w, 0.0, f64::NAN, 0.0) }, SC_ERROR_INVALID_ARGUMENT);
    assert_eq!(last(), "sc_world_set_gravity: gy = NaN is not finite");
    unsafe { sc_world_destroy(w) };
}

#[test]
fn body_is_valid_answers_without_touching_the_last_error() {
    let a = world();
    let b = world();
    let (st, body) = add_tet(a, &sc_default_solid_def());
    assert_eq!(st, SC_OK, "{}", last());
    let (st, other) = add_tet(b, &sc_default_solid_def());
    assert_eq!(st, SC_OK, "{}", last());
    // A failed call leaves a message that the queries below must keep.
    assert_eq!(unsafe { sc_world_step(a, f64::NAN) }, SC_ERROR_INVALID_ARGUMENT);
    let kept = last();
    unsafe {
        assert_eq!(sc_body_is_valid(a, body), 1);
        assert_eq!(sc_body_is_valid(b, body), 0, "a body of another world");
        assert_eq!(sc_body_is_valid(a, other), 0, "a body of another world");
        assert_eq!(sc_body_is_valid(null(), body), 0, "NULL world");
        assert_eq!(sc_body_is_valid(a, ScBodyId { index: body.index, generation: 0 }), 0, "generation 0");
        assert_eq!(sc_body_is_valid(a, ScBodyId { index: 1000, generation: body.generation }), 0, "unknown index");
        assert_eq!(sc_body_is_valid(a, ScBodyId::default()), 0, "{{0, 0}}");
    }
    assert_eq!(last(), kept);
    assert_eq!(unsafe { sc_world_remove_body(a, body) }, SC_OK);
    assert_eq!(unsafe { sc_body_is_valid(a, body) }, 0, "a removed body");
    unsafe {
        sc_world_destroy(a);
        sc_world_destroy(b);
    }
}
