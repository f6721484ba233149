//! Contact between bodies: `ScSurfaceModel`, `ScContactDef`, `sc_world_add_contact`,
//! `sc_world_add_contact_group`, `sc_world_remove_contact`, `sc_body_get_contact_impulses`.
//!
//! `sc_world_add_contact` checks, in order: NULL pointers (world, def), the handles
//! (surface_body, then point_body), the def cookie, the def's fields in declaration order
//! (but not `self_contact`, which only the group call reads), then the pair itself (a
//! kinematic or rigid body with itself, a surface body without triangles, two kinematic
//! bodies, a pair already declared; all SC_ERROR_INVALID_ARGUMENT).
//!
//! `sc_world_add_contact_group` checks, in order: NULL pointers (world, def, then bodies
//! when body_count > 0), body_count, the handles in list order (`bodies[k]`), the def
//! cookie, the def's fields in declaration order (`self_contact` last: 0 or 1), then
//! `World::add_contact_group` (a surface that
//! cannot be built).

use super::args::{check_id_count, require, require_buffer, write_points};
use super::body::{check_body, check_vertex_buffer, ScBodyId};
use super::defs::{check_def, Def};
use super::enums::{c_enum, CEnum};
use super::opaque;
use super::status::{guard, guard_query, FfiResult, ScStatus};
use super::world::ScWorld;
use crate::contact::{ContactParams, SurfaceModel};

/// Which potential a contact surface uses. Read as a 32-bit integer; unknown values are
/// refused with SC_ERROR_INVALID_ARGUMENT. (A `uint32_t` typedef with constants, so that no
/// value is undefined behaviour.)
pub type ScSurfaceModel = u32;

/// The MLS implicit surface (the paper's method); the default.
pub const SC_SURFACE_SMOOTH: ScSurfaceModel = 0;
/// Baseline: signed distance to the triangle mesh.
pub const SC_SURFACE_POLYGONAL: ScSurfaceModel = 1;

/// Parameters of a contact pair, or of a standalone implicit surface. Make it with
/// `sc_default_contact_def()`, then edit the fields.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScContactDef {
    /// Coulomb coefficient mu, >= 0 and finite; default 0.
    pub friction: f64,
    /// Scales the local sample spacing, > 0 and finite; default 1.5. The smooth surface
    /// splits each triangle into samples no longer than the local spacing (at most the
    /// surface's rest bounding-box diagonal / 32); each sample's kernel radius is
    /// radius_multiplier x its largest centroid-to-corner distance at rest. The polygonal
    /// model constrains points within radius_multiplier x the largest centroid-to-vertex
    /// distance over the triangles.
    pub radius_multiplier: f64,
    /// eps of the local kernel, > 0 and finite; default 1e-3.
    pub kernel_tolerance: f64,
    /// Contact offset (m), finite; default 0: points are kept at phi >= offset.
    pub offset: f64,
    /// Default SC_SURFACE_SMOOTH.
    pub surface: ScSurfaceModel,
    /// 0 or 1, default 0; only read by sc_world_add_contact_group: 1 also declares each
    /// solid and shell against itself.
    pub self_contact: u32,
    /// Set by sc_default_contact_def; do not touch.
    pub internal_cookie: u32,
}

impl Def for ScContactDef {
    const COOKIE: u32 = 0x5343_6364; // "SCcd"
    const TYPE_NAME: &'static str = "ScContactDef";
    const MAKER: &'static str = "sc_default_contact_def";
    fn cookie(&self) -> u32 {
        self.internal_cookie
    }
}

c_enum!(SurfaceModel as ScSurfaceModel {
    SC_SURFACE_SMOOTH => SurfaceModel::Smooth,
    SC_SURFACE_POLYGONAL => SurfaceModel::Polygonal,
});

impl ScContactDef {
    /// The Rust parameters, checked field by field in declaration order (the first bad
    /// field is reported): the doubles, then `surface`. The kernel is the default one (the
    /// kernel choice is a Rust-only option).
    pub(crate) fn to_params(self) -> FfiResult<ContactParams> {
        let mut params = ContactParams {
            friction: self.friction,
            radius_multiplier: self.radius_multiplier,
            kernel_tolerance: self.kernel_tolerance,
            offset: self.offset,
            ..ContactParams::default()
        };
        params.validate()?;
        params.surface = SurfaceModel::from_c(self.surface, "def->surface")?;
        Ok(params)
    }

    /// `self_contact` as a flag: 0 or 1, else SC_ERROR_INVALID_ARGUMENT naming it.
    pub(crate) fn self_contact(self) -> FfiResult<bool> {
        match self.self_contact {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(super::status::Failure::invalid_argument(format!("def->self_contact = {v} must be 0 or 1"))),
        }
    }
}

/// The default contact parameters, with the cookie set. Does not change the last error
/// message.
#[no_mangle]
pub extern "C" fn sc_default_contact_def() -> ScContactDef {
    let broken = ScContactDef {
        friction: 0.0,
        radius_multiplier: 0.0,
        kernel_tolerance: 0.0,
        offset: 0.0,
        surface: SC_SURFACE_SMOOTH,
        self_contact: 0,
        internal_cookie: 0,
    };
    guard_query("sc_default_contact_def", broken, || {
        let p = ContactParams::default();
        ScContactDef {
            friction: p.friction,
            radius_multiplier: p.radius_multiplier,
            kernel_tolerance: p.kernel_tolerance,
            offset: p.offset,
            surface: p.surface.to_c(),
            self_contact: 0,
            internal_cookie: ScContactDef::COOKIE,
        }
    })
}

/// Declares contact: the points of `point_body` (a solid's boundary vertices, or every
/// vertex of a kinematic mesh) are kept at phi >= def->offset, phi being the potential of
/// the surface of `surface_body` (a solid's outward boundary, or a mesh's own triangles).
/// The surface's kernel radius is fixed from the surface body's rest shape. An ordered pair
/// may be declared once; declare the reverse pair too for two-way surface contact.
/// `surface_body == point_body` declares a solid or shell against itself (self-contact: a
/// point ignores its own surface near it at rest). A kinematic or rigid body with itself, a
/// second declaration, or two kinematic bodies: SC_ERROR_INVALID_ARGUMENT (checked after
/// the def's fields). A shell as the surface is a sheet with two sides: points are kept
/// `thickness / 2 + offset` off it on either side. `def->self_contact` is not read (only
/// sc_world_add_contact_group reads it).
///
/// # Safety
/// `world` is NULL or a live world; `def` is NULL or points to an `ScContactDef`.
#[no_mangle]
pub unsafe extern "C" fn sc_world_add_contact(
    world: *mut ScWorld,
    surface_body: ScBodyId,
    point_body: ScBodyId,
    def: *const ScContactDef,
) -> ScStatus {
    guard("sc_world_add_contact", || {
        let w = opaque::get_mut(world, "world")?;
        require(def, "def")?;
        let (surface_id, _) = check_body(w, surface_body, "surface_body")?;
        let (point_id, _) = check_body(w, point_body, "point_body")?;
        let def = *def;
        check_def(&def, "def")?;
        let params = def.to_params()?;
        w.add_contact(surface_id, point_id, &params)?;
        Ok(())
    })
}

/// Declares every pair among the `body_count` bodies of `bodies`: both orders of each pair
/// of distinct bodies, skipping pairs of two kinematic bodies, pairs whose surface body has
/// no triangles (kinematic point sets, point-sampled rigid bodies: they stay point bodies)
/// and pairs already declared (a body listed twice yields its pairs once). The pairs are
/// declared in list order: each body in turn as the surface body, with each other body in
/// list order as the point body (the same order as declaring them one by one that way).
/// `def->self_contact` must be 0 or 1; 1 also declares each solid and shell of the list
/// against itself (at its place in the double loop). All or nothing: on failure no
/// pair is added. An empty list, or one whose pairs are all skipped, is SC_OK. Pairs whose
/// bodies are far apart cost (almost) nothing: a step tests them by bounding boxes first.
///
/// Checked in order: NULL world or def, then NULL `bodies` with `body_count` > 0
/// (SC_ERROR_NULL_ARGUMENT); a `body_count` that could not be a buffer
/// (SC_ERROR_INVALID_ARGUMENT); each `bodies[k]` (SC_ERROR_INVALID_HANDLE); the def's cookie
/// and fields; then the pairs (a surface that cannot be built: as sc_world_add_contact).
///
/// # Safety
/// `world` is NULL or a live world; `def` is NULL or points to an `ScContactDef`; `bodies`
/// is NULL or valid for reading `body_count` `ScBodyId`s.
#[no_mangle]
pub unsafe extern "C" fn sc_world_add_contact_group(
    world: *mut ScWorld,
    bodies: *const ScBodyId,
    body_count: usize,
    def: *const ScContactDef,
) -> ScStatus {
    guard("sc_world_add_contact_group", || {
        let w = opaque::get_mut(world, "world")?;
        require(def, "def")?;
        require_buffer(bodies, body_count, "bodies", "body_count")?;
        check_id_count::<ScBodyId>(body_count, "body_count")?;
        let mut ids = crate::alloc::vec_with_capacity(body_count, "the list of bodies")?;
        if body_count > 0 {
            for (k, &body) in std::slice::from_raw_parts(bodies, body_count).iter().enumerate() {
                let id = crate::body::BodyId::from(body);
                if !w.contains(id) {
                    check_body(w, body, &format!("bodies[{k}]"))?; // the error, named
                }
                ids.push(id);
            }
        }
        let def = *def;
        check_def(&def, "def")?;
        let params = def.to_params()?;
        let self_contact = def.self_contact()?;
        w.add_contact_group(&ids, &params, self_contact)?;
        Ok(())
    })
}

/// Removes the declared pair (surface_body, point_body); the reverse pair, if declared,
/// stays. A pair that was not declared is SC_ERROR_INVALID_ARGUMENT. Removing a body
/// removes its pairs by itself.
///
/// # Safety
/// `world` is NULL or a live world.
#[no_mangle]
pub unsafe extern "C" fn sc_world_remove_contact(
    world: *mut ScWorld,
    surface_body: ScBodyId,
    point_body: ScBodyId,
) -> ScStatus {
    guard("sc_world_remove_contact", || {
        let w = opaque::get_mut(world, "world")?;
        let (surface_id, _) = check_body(w, surface_body, "surface_body")?;
        let (point_id, _) = check_body(w, point_body, "point_body")?;
        w.remove_contact(surface_id, point_id)?;
        Ok(())
    })
}

/// The impulse (N s, world axes) that acted on each vertex of the body during the last step:
/// normal plus friction, summed over all its contact pairs (as points and as surface) and all
/// committed substeps; `vertex_count` points, 3 floats each, and `vertex_count` must equal the
/// body's vertex count. A block resting on a ground facing +y receives +y impulses summing to
/// its weight times dt; the ground receives the opposite. Zero before the first step. On
/// failure the buffer is not written.
///
/// # Safety
/// `world` is NULL or a live world; `out_impulses` is NULL or valid for `3 * vertex_count`
/// writes.
#[no_mangle]
pub unsafe extern "C" fn sc_body_get_contact_impulses(
    world: *const ScWorld,
    body: ScBodyId,
    out_impulses: *mut f32,
    vertex_count: usize,
) -> ScStatus {
    guard("sc_body_get_contact_impulses", || {
        let w = opaque::get(world, "world")?;
        let id = check_vertex_buffer(w, body, out_impulses, vertex_count, "out_impulses")?;
        write_points(out_impulses, w.contact_impulses(id)?);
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

    const TET_X: [f32; 12] = [0., 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1.];
    const TET_T: [u32; 4] = [0, 1, 2, 3];
    const GROUND_X: [f32; 12] = [-2., -0.1, -2., 2., -0.1, -2., 2., -0.1, 2., -2., -0.1, 2.];
    const GROUND_T: [u32; 6] = [0, 2, 1, 0, 3, 2];

    /// A world with a tet, a kinematic ground and a second kinematic mesh.
    struct Scene {
        w: *mut ScWorld,
        tet: ScBodyId,
        ground: ScBodyId,
        plate: ScBodyId,
    }

    impl Scene {
        fn new() -> Scene {
            let def = sc_default_world_def();
            let mut w = null_mut();
            let mut tet = ScBodyId::default();
            let mut ground = ScBodyId::default();
            let mut plate = ScBodyId::default();
            unsafe {
                assert_eq!(sc_world_create(&def, &mut w), SC_OK);
                let sdef = sc_default_solid_def();
                let st = sc_world_add_solid(w, &sdef, TET_X.as_ptr(), 4, TET_T.as_ptr(), 1, &mut tet);
                assert_eq!(st, SC_OK, "{}", last());
                for id in [&mut ground, &mut plate] {
                    let st = sc_world_add_kinematic_mesh(w, GROUND_X.as_ptr(), 4, GROUND_T.as_ptr(), 2, id);
                    assert_eq!(st, SC_OK, "{}", last());
                }
            }
            Scene { w, tet, ground, plate }
        }
    }

    impl Drop for Scene {
        fn drop(&mut self) {
            unsafe { sc_world_destroy(self.w) };
        }
    }

    #[test]
    fn default_def_matches_the_contract_and_has_its_own_cookie() {
        let d = sc_default_contact_def();
        assert_eq!((d.friction, d.radius_multiplier, d.kernel_tolerance, d.offset), (0.0, 1.5, 1e-3, 0.0));
        assert_eq!(d.surface, SC_SURFACE_SMOOTH);
        assert_ne!(d.internal_cookie, 0);
        assert_ne!(d.internal_cookie, sc_default_world_def().internal_cookie);
        assert_ne!(d.internal_cookie, sc_default_solid_def().internal_cookie);
        assert_eq!(d.self_contact, 0);
        assert_eq!(std::mem::size_of::<ScContactDef>(), 48);
        assert_eq!(std::mem::offset_of!(ScContactDef, self_contact), 36);
        assert_eq!(std::mem::offset_of!(ScContactDef, internal_cookie), 40);
        assert_eq!(d.to_params().unwrap(), ContactParams::default());
    }

    #[test]
    fn add_contact_checks_in_the_order_of_the_contract() {
        let s = Scene::new();
        let good = sc_default_contact_def();
        let mut zeroed = good;
        zeroed.internal_cookie = 0;
        zeroed.friction = -1.0;
        let removed = {
            let mut id = ScBodyId::default();
            let st = unsafe { sc_world_add_kinematic_mesh(s.w, GROUND_X.as_ptr(), 4, GROUND_T.as_ptr(), 2, &mut id) };
            assert_eq!(st, SC_OK);
            assert_eq!(unsafe { sc_world_remove_body(s.w, id) }, SC_OK);
            id
        };
        unsafe {
            assert_eq!(sc_world_add_contact(null_mut(), s.ground, s.tet, &good), SC_ERROR_NULL_ARGUMENT);
            assert!(last().contains("world is NULL"), "{}", last());
            // NULL before handles, handles before the cookie, surface_body before point_body.
            assert_eq!(sc_world_add_contact(s.w, removed, s.tet, null()), SC_ERROR_NULL_ARGUMENT);
            assert!(last().contains("def is NULL"), "{}", last());
            assert_eq!(sc_world_add_contact(s.w, removed, removed, &zeroed), SC_ERROR_INVALID_HANDLE);
            assert!(last().starts_with("sc_world_add_contact: surface_body = "), "{}", last());
            assert_eq!(sc_world_add_contact(s.w, s.ground, removed, &zeroed), SC_ERROR_INVALID_HANDLE);
            assert!(last().contains("point_body = "), "{}", last());
            // The cookie before values, values before the pair.
            assert_eq!(sc_world_add_contact(s.w, s.tet, s.tet, &zeroed), SC_ERROR_UNINITIALIZED_DEF);
            assert!(last().contains("ScContactDef"), "{}", last());
            let mut def = good;
            def.friction = -1.0;
            def.surface = 9;
            assert_eq!(sc_world_add_contact(s.w, s.tet, s.tet, &def), SC_ERROR_INVALID_ARGUMENT);
            assert!(last().contains("def->friction = -1"), "{}", last());
            def.friction = 0.5;
            assert_eq!(sc_world_add_contact(s.w, s.ground, s.tet, &def), SC_ERROR_INVALID_ARGUMENT);
            assert!(last().contains("def->surface = 9"), "{}", last());
            assert_eq!(sc_world_add_contact(s.w, s.ground, s.ground, &good), SC_ERROR_INVALID_ARGUMENT);
            assert!(last().contains("kinematic: it cannot meet itself"), "{}", last());
            assert_eq!(sc_world_add_contact(s.w, s.ground, s.plate, &good), SC_ERROR_INVALID_ARGUMENT);
            assert!(last().contains("kinematic"), "{}", last());
            // A good pair, then the same pair again; the reverse pair is another pair.
            assert_eq!(sc_world_add_contact(s.w, s.ground, s.tet, &good), SC_OK, "{}", last());
            assert_eq!(last(), "");
            assert_eq!(sc_world_add_contact(s.w, s.ground, s.tet, &good), SC_ERROR_INVALID_ARGUMENT);
            assert!(last().contains("already declared"), "{}", last());
            def.surface = SC_SURFACE_POLYGONAL;
            assert_eq!(sc_world_add_contact(s.w, s.tet, s.ground, &def), SC_OK, "{}", last());
        }
    }

    #[test]
    fn add_contact_group_checks_in_the_order_of_the_contract_and_adds_all_or_nothing() {
        let s = Scene::new();
        let pairs = || unsafe { opaque::get(s.w as *const ScWorld, "world") }.unwrap().contact_pairs().count();
        let good = sc_default_contact_def();
        let mut zeroed = good;
        zeroed.internal_cookie = 0;
        let list = [s.ground, s.tet, s.plate];
        let with_bad = [s.ground, s.tet, ScBodyId { index: 7, generation: 3 }];
        let group = |bodies: *const ScBodyId, n: usize, def: *const ScContactDef| unsafe {
            sc_world_add_contact_group(s.w, bodies, n, def)
        };
        unsafe {
            assert_eq!(sc_world_add_contact_group(null_mut(), list.as_ptr(), 3, &good), SC_ERROR_NULL_ARGUMENT);
            assert!(last().contains("world is NULL"), "{}", last());
        }
        // NULL before the count, the count before the handles, handles before the cookie
        assert_eq!(group(with_bad.as_ptr(), 3, null()), SC_ERROR_NULL_ARGUMENT);
        assert!(last().contains("def is NULL"), "{}", last());
        assert_eq!(group(null(), 2, &zeroed), SC_ERROR_NULL_ARGUMENT);
        assert_eq!(last(), "sc_world_add_contact_group: bodies is NULL but body_count = 2");
        assert_eq!(group(list.as_ptr(), usize::MAX, &zeroed), SC_ERROR_INVALID_ARGUMENT);
        assert!(last().contains("body_count = 18446744073709551615 is too large"), "{}", last());
        assert_eq!(group(with_bad.as_ptr(), 3, &zeroed), SC_ERROR_INVALID_HANDLE);
        assert!(last().starts_with("sc_world_add_contact_group: bodies[2] = {index 7, generation 3} is"), "{}", last());
        assert_eq!(group(list.as_ptr(), 3, &zeroed), SC_ERROR_UNINITIALIZED_DEF);
        assert!(last().contains("ScContactDef"), "{}", last());
        // the fields in declaration order, self_contact last
        let mut def = good;
        def.friction = -1.0;
        def.self_contact = 7;
        assert_eq!(group(list.as_ptr(), 3, &def), SC_ERROR_INVALID_ARGUMENT);
        assert!(last().contains("def->friction = -1"), "{}", last());
        def.friction = 0.5;
        assert_eq!(group(list.as_ptr(), 3, &def), SC_ERROR_INVALID_ARGUMENT);
        assert_eq!(last(), "sc_world_add_contact_group: def->self_contact = 7 must be 0 or 1");
        assert_eq!(pairs(), 0, "a refused group added pairs");
        // sc_world_add_contact does not read self_contact
        def.self_contact = 7;
        assert_eq!(unsafe { sc_world_add_contact(s.w, s.ground, s.tet, &def) }, SC_OK, "{}", last());
        // tet and two kinematic meshes: (ground, tet) is declared, the meshes are not paired
        assert_eq!(group(list.as_ptr(), 3, &good), SC_OK, "{}", last());
        assert_eq!(pairs(), 4);
        for (a, b) in [(s.tet, s.ground), (s.tet, s.plate), (s.plate, s.tet)] {
            assert_eq!(unsafe { sc_world_add_contact(s.w, a, b, &good) }, SC_ERROR_INVALID_ARGUMENT);
            assert!(last().contains("already declared"), "{}", last());
        }
        assert_eq!(group(list.as_ptr(), 3, &good), SC_OK);
        assert_eq!(group(null(), 0, &good), SC_OK);
        assert_eq!(pairs(), 4);
        // self_contact = 1 adds the solid against itself, not the kinematic meshes
        let mut with_self = good;
        with_self.self_contact = 1;
        assert_eq!(group(list.as_ptr(), 3, &with_self), SC_OK, "{}", last());
        assert_eq!(pairs(), 5);
        assert_eq!(unsafe { sc_world_add_contact(s.w, s.tet, s.tet, &good) }, SC_ERROR_INVALID_ARGUMENT);
        assert!(last().contains("already declared"), "{}", last());
    }

    #[test]
    fn remove_contact_needs_a_declared_pair_and_then_it_can_be_declared_again() {
        let s = Scene::new();
        let def = sc_default_contact_def();
        unsafe {
            assert_eq!(sc_world_remove_contact(null_mut(), s.ground, s.tet), SC_ERROR_NULL_ARGUMENT);
            assert_eq!(sc_world_remove_contact(s.w, s.ground, s.tet), SC_ERROR_INVALID_ARGUMENT);
            assert!(last().contains("no contact"), "{}", last());
            assert_eq!(sc_world_add_contact(s.w, s.ground, s.tet, &def), SC_OK);
            // The reverse pair was not declared.
            assert_eq!(sc_world_remove_contact(s.w, s.tet, s.ground), SC_ERROR_INVALID_ARGUMENT);
            assert_eq!(sc_world_remove_contact(s.w, ScBodyId::default(), s.tet), SC_ERROR_INVALID_HANDLE);
            assert_eq!(sc_world_remove_contact(s.w, s.ground, s.tet), SC_OK, "{}", last());
            assert_eq!(sc_world_remove_contact(s.w, s.ground, s.tet), SC_ERROR_INVALID_ARGUMENT);
            assert_eq!(sc_world_add_contact(s.w, s.ground, s.tet, &def), SC_OK, "{}", last());
            // Removing a body removes its pairs: the ground's id is gone, and a new ground
            // can be paired with the tet again.
            assert_eq!(sc_world_remove_body(s.w, s.ground), SC_OK);
            assert_eq!(sc_world_remove_contact(s.w, s.ground, s.tet), SC_ERROR_INVALID_HANDLE);
            assert_eq!(sc_world_add_contact(s.w, s.plate, s.tet, &def), SC_OK, "{}", last());
        }
    }

    #[test]
    fn impulses_are_zero_before_a_step_and_never_written_on_failure() {
        let s = Scene::new();
        let def = sc_default_contact_def();
        let mut buf = [7.0f32; 15];
        unsafe {
            assert_eq!(sc_world_add_contact(s.w, s.ground, s.tet, &def), SC_OK);
            assert_eq!(sc_body_get_contact_impulses(null(), s.tet, buf.as_mut_ptr(), 4), SC_ERROR_NULL_ARGUMENT);
            assert_eq!(sc_body_get_contact_impulses(s.w, s.tet, null_mut(), 4), SC_ERROR_NULL_ARGUMENT);
            assert!(last().contains("out_impulses is NULL but vertex_count = 4"), "{}", last());
            assert_eq!(
                sc_body_get_contact_impulses(s.w, ScBodyId::default(), buf.as_mut_ptr(), 4),
                SC_ERROR_INVALID_HANDLE
            );
            for n in [0, 3, 5] {
                assert_eq!(sc_body_get_contact_impulses(s.w, s.tet, buf.as_mut_ptr(), n), SC_ERROR_INVALID_ARGUMENT);
                assert!(last().contains("but the body has 4 vertices"), "{}", last());
            }
            assert!(buf.iter().all(|&v| v == 7.0));
            assert_eq!(sc_body_get_contact_impulses(s.w, s.tet, buf.as_mut_ptr(), 4), SC_OK);
            assert!(buf[..12].iter().all(|&v| v == 0.0) && buf[12..].iter().all(|&v| v == 7.0));
        }
    }

    #[test]
    fn a_tet_resting_on_the_ground_gets_its_weight_as_impulse() {
        // The tet (volume 1/6 m^3, rho 1000) starts 1 mm above the ground plane y = -0.1.
        // Over the last 100 steps the impulses sum to the weight times the time up to the
        // change of momentum, which is small once it rests (the soft tet still vibrates a
        // little, so single steps are not compared).
        let s = Scene::new();
        let mut def = sc_default_contact_def();
        def.friction = 0.5;
        let mut x = TET_X;
        for v in 0..4 {
            x[3 * v + 1] -= 0.099;
        }
        let dt = 0.01;
        let mut p = [0f32; 12];
        let mut q = [0f32; 12];
        let mut on_tet = [0f64; 3];
        let mut on_ground = [0f64; 3];
        unsafe {
            assert_eq!(sc_body_set_positions(s.w, s.tet, x.as_ptr(), 4), SC_OK);
            assert_eq!(sc_world_add_contact(s.w, s.ground, s.tet, &def), SC_OK);
            for step in 0..200 {
                assert_eq!(sc_world_step(s.w, dt), SC_OK, "{}", last());
                if step < 100 {
                    continue;
                }
                assert_eq!(sc_body_get_contact_impulses(s.w, s.tet, p.as_mut_ptr(), 4), SC_OK);
                assert_eq!(sc_body_get_contact_impulses(s.w, s.ground, q.as_mut_ptr(), 4), SC_OK);
                for k in 0..3 {
                    on_tet[k] += p.chunks(3).map(|c| c[k] as f64).sum::<f64>();
                    on_ground[k] += q.chunks(3).map(|c| c[k] as f64).sum::<f64>();
                }
            }
        }
        let weight_time = 1000.0 / 6.0 * 9.81 * dt * 100.0;
        assert!((on_tet[1] - weight_time).abs() < 0.01 * weight_time, "{on_tet:?}");
        assert!((on_ground[1] + weight_time).abs() < 0.01 * weight_time, "{on_ground:?}");
        assert!(on_tet[0].abs() < 1e-3 * weight_time && on_tet[2].abs() < 1e-3 * weight_time);
    }
}
