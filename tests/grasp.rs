//! The grasp (issue 13 item 5, the paper's Fig. 1 scene): two soft fingertips (tet boxes)
//! whose back faces are animated squeeze a rigid glass (a closed 64-facet cylinder) and lift
//! it 10 cm. With mu well above m g / (2 N) the glass rises with the fingertips, slipping
//! less than 1 mm against them; with mu well below it slips out and falls.

use smoothcontact::contact::ContactParams;
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, fan_cylinder};
use smoothcontact::{BodyId, RigidParams, SolidParams, World, WorldSettings};

const G: f64 = 9.81;
/// Glass radius and height (m), density (kg/m^3).
const R: f64 = 0.03;
const H: f64 = 0.1;
const RHO: f64 = 200.0;
/// Fingertip edge (m), squeeze (m) and its duration (s), lift (m) and its duration (s).
const TIP: f64 = 0.02;
const SQUEEZE: f64 = 0.003;
const T_SQUEEZE: f64 = 0.2;
const LIFT: f64 = 0.1;
const T_LIFT: f64 = 0.5;
const DT: f64 = 0.01;

struct Grasp {
    w: World,
    glass: BodyId,
    tips: [BodyId; 2],
    /// Per fingertip: its back-face vertices and their rest positions.
    backs: [(Vec<u32>, Vec<Vec3>); 2],
}

/// The scene: glass axis along z (gravity -z) at the origin, fingertips on either side in
/// x, their front faces touching the glass at x = +-R.
fn grasp(mu: f64) -> Grasp {
    let mut w =
        World::new(WorldSettings { gravity: Vec3::new(0.0, 0.0, -G), thread_count: 2, ..Default::default() }).unwrap();
    let (gp, gt) = fan_cylinder(Vec3::zeros(), R, H, 64, 0.0);
    let glass = w.add_rigid(&RigidParams { density: RHO, ..Default::default() }, gp, gt).unwrap();
    let mut tips = Vec::new();
    let mut backs = Vec::new();
    for side in [1.0, -1.0] {
        let (lo, hi) = if side > 0.0 {
            (Vec3::new(R, -TIP / 2.0, -TIP / 2.0), Vec3::new(R + TIP, TIP / 2.0, TIP / 2.0))
        } else {
            (Vec3::new(-R - TIP, -TIP / 2.0, -TIP / 2.0), Vec3::new(-R, TIP / 2.0, TIP / 2.0))
        };
        let (p, t) = box_tets(lo, hi, [3, 3, 3]);
        let back_x = side * (R + TIP);
        let back: Vec<u32> = (0..p.len() as u32).filter(|&i| (p[i as usize].x - back_x).abs() < 1e-12).collect();
        let rest: Vec<Vec3> = back.iter().map(|&i| p[i as usize]).collect();
        let tip = w.add_solid(&SolidParams { youngs_modulus: 1e5, damping: 0.01, ..Default::default() }, p, t).unwrap();
        w.set_animated_vertices(tip, &back).unwrap();
        // one way: the fingertip's vertices against the glass. A slipping glass's top rim
        // then passes through the fingertips (both ways, the slippery grasp fails cleanly
        // at step 9, docs/known-issues.md); the held glass's rim never comes near them.
        w.add_contact(glass, tip, &ContactParams { friction: mu, ..Default::default() }).unwrap();
        tips.push(tip);
        backs.push((back, rest));
    }
    Grasp { w, glass, tips: [tips[0], tips[1]], backs: [backs[0].clone(), backs[1].clone()] }
}

/// Where the back faces are at time t: squeezed in over T_SQUEEZE, then lifted over T_LIFT.
fn back_offset(side: f64, t: f64) -> Vec3 {
    let s = (t / T_SQUEEZE).min(1.0);
    let l = ((t - T_SQUEEZE) / T_LIFT).clamp(0.0, 1.0);
    Vec3::new(-side * SQUEEZE * s, 0.0, LIFT * l)
}

/// The mean height (m) of the right fingertip's front-face vertices (those at x = R at rest).
fn front_height(g: &Grasp, front: &[usize]) -> f64 {
    let p = g.w.positions(g.tips[0]).unwrap();
    front.iter().map(|&i| p[i].z).sum::<f64>() / front.len() as f64
}

/// From the end of the squeeze to the end of the lift and a hold of 0.1 s: the glass's
/// rise and the right fingertip's front face's (m); and the squeezing force (N) at the end
/// of the squeeze.
fn run(mu: f64) -> (f64, f64, f64) {
    let mut g = grasp(mu);
    let rest = g.w.positions(g.tips[0]).unwrap().to_vec();
    let front: Vec<usize> = (0..rest.len()).filter(|&i| (rest[i].x - R).abs() < 1e-12).collect();
    let steps = ((T_SQUEEZE + T_LIFT + 0.1) / DT).round() as usize;
    let (mut glass_start, mut front_start, mut squeeze_force) = (0.0, 0.0, 0.0);
    for k in 1..=steps {
        let t = k as f64 * DT;
        for (side, (tip, (_, rest))) in [1.0, -1.0].into_iter().zip(g.tips.iter().zip(&g.backs)) {
            let targets: Vec<Vec3> = rest.iter().map(|p| p + back_offset(side, t)).collect();
            g.w.set_animated_positions(*tip, &targets).unwrap();
        }
        g.w.step(DT).unwrap_or_else(|e| panic!("mu {mu} step {k}: {}", e.message()));
        if k == (T_SQUEEZE / DT).round() as usize {
            glass_start = g.w.transform(g.glass).unwrap().0.z;
            front_start = front_height(&g, &front);
            // the right fingertip's contact impulse on its points, x component, over dt
            let j: Vec3 = g.w.contact_impulses(g.tips[0]).unwrap().iter().sum();
            squeeze_force = j.x.abs() / DT;
        }
    }
    let glass_end = g.w.transform(g.glass).unwrap().0.z;
    (glass_end - glass_start, front_height(&g, &front) - front_start, squeeze_force)
}

/// mu = 1, far above m g / (2 N) (measured 0.04: N = 6.7 N): the glass rises the 10 cm with
/// the fingertips, slipping less than 1 mm against their front faces.
#[test]
fn a_firm_grasp_lifts_the_glass() {
    let mass = RHO * std::f64::consts::PI * R * R * H;
    let (rise, front, n) = run(1.0);
    let need = mass * G / (2.0 * n);
    eprintln!(
        "grasp mu 1: glass rose {rise:.5} m, fingertip face {front:.5} m (slip {:.2e} m), N = {n:.3} N, m g / 2N = {need:.3}",
        front - rise
    );
    assert!(need < 0.5, "the squeeze must need mu well below 1 (m g / 2N = {need})");
    assert!(front > 0.099, "the fingertips rose only {front} m");
    assert!((front - rise).abs() < 1e-3, "the glass slipped {} m", front - rise);
}

/// mu = 0.01, well below m g / (2 N) (N from the same squeeze with mu = 1): the glass slips
/// out and falls (it ends below where it started, while the fingertips rose 10 cm). Once
/// its top passes the fingertips it falls faster than freely (measured 3.68 m against 2.97
/// m from the squeeze's end): with contact one way, fingertip vertices inside it push it.
#[test]
fn a_slippery_grasp_drops_the_glass() {
    let mass = RHO * std::f64::consts::PI * R * R * H;
    let (_, _, n) = run(1.0);
    let need = mass * G / (2.0 * n);
    let (rise, front, _) = run(0.01);
    eprintln!("grasp mu 0.01: glass rose {rise:.5} m, fingertip face {front:.5} m; m g / 2N = {need:.3}");
    assert!(0.01 < 0.5 * need, "mu must be well below m g / 2N = {need}");
    assert!(rise < 0.0, "the glass should fall, it rose {rise} m");
}
