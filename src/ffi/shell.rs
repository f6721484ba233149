//! Shells and cloth: `ScShellDef`, `sc_world_add_shell`.

use super::body::ScBodyId;
use super::defs::Def;
use super::status::{guard_query, ScStatus};
use super::world::ScWorld;
use crate::body::ShellParams;

/// Material of a shell (cloth, sheet). Make it with `sc_default_shell_def()`, then edit.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScShellDef {
    /// kg/m^3, > 0; default 200.
    pub density: f64,
    /// m, > 0; default 1e-3.
    pub thickness: f64,
    /// Pa, > 0 (membrane, St. Venant-Kirchhoff, plane stress); default 1e6.
    pub youngs_modulus: f64,
    /// In (-1, 0.5); default 0.3.
    pub poisson_ratio: f64,
    /// Flexural rigidity D (N m), >= 0 (0: a membrane): a sheet bent to radius R stores
    /// D / (2 R^2) per area; default 1e-4.
    pub bending_stiffness: f64,
    /// Rayleigh stiffness-proportional damping coefficient (s), >= 0; default 0.
    pub damping: f64,
    /// Set by sc_default_shell_def; do not touch.
    pub internal_cookie: u32,
}

impl Def for ScShellDef {
    const COOKIE: u32 = 0x5343_7368; // "SCsh"
    const TYPE_NAME: &'static str = "ScShellDef";
    const MAKER: &'static str = "sc_default_shell_def";
    fn cookie(&self) -> u32 {
        self.internal_cookie
    }
}

impl ScShellDef {
    fn to_params(self) -> ShellParams {
        ShellParams {
            density: self.density,
            thickness: self.thickness,
            youngs_modulus: self.youngs_modulus,
            poisson_ratio: self.poisson_ratio,
            bending_stiffness: self.bending_stiffness,
            damping: self.damping,
        }
    }
}

/// The default shell material, with the cookie set. Does not change the last error message.
#[no_mangle]
pub extern "C" fn sc_default_shell_def() -> ScShellDef {
    let broken = ScShellDef {
        density: 0.0,
        thickness: 0.0,
        youngs_modulus: 0.0,
        poisson_ratio: 0.0,
        bending_stiffness: 0.0,
        damping: 0.0,
        internal_cookie: 0,
    };
    guard_query("sc_default_shell_def", broken, || {
        let p = ShellParams::default();
        ScShellDef {
            density: p.density,
            thickness: p.thickness,
            youngs_modulus: p.youngs_modulus,
            poisson_ratio: p.poisson_ratio,
            bending_stiffness: p.bending_stiffness,
            damping: p.damping,
            internal_cookie: ScShellDef::COOKIE,
        }
    })
}

/// Adds a shell: a triangle mesh (open or closed; `positions` holds `vertex_count` rest
/// positions, m, 3 floats each; `triangles` holds `triangle_count` triangles, 3 vertex
/// indices each) with membrane and bending energy and lumped mass rho t A / 3 per corner.
/// Every vertex must be in a triangle, every triangle must have an area, and every edge may
/// be in at most two triangles that traverse it in opposite directions (a consistently
/// oriented manifold), else SC_ERROR_INVALID_MESH. Its vertices may be animated
/// (sc_body_set_animated_vertices, e.g. pinned corners). As a contact surface it is a
/// sheet with two sides: points are kept at least thickness / 2 + offset from its
/// mid-surface on whichever side they are. Initial velocities are zero. On failure `*out_body` is {0, 0}.
///
/// # Safety
/// `world` is NULL or a live world; `def` is NULL or points to an `ScShellDef`; `positions`
/// is NULL or valid for `3 * vertex_count` reads, `triangles` for `3 * triangle_count`;
/// `out_body` is NULL or valid for a write.
#[no_mangle]
pub unsafe extern "C" fn sc_world_add_shell(
    world: *mut ScWorld,
    def: *const ScShellDef,
    positions: *const f32,
    vertex_count: usize,
    triangles: *const u32,
    triangle_count: usize,
    out_body: *mut ScBodyId,
) -> ScStatus {
    let call = super::body::TriangleBodyCall {
        function: "sc_world_add_shell",
        world,
        def,
        positions,
        vertex_count,
        triangles,
        triangle_count,
        out_body,
    };
    super::body::add_triangle_body(
        call,
        |def| {
            let params = def.to_params();
            params.validate()?;
            Ok(params)
        },
        |w, params, points, elements| w.add_shell(params, points, elements),
    )
}
