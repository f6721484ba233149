//! The C layer called directly from Rust, for what the C examples cannot see easily:
//! per-thread messages, check order inside a def, concurrent const calls.

use std::ffi::CStr;
use std::ptr::{null, null_mut};

use super::*;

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
        sc_world_destroy(w);
    }
}
