//! Contact is never lost silently (issue 11 item 5): stacked boxes with mass ratios
//! 1e-4..1e4, a jelly (E = 1 Pa) and a 1e9 kg/m^3 box on the ground. Every step either
//! keeps each constrained point out of the body below it, judged from the geometry (vertex
//! positions against the lower body's faces, not the solver's own statistic), or fails with
//! a message and the world unchanged.

use smoothcontact::contact::{ContactParams, SurfaceModel};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, ground_grid};
use smoothcontact::{BodyId, SolidParams, World, WorldSettings};

/// What a run did: steps that succeeded, failed, and the deepest point found inside a body
/// below it after a successful step (m).
#[derive(Debug, Default)]
struct Outcome {
    ok: usize,
    failed: usize,
    worst_inside: f64,
    first_failure: Option<String>,
}

/// How far the points of `upper` are inside the box `lower` whose top face is the set of
/// its vertices that started at height `top0`: a point over the face's footprint that is
/// below the face's lowest vertex is inside (the box is 10 cm tall and sags far less), by
/// that much. A lower bound of the penetration, blind to dips shallower than the sag.
fn inside_box(w: &World, lower: BodyId, top_vertices: &[usize], upper: BodyId) -> f64 {
    let p = w.positions(lower).unwrap();
    let top: Vec<Vec3> = top_vertices.iter().map(|&v| p[v]).collect();
    let lowest = top.iter().fold(f64::INFINITY, |m, v| m.min(v.y));
    let (x0, x1) = top.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v.x), b.max(v.x)));
    let (z0, z1) = top.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v.z), b.max(v.z)));
    let bottom = p.iter().fold(f64::INFINITY, |m, v| m.min(v.y));
    w.positions(upper)
        .unwrap()
        .iter()
        .filter(|q| q.x > x0 && q.x < x1 && q.z > z0 && q.z < z1 && q.y > bottom)
        .fold(0.0f64, |m, q| m.max(lowest - q.y))
}

/// The ground: a 0.8 m square at y = 0 centred on (0.05, 0.05), facing +y.
const GROUND_CENTRE: f64 = 0.05;
const GROUND_HALF: f64 = 0.4;

/// How far any vertex of `body` over the ground's square is below it (m).
fn below_ground(w: &World, body: BodyId) -> f64 {
    let over = |c: f64| (c - GROUND_CENTRE).abs() < GROUND_HALF;
    w.positions(body).unwrap().iter().filter(|q| over(q.x) && over(q.z)).fold(0.0f64, |m, q| m.max(-q.y))
}

fn world() -> (World, BodyId) {
    let mut w = World::new(WorldSettings { thread_count: 1, ..Default::default() }).unwrap();
    let (gp, gt) = ground_grid(GROUND_CENTRE, GROUND_CENTRE, GROUND_HALF, 0.0, 8);
    let ground = w.add_kinematic_mesh(gp, gt).unwrap();
    (w, ground)
}

/// An upper box (6 cm wide) of `ratio` x the lower box's density resting on a 10 cm box on
/// the ground.
fn stack(ratio: f64, steps: usize) -> Outcome {
    let (mut w, ground) = world();
    let (p, t) = box_tets(Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.1, 0.1, 0.1), [3, 3, 3]);
    let top: Vec<usize> = (0..p.len()).filter(|&v| p[v].y > 0.1 - 1e-12).collect();
    let lower = w.add_solid(&SolidParams::default(), p, t).unwrap();
    let (p, t) = box_tets(Vec3::new(0.02, 0.101, 0.02), Vec3::new(0.08, 0.161, 0.08), [2, 2, 2]);
    let upper = w.add_solid(&SolidParams { density: 1000.0 * ratio, ..Default::default() }, p, t).unwrap();
    w.add_contact(ground, lower, &ContactParams::default()).unwrap();
    w.add_contact(lower, upper, &ContactParams::default()).unwrap();
    run(&mut w, steps, |w| inside_box(w, lower, &top, upper).max(below_ground(w, lower)))
}

/// One box with `params` dropped from 1 mm onto the ground (a `surface` one).
fn single(params: SolidParams, surface: SurfaceModel, steps: usize) -> Outcome {
    let (mut w, ground) = world();
    let (p, t) = box_tets(Vec3::new(0.0, 0.001, 0.0), Vec3::new(0.1, 0.101, 0.1), [3, 3, 3]);
    let b = w.add_solid(&params, p, t).unwrap();
    w.add_contact(ground, b, &ContactParams { surface, ..Default::default() }).unwrap();
    run(&mut w, steps, |w| below_ground(w, b))
}

fn run(w: &mut World, steps: usize, inside: impl Fn(&World) -> f64) -> Outcome {
    let mut out = Outcome::default();
    for _ in 0..steps {
        let before = w.save_state();
        match w.step(0.01) {
            Ok(()) => {
                out.ok += 1;
                out.worst_inside = out.worst_inside.max(inside(w));
            }
            Err(e) => {
                out.failed += 1;
                assert!(!e.message().is_empty());
                assert_eq!(w.save_state(), before, "a failed step changed the world");
                out.first_failure.get_or_insert(e.message());
            }
        }
    }
    out
}

/// A point this deep inside a body (m) is lost contact, not the solver's tolerance (1e-6 x
/// the 0.2 m scene, 2e-7 m) nor the barrier's gap: 50 tolerances.
const LOST: f64 = 1e-5;

/// Upper boxes up to the lower box's density: every step succeeds and no vertex of the
/// upper box is inside the lower one (measured: 0 m, 60 steps each).
#[test]
fn light_and_equal_upper_boxes_stay_on_top() {
    for ratio in [1e-4, 1e-2, 1.0] {
        let o = stack(ratio, 60);
        assert_eq!(o.failed, 0, "ratio {ratio:e}: {o:?}");
        assert!(o.worst_inside <= LOST, "ratio {ratio:e}: {o:?}");
    }
}

/// Known failures (issue 11 item 5), measured over 60 steps of 0.01 s: at a density ratio
/// of 1e2 the upper box sank 2.0 cm into the lower one with every step `Ok` until the
/// guard rows (mesh distance) came in; now it stays out (0 m) but from step 13 every step
/// fails cleanly (`SolverFailed`: the outer contact passes alternate between the two faces
/// of a folded edge under the upper box's bottom-centre vertex, 4.3e-6 m deep; the world is
/// unchanged, so the same step fails again): 47 of 60; at 1e4 from step 9, 51 of 60
/// (docs/known-issues.md, "A heavy box crushing a soft one"). The goal is every step `Ok`.
/// `cargo test --release --test contact_loss -- --ignored`
#[test]
#[ignore = "known failure: heavy upper boxes (1e2, 1e4 x the lower box's density) fail most steps cleanly"]
fn heavy_upper_boxes_stay_on_top() {
    for ratio in [1e2, 1e4] {
        let o = stack(ratio, 60);
        assert_eq!(o.failed, 0, "ratio {ratio:e}: {o:?}");
        assert!(o.worst_inside <= LOST, "ratio {ratio:e}: {o:?}");
    }
}

/// Collapsing materials: a jelly (E = 1 Pa) and a 1e9 kg/m^3 box are crushed flat by their
/// weight; a step may fail, but one that succeeds must keep every vertex, interior ones
/// included, above the ground. (They used to end with vertices 1.67 m and 1.75 m below it,
/// every step `Ok`: from step 8 the box's 8 interior vertices, no contact points, fell
/// through its inverted bottom elements and on through the ground in free fall.) Measured
/// now, either surface: every step `Ok` (60 each), the box a pancake 0.9 um (smooth) and 0.5 um (polygonal)
/// thick, nothing below.
#[test]
fn collapsing_materials_stay_above_the_ground_or_fail() {
    for surface in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
        for (name, params) in [
            ("jelly", SolidParams { youngs_modulus: 1.0, ..Default::default() }),
            ("dense", SolidParams { density: 1e9, ..Default::default() }),
        ] {
            let o = single(params, surface, 60);
            assert!(o.worst_inside <= LOST, "{name}, {surface:?}: {o:?}");
        }
    }
}
