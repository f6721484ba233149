//! Elastic solids: `ScSolidDef`, `ScElasticModel`, `sc_world_add_solid`.

use super::args::{check_element_count, check_point_count, clear, read_elements, read_points, require, require_buffer};
use super::body::ScBodyId;
use super::defs::{check_def, Def};
use super::enums::{c_enum, CEnum};
use super::opaque;
use super::status::{guard, guard_query, FfiResult, ScStatus};
use super::world::ScWorld;
use crate::world::ElasticModel;
use crate::SolidParams;

/// The elastic energy of a solid. Read as a 32-bit integer; unknown values are refused with
/// SC_ERROR_INVALID_ARGUMENT. (A `uint32_t` typedef with constants, so that no value is
/// undefined behaviour.)
pub type ScElasticModel = u32;

/// Stable neo-Hookean (Smith et al. 2018); the default.
pub const SC_ELASTIC_STABLE_NEO_HOOKEAN: ScElasticModel = 0;
/// Classic neo-Hookean; needs poisson_ratio >= 0.
pub const SC_ELASTIC_NEO_HOOKEAN: ScElasticModel = 1;

/// Material of a tetrahedral solid. Make it with `sc_default_solid_def()`, then edit.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScSolidDef {
    /// kg/m^3, > 0; default 1000.
    pub density: f64,
    /// Pa, > 0; default 1e5.
    pub youngs_modulus: f64,
    /// In (-1, 0.5); default 0.4.
    pub poisson_ratio: f64,
    /// Rayleigh stiffness-proportional damping coefficient beta (s), >= 0; default 0.
    pub damping: f64,
    /// Default SC_ELASTIC_STABLE_NEO_HOOKEAN.
    pub model: ScElasticModel,
    /// Set by sc_default_solid_def; do not touch.
    pub internal_cookie: u32,
}

impl Def for ScSolidDef {
    const COOKIE: u32 = 0x5343_7364; // "SCsd"
    const TYPE_NAME: &'static str = "ScSolidDef";
    const MAKER: &'static str = "sc_default_solid_def";
    fn cookie(&self) -> u32 {
        self.internal_cookie
    }
}

c_enum!(ElasticModel as ScElasticModel {
    SC_ELASTIC_STABLE_NEO_HOOKEAN => ElasticModel::StableNeoHookean,
    SC_ELASTIC_NEO_HOOKEAN => ElasticModel::NeoHookean,
});

impl ScSolidDef {
    /// The Rust parameters, checked field by field in declaration order (the first bad field
    /// is reported): the doubles, then `model`, then the combination (NEO_HOOKEAN needs
    /// poisson_ratio >= 0).
    fn to_params(self) -> FfiResult<SolidParams> {
        let mut params = SolidParams {
            density: self.density,
            youngs_modulus: self.youngs_modulus,
            poisson_ratio: self.poisson_ratio,
            damping: self.damping,
            model: ElasticModel::StableNeoHookean, // valid with any valid doubles
        };
        params.validate()?; // the doubles
        params.model = ElasticModel::from_c(self.model, "def->model")?;
        params.validate()?; // the combination
        Ok(params)
    }
}

/// The default solid material, with the cookie set. Does not change the last error message.
#[no_mangle]
pub extern "C" fn sc_default_solid_def() -> ScSolidDef {
    let broken = ScSolidDef {
        density: 0.0,
        youngs_modulus: 0.0,
        poisson_ratio: 0.0,
        damping: 0.0,
        model: SC_ELASTIC_STABLE_NEO_HOOKEAN,
        internal_cookie: 0,
    };
    guard_query("sc_default_solid_def", broken, || {
        let p = SolidParams::default();
        ScSolidDef {
            density: p.density,
            youngs_modulus: p.youngs_modulus,
            poisson_ratio: p.poisson_ratio,
            damping: p.damping,
            model: p.model.to_c(),
            internal_cookie: ScSolidDef::COOKIE,
        }
    })
}

/// Adds a tetrahedral solid: `positions` holds `vertex_count` rest positions (m, 3 floats
/// each), `tets` holds `tet_count` tets (4 vertex indices each). Tets of negative orientation
/// are accepted (reoriented). Every vertex must be used by a tet; an index >= vertex_count, a
/// repeated index in a tet or a zero-volume tet is SC_ERROR_INVALID_MESH. The boundary
/// (triangles of exactly one tet) is extracted and oriented outward. Initial velocities are
/// zero. On failure `*out_body` is {0, 0}.
///
/// # Safety
/// `world` is NULL or a live world; `def` is NULL or points to an `ScSolidDef`; `positions`
/// is NULL or valid for `3 * vertex_count` reads, `tets` for `4 * tet_count`; `out_body` is
/// NULL or valid for a write.
#[no_mangle]
pub unsafe extern "C" fn sc_world_add_solid(
    world: *mut ScWorld,
    def: *const ScSolidDef,
    positions: *const f32,
    vertex_count: usize,
    tets: *const u32,
    tet_count: usize,
    out_body: *mut ScBodyId,
) -> ScStatus {
    clear(out_body, ScBodyId::default());
    guard("sc_world_add_solid", || {
        let w = opaque::get_mut(world, "world")?;
        require(def, "def")?;
        require_buffer(positions, vertex_count, "positions", "vertex_count")?;
        require_buffer(tets, tet_count, "tets", "tet_count")?;
        require(out_body, "out_body")?;
        let def = *def;
        check_def(&def, "def")?;
        let params = def.to_params()?;
        check_point_count(vertex_count, "vertex_count")?;
        // arguments left to right: the coordinates are checked before the element count
        let points = read_points(positions, vertex_count, "positions")?;
        crate::error::check_finite_points("positions", &points)?;
        check_element_count::<4>(tet_count, "tet_count")?;
        let id = w.add_solid(&params, points, read_elements(tets, tet_count, "tets")?)?;
        out_body.write(id.into());
        Ok(())
    })
}
