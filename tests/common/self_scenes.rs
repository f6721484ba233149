//! The self-contact scenes, built through the public API. Each builder takes
//! `self_contact`: when true it also declares each cloth, sheet or rope against itself
//! (`add_contact(body, body, ..)`); the builders return the `Result`.
//!
//! Common to all: gravity -9.81 m/s^2 along y, steps of [`DT`], every pair with Coulomb
//! coefficient [`FRICTION`] (the cloth drop's, `smoothcontact::scenes::cloth`) and otherwise
//! default contact parameters (smooth surface, kernel radius 1.5, offset 0); shells with the
//! cloth drop's parameters (`ShellParams::default()`: rho 200 kg/m^3, t 1 mm, E 1e6 Pa,
//! nu 0.3, D 1e-4 N m, no damping); a ground, where there is one, is the cloth drop's: a
//! kinematic square of 2 triangles at y = 0, half side 2 m. A perfectly flat or straight body
//! falling along gravity has no force out of its plane or off its axis and would never
//! buckle, so the strip and the rope start with a small stated bow.

use smoothcontact::body::{BodyId, ShellParams};
use smoothcontact::contact::ContactParams;
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, fan_cylinder, ground_grid, icosphere};
use smoothcontact::{Result, SolidParams, World, WorldSettings};

/// Time step (s).
pub const DT: f64 = 1.0 / 60.0;
/// Coulomb coefficient of every pair.
pub const FRICTION: f64 = 0.5;

fn contact() -> ContactParams {
    ContactParams { friction: FRICTION, ..Default::default() }
}

fn new_world() -> Result<World> {
    World::new(WorldSettings { gravity: Vec3::new(0.0, -9.81, 0.0), ..Default::default() })
}

fn add_ground(w: &mut World) -> Result<BodyId> {
    let (p, t) = ground_grid(0.0, 0.0, 2.0, 0.0, 1);
    w.add_kinematic_mesh(p, t)
}

/// The body against itself, when asked for.
fn add_self(w: &mut World, body: BodyId, self_contact: bool) -> Result<()> {
    if self_contact {
        w.add_contact(body, body, &contact())?;
    }
    Ok(())
}

/// A grid of `nu x nv` quads, two triangles each: vertex (i, j) at `origin + i du + j dv`
/// with index `i + (nu + 1) j`, every triangle counter-clockwise about `du x dv`.
pub fn grid(origin: Vec3, du: Vec3, dv: Vec3, nu: usize, nv: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let id = |i: usize, j: usize| (i + (nu + 1) * j) as u32;
    let positions = (0..(nu + 1) * (nv + 1)).map(|k| origin + du * (k % (nu + 1)) as f64 + dv * (k / (nu + 1)) as f64);
    let mut triangles = Vec::with_capacity(2 * nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (positions.collect(), triangles)
}

/// A horizontal `side` m square cloth of `cells x cells` quads centred on the y axis at
/// height `y`, facing +y.
pub fn square_cloth(side: f64, cells: usize, y: f64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let h = side / cells as f64;
    // z x x = +y: counter-clockwise seen from above
    grid(Vec3::new(-0.5 * side, y, -0.5 * side), Vec3::new(0.0, 0.0, h), Vec3::new(h, 0.0, 0.0), cells, cells)
}

/// The strip: a 0.1 x 1.5 m cloth strip of 4 x 60 quads (305 vertices, 480 triangles) held
/// vertically in the x-y plane (width along x, facing +z), its lower edge [`STRIP_DROP`]
/// above the ground, dropped onto it; bowed out of its plane by
/// `z = STRIP_BOW sin(pi STRIP_WAVES s / 1.5 m)` at height s along it, so that it buckles.
/// Pairs: the ground against the strip, and the strip against itself if asked.
pub struct Strip {
    pub world: World,
    pub ground: BodyId,
    pub strip: BodyId,
    pub triangles: Vec<[u32; 3]>,
}

/// The strip's starting height above the ground (m).
pub const STRIP_DROP: f64 = 0.01;
/// Amplitude of the strip's initial bow (m).
pub const STRIP_BOW: f64 = 0.005;
/// Half waves of the strip's initial bow along its length.
pub const STRIP_WAVES: f64 = 5.0;

pub fn strip(self_contact: bool) -> Result<Strip> {
    let (length, width) = (1.5, 0.1);
    let (mut p, t) = grid(
        Vec3::new(-0.5 * width, STRIP_DROP, 0.0),
        Vec3::new(width / 4.0, 0.0, 0.0),
        Vec3::new(0.0, length / 60.0, 0.0),
        4,
        60,
    );
    for q in &mut p {
        q.z = STRIP_BOW * (std::f64::consts::PI * STRIP_WAVES * (q.y - STRIP_DROP) / length).sin();
    }
    let mut world = new_world()?;
    let ground = add_ground(&mut world)?;
    let strip = world.add_shell(&ShellParams::default(), p, t.clone())?;
    world.add_contact(ground, strip, &contact())?;
    add_self(&mut world, strip, self_contact)?;
    Ok(Strip { world, ground, strip, triangles: t })
}

/// The rope: a soft tetrahedral bar of 2 x 2 x 80 cm, 1 x 40 x 1 cells of 6 tets (164
/// vertices, 240 tets), E 2e5 Pa, rho 1000 kg/m^3, nu 0.4, stable neo-Hookean, standing on
/// its end [`ROPE_DROP`] above the ground and dropped; bowed by
/// `x = ROPE_BOW sin(pi ROPE_WAVES s / 0.8 m)` at height s along it. Pairs: the ground
/// against the rope, and the rope against itself if asked.
pub struct Rope {
    pub world: World,
    pub ground: BodyId,
    pub rope: BodyId,
    pub tets: Vec<[u32; 4]>,
}

/// The rope's starting height above the ground (m).
pub const ROPE_DROP: f64 = 0.5;
/// Amplitude of the rope's initial bow (m).
pub const ROPE_BOW: f64 = 0.005;
/// Half waves of the rope's initial bow along its length.
pub const ROPE_WAVES: f64 = 5.0;

pub fn rope(self_contact: bool) -> Result<Rope> {
    let length = 0.8;
    let (mut p, t) =
        box_tets(Vec3::new(-0.01, ROPE_DROP, -0.01), Vec3::new(0.01, ROPE_DROP + length, 0.01), [1, 40, 1]);
    for q in &mut p {
        let a = std::f64::consts::PI * ROPE_WAVES * (q.y - ROPE_DROP) / length;
        q.x += ROPE_BOW * a.sin();
        q.z += ROPE_BOW * (1.0 - a.cos());
    }
    let mut world = new_world()?;
    let ground = add_ground(&mut world)?;
    let params = SolidParams { youngs_modulus: 2e5, ..Default::default() };
    let rope = world.add_solid(&params, p, t.clone())?;
    world.add_contact(ground, rope, &contact())?;
    add_self(&mut world, rope, self_contact)?;
    Ok(Rope { world, ground, rope, tets: t })
}

/// Two cloths onto a sphere: two 1 m cloths of 20 x 20 quads (441 vertices each), both
/// facing +y (so that the lower one's vertices meet the upper one's back: the scene needs
/// two-sided sheets), flat over a kinematic sphere (an icosphere of 3 subdivisions, 1280 triangles)
/// of radius [`SPHERE_RADIUS`] centred at the origin: the lower at [`LOWER_HEIGHT`], the
/// upper at [`UPPER_HEIGHT`], so that it lands after the lower one. No ground. Pairs: the
/// sphere against each cloth, each cloth against the other (both ways), and each cloth
/// against itself if asked.
pub struct TwoCloths {
    pub world: World,
    pub sphere: BodyId,
    pub lower: BodyId,
    pub upper: BodyId,
    pub triangles: Vec<[u32; 3]>,
}

/// Radius of the sphere (m).
pub const SPHERE_RADIUS: f64 = 0.25;
/// Height of the lower cloth at the start (m): 5 cm above the sphere.
pub const LOWER_HEIGHT: f64 = 0.30;
/// Height of the upper cloth at the start (m).
pub const UPPER_HEIGHT: f64 = 0.45;
/// The vertex at the middle of a 20 x 20 cloth.
pub const CLOTH_CENTRE: usize = 220;

pub fn two_cloths(self_contact: bool) -> Result<TwoCloths> {
    two_cloths_with(self_contact, true)
}

/// [`two_cloths`], with the two cloth-cloth pairs left out when `cloth_pairs` is false (the
/// cloths then pass through each other: the control that shows the checks see it).
pub fn two_cloths_with(self_contact: bool, cloth_pairs: bool) -> Result<TwoCloths> {
    let mut world = new_world()?;
    let (p, t) = icosphere(Vec3::zeros(), SPHERE_RADIUS, 3);
    let sphere = world.add_kinematic_mesh(p, t)?;
    let (p, t) = square_cloth(1.0, 20, LOWER_HEIGHT);
    let lower = world.add_shell(&ShellParams::default(), p, t.clone())?;
    let (p, _) = square_cloth(1.0, 20, UPPER_HEIGHT);
    let upper = world.add_shell(&ShellParams::default(), p, t.clone())?;
    world.add_contact(sphere, lower, &contact())?;
    world.add_contact(sphere, upper, &contact())?;
    if cloth_pairs {
        world.add_contact(lower, upper, &contact())?;
        world.add_contact(upper, lower, &contact())?;
    }
    add_self(&mut world, lower, self_contact)?;
    add_self(&mut world, upper, self_contact)?;
    Ok(TwoCloths { world, sphere, lower, upper, triangles: t })
}

/// The pinned sheet: a 1 m sheet of 20 x 20 quads facing +y at y = 0, its 4 corners
/// animated (held where they are), and 9 kinematic points in a 3 x 3 grid 25 cm apart
/// centred under it, starting [`POINTS_BELOW`] under the sheet and rising [`POINTS_RISE`] at
/// constant speed over [`PINNED_STEPS`] steps (1 s): [`PinnedSheet::points_at`]. Pairs: the
/// sheet against the points, and the sheet against itself if asked.
pub struct PinnedSheet {
    pub world: World,
    pub sheet: BodyId,
    pub points: BodyId,
    pub triangles: Vec<[u32; 3]>,
}

/// How far below the sheet the points start (m).
pub const POINTS_BELOW: f64 = 0.005;
/// How far the points rise (m).
pub const POINTS_RISE: f64 = 0.08;
/// Steps of the pinned-sheet scene (1 s).
pub const PINNED_STEPS: usize = 60;

impl PinnedSheet {
    /// The points' positions at the end of step `step` (0: the start).
    pub fn points_at(step: usize) -> Vec<Vec3> {
        let y = -POINTS_BELOW + POINTS_RISE * step as f64 / PINNED_STEPS as f64;
        (0..9).map(|k| Vec3::new(0.25 * (k % 3) as f64 - 0.25, y, 0.25 * (k / 3) as f64 - 0.25)).collect()
    }
}

pub fn pinned_sheet(self_contact: bool) -> Result<PinnedSheet> {
    let mut world = new_world()?;
    let (p, t) = square_cloth(1.0, 20, 0.0);
    let sheet = world.add_shell(&ShellParams::default(), p, t.clone())?;
    world.set_animated_vertices(sheet, &[0, 20, 420, 440])?;
    let points = world.add_kinematic_points(PinnedSheet::points_at(0))?;
    world.add_contact(sheet, points, &contact())?;
    add_self(&mut world, sheet, self_contact)?;
    Ok(PinnedSheet { world, sheet, points, triangles: t })
}

/// The cloth on a turntable: a 1 m cloth of 20 x 20 quads facing +y at
/// [`TURNTABLE_CLOTH_HEIGHT`], dropped onto a kinematic cylinder standing on the ground
/// (vertical axis, radius [`TURNTABLE_RADIUS`], height [`TURNTABLE_HEIGHT`], 32 side facets
/// and fan caps: `fan_cylinder`, 124 triangles) that turns about its axis at
/// [`TURNTABLE_SPIN`] from the start: [`Turntable::table_at`]. Its top carries the middle of
/// the cloth round by friction while the skirt lies on the ground, so the cloth folds as it
/// turns. Pairs: the turntable and the ground against the cloth, and the cloth against
/// itself if asked.
///
/// A cylinder rather than a box: a turning box's vertical faces sweep through the hanging
/// skirt, and today a step of that scene fails (the 0.4 x 0.3 x 0.4 m box at 0.5 rad/s: step
/// 30, "points still penetrate by 7e-2 m" after 32 substeps, steps of 1-3 s before it); a
/// cylinder's side only slides under the cloth. At 2 rad/s the cylinder scene blows up today
/// (step 22: the cloth leaves at 4000 m/s, no energy gain reported since a kinematic body
/// moved), hence 0.5 rad/s.
pub struct Turntable {
    pub world: World,
    pub ground: BodyId,
    pub table: BodyId,
    pub cloth: BodyId,
    pub triangles: Vec<[u32; 3]>,
    /// The turntable's vertices unturned.
    pub table_rest: Vec<Vec3>,
}

/// Height of the cloth at the start (m): 5 cm above the turntable.
pub const TURNTABLE_CLOTH_HEIGHT: f64 = 0.35;
/// Radius of the turntable (m).
pub const TURNTABLE_RADIUS: f64 = 0.2;
/// Height of the turntable (m).
pub const TURNTABLE_HEIGHT: f64 = 0.3;
/// The turntable's angular speed about +y (rad/s).
pub const TURNTABLE_SPIN: f64 = 0.5;

impl Turntable {
    /// The turntable's vertices at the end of step `step` (0: the start): turned by
    /// `TURNTABLE_SPIN step DT` about the y axis.
    pub fn table_at(&self, step: usize) -> Vec<Vec3> {
        let (s, c) = (TURNTABLE_SPIN * step as f64 * DT).sin_cos();
        self.table_rest.iter().map(|p| Vec3::new(c * p.x + s * p.z, p.y, -s * p.x + c * p.z)).collect()
    }
}

pub fn turntable(self_contact: bool) -> Result<Turntable> {
    let mut world = new_world()?;
    let ground = add_ground(&mut world)?;
    let (p, t) = fan_cylinder(Vec3::zeros(), TURNTABLE_RADIUS, TURNTABLE_HEIGHT, 32, 0.0);
    // axis z -> y by the rotation (x, y, z) -> (x, z, -y) (proper: the triangles stay
    // counter-clockwise seen from outside), standing on the ground
    let table_rest: Vec<Vec3> = p.iter().map(|q| Vec3::new(q.x, q.z + 0.5 * TURNTABLE_HEIGHT, -q.y)).collect();
    let table = world.add_kinematic_mesh(table_rest.clone(), t)?;
    let (p, t) = square_cloth(1.0, 20, TURNTABLE_CLOTH_HEIGHT);
    let cloth = world.add_shell(&ShellParams::default(), p, t.clone())?;
    world.add_contact(table, cloth, &contact())?;
    world.add_contact(ground, cloth, &contact())?;
    add_self(&mut world, cloth, self_contact)?;
    Ok(Turntable { world, ground, table, cloth, triangles: t, table_rest })
}
